// DSDL bit packing, the integer casts and float16 (include/lqdg/dronecan/bits.hpp).
//
// The constants written here are the specification's own vectors (bit packing) and the
// float16 tie docs/dronecan.md describes; the float16 conversions in both directions are
// checked against tests/data/dronecan_vectors.json (the PyPI `dronecan` package's, made by
// tools/python/make_dronecan_vectors.py).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "lqdg/dronecan/bits.hpp"
#include "support/dronecan_vectors.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)

TEST(DroneCanBits, SpecificationVector) {
  // DSDL spec, "Bit and byte ordering": 0xBEDA as truncated uint12, -1 as int3, -5 as int4,
  // -1 as int2, 0x88 as truncated uint4 -> DA EF 7C 00.
  std::array<std::uint8_t, 4> buf{0xAA, 0xAA, 0xAA, 0xAA};
  dc::BitWriter w(buf);
  w.write_unsigned(dc::truncate_unsigned(0xBEDA, 12), 12);
  w.write_signed(-1, 3);
  w.write_signed(-5, 4);
  w.write_signed(-1, 2);
  w.write_unsigned(dc::truncate_unsigned(0x88, 4), 4);
  EXPECT_FALSE(w.overflow());
  EXPECT_EQ(w.size_bytes(), 4U);
  EXPECT_EQ(buf, (std::array<std::uint8_t, 4>{0xDA, 0xEF, 0x7C, 0x00}));

  dc::BitReader r(buf);
  EXPECT_EQ(r.read_unsigned(12), 0xEDAU);
  EXPECT_EQ(r.read_signed(3), -1);
  EXPECT_EQ(r.read_signed(4), -5);
  EXPECT_EQ(r.read_signed(2), -1);
  EXPECT_EQ(r.read_unsigned(4), 0x8U);
  EXPECT_FALSE(r.truncated());
}

TEST(DroneCanBits, RandomFieldsRoundTripAndBoundsAreKept) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    std::array<unsigned, 12> widths{};
    std::array<std::uint64_t, 12> values{};
    std::vector<std::uint8_t> buf(40);  // exactly sized: ASan sees any overrun
    dc::BitWriter w(buf);
    std::size_t bits = 0;
    for (std::size_t i = 0; i < widths.size(); ++i) {
      widths[i] = 1U + static_cast<unsigned>(rng() % 64U);
      values[i] = dc::truncate_unsigned(rng(), widths[i]);
      w.write_unsigned(values[i], widths[i]);
      if (!w.overflow()) bits += widths[i];
    }
    EXPECT_EQ(w.bit_offset(), bits);
    dc::BitReader r(std::span<const std::uint8_t>(buf.data(), (bits + 7) / 8));
    for (std::size_t i = 0; i < widths.size(); ++i) {
      const std::uint64_t got = r.read_unsigned(widths[i]);
      if (r.truncated()) {
        EXPECT_EQ(got, 0U);
        break;
      }
      EXPECT_EQ(got, values[i]) << "field " << i << " width " << widths[i];
    }
  }
  // reading past the end: 0 and a sticky flag, never a byte beyond the span
  const std::vector<std::uint8_t> one{0xFF};
  dc::BitReader r(one);
  EXPECT_EQ(r.read_unsigned(7), 0x7FU);
  EXPECT_EQ(r.read_unsigned(2), 0U);
  EXPECT_TRUE(r.truncated());
  std::vector<std::uint8_t> small(2);
  dc::BitWriter w(small);
  w.write_unsigned(0xFFFF, 16);
  w.write_unsigned(1, 1);
  EXPECT_TRUE(w.overflow());
  EXPECT_EQ(w.size_bytes(), 2U);
}

