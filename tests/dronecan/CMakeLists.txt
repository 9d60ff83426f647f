# dronecan/: one file and one executable per module of include/lqdg/dronecan/ (label can):
# bits (bit packing, casts, float16), crc, can_id (CAN ID codec, frames_needed,
# encode_transfer), tx_queue, tx_guard, receiver (reassembly, corruption, eviction, timeouts,
# rejections, monitor mode), messages (the codecs against tests/data/dronecan_vectors.json,
# made by tools/scripts/make-dronecan-vectors.sh), ahrs (parser), esc (RawCommand map and
# tracker), node, settings; can_pressure checks the test checker that tx_guard and the VM's
# pressure test rely on. Shared helpers: support/dronecan_frames.hpp, dronecan_vectors.hpp.
#
# One executable per module rather than one for the folder: these units are light (no Eigen),
# so the extra links cost seconds, and each module's tests build and run (`test_receiver`)
# without the others; ahrs and esc each keep their own typed fixture DroneCanScalar, which two
# translation units of one executable could not (gtest refuses two fixture classes of one name).
# The SocketCAN driver (src/) is tested in host/test_socketcan.cpp.
foreach(module can_id tx_queue tx_guard can_pressure esc ahrs node settings)
  lqdg_add_test(test_${module} SOURCES test_${module}.cpp LABELS can)
endforeach()
foreach(module bits crc receiver messages)  # tests/data/dronecan_vectors.json
  lqdg_add_test(test_${module} SOURCES test_${module}.cpp LIBS nlohmann_json::nlohmann_json
                LABELS can)
endforeach()
