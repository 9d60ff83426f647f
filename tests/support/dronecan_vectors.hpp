// The reference vectors of the DroneCAN tests: tests/data/dronecan_vectors.json, made by
// tools/python/make_dronecan_vectors.py (tools/scripts/make-dronecan-vectors.sh) with the PyPI
// `dronecan` package, an independent implementation. Loading, the reference's frames, and
// float32 comparison bit for bit. Test-only code.
#pragma once

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/dronecan_frames.hpp"

namespace lqdg::test {

using json = nlohmann::json;

/// The whole file (null when it is missing).
inline const json& vectors() {
  static const json j = [] {
    std::ifstream f(std::string(LQDG_TEST_DATA_DIR) + "/dronecan_vectors.json");
    if (!f) return json();
    return json::parse(f);
  }();
  return j;
}

/// The reference transfers (a failure when the file is missing).
inline const json& transfers() {
  const json& v = vectors();
  EXPECT_TRUE(v.contains("transfers")) << "tests/data/dronecan_vectors.json missing; run "
                                          "tools/scripts/make-dronecan-vectors.sh";
  static const json empty = json::array();
  return v.contains("transfers") ? v["transfers"] : empty;
}

/// The reference's frames of one transfer.
inline std::vector<dc::CanFrame> frames_of(const json& v) {
  std::vector<dc::CanFrame> out;
  for (const json& f : v["frames"]) {
    out.push_back(frame(f[0].get<std::uint32_t>(), from_hex(f[1].get<std::string>())));
  }
  return out;
}

inline float f32(std::uint32_t bits) {
  return std::bit_cast<float>(bits);
}

/// ours == the reference's float32 (bit for bit; any NaN for a NaN).
inline ::testing::AssertionResult same_float(float ours, std::uint32_t ref) {
  if (std::isnan(f32(ref))) {
    if (std::isnan(ours)) return ::testing::AssertionSuccess();
  } else if (std::bit_cast<std::uint32_t>(ours) == ref) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "ours " << ours << " (0x" << std::hex << std::bit_cast<std::uint32_t>(ours)
         << ") reference " << f32(ref) << " (0x" << ref << ")";
}

// The reference's type names, as the vectors' "type" field spells them.
inline const std::string kRaw = "uavcan.equipment.esc.RawCommand";
inline const std::string kStatus = "uavcan.equipment.esc.Status";
inline const std::string kSolution = "uavcan.equipment.ahrs.Solution";
inline const std::string kNodeStatus = "uavcan.protocol.NodeStatus";
inline const std::string kInfoReq = "uavcan.protocol.GetNodeInfo.Request";
inline const std::string kInfoResp = "uavcan.protocol.GetNodeInfo.Response";

}  // namespace lqdg::test
