# net/: operator commands across a network (docs/security.md), label "net": two network
# namespaces joined by a veth pair, the board's command path (lqdg-command-rig, command_rig.cpp:
# the firmware's LcmCommands around the flight stack flying the simulated rig) in one, the
# operator (lqdg-cmd) and an attacker (lqdg-cmd-forge, command_forge.cpp) in the other. Needs
# root for `ip netns` (CI runs as root); skipped (77) where namespaces cannot be made. In the ci
# and the asan builds (docs/security.md, "Tests": under ASan the flood used to drown the
# operator's disarm; the reader's cheap refusals and lqdg-cmd's fresh disarm resends fixed it).
find_package(CLI11 REQUIRED)
if(TARGET lqdg-cmd AND TARGET lqdg_sil_host)
  add_executable(lqdg-command-rig command_rig.cpp)
  target_link_libraries(lqdg-command-rig PRIVATE lqdg_command_lcm lqdg_sil_host lqdg_flight_setup lqdg::socketcan
                        lqdg::design_instances lqdg_rt CLI11::CLI11 lqdg_warnings)
  target_include_directories(lqdg-command-rig PRIVATE ${PROJECT_SOURCE_DIR})
  add_executable(lqdg-cmd-forge command_forge.cpp)
  target_link_libraries(lqdg-cmd-forge PRIVATE lqdg_command_lcm CLI11::CLI11 lqdg_warnings)

  # The harness is not SCHED_FIFO and CI runs two tests at once: the copy of the configuration
  # widens the loop's timing limits (as the VM flight does), which this test does not judge.
  set(net_config ${CMAKE_CURRENT_BINARY_DIR}/net_rig.toml)
  add_test(NAME net_commands
           COMMAND bash -c "sed -e 's/^loop_late_s = [0-9.]*/loop_late_s = 0.25/' -e 's/^ahrs_timeout_s = [0-9.]*/ahrs_timeout_s = 0.25/' -e 's/^esc_timeout_s = [0-9.]*/esc_timeout_s = 0.25/' -e 's/^ahrs_max_age_s = [0-9.]*/ahrs_max_age_s = 0.25/' \"$0\" > \"$1\" && exec bash \"$2\" \"$3\" \"$4\" \"$5\" \"$1\" \"$6\""
                   ${PROJECT_SOURCE_DIR}/config/rig.toml ${net_config}
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_command_netns.sh
                   $<TARGET_FILE:lqdg-command-rig> $<TARGET_FILE:lqdg-cmd>
                   $<TARGET_FILE:lqdg-cmd-forge> ${CMAKE_CURRENT_BINARY_DIR}/net_commands)
  set_tests_properties(net_commands PROPERTIES LABELS "net;firmware;netns" SKIP_RETURN_CODE 77
                       TIMEOUT 300)
endif()
