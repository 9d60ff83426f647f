// The transfer CRC (include/lqdg/dronecan/crc.hpp): the specification's check value, the
// per-type seeds docs/dronecan.md lists, and random data against tests/data/dronecan_vectors.json
// (tools/python/make_dronecan_vectors.py, the PyPI `dronecan` package).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <span>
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

/// The byte-at-a-time definition: the reference the two-byte loop is checked against.
std::uint16_t crc_bytewise(std::uint16_t crc, std::span<const std::uint8_t> bytes) {
  for (const std::uint8_t b : bytes) crc = dc::crc16_add(crc, b);
  return crc;
}

TEST(DroneCanCrc, TwoBytesAtATimeEqualsTheByteLoop) {
  // crc16_add takes two bytes per table step (crc.hpp); the byte-at-a-time definition is the
  // reference, over every length 0..131 (odd and even: the last byte alone) at start offsets
  // 0..3 in a buffer (alignment), with random seeds and data.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes buf(140);
  for (int trial = 0; trial < 20; ++trial) {
    for (auto& b : buf) b = static_cast<std::uint8_t>(byte(rng));
    const int hi = byte(rng);
    const auto seed = static_cast<std::uint16_t>(hi << 8 | byte(rng));
    for (std::size_t off = 0; off < 4; ++off) {
      for (std::size_t n = 0; n <= 131; ++n) {
        const std::span<const std::uint8_t> s(buf.data() + off, n);
        ASSERT_EQ(dc::crc16_add(seed, s), crc_bytewise(seed, s))
            << "length " << n << " offset " << off << " seed " << seed;
      }
    }
  }
  // one two-byte step into each of the second table's 256 entries (index (crc >> 8) ^ b0),
  // for several b0
  for (unsigned hi = 0; hi < 256U; ++hi) {
    for (unsigned b0 = 0; b0 < 256U; b0 += 51U) {
      const std::array<std::uint8_t, 2> two{static_cast<std::uint8_t>(b0), 0x5AU};
      const auto c = static_cast<std::uint16_t>(hi << 8 | 0x3CU);
      ASSERT_EQ(dc::crc16_add(c, two), crc_bytewise(c, two)) << hi << " " << b0;
    }
  }
}

}  // namespace
