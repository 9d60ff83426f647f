find_package(GTest REQUIRED)
include(GoogleTest)

# lqdg_add_test(<name> SOURCES <files...> [LIBS <targets...>] [LABELS <labels...>])
# One executable per subsystem; every gtest case becomes its own ctest test.
function(lqdg_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE lqdg::core GTest::gtest_main lqdg_warnings ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    LQDG_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    LQDG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

find_package(nlohmann_json 3 REQUIRED)
lqdg_add_test(test_config SOURCES test_config.cpp LIBS lqdg::config)

lqdg_add_test(test_riccati SOURCES test_riccati.cpp
              LIBS nlohmann_json::nlohmann_json lqdg::design_instances)
lqdg_add_test(test_no_heap SOURCES test_no_heap.cpp LIBS lqdg::design_instances)

# Controllers, mixer and the control loop (issue 3).
lqdg_add_test(test_mixer SOURCES test_mixer.cpp LABELS loop)
lqdg_add_test(test_controller SOURCES test_controller.cpp LIBS lqdg::design_instances LABELS loop)
lqdg_add_test(test_loop SOURCES test_loop.cpp LIBS lqdg::design_instances LABELS loop)
lqdg_add_test(test_loop_linear SOURCES test_loop_linear.cpp
              LIBS nlohmann_json::nlohmann_json lqdg::design_instances LABELS loop)

# lqdg-design (tools/): the JSON layer in gtest, the executable end to end in bash.
if(TARGET lqdg-design)
  lqdg_add_test(test_design_json SOURCES test_design_json.cpp LIBS lqdg_design_json)
  add_test(NAME cli_lqdg_design
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_lqdg_design.sh
                   $<TARGET_FILE:lqdg-design> ${CMAKE_CXX_COMPILER}
                   ${CMAKE_CURRENT_SOURCE_DIR}/cli ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_design)
  set_tests_properties(cli_lqdg_design PROPERTIES LABELS "cli" TIMEOUT 600)
endif()

# DroneCAN transport, message codecs, AHRS parser and node (issue 4); reference frames in
# tests/data/dronecan_vectors.json (tools/make-dronecan-vectors.sh).
lqdg_add_test(test_dronecan SOURCES test_dronecan.cpp LIBS nlohmann_json::nlohmann_json LABELS can)

# lqdg-candump (tools/): the decoder against the reference vectors in gtest, the executable in
# bash.
if(TARGET lqdg-candump)
  lqdg_add_test(test_candump SOURCES test_candump.cpp
                LIBS lqdg_candump_decode nlohmann_json::nlohmann_json LABELS can)
  add_test(NAME cli_lqdg_candump
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_lqdg_candump.sh
                   $<TARGET_FILE:lqdg-candump> ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_candump)
  set_tests_properties(cli_lqdg_candump PROPERTIES LABELS "cli;can" TIMEOUT 120)
endif()

# The fuzz targets' seed corpora, replayed once (the fuzz preset runs libFuzzer on them).
add_subdirectory(fuzz)

# The simulated rig of the SIL (sil/): plant dynamics, disturbance torques, AHRS model.
lqdg_add_test(test_plant SOURCES test_plant.cpp LIBS lqdg::sil LABELS sil)

# The SIL (sil/): scenarios, metrics and closed-loop flights in gtest, lqdg-sil end to end.
if(TARGET lqdg-sil)
  lqdg_add_test(test_sil SOURCES test_sil.cpp
                LIBS lqdg_sil_host lqdg::config lqdg::design_instances LABELS sil)
  add_test(NAME cli_lqdg_sil
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_lqdg_sil.sh
                   $<TARGET_FILE:lqdg-sil> ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_sil)
  set_tests_properties(cli_lqdg_sil PROPERTIES LABELS "cli;sil" TIMEOUT 600)
endif()

# LCM telemetry (issue 6; docs/telemetry.md), label "lcm": the SPSC queue; the publisher over
# memq://; UDP multicast end to end in a private network namespace (skipped, exit 77, where
# no namespace can be made); the Java types jar decoding C++'s bytes as lcm-spy does; and
# tools/lcm-spy. lqdg-lcm-peer (tests/lcm/lcm_peer.cpp) is the scripts' publisher, subscriber
# and sample writer.
find_package(Threads REQUIRED)
lqdg_add_test(test_spsc_queue SOURCES test_spsc_queue.cpp LIBS Threads::Threads LABELS lcm)
lqdg_add_test(test_telemetry_lcm SOURCES test_telemetry_lcm.cpp LIBS lqdg::telemetry_lcm
              LABELS lcm)
add_executable(lqdg-lcm-peer lcm/lcm_peer.cpp)
target_link_libraries(lqdg-lcm-peer PRIVATE lqdg::telemetry_lcm lqdg_warnings)
target_include_directories(lqdg-lcm-peer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME lcm_udpm_netns
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/test_udpm_netns.sh
                 $<TARGET_FILE:lqdg-lcm-peer> ${CMAKE_CURRENT_BINARY_DIR}/lcm_udpm_netns 1000)
set_tests_properties(lcm_udpm_netns PROPERTIES LABELS "lcm" SKIP_RETURN_CODE 77 TIMEOUT 60)

get_target_property(lqdg_types_jar lqdg_lcm_java LQDG_JAR)
# lcm-spy's classpath (jchart2d too: spy's type database scans lcm.jar's own classes).
find_file(LQDG_JCHART2D_JAR jchart2d.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(NOT LQDG_JCHART2D_JAR)
  message(FATAL_ERROR "/usr/share/java/jchart2d.jar not found: lcm-spy needs it. Install the "
                      "Debian package libjchart2d-java (apt-get install libjchart2d-java).")
endif()
set(lqdg_decode_dir ${CMAKE_CURRENT_BINARY_DIR}/lcm_java)
add_custom_command(
  OUTPUT ${lqdg_decode_dir}/DecodeCheck.class
  COMMAND ${CMAKE_COMMAND} -E make_directory ${lqdg_decode_dir}
  COMMAND ${LQDG_JAVAC} -encoding UTF-8 -Xlint:all -Werror
          -cp ${LQDG_LCM_JAVA_JAR}:${lqdg_types_jar} -d ${lqdg_decode_dir}
          ${CMAKE_CURRENT_SOURCE_DIR}/lcm/DecodeCheck.java
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lcm/DecodeCheck.java ${lqdg_types_jar} lqdg_lcm_java
  COMMENT "javac DecodeCheck.java"
  VERBATIM)
add_custom_target(lqdg_lcm_decode_check ALL DEPENDS ${lqdg_decode_dir}/DecodeCheck.class)
add_test(NAME lcm_java_decode
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/test_java_decode.sh
                 $<TARGET_FILE:lqdg-lcm-peer> ${LQDG_JAVA}
                 ${LQDG_LCM_JAVA_JAR}:${LQDG_JCHART2D_JAR}:${lqdg_types_jar}:${lqdg_decode_dir}
                 ${CMAKE_CURRENT_BINARY_DIR}/lcm_java_decode)
set_tests_properties(lcm_java_decode PROPERTIES LABELS "lcm" TIMEOUT 120)
add_test(NAME lcm_spy_script
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/test_lcm_spy_script.sh
                 ${PROJECT_SOURCE_DIR}/tools/lcm-spy ${lqdg_types_jar})
set_tests_properties(lcm_spy_script PROPERTIES LABELS "lcm" TIMEOUT 120)
if(TARGET lqdg-sil)
  # lqdg-sil itself publishing, received by a subscriber built from the same .lcm files.
  add_test(NAME lcm_sil_udpm_netns
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm/test_sil_udpm_netns.sh
                   $<TARGET_FILE:lqdg-lcm-peer> $<TARGET_FILE:lqdg-sil>
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_sil_udpm_netns)
  set_tests_properties(lcm_sil_udpm_netns PROPERTIES LABELS "lcm;sil" SKIP_RETURN_CODE 77
                       TIMEOUT 120)
endif()

# SocketCAN driver (issue 5): the logic that needs no kernel here; against a real kernel with
# vcan under qemu in vm/ (label vm).
lqdg_add_test(test_can_driver SOURCES test_can_driver.cpp LIBS lqdg::socketcan LABELS can)
if(TARGET lqdg_candump_decode)
  # Runs inside the VM only (tests/vm/guest_socketcan.sh): candump/cansend/cangen are its peers.
  add_executable(test_socketcan_vm vm/test_socketcan_vm.cpp)
  target_link_libraries(test_socketcan_vm PRIVATE lqdg::socketcan lqdg_candump_decode
                        GTest::gtest_main lqdg_warnings)
endif()

# The firmware (issue 5's driver in lqdg-fw): the command validation in gtest, the programs'
# refusals on this CAN-less host in bash; flying is vm_flight (vm/).
lqdg_add_test(test_firmware SOURCES test_firmware.cpp LIBS lqdg_command_lcm LABELS firmware)
if(TARGET lqdg-fw AND TARGET lqdg-rig-sim AND TARGET lqdg-cmd)
  add_test(NAME cli_lqdg_fw
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_lqdg_fw.sh $<TARGET_FILE:lqdg-fw>
                   $<TARGET_FILE:lqdg-rig-sim> $<TARGET_FILE:lqdg-cmd>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_lqdg_fw)
  set_tests_properties(cli_lqdg_fw PROPERTIES LABELS "cli;firmware" TIMEOUT 120)
endif()

# Tests in the qemu VM (label vm).
add_subdirectory(vm)
