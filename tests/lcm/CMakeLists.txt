# lcm/: LCM telemetry end to end (docs/telemetry.md), label "lcm": UDP multicast in a private
# network namespace (skipped, exit 77, where no namespace can be made); where Java is, the
# Java types jar decoding C++'s bytes as lcm-spy does, and tools/lcm-spy. lqdg-lcm-peer
# (lcm_peer.cpp) is the scripts' publisher, subscriber and sample writer.
add_executable(lqdg-lcm-peer lcm_peer.cpp)
target_link_libraries(lqdg-lcm-peer PRIVATE lqdg::telemetry_lcm lqdg_warnings)
target_include_directories(lqdg-lcm-peer PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# lqdg-lcm-logcheck (log_check.cpp): records an LCM log, and joins a recorded SIL log's truth
# and telemetry on (flight_id, step) into the SIL's CSV (lcm_sil_log_join).
add_executable(lqdg-lcm-logcheck log_check.cpp)
target_link_libraries(lqdg-lcm-logcheck PRIVATE lqdg::telemetry_lcm lqdg_warnings)
add_test(NAME lcm_udpm_netns
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_udpm_netns.sh
                 $<TARGET_FILE:lqdg-lcm-peer> ${CMAKE_CURRENT_BINARY_DIR}/lcm_udpm_netns 1000)
set_tests_properties(lcm_udpm_netns PROPERTIES LABELS "lcm;netns" SKIP_RETURN_CODE 77 TIMEOUT 60)

# The Java side (lcm_java_decode, lcm_spy_script) needs the types jar (lcm/CMakeLists.txt builds
# it when javac, jar, java and lcm.jar are there) and jchart2d.jar (lcm-spy's classpath: spy's
# type database scans lcm.jar's own classes). Without them those two tests are not defined and
# the configure says which Debian packages would add them; everything else here is C++.
# -DLQDG_JCHART2D_JAR=/nonexistent (or -DLQDG_JAVAC=/nonexistent) configures as without them.
# This machine's jar in a cross build too (Java is not the target's; the tests are labelled java).
find_file(LQDG_JCHART2D_JAR jchart2d.jar PATHS /usr/share/java NO_DEFAULT_PATH
          NO_CMAKE_FIND_ROOT_PATH)
set(lqdg_java_tests_missing "")
if(NOT TARGET lqdg_lcm_java)
  get_property(lqdg_java_tests_missing GLOBAL PROPERTY LQDG_JAVA_PACKAGES_MISSING)
endif()
if(NOT LQDG_JCHART2D_JAR OR NOT EXISTS "${LQDG_JCHART2D_JAR}")
  list(APPEND lqdg_java_tests_missing libjchart2d-java)
endif()
if(lqdg_java_tests_missing)
  list(JOIN lqdg_java_tests_missing " " packages)
  message(STATUS "Tests lcm_java_decode and lcm_spy_script not defined (they run Java): "
                 "install the Debian packages ${packages} (apt-get install ${packages}) "
                 "to add them.")
else()
  get_target_property(lqdg_types_jar lqdg_lcm_java LQDG_JAR)
  set(lqdg_decode_dir ${CMAKE_CURRENT_BINARY_DIR}/lcm_java)
  add_custom_command(
    OUTPUT ${lqdg_decode_dir}/DecodeCheck.class
    COMMAND ${CMAKE_COMMAND} -E make_directory ${lqdg_decode_dir}
    COMMAND ${LQDG_JAVAC} -encoding UTF-8 -Xlint:all -Werror
            -cp ${LQDG_LCM_JAVA_JAR}:${lqdg_types_jar} -d ${lqdg_decode_dir}
            ${CMAKE_CURRENT_SOURCE_DIR}/DecodeCheck.java
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/DecodeCheck.java ${lqdg_types_jar} lqdg_lcm_java
    COMMENT "javac DecodeCheck.java"
    VERBATIM)
  add_custom_target(lqdg_lcm_decode_check ALL DEPENDS ${lqdg_decode_dir}/DecodeCheck.class)
  add_test(NAME lcm_java_decode
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_java_decode.sh
                   $<TARGET_FILE:lqdg-lcm-peer> ${LQDG_JAVA}
                   ${LQDG_LCM_JAVA_JAR}:${LQDG_JCHART2D_JAR}:${lqdg_types_jar}:${lqdg_decode_dir}
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_java_decode)
  set_tests_properties(lcm_java_decode PROPERTIES LABELS "lcm;java" TIMEOUT 120)
  # lcm-spy's window under Xvfb against a live SIL flight: every channel decoded (SpyCheck.java
  # reads spy's channel table in its JVM); skipped (77) without Xvfb or a JRE with AWT.
  if(TARGET lqdg-sil)
    add_custom_command(
      OUTPUT ${lqdg_decode_dir}/SpyCheck.class
      COMMAND ${CMAKE_COMMAND} -E make_directory ${lqdg_decode_dir}
      COMMAND ${LQDG_JAVAC} -encoding UTF-8 -Xlint:all -Werror
              -cp ${LQDG_LCM_JAVA_JAR}:${LQDG_JCHART2D_JAR} -d ${lqdg_decode_dir}
              ${CMAKE_CURRENT_SOURCE_DIR}/SpyCheck.java
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/SpyCheck.java
      COMMENT "javac SpyCheck.java"
      VERBATIM)
    add_custom_target(lqdg_lcm_spy_check ALL DEPENDS ${lqdg_decode_dir}/SpyCheck.class)
    add_test(NAME lcm_spy_xvfb
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lcm_spy_xvfb.sh ${LQDG_JAVA}
                     ${LQDG_LCM_JAVA_JAR}:${LQDG_JCHART2D_JAR}:${lqdg_types_jar}:${lqdg_decode_dir}
                     $<TARGET_FILE:lqdg-sil> ${CMAKE_CURRENT_BINARY_DIR}/lcm_spy_xvfb)
    set_tests_properties(lcm_spy_xvfb PROPERTIES LABELS "lcm;sil;java;netns" SKIP_RETURN_CODE 77
                         TIMEOUT 180)
  endif()
  add_test(NAME lcm_spy_script
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lcm_spy_script.sh
                   ${PROJECT_SOURCE_DIR}/tools/lcm-spy ${lqdg_types_jar})
  set_tests_properties(lcm_spy_script PROPERTIES LABELS "lcm;java" TIMEOUT 120)
endif()
if(TARGET lqdg-sil)
  lqdg_program(logcheck lqdg-lcm-logcheck)
  lqdg_program(sil lqdg-sil)
endif()
if(sil AND logcheck)
  # lqdg-sil itself publishing, received by a subscriber built from the same .lcm files.
  add_test(NAME lcm_sil_udpm_netns
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sil_udpm_netns.sh
                   $<TARGET_FILE:lqdg-lcm-peer> $<TARGET_FILE:lqdg-sil>
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_sil_udpm_netns)
  set_tests_properties(lcm_sil_udpm_netns PROPERTIES LABELS "lcm;sil;netns" SKIP_RETURN_CODE 77
                       TIMEOUT 120)
  # A recorded log of two SIL flights: truth and telemetry join on (flight_id, step), and the
  # pairs give back, byte for byte, the CSVs lqdg-sil wrote (issue 14).
  add_test(NAME lcm_sil_log_join
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sil_log_join.sh
                   ${logcheck} ${sil} ${CMAKE_CURRENT_BINARY_DIR}/lcm_sil_log_join)
  set_tests_properties(lcm_sil_log_join PROPERTIES LABELS "lcm;sil;netns" SKIP_RETURN_CODE 77
                       TIMEOUT 120 FIXTURES_SETUP lqdg_sil_log)
  # lqdg-log record (tools/lqdg_log_record.cpp) on two SIL flights: 0 lost, the log joins into
  # lqdg-sil's CSVs, lcm-logplayer plays it, a partial playback is reported, refusals.
  if(TARGET lqdg-log-record)
    add_test(NAME lcm_log_record
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_log_record.sh
                     $<TARGET_FILE:lqdg-log-record> $<TARGET_FILE:lqdg-lcm-logcheck>
                     $<TARGET_FILE:lqdg-sil> ${CMAKE_CURRENT_BINARY_DIR}/lcm_log_record)
    set_tests_properties(lcm_log_record PROPERTIES LABELS "lcm;sil;netns" SKIP_RETURN_CODE 77
                         TIMEOUT 120 FIXTURES_SETUP lqdg_recorded_log)
  endif()
  # lqdg-log csv (tools/python/lqdg_log) on that log gives back lqdg-sil's CSVs byte for byte;
  # lqdg-log mcap's file, read back with the mcap package's reader, holds every message. Need a
  # Python with the PyPI packages ($LQDG_PYTHON, which tools/quickstart test sets, or
  # <repo>/.venv): skipped (77) without one, failed if $LQDG_PYTHON lacks them.
  get_target_property(lqdg_lcm_py_dir lqdg_lcm_python LQDG_PYTHON_DIR)
  # The log is the one lqdg-log record wrote in lcm_log_record (two flights, lqdg and lqr).
  add_test(NAME lcm_log_csv
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_log_csv.sh ${lqdg_lcm_py_dir}
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_log_record
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_log_csv)
  set_tests_properties(lcm_log_csv PROPERTIES LABELS "lcm;sil;netns" SKIP_RETURN_CODE 77 TIMEOUT 90
                       FIXTURES_REQUIRED lqdg_recorded_log)
  add_test(NAME lcm_log_mcap
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_log_mcap.sh ${lqdg_lcm_py_dir}
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_log_record
                   ${CMAKE_CURRENT_BINARY_DIR}/lcm_log_mcap)
  set_tests_properties(lcm_log_mcap PROPERTIES LABELS "lcm;sil;netns" SKIP_RETURN_CODE 77 TIMEOUT 60
                       FIXTURES_REQUIRED lqdg_recorded_log)
endif()

