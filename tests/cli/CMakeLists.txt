# cli/: every program end to end, in bash (checks.sh is the shared harness), label cli.

# lqdg_program(<var> <target>): how a bash test starts <target>. Natively its file; in a cross
# build (the aarch64 preset) a generated wrapper that starts it under
# CMAKE_CROSSCOMPILING_EMULATOR (qemu-aarch64 -L <sysroot>), so the same scripts test the
# arm64 programs. Empty when a cross build has no emulator (the test is then not added).
function(lqdg_program var target)
  if(NOT CMAKE_CROSSCOMPILING)
    set(${var} $<TARGET_FILE:${target}> PARENT_SCOPE)
  elseif(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "\" \"" emulator)
    set(wrapper ${CMAKE_CURRENT_BINARY_DIR}/emulated/${target})
    file(GENERATE OUTPUT ${wrapper}
         CONTENT "#!/bin/sh\nexec \"${emulator}\" \"$<TARGET_FILE:${target}>\" \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                          WORLD_READ WORLD_EXECUTE)
    set(${var} ${wrapper} PARENT_SCOPE)
  else()
    set(${var} "" PARENT_SCOPE)
  endif()
endfunction()

if(TARGET lqdg-design)
  add_test(NAME cli_lqdg_design
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_design.sh
                   $<TARGET_FILE:lqdg-design> ${CMAKE_CXX_COMPILER}
                   ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_design)
  set_tests_properties(cli_lqdg_design PROPERTIES LABELS "cli" TIMEOUT 600)
endif()
if(TARGET lqdg-candump)
  add_test(NAME cli_lqdg_candump
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_candump.sh
                   $<TARGET_FILE:lqdg-candump> ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_candump)
  set_tests_properties(cli_lqdg_candump PROPERTIES LABELS "cli;can" TIMEOUT 120)
endif()
if(TARGET lqdg-sil)
  add_test(NAME cli_lqdg_sil
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_sil.sh
                   $<TARGET_FILE:lqdg-sil> ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_sil)
  set_tests_properties(cli_lqdg_sil PROPERTIES LABELS "cli;sil" TIMEOUT 600)
endif()
if(TARGET lqdg-sweep)
  add_test(NAME cli_lqdg_sweep
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_sweep.sh
                   $<TARGET_FILE:lqdg-sweep> ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_sweep)
  set_tests_properties(cli_lqdg_sweep PROPERTIES LABELS "cli;sil" TIMEOUT 300)
endif()
# The firmware's and the rig simulator's refusals on this CAN-less host; flying is vm_flight.
if(TARGET lqdg-fw AND TARGET lqdg-rig-sim AND TARGET lqdg-cmd)
  lqdg_program(fw lqdg-fw)
  lqdg_program(rig_sim lqdg-rig-sim)
  lqdg_program(cmd lqdg-cmd)
endif()
if(fw AND rig_sim AND cmd)
  add_test(NAME cli_lqdg_fw
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lqdg_fw.sh ${fw} ${rig_sim} ${cmd}
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_fw)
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
if(TARGET lqdg-design AND TARGET lqdg-candump)
  add_test(NAME cli_readme
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_readme.sh ${PROJECT_SOURCE_DIR}/README.md
                   $<TARGET_FILE_DIR:lqdg-design> ${CMAKE_CURRENT_BINARY_DIR}/cli_readme)
  set_tests_properties(cli_readme PROPERTIES LABELS "cli" TIMEOUT 600)
endif()
add_test(NAME cli_readme_catches_failures
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_readme_selftest.sh
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_readme_selftest)
set_tests_properties(cli_readme_catches_failures PROPERTIES LABELS "cli" TIMEOUT 120)
