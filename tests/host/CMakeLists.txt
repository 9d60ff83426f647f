# host/: the libraries of src/: file inputs, the strict TOML reader and the rig config loader,
# the JSON design layer and the rig report, the candump decoder, the SocketCAN driver, LCM
# telemetry and commands.
lqdg_add_test(test_design_json SOURCES test_design_json.cpp LIBS lqdg_design_report)
lqdg_add_test(test_candump SOURCES test_candump.cpp
              LIBS lqdg_candump_decode nlohmann_json::nlohmann_json LABELS can)
# The SocketCAN driver's logic on this CAN-less host; against a real kernel: tests/vm/.
lqdg_add_test(test_socketcan SOURCES test_socketcan.cpp LIBS lqdg::socketcan LABELS can)
lqdg_add_test(test_telemetry_lcm SOURCES test_telemetry_lcm.cpp LIBS lqdg::telemetry_lcm
              LABELS lcm)
# lqdg-log record's loss counting (step numbers per flight, the publisher's stats_t counts).
lqdg_add_test(test_log_recorder SOURCES test_log_recorder.cpp LIBS lqdg_log_recorder
              LABELS lcm)
# Operator commands (docs/security.md): the MAC, keys, replay guard and verifier against the
# reference vectors of tools/python/make_command_vectors.py; the reader and lqdg-cmd's link
# against each other over UDP multicast in a private network namespace (one ctest, run by
# tests/support/in_netns.sh; skipped, 77, where no namespace can be made).
lqdg_add_test(test_command_auth SOURCES test_command_auth.cpp
              LIBS lqdg_command_lcm nlohmann_json::nlohmann_json LABELS firmware)
add_executable(test_command_lcm test_command_lcm.cpp)
target_link_libraries(test_command_lcm PRIVATE lqdg_operator_link lqdg::design_instances
                      GTest::gtest_main lqdg_warnings)
target_include_directories(test_command_lcm PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_test(NAME test_command_lcm
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/support/in_netns.sh
                 $<TARGET_FILE:test_command_lcm>)
set_tests_properties(test_command_lcm PROPERTIES LABELS "firmware;lcm;netns" SKIP_RETURN_CODE 77
                     TIMEOUT 120)
# The loop's timing histograms (header-only; lqdg-fw records into them, LQDG_STATS reports).
lqdg_add_test(test_latency_histogram SOURCES test_latency_histogram.cpp LIBS lqdg_rt
              LABELS firmware)
lqdg_add_test(test_config_toml SOURCES test_config_toml.cpp LIBS lqdg::config)
lqdg_add_test(test_text_file SOURCES test_text_file.cpp LIBS lqdg_host_io Threads::Threads)
lqdg_add_test(test_text_format SOURCES test_text_format.cpp LIBS lqdg_host_io)
lqdg_add_test(test_cli SOURCES test_cli.cpp LIBS lqdg_cli)
lqdg_add_test(test_toml_reader SOURCES test_toml_reader.cpp LIBS lqdg_host_io)
# The H-infinity norms, margins and LQIR-DG certificate (src/robustness.cpp) against
# tests/data/robustness_reference.json (scipy, SLICOT, python-control).
lqdg_add_test(test_robustness SOURCES test_robustness.cpp LIBS lqdg_design_report lqdg::config)
