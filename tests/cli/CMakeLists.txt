# cli/: every program end to end, in bash (checks.sh is the shared harness), label cli.

foreach(t lqdg-design lqdg-candump lqdg-sil lqdg-sweep lqdg-fw lqdg-rig-sim lqdg-cmd lqdg-log-record)
  if(TARGET ${t})
    lqdg_program(program_${t} ${t})
  endif()
endforeach()
if(program_lqdg-design)
  add_test(NAME cli_lqdg_design
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_design.sh
                   ${program_lqdg-design} ${CMAKE_CXX_COMPILER}
                   ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_design)
  set_tests_properties(cli_lqdg_design PROPERTIES LABELS "cli" TIMEOUT 600)
endif()
if(program_lqdg-candump)
  add_test(NAME cli_lqdg_candump
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_candump.sh
                   ${program_lqdg-candump} ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_candump)
  set_tests_properties(cli_lqdg_candump PROPERTIES LABELS "cli;can" TIMEOUT 120)
endif()
if(program_lqdg-sil)
  add_test(NAME cli_lqdg_sil
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_sil.sh
                   ${program_lqdg-sil} ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_sil)
  set_tests_properties(cli_lqdg_sil PROPERTIES LABELS "cli;sil" TIMEOUT 600)
endif()
if(program_lqdg-sweep)
  add_test(NAME cli_lqdg_sweep
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_sweep.sh
                   ${program_lqdg-sweep} ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_sweep)
  set_tests_properties(cli_lqdg_sweep PROPERTIES LABELS "cli;sil" TIMEOUT 300)
endif()
# The firmware's and the rig simulator's refusals on this CAN-less host; flying is vm_flight.
if(program_lqdg-fw AND program_lqdg-rig-sim AND program_lqdg-cmd)
  set(fw ${program_lqdg-fw})
  add_test(NAME cli_lqdg_fw
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_fw.sh ${fw} ${program_lqdg-rig-sim}
                   ${program_lqdg-cmd} ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_fw)
  set_tests_properties(cli_lqdg_fw PROPERTIES LABELS "cli;firmware" TIMEOUT 120)
  # lqdg-fw --sim-rig: the firmware binary flying the SIL's rig in-process, in real time.
  add_test(NAME cli_lqdg_fw_sim
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_fw_sim.sh ${fw}
                   ${PROJECT_SOURCE_DIR}/config/rig.toml ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_fw_sim)
  set_tests_properties(cli_lqdg_fw_sim PROPERTIES LABELS "cli;firmware" SKIP_RETURN_CODE 77
                       TIMEOUT 120)
endif()
# tools/board-check: cyclictest beside the firmware's loop (3 s; not in cross builds, where
# cyclictest would be this machine's and the firmware emulated).
if(TARGET lqdg-fw AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME cli_board_check
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_board_check.sh
                   ${PROJECT_SOURCE_DIR}/tools/board-check $<TARGET_FILE:lqdg-fw>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_board_check)
  set_tests_properties(cli_board_check PROPERTIES LABELS "cli;firmware" SKIP_RETURN_CODE 77
                       TIMEOUT 120 RUN_SERIAL TRUE)
endif()
# The README's examples after its first command, as a new user runs them (docs test), and a
# check that this test can fail.
# In a cross build the programs' directory is that of the emulator wrappers (lqdg_program).
if(program_lqdg-design AND program_lqdg-candump AND program_lqdg-sil)
  if(CMAKE_CROSSCOMPILING)
    set(readme_bin ${CMAKE_CURRENT_BINARY_DIR}/emulated)
  else()
    set(readme_bin $<TARGET_FILE_DIR:lqdg-design>)
  endif()
  add_test(NAME cli_readme
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_readme.sh ${PROJECT_SOURCE_DIR}/README.md
                   ${readme_bin} ${CMAKE_CURRENT_BINARY_DIR}/cli_readme)
  set_tests_properties(cli_readme PROPERTIES LABELS "cli" TIMEOUT 600)
endif()
add_test(NAME cli_readme_catches_failures
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_readme_selftest.sh
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_readme_selftest)
set_tests_properties(cli_readme_catches_failures PROPERTIES LABELS "cli" TIMEOUT 120)
