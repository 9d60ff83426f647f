// The transfer CRC (include/lqdg/dronecan/crc.hpp): the specification's check value, the
// per-type seeds docs/dronecan.md lists, and random data against tests/data/dronecan_vectors.json
// (tools/python/make_dronecan_vectors.py, the PyPI `dronecan` package).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "lqdg/dronecan/crc.hpp"
#include "support/dronecan_vectors.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)

TEST(DroneCanCrc, CheckValueAndSeeds) {
  const std::string s = "123456789";
  const Bytes b(s.begin(), s.end());
  EXPECT_EQ(dc::crc16_add(dc::kCrcInitial, b), 0x29B1U);
  // the seeds quoted in the notes, from the signatures
  EXPECT_EQ(dc::crc16_of_signature(0x217F5C87D7EC951DULL), 0xE4B8U);
  EXPECT_EQ(dc::crc16_of_signature(0xA9AF28AEA2FBB254ULL), 0x1591U);
  EXPECT_EQ(dc::crc16_of_signature(0x72A63A3C6F41FA9BULL), 0x2055U);
  EXPECT_EQ(dc::crc16_of_signature(0x8280632C40E574B5ULL), 0x4E3EU);
  EXPECT_EQ(dc::crc16_of_signature(0x0F0868D0C1A7C6F1ULL), 0xBE5FU);
}

TEST(DroneCanCrc, MatchesReference) {
  const json& v = vectors();
  ASSERT_TRUE(v.contains("crc"));
  ASSERT_GT(v["crc"].size(), 100U);
  for (const json& c : v["crc"]) {
    const Bytes data = from_hex(c[1].get<std::string>());
    EXPECT_EQ(dc::crc16_add(c[0].get<std::uint16_t>(), data), c[2].get<std::uint16_t>())
        << c[1].get<std::string>();
  }
}

}  // namespace