TEST(DroneCanBits, Float16FieldsAreThe16BitFieldAtEveryOffset) {
  // write_f16 / read_f16 store two bytes directly at a byte boundary (bits.hpp): at every bit
  // offset, with room and without, they give the bytes, offsets and flags of the general
  // 16-bit field, and read back what was written.
  std::mt19937_64 rng(9);
  for (unsigned lead = 0; lead < 24U; ++lead) {
    for (std::size_t size = 0; size <= 6U; ++size) {
      const auto h = static_cast<std::uint16_t>(rng());
      const auto pre = dc::truncate_unsigned(rng(), lead);
      std::vector<std::uint8_t> a(size), b(size);  // exactly sized: ASan sees any overrun
      dc::BitWriter wa(a), wb(b);
      wa.write_unsigned(pre, lead);
      wb.write_unsigned(pre, lead);
      wa.write_f16(h);
      wb.write_unsigned(h, 16);
      wa.write_f16(h);  // a second one: after an overflow nothing more is written
      wb.write_unsigned(h, 16);
      ASSERT_EQ(a, b) << "lead " << lead << " size " << size;
      ASSERT_EQ(wa.bit_offset(), wb.bit_offset());
      ASSERT_EQ(wa.overflow(), wb.overflow());

      dc::BitReader ra(a), rb(a);
      EXPECT_EQ(ra.read_unsigned(lead), rb.read_unsigned(lead));
      const std::uint16_t got = ra.read_f16();
      EXPECT_EQ(got, static_cast<std::uint16_t>(rb.read_unsigned(16)));
      EXPECT_EQ(ra.bit_offset(), rb.bit_offset());
      EXPECT_EQ(ra.truncated(), rb.truncated());
      if (!wa.overflow()) {
        EXPECT_EQ(got, h);  // everything fitted
      }
    }
  }
}

TEST(DroneCanBits, Casts) {
  EXPECT_EQ(dc::saturate_signed(9000, 14), 8191);
  EXPECT_EQ(dc::saturate_signed(-9000, 14), -8192);
  EXPECT_EQ(dc::saturate_signed(-5, 14), -5);
  EXPECT_EQ(dc::saturate_unsigned(200, 7), 127U);
  EXPECT_EQ(dc::saturate_unsigned(~0ULL, 64), ~0ULL);
  EXPECT_EQ(dc::truncate_unsigned(0x1234'5678'9ABC'DEF0ULL, 56), 0x34'5678'9ABC'DEF0ULL);
  EXPECT_EQ(dc::signed_min(18), -131072);
  EXPECT_EQ(dc::signed_max(18), 131071);
}

// ---------------------------------------------------------------------------------------------
// float16

TEST(DroneCanFloat16, TieRoundsAwayFromZero) {
  // the notes: the reference rounds exact ties away from zero
  EXPECT_EQ(dc::f16_from_float(1.91845703125F), 0x3FADU);
  EXPECT_EQ(dc::f16_from_float(-1.91845703125F), 0xBFADU);
  EXPECT_EQ(dc::f16_saturated(std::nanf("")), 0x7FFFU);
  EXPECT_EQ(dc::f16_saturated(1e9F), 0x7BFFU);  // 65504
  EXPECT_EQ(dc::f16_saturated(-INFINITY), 0xFBFFU);
  EXPECT_EQ(dc::f16_truncated(65505.0F), 0x7C00U);
  EXPECT_EQ(dc::f16_from_float(INFINITY), 0x7C00U);
}

TEST(DroneCanFloat16, FromFloat32MatchesReference) {
  const json& v = vectors();
  ASSERT_TRUE(v.contains("f32_to_f16"));
  ASSERT_GT(v["f32_to_f16"].size(), 1000U);
  for (const json& c : v["f32_to_f16"]) {
    const auto bits = c[0].get<std::uint32_t>();
    const float f = f32(bits);
    EXPECT_EQ(dc::f16_bits_from_f32_bits(bits), c[1].get<std::uint16_t>()) << std::hex << bits;
    EXPECT_EQ(dc::f16_saturated(f), c[2].get<std::uint16_t>()) << std::hex << bits;
    EXPECT_EQ(dc::f16_truncated(f), c[3].get<std::uint16_t>()) << std::hex << bits;
  }
}

TEST(DroneCanFloat16, ToFloat32MatchesReference) {
  const json& v = vectors();
  ASSERT_TRUE(v.contains("f16_to_f32"));
  ASSERT_GT(v["f16_to_f32"].size(), 1000U);
  for (const json& c : v["f16_to_f32"]) {
    const auto h = c[0].get<std::uint16_t>();
    EXPECT_TRUE(same_float(dc::float_from_f16(h), c[1].get<std::uint32_t>())) << std::hex << h;
  }
}

TEST(DroneCanFloat16, EveryFloat16SurvivesARoundTrip) {
  for (std::uint32_t h = 0; h <= 0xFFFFU; ++h) {
    const auto h16 = static_cast<std::uint16_t>(h);
    const float f = dc::float_from_f16(h16);
    if (std::isnan(f)) {
      EXPECT_EQ(dc::f16_from_float(f) & 0x7FFFU, 0x7FFFU);
    } else {
      EXPECT_EQ(dc::f16_from_float(f), h16) << std::hex << h;
    }
  }
}

}  // namespace
