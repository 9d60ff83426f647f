# host/: the libraries of src/ (the JSON design layer, the candump decoder, the SocketCAN
# driver, LCM telemetry and commands).
lqdg_add_test(test_design_json SOURCES test_design_json.cpp LIBS lqdg_design_json)
lqdg_add_test(test_candump SOURCES test_candump.cpp
              LIBS lqdg_candump_decode nlohmann_json::nlohmann_json LABELS can)
# The SocketCAN driver's logic on this CAN-less host; against a real kernel: tests/vm/.
lqdg_add_test(test_socketcan SOURCES test_socketcan.cpp LIBS lqdg::socketcan LABELS can)
lqdg_add_test(test_telemetry_lcm SOURCES test_telemetry_lcm.cpp LIBS lqdg::telemetry_lcm
              LABELS lcm)
lqdg_add_test(test_command_lcm SOURCES test_command_lcm.cpp LIBS lqdg_command_lcm
              LABELS firmware)
