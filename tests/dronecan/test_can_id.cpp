// The CAN ID codec, frames_needed and splitting a transfer into frames
// (include/lqdg/dronecan/can_id.hpp).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "lqdg/dronecan/can_id.hpp"

namespace {

namespace dc = lqdg::dronecan;
using Bytes = std::vector<std::uint8_t>;

TEST(DroneCanTransport, CanIdFieldsRoundTrip) {
  dc::TransferMeta m{};
  m.priority = 20;
  m.data_type_id = 1030;
  m.source = 10;
  EXPECT_EQ(dc::make_can_id(m), 0x1404060AU);
  dc::TransferMeta s{};
  s.kind = dc::TransferKind::request;
  s.priority = 30;
  s.data_type_id = 1;
  s.source = 127;
  s.destination = 10;
  const std::uint32_t id = dc::make_can_id(s);
  EXPECT_EQ(dc::parse_can_id(id), s);
  const dc::TransferMeta anon = dc::parse_can_id((5U << 24) | (0x1234U << 10) | (2U << 8));
  EXPECT_TRUE(anon.anonymous);
  EXPECT_EQ(anon.discriminator, 0x1234U);
  EXPECT_EQ(anon.data_type_id, 2U);
  EXPECT_EQ(anon.priority, 5U);
}

TEST(DroneCanTransport, FramesNeededAndRefusals) {
  EXPECT_EQ(dc::frames_needed(0), 1U);
  EXPECT_EQ(dc::frames_needed(7), 1U);
  EXPECT_EQ(dc::frames_needed(8), 2U);   // 10 with the CRC
  EXPECT_EQ(dc::frames_needed(12), 2U);  // 14
  EXPECT_EQ(dc::frames_needed(13), 3U);
  EXPECT_EQ(dc::frames_needed(29), 5U);  // ahrs.Solution without covariances
  std::array<dc::CanFrame, 2> out{};
  const Bytes payload(20, 0x55);
  dc::TransferMeta m{};
  m.source = 10;
  EXPECT_EQ(dc::encode_transfer(m, 0xFFFF, payload, out), 0U);  // needs 4 frames
  m.source = 0;
  EXPECT_EQ(dc::encode_transfer(m, 0xFFFF, Bytes(3), out), 0U);  // no anonymous TX
  m.source = 10;
  m.priority = 32;
  EXPECT_EQ(dc::encode_transfer(m, 0xFFFF, Bytes(3), out), 0U);
  m.priority = 0;
  m.kind = dc::TransferKind::request;
  m.data_type_id = 300;  // services have 8-bit IDs
  m.destination = 5;
  EXPECT_EQ(dc::encode_transfer(m, 0xFFFF, Bytes(3), out), 0U);
  m.data_type_id = 1;
  m.destination = 0;
  EXPECT_EQ(dc::encode_transfer(m, 0xFFFF, Bytes(3), out), 0U);
}

}  // namespace
