# dronecan/: transport, message codecs, AHRS parser, ESC tracker and node (label can); reference
# frames in tests/data/dronecan_vectors.json (tools/scripts/make-dronecan-vectors.sh). The
# transmit guard and the SocketCAN driver's logic that needs no kernel are in test_can_driver.
lqdg_add_test(test_dronecan SOURCES test_dronecan.cpp LIBS nlohmann_json::nlohmann_json LABELS can)
lqdg_add_test(test_can_driver SOURCES test_can_driver.cpp LIBS lqdg::socketcan LABELS can)
