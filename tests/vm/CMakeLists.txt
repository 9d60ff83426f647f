# Tests that need a real SocketCAN stack, run in a VM by tests/vm/vm-run.sh (a Debian kernel
# with vcan under qemu TCG; the build machines' kernel has no CAN). The kernel, busybox and
# can-utils are fetched once with apt-get download into <build>/vm-cache. The tests report
# "skipped" (exit 77) when qemu or the packages are not available. Run them with `ctest -L vm`.

# lqdg_add_vm_test(<name> SCRIPT <guest script> [FILES <files...>] [TIMEOUT <seconds>])
# SCRIPT (relative to the calling directory) runs in the guest as /opt/lqdg/guest.sh, in
# /opt/lqdg, with vcan0 up; its exit status is the test's. FILES (paths or generator
# expressions such as $<TARGET_FILE:tgt>) are copied to /opt/lqdg/<basename> with their shared
# libraries. TIMEOUT is ctest's (default 600); the VM itself gets 120 s less (half when
# TIMEOUT is under 240 s), which leaves time for a cold cache and makes a hung guest show up as
# vm-run.sh's "timed out" with the console in <name>.log rather than as a ctest kill.
function(lqdg_add_vm_test name)
  cmake_parse_arguments(PARSE_ARGV 1 VM "" "SCRIPT;TIMEOUT" "FILES")
  if(VM_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "lqdg_add_vm_test(${name}): unknown arguments ${VM_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT VM_SCRIPT)
    message(FATAL_ERROR "lqdg_add_vm_test(${name}): SCRIPT <guest script> is required")
  endif()
  if(NOT DEFINED VM_TIMEOUT)
    set(VM_TIMEOUT 600)
  endif()
  if(NOT VM_TIMEOUT MATCHES "^[1-9][0-9]*$" OR VM_TIMEOUT LESS 60)
    message(FATAL_ERROR "lqdg_add_vm_test(${name}): TIMEOUT must be at least 60 seconds")
  endif()
  if(VM_TIMEOUT LESS 240)
    math(EXPR vm_timeout "${VM_TIMEOUT} / 2")
  else()
    math(EXPR vm_timeout "${VM_TIMEOUT} - 120")
  endif()
  cmake_path(ABSOLUTE_PATH VM_SCRIPT BASE_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
             OUTPUT_VARIABLE script)

  add_test(NAME ${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vm-run.sh
                   --cache ${PROJECT_BINARY_DIR}/vm-cache
                   --log ${CMAKE_CURRENT_BINARY_DIR}/${name}.log
                   --timeout ${vm_timeout}
                   --script ${script} ${VM_FILES})
  # RESOURCE_LOCK: one VM test at a time, so two never prepare the cache at once (vm-run.sh
  # also locks it) and the TCG guests do not compete for the machine's two cores.
  set_tests_properties(${name} PROPERTIES
                       LABELS "vm" SKIP_RETURN_CODE 77 TIMEOUT ${VM_TIMEOUT}
                       RESOURCE_LOCK vm_cache)
endfunction()

# Runs inside the VM only (guest_socketcan.sh): candump/cansend/cangen are its peers.
if(TARGET lqdg_candump_decode)
  add_executable(test_socketcan_vm test_socketcan_vm.cpp)
  target_link_libraries(test_socketcan_vm PRIVATE lqdg::socketcan lqdg_candump_decode
                        GTest::gtest_main lqdg_warnings)
  target_include_directories(test_socketcan_vm PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()

# The bench itself: frames through vcan0 into candump, a tbf qdisc and txqueuelen on vcan0.
lqdg_add_vm_test(vm_smoke SCRIPT guest_smoke.sh)

# The SocketCAN driver against the real kernel, with candump, cansend and cangen as its peers
# (docs/socketcan.md): round trip, kernel timestamps, filters, error frames, interface down
# and up, open errors, and the pressure test.
if(TARGET test_socketcan_vm)
  lqdg_add_vm_test(vm_socketcan SCRIPT guest_socketcan.sh
                   FILES $<TARGET_FILE:test_socketcan_vm> TIMEOUT 600)
endif()

# The firmware flies the simulated rig over the real kernel's CAN stack: lqdg-fw and
# lqdg-rig-sim on vcan0, lqdg-cmd arming it and giving a setpoint over LCM, then the AHRS
# falls silent and the firmware must go FAILSAFE (tests/vm/guest_flight.sh).
# Not in the sanitizer build: ASan's slowdown on an emulated CPU would only make the flight
# miss real time (the test would report itself skipped); vm_socketcan runs there.
if(TARGET lqdg-fw AND TARGET lqdg-rig-sim AND TARGET lqdg-cmd AND NOT LQDG_SANITIZE)
  lqdg_add_vm_test(vm_flight SCRIPT guest_flight.sh
                   FILES $<TARGET_FILE:lqdg-fw> $<TARGET_FILE:lqdg-cmd>
                         $<TARGET_FILE:lqdg-rig-sim> ${PROJECT_SOURCE_DIR}/config/rig.toml
                   TIMEOUT 600)
  # Real time in an emulated CPU: nothing else may run beside it.
  set_tests_properties(vm_flight PROPERTIES RUN_SERIAL TRUE)
endif()

# The bench's own promise, without booting: no qemu, or no packages, is "skipped", never passed.
add_test(NAME vm_run_skips
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_vm_run_skips.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/vm-run.sh ${CMAKE_CURRENT_BINARY_DIR}/vm_run_skips)
set_tests_properties(vm_run_skips PROPERTIES LABELS "cli" TIMEOUT 120)

# The rig's board in the bench, for timing (tests/vm/board-vm.sh): Debian's arm64 PREEMPT_RT
# kernel under qemu-system-aarch64 (TCG), the arm64 package's lqdg-fw --sim-rig beside
# cyclictest (tools/board-check) for 30 s. Cross builds only (the aarch64 preset), label
# board_vm, excluded from that preset's test run: minutes of emulated CPU, and its figures are
# for docs/firmware.md, not a pass/fail of the code. Run it with
#   ctest --test-dir build/aarch64 -L board_vm --output-on-failure
if(CMAKE_CROSSCOMPILING AND LQDG_TARGET_SYSROOT AND TARGET lqdg-fw)
  add_test(NAME board_vm_timing
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/board-vm.sh
                   --cache ${PROJECT_BINARY_DIR}/board-vm-cache --sysroot ${LQDG_TARGET_SYSROOT}
                   --build ${PROJECT_BINARY_DIR} --duration 30
                   --log ${CMAKE_CURRENT_BINARY_DIR}/board_vm_timing.log --timeout 1500)
  # exit 1 is "measured, the loop's p99 over 1.1x cyclictest's": a figure, reported as a
  # failure so that it is seen.
  set_tests_properties(board_vm_timing PROPERTIES LABELS "board_vm" SKIP_RETURN_CODE 77
                       TIMEOUT 1800 RUN_SERIAL TRUE)
  # The arm64 flight on the same kernel (board-vm.sh --flight, tests/vm/guest_board_flight.sh):
  # the package installed with dpkg -i in the guest, lqdg-fw started with the installed unit's
  # ExecStart as the user lqdg, the package's lqdg-rig-sim on vcan, armed over LCM with the key
  # the postinst made; level hold, a setpoint and the failsafe checked as vm_flight does.
  # Four vCPUs, as the Raspberry Pi 4 / CM4 class board has cores. Label board_vm too (it needs
  # the arm64 build; docs/firmware.md "The board in the test bench"):
  #   ctest --test-dir build/aarch64 -R board_vm_flight --output-on-failure
  if(TARGET lqdg-rig-sim AND TARGET lqdg-cmd)
    add_test(NAME board_vm_flight
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/board-vm.sh --flight --cpus 4
                     --cache ${PROJECT_BINARY_DIR}/board-vm-cache --sysroot ${LQDG_TARGET_SYSROOT}
                     --build ${PROJECT_BINARY_DIR}
                     --log ${CMAKE_CURRENT_BINARY_DIR}/board_vm_flight.log --timeout 900)
    set_tests_properties(board_vm_flight PROPERTIES LABELS "board_vm" SKIP_RETURN_CODE 77
                         TIMEOUT 1200 RUN_SERIAL TRUE)
  endif()
endif()
