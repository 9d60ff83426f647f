// DroneCAN transport, codecs, AHRS parser, ESC tracker and node (include/lqdg/dronecan/).
//
// Reference data: tests/data/dronecan_vectors.json, made by tools/python/make_dronecan_vectors.py with
// the PyPI `dronecan` package (an independent implementation). Constants written here are only
// the specification's own vectors (bit packing, CRC check value, the float16 tie) and the
// reference frames quoted in the project's notes (docs/dronecan.md lists them).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <numbers>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "lqdg/config/defaults.hpp"
#include "lqdg/config/validate.hpp"
#include "lqdg/dronecan/ahrs.hpp"
#include "lqdg/dronecan/bits.hpp"
#include "lqdg/dronecan/crc.hpp"
#include "lqdg/dronecan/esc.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/dronecan/settings.hpp"
#include "lqdg/dronecan/receiver.hpp"
#include "lqdg/dronecan/tx_queue.hpp"

namespace {

namespace dc = lqdg::dronecan;
using json = nlohmann::json;
using Bytes = std::vector<std::uint8_t>;
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// helpers

const json& vectors() {
  static const json j = [] {
    std::ifstream f(std::string(LQDG_TEST_DATA_DIR) + "/dronecan_vectors.json");
    if (!f) return json();
    return json::parse(f);
  }();
  return j;
}

const json& transfers() {
  const json& v = vectors();
  EXPECT_TRUE(v.contains("transfers")) << "tests/data/dronecan_vectors.json missing; run "
                                          "tools/scripts/make-dronecan-vectors.sh";
  static const json empty = json::array();
  return v.contains("transfers") ? v["transfers"] : empty;
}

Bytes from_hex(const std::string& s) {
  Bytes out;
  for (std::size_t i = 0; i + 1 < s.size(); i += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
  }
  return out;
}

dc::CanFrame frame(std::uint32_t id, const Bytes& data) {
  dc::CanFrame f{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

std::vector<dc::CanFrame> frames_of(const json& v) {
  std::vector<dc::CanFrame> out;
  for (const json& f : v["frames"]) {
    out.push_back(frame(f[0].get<std::uint32_t>(), from_hex(f[1].get<std::string>())));
  }
  return out;
}

std::string hex(const dc::CanFrame& f) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < f.len; ++i) {
    std::snprintf(b, sizeof b, "%02x", f.data[i]);
    s += b;
  }
  return s;
}

float f32(std::uint32_t bits) {
  return std::bit_cast<float>(bits);
}

/// ours == the reference's float32 (bit for bit; any NaN for a NaN).
::testing::AssertionResult same_float(float ours, std::uint32_t ref) {
  if (std::isnan(f32(ref))) {
    if (std::isnan(ours)) return ::testing::AssertionSuccess();
  } else if (std::bit_cast<std::uint32_t>(ours) == ref) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "ours " << ours << " (0x" << std::hex << std::bit_cast<std::uint32_t>(ours)
         << ") reference " << f32(ref) << " (0x" << ref << ")";
}

template <std::size_t N>
std::array<float, N> floats(const json& a) {
  std::array<float, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = f32(a[i].get<std::uint32_t>());
  return out;
}
dc::BoundedArray<float, 9> bounded_floats(const json& a) {
  dc::BoundedArray<float, 9> out{};
  for (const json& x : a) out.push_back(f32(x.get<std::uint32_t>()));
  return out;
}

dc::RawCommand raw_from(const json& in) {
  dc::RawCommand m{};
  for (const json& c : in["cmd"]) m.cmd.push_back(c.get<std::int32_t>());
  return m;
}
dc::EscStatusMessage esc_from(const json& in) {
  dc::EscStatusMessage m{};
  m.error_count = in["error_count"].get<std::uint32_t>();
  m.voltage = f32(in["voltage"].get<std::uint32_t>());
  m.current = f32(in["current"].get<std::uint32_t>());
  m.temperature = f32(in["temperature"].get<std::uint32_t>());
  // the generator goes beyond the C++ field types only where the DSDL field is narrower
  m.rpm = in["rpm"].get<std::int32_t>();
  m.power_rating_pct = in["power_rating_pct"].get<std::uint8_t>();
  m.esc_index = in["esc_index"].get<std::uint8_t>();
  return m;
}
dc::AhrsSolution solution_from(const json& in) {
  dc::AhrsSolution m{};
  m.timestamp_usec = in["timestamp_usec"].get<std::uint64_t>();
  m.orientation_xyzw = floats<4>(in["orientation_xyzw"]);
  m.orientation_covariance = bounded_floats(in["orientation_covariance"]);
  m.angular_velocity = floats<3>(in["angular_velocity"]);
  m.angular_velocity_covariance = bounded_floats(in["angular_velocity_covariance"]);
  m.linear_acceleration = floats<3>(in["linear_acceleration"]);
  m.linear_acceleration_covariance = bounded_floats(in["linear_acceleration_covariance"]);
  return m;
}
dc::NodeStatus node_status_from(const json& in) {
  dc::NodeStatus m{};
  m.uptime_sec = in["uptime_sec"].get<std::uint32_t>();
  m.health = in["health"].get<std::uint8_t>();
  m.mode = in["mode"].get<std::uint8_t>();
  m.sub_mode = in["sub_mode"].get<std::uint8_t>();
  m.vendor_specific_status_code = in["vendor_specific_status_code"].get<std::uint16_t>();
  return m;
}
dc::GetNodeInfoResponse info_from(const json& in) {
  dc::GetNodeInfoResponse m{};
  m.status = node_status_from(in["status"]);
  const json& sw = in["software_version"];
  m.software_version.major = sw["major"].get<std::uint8_t>();
  m.software_version.minor = sw["minor"].get<std::uint8_t>();
  m.software_version.optional_field_flags = sw["optional_field_flags"].get<std::uint8_t>();
  m.software_version.vcs_commit = sw["vcs_commit"].get<std::uint32_t>();
  m.software_version.image_crc = sw["image_crc"].get<std::uint64_t>();
  const json& hw = in["hardware_version"];
  m.hardware_version.major = hw["major"].get<std::uint8_t>();
  m.hardware_version.minor = hw["minor"].get<std::uint8_t>();
  const Bytes uid = from_hex(hw["unique_id"].get<std::string>());
  std::copy(uid.begin(), uid.end(), m.hardware_version.unique_id.begin());
  for (const std::uint8_t b : from_hex(hw["certificate_of_authenticity"].get<std::string>())) {
    m.hardware_version.certificate_of_authenticity.push_back(b);
  }
  m.set_name(in["name"].get<std::string>());
  return m;
}

dc::TransferMeta meta_of(const json& v) {
  dc::TransferMeta m{};
  m.priority = v["priority"].get<std::uint8_t>();
  m.source = v["source"].get<std::uint8_t>();
  m.destination = v["destination"].get<std::uint8_t>();
  m.transfer_id = v["transfer_id"].get<std::uint8_t>();
  return m;
}

const std::string kRaw = "uavcan.equipment.esc.RawCommand";
const std::string kStatus = "uavcan.equipment.esc.Status";
const std::string kSolution = "uavcan.equipment.ahrs.Solution";
const std::string kNodeStatus = "uavcan.protocol.NodeStatus";
const std::string kInfoReq = "uavcan.protocol.GetNodeInfo.Request";
const std::string kInfoResp = "uavcan.protocol.GetNodeInfo.Response";

/// Our frames for a vector's input.
std::vector<dc::CanFrame> encode_vector(const json& v) {
  std::array<dc::CanFrame, 64> out{};
  const std::string t = v["type"].get<std::string>();
  const dc::TransferMeta meta = meta_of(v);
  const json& in = v["input"];
  std::size_t n = 0;
  if (t == kRaw) n = dc::encode_frames(raw_from(in), meta, out);
  if (t == kStatus) n = dc::encode_frames(esc_from(in), meta, out);
  if (t == kSolution) n = dc::encode_frames(solution_from(in), meta, out);
  if (t == kNodeStatus) n = dc::encode_frames(node_status_from(in), meta, out);
  if (t == kInfoReq) n = dc::encode_frames(dc::GetNodeInfoRequest{}, meta, out);
  if (t == kInfoResp) n = dc::encode_frames(info_from(in), meta, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

using BigReceiver = dc::Receiver<8, dc::kMaxPayload, 8>;

BigReceiver all_types_receiver(std::uint8_t local) {
  BigReceiver rx(local);
  EXPECT_TRUE(rx.subscribe(dc::RawCommand::kType));
  EXPECT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  EXPECT_TRUE(rx.subscribe(dc::AhrsSolution::kType));
  EXPECT_TRUE(rx.subscribe(dc::NodeStatus::kType));
  EXPECT_TRUE(rx.subscribe(dc::GetNodeInfoRequest::kType));
  EXPECT_TRUE(rx.subscribe(dc::GetNodeInfoResponse::kType));
  return rx;
}

/// A delivered transfer, copied out of the receiver.
struct Delivered {
  dc::TransferMeta meta{};
  std::uint64_t timestamp_us = 0;
  Bytes payload;
};

/// Feeds frames (timestamps t0, t0 + 1, ...) and returns what was delivered.
template <typename Rx>
std::vector<Delivered> feed(Rx& rx, const std::vector<dc::CanFrame>& frames,
                            std::uint64_t t0 = 1000) {
  std::vector<Delivered> out;
  std::uint64_t t = t0;
  for (const dc::CanFrame& f : frames) {
    if (rx.accept(t++, f).status == dc::RxStatus::complete) {
      const dc::RxTransfer& x = rx.transfer();
      out.push_back({x.meta, x.timestamp_us, Bytes(x.payload.begin(), x.payload.end())});
    }
  }
  return out;
}

dc::RxTransfer as_transfer(const Delivered& d) {
  dc::RxTransfer t{};
  t.meta = d.meta;
  t.timestamp_us = d.timestamp_us;
  t.payload = std::span<const std::uint8_t>(d.payload.data(), d.payload.size());
  return t;
}

void expect_node_status(const json& d, const dc::NodeStatus& m) {
  EXPECT_EQ(m.uptime_sec, d["uptime_sec"].get<std::uint32_t>());
  EXPECT_EQ(m.health, d["health"].get<std::uint8_t>());
  EXPECT_EQ(m.mode, d["mode"].get<std::uint8_t>());
  EXPECT_EQ(m.sub_mode, d["sub_mode"].get<std::uint8_t>());
  EXPECT_EQ(m.vendor_specific_status_code, d["vendor_specific_status_code"].get<std::uint16_t>());
}
template <std::size_t N>
void expect_floats(const json& d, const std::array<float, N>& a) {
  ASSERT_EQ(d.size(), N);
  for (std::size_t i = 0; i < N; ++i) EXPECT_TRUE(same_float(a[i], d[i].get<std::uint32_t>())) << i;
}
void expect_floats(const json& d, const dc::BoundedArray<float, 9>& a) {
  ASSERT_EQ(d.size(), a.len);
  for (std::size_t i = 0; i < a.len; ++i) {
    EXPECT_TRUE(same_float(a.items[i], d[i].get<std::uint32_t>())) << i;
  }
}

/// Decodes a delivered transfer of vector v's type and compares with the reference's fields.
void expect_decoded(const json& v, const dc::RxTransfer& t) {
  const std::string ty = v["type"].get<std::string>();
  const json& d = v["decoded"];
  if (ty == kRaw) {
    dc::RawCommand m{};
    ASSERT_EQ(dc::decode_transfer(t, m), dc::DecodeStatus::ok);
    ASSERT_EQ(m.cmd.len, d["cmd"].size());
    for (std::size_t i = 0; i < m.cmd.len; ++i) EXPECT_EQ(m.cmd.items[i], d["cmd"][i].get<int>());
  } else if (ty == kStatus) {
    dc::EscStatusMessage m{};
    ASSERT_EQ(dc::decode_transfer(t, m), dc::DecodeStatus::ok);
    EXPECT_EQ(m.error_count, d["error_count"].get<std::uint32_t>());
    EXPECT_TRUE(same_float(m.voltage, d["voltage"].get<std::uint32_t>()));
    EXPECT_TRUE(same_float(m.current, d["current"].get<std::uint32_t>()));
    EXPECT_TRUE(same_float(m.temperature, d["temperature"].get<std::uint32_t>()));
    EXPECT_EQ(m.rpm, d["rpm"].get<std::int32_t>());
    EXPECT_EQ(m.power_rating_pct, d["power_rating_pct"].get<std::uint8_t>());
    EXPECT_EQ(m.esc_index, d["esc_index"].get<std::uint8_t>());
  } else if (ty == kSolution) {
    dc::AhrsSolution m{};
    ASSERT_EQ(dc::decode_transfer(t, m), dc::DecodeStatus::ok);
    EXPECT_EQ(m.timestamp_usec, d["timestamp_usec"].get<std::uint64_t>());
    expect_floats(d["orientation_xyzw"], m.orientation_xyzw);
    expect_floats(d["orientation_covariance"], m.orientation_covariance);
    expect_floats(d["angular_velocity"], m.angular_velocity);
    expect_floats(d["angular_velocity_covariance"], m.angular_velocity_covariance);
    expect_floats(d["linear_acceleration"], m.linear_acceleration);
    expect_floats(d["linear_acceleration_covariance"], m.linear_acceleration_covariance);
  } else if (ty == kNodeStatus) {
    dc::NodeStatus m{};
    ASSERT_EQ(dc::decode_transfer(t, m), dc::DecodeStatus::ok);
    expect_node_status(d, m);
  } else if (ty == kInfoReq) {
    dc::GetNodeInfoRequest m{};
    ASSERT_EQ(dc::decode_transfer(t, m), dc::DecodeStatus::ok);
  } else if (ty == kInfoResp) {
    dc::GetNodeInfoResponse m{};
    ASSERT_EQ(dc::decode_transfer(t, m), dc::DecodeStatus::ok);
    expect_node_status(d["status"], m.status);
    const json& sw = d["software_version"];
    EXPECT_EQ(m.software_version.major, sw["major"].get<std::uint8_t>());
    EXPECT_EQ(m.software_version.minor, sw["minor"].get<std::uint8_t>());
    EXPECT_EQ(m.software_version.optional_field_flags,
              sw["optional_field_flags"].get<std::uint8_t>());
    EXPECT_EQ(m.software_version.vcs_commit, sw["vcs_commit"].get<std::uint32_t>());
    EXPECT_EQ(m.software_version.image_crc, sw["image_crc"].get<std::uint64_t>());
    const json& hw = d["hardware_version"];
    EXPECT_EQ(m.hardware_version.major, hw["major"].get<std::uint8_t>());
    EXPECT_EQ(m.hardware_version.minor, hw["minor"].get<std::uint8_t>());
    const Bytes uid = from_hex(hw["unique_id"].get<std::string>());
    EXPECT_TRUE(std::equal(uid.begin(), uid.end(), m.hardware_version.unique_id.begin()));
    const Bytes coa = from_hex(hw["certificate_of_authenticity"].get<std::string>());
    const auto our_coa = m.hardware_version.certificate_of_authenticity.view();
    EXPECT_EQ(Bytes(our_coa.begin(), our_coa.end()), coa);
    const auto name = m.name.view();
    EXPECT_EQ(std::string(name.begin(), name.end()), d["name"].get<std::string>());
  } else {
    ADD_FAILURE() << "unknown type " << ty;
  }
}

/// Re-serializes a delivered transfer with our codec (for "decodes to the same value").
std::optional<Bytes> reserialize(const dc::RxTransfer& t) {
  std::array<std::uint8_t, dc::kMaxPayload> buf{};
  std::optional<std::size_t> n;
  auto go = [&](auto m) {
    if (dc::decode_transfer(t, m) == dc::DecodeStatus::ok) n = dc::serialize(m, buf);
  };
  if (t.meta.kind == dc::TransferKind::message) {
    switch (t.meta.data_type_id) {
      case dc::RawCommand::kType.id:
        go(dc::RawCommand{});
        break;
      case dc::EscStatusMessage::kType.id:
        go(dc::EscStatusMessage{});
        break;
      case dc::AhrsSolution::kType.id:
        go(dc::AhrsSolution{});
        break;
      case dc::NodeStatus::kType.id:
        go(dc::NodeStatus{});
        break;
      default:
        break;
    }
  } else if (t.meta.kind == dc::TransferKind::response) {
    go(dc::GetNodeInfoResponse{});
  } else {
    go(dc::GetNodeInfoRequest{});
  }
  if (!n) return std::nullopt;
  return Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(*n));
}

/// Everything a receiver counted adds up to the frames it was given.
template <typename Rx>
std::uint64_t accounted(const Rx& rx, std::uint64_t incomplete) {
  std::uint64_t n = rx.counters().transfers + incomplete;
  for (const std::uint32_t c : rx.counters().rejected) n += c;
  return n;
}

// ---------------------------------------------------------------------------------------------
// bits, CRC, float16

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

// ---------------------------------------------------------------------------------------------
// CAN IDs, frames, TX queue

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

TEST(DroneCanTransport, TxQueueIsPriorityOrderedFifoAndAllOrNothing) {
  dc::TxQueue<6> q;
  auto f = [](std::uint32_t id, std::uint8_t tag) {
    dc::CanFrame x{};
    x.id = id;
    x.len = 1;
    x.data[0] = tag;
    return x;
  };
  const std::array<dc::CanFrame, 3> low{f(0x1F000100, 1), f(0x1F000100, 2), f(0x1F000100, 3)};
  const std::array<dc::CanFrame, 1> high{f(0x00000100, 9)};
  const std::array<dc::CanFrame, 2> low2{f(0x1F000100, 4), f(0x1F000100, 5)};
  EXPECT_TRUE(q.push(low));
  EXPECT_TRUE(q.push(high));
  EXPECT_TRUE(q.push(low2));
  const std::array<dc::CanFrame, 1> more{f(0x10000000, 7)};
  EXPECT_FALSE(q.push(low));  // 3 more do not fit in 6: nothing queued
  EXPECT_EQ(q.size(), 6U);
  EXPECT_EQ(q.refused_transfers(), 1U);
  std::vector<int> order;
  while (const dc::CanFrame* x = q.front()) {
    order.push_back(x->data[0]);
    q.pop();
  }
  EXPECT_EQ(order, (std::vector<int>{9, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(q.push(more));
  q.pop();
  q.pop();  // popping an empty queue is harmless
  EXPECT_TRUE(q.empty());
}

// The frames quoted in the notes (made by the reference implementation).
struct NotesFrames {
  static std::vector<dc::CanFrame> raw1() {
    return {frame(0x1404060A, from_hex("e80f407b82e80fc3"))};
  }
  static std::vector<dc::CanFrame> raw2() {
    return {frame(0x0004060A, from_hex("5548ff7c0200009f")),
            frame(0x0004060A, from_hex("004002007f"))};
  }
  static std::vector<dc::CanFrame> status() {
    return {frame(0x14040A14, from_hex("6dd7050000003387")),
            frame(0x14040A14, from_hex("4c404ab05c20d127")), frame(0x14040A14, from_hex("db8847"))};
  }
  static std::vector<dc::CanFrame> node_status() {
    return {frame(0x1401550A, from_hex("d204000000efbec3"))};
  }
  static std::vector<dc::CanFrame> solution() {
    return {frame(0x1403E80A, from_hex("53f315cd5b070083")),
            frame(0x1403E80A, from_hex("000000000000a823")),
            frame(0x1403E80A, from_hex("39a83900662e6603")),
            frame(0x1403E80A, from_hex("b2cd340000000023")),
            frame(0x1403E80A, from_hex("00e8c843"))};
  }
};

void expect_same_frames(const std::vector<dc::CanFrame>& ours,
                        const std::vector<dc::CanFrame>& ref) {
  ASSERT_EQ(ours.size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_EQ(ours[i].id, ref[i].id) << "frame " << i;
    EXPECT_EQ(hex(ours[i]), hex(ref[i])) << "frame " << i;
  }
}

std::vector<dc::CanFrame> to_vector(std::span<const dc::CanFrame> f) {
  return {f.begin(), f.end()};
}

TEST(DroneCanTransport, NotesReferenceFramesBothWays) {
  std::array<dc::CanFrame, 8> out{};
  dc::TransferMeta m{};
  m.priority = 20;
  m.source = 10;
  m.transfer_id = 3;
  std::size_t n = dc::encode_frames(dc::make_raw_command({1000, 2000, 3000, 4000}), m, out);
  expect_same_frames(to_vector(std::span(out.data(), n)), NotesFrames::raw1());

  dc::RawCommand rc{};
  for (const int c : {8191, -8192, 0, 1, 2}) rc.cmd.push_back(c);
  m.priority = 0;
  m.transfer_id = 31;
  n = dc::encode_frames(rc, m, out);
  expect_same_frames(to_vector(std::span(out.data(), n)), NotesFrames::raw2());

  dc::EscStatusMessage st{5, 16.8F, 12.5F, 300.0F, -12000, 55, 2};
  m = dc::TransferMeta{};
  m.priority = 20;
  m.source = 20;
  m.transfer_id = 7;
  n = dc::encode_frames(st, m, out);
  expect_same_frames(to_vector(std::span(out.data(), n)), NotesFrames::status());

  dc::NodeStatus ns{};
  ns.uptime_sec = 1234;
  ns.vendor_specific_status_code = 0xBEEF;
  m.source = 10;
  m.transfer_id = 3;
  n = dc::encode_frames(ns, m, out);
  expect_same_frames(to_vector(std::span(out.data(), n)), NotesFrames::node_status());

  dc::AhrsSolution sol{};
  sol.timestamp_usec = 123456789;
  sol.orientation_xyzw = {0.0F, 0.0F, 0.70710678F, 0.70710678F};
  sol.angular_velocity = {0.1F, -0.2F, 0.3F};
  sol.linear_acceleration = {0.0F, 0.0F, -9.81F};
  m.transfer_id = 3;
  n = dc::encode_frames(sol, m, out);
  expect_same_frames(to_vector(std::span(out.data(), n)), NotesFrames::solution());
  EXPECT_EQ(out[0].data[0] | (out[0].data[1] << 8), 0xF353);  // the CRC the notes quote

  // and back
  auto rx = all_types_receiver(0);
  auto d = feed(rx, NotesFrames::status());
  ASSERT_EQ(d.size(), 1U);
  dc::EscStatusMessage back{};
  ASSERT_EQ(dc::decode_transfer(as_transfer(d[0]), back), dc::DecodeStatus::ok);
  EXPECT_EQ(back.error_count, 5U);
  EXPECT_EQ(back.rpm, -12000);
  EXPECT_EQ(back.power_rating_pct, 55U);
  EXPECT_EQ(back.esc_index, 2U);
  EXPECT_EQ(back.voltage, dc::float_from_f16(dc::f16_saturated(16.8F)));
  EXPECT_EQ(back.temperature, 300.0F);
  EXPECT_EQ(d[0].meta.source, 20U);
  EXPECT_EQ(d[0].meta.transfer_id, 7U);
  EXPECT_EQ(d[0].meta.priority, 20U);
  d = feed(rx, NotesFrames::raw2());
  ASSERT_EQ(d.size(), 1U);
  dc::RawCommand rback{};
  ASSERT_EQ(dc::decode_transfer(as_transfer(d[0]), rback), dc::DecodeStatus::ok);
  ASSERT_EQ(rback.cmd.len, 5U);
  EXPECT_EQ(rback.cmd.items[0], 8191);
  EXPECT_EQ(rback.cmd.items[1], -8192);
  EXPECT_EQ(rback.cmd.items[4], 2);
}

// ---------------------------------------------------------------------------------------------
// bit-exact against the reference implementation

TEST(DroneCanReference, TypesMatch) {
  const json& v = vectors();
  ASSERT_TRUE(v.contains("types"));
  const std::array<const dc::DataType*, 6> ours{
      &dc::RawCommand::kType, &dc::EscStatusMessage::kType,   &dc::AhrsSolution::kType,
      &dc::NodeStatus::kType, &dc::GetNodeInfoRequest::kType, &dc::GetNodeInfoResponse::kType};
  ASSERT_EQ(v["types"].size(), ours.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    const json& t = v["types"][i];
    SCOPED_TRACE(t["name"].get<std::string>());
    EXPECT_EQ(std::string(ours[i]->name), t["name"].get<std::string>());
    EXPECT_EQ(ours[i]->id, t["id"].get<std::uint16_t>());
    EXPECT_EQ(ours[i]->signature, std::stoull(t["signature"].get<std::string>(), nullptr, 16));
    EXPECT_EQ(ours[i]->crc_seed, t["crc_seed"].get<std::uint16_t>());
    EXPECT_EQ(ours[i]->max_payload, t["max_payload"].get<std::uint16_t>());
    EXPECT_EQ(ours[i]->crc_seed, dc::crc16_of_signature(ours[i]->signature));
  }
}

TEST(DroneCanReference, EncoderProducesTheSameFrames) {
  const json& ts = transfers();
  ASSERT_GT(ts.size(), 1000U);
  std::size_t multi = 0;
  for (const json& v : ts) {
    SCOPED_TRACE(v.dump().substr(0, 300));
    const auto ref = frames_of(v);
    const auto ours = encode_vector(v);
    expect_same_frames(ours, ref);
    multi += ref.size() > 1 ? 1U : 0U;
    if (::testing::Test::HasFailure()) return;  // one clear failure, not a thousand
  }
  EXPECT_GT(multi, 500U);
}

TEST(DroneCanReference, DecoderYieldsTheSameFields) {
  const json& ts = transfers();
  ASSERT_GT(ts.size(), 1000U);
  for (const json& v : ts) {
    SCOPED_TRACE(v.dump().substr(0, 300));
    const std::string kind = v["kind"].get<std::string>();
    auto rx = all_types_receiver(kind == "message" ? std::uint8_t{0}
                                                   : v["destination"].get<std::uint8_t>());
    const auto frames = frames_of(v);
    std::uint64_t t = 5000;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const dc::RxResult r = rx.accept(t++, frames[i]);
      ASSERT_EQ(r.status,
                i + 1 == frames.size() ? dc::RxStatus::complete : dc::RxStatus::incomplete)
          << "frame " << i << ": " << dc::to_string(r.error);
    }
    const dc::RxTransfer& x = rx.transfer();
    EXPECT_EQ(x.meta.source, v["source"].get<std::uint8_t>());
    EXPECT_EQ(x.meta.destination, v["destination"].get<std::uint8_t>());
    EXPECT_EQ(x.meta.transfer_id, v["transfer_id"].get<std::uint8_t>());
    EXPECT_EQ(x.meta.priority, v["priority"].get<std::uint8_t>());
    EXPECT_EQ(x.timestamp_us, 5000U);
    ASSERT_NE(x.type, nullptr);
    EXPECT_EQ(std::string(x.type->name), v["type"].get<std::string>());
    expect_decoded(v, x);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(DroneCanReference, DecodersNeverReadPastTheirPayload) {
  // Every prefix and every extension of every reference payload, in an exactly sized buffer
  // (ASan reports a read one byte beyond). Fixed-size types must refuse all of them.
  for (const json& v : transfers()) {
    auto rx = all_types_receiver(v["kind"] == "message" ? std::uint8_t{0}
                                                        : v["destination"].get<std::uint8_t>());
    const auto d = feed(rx, frames_of(v));
    ASSERT_EQ(d.size(), 1U);
    const Bytes& p = d[0].payload;
    const std::string ty = v["type"].get<std::string>();
    for (std::size_t len = 0; len <= p.size() + 9; ++len) {
      Bytes cut(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(std::min(len, p.size())));
      cut.resize(len, 0x00);
      Delivered dd = d[0];
      dd.payload = cut;
      const dc::RxTransfer t = as_transfer(dd);
      const std::optional<Bytes> again = reserialize(t);
      if (len == p.size()) {
        EXPECT_TRUE(again.has_value()) << ty;
      } else if (ty == kStatus || ty == kNodeStatus || ty == kInfoReq) {
        EXPECT_FALSE(again.has_value()) << ty << " len " << len;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// corruption: bit flips, truncation, reordering, duplication, interleaving

TEST(DroneCanCorruption, EverySingleBitFlipIsDetectedOrHarmless) {
  // Every bit of every frame's data and CAN ID, one at a time, for 60 transfers of 3 frames or
  // more (15 of each type). Outcomes: nothing delivered (the transport refused it), delivered but
  // refused by the decoder (wrong length for the type), or delivered with the same value (priority
  // bits are not part of a transfer's identity). The one flip DroneCAN cannot detect: the
  // end-of-transfer bit of a first frame makes it a 7-byte single-frame transfer, which has no CRC;
  // that decodes only for a type with no fixed length, here RawCommand (which the controller sends,
  // never receives). It is counted, and must be exactly that flip.
  std::size_t checked = 0, refused = 0, codec_refused = 0, harmless = 0, undetectable = 0;
  std::size_t raw_checked = 0;
  std::map<std::string, std::size_t> per_type;
  for (const json& v : transfers()) {
    const auto frames = frames_of(v);
    std::size_t& n = per_type[v["type"].get<std::string>()];
    if (frames.size() < 3 || n >= 15) continue;  // 15 of each multi-frame type
    ++n;
    ++checked;
    const bool raw = v["type"] == kRaw;
    raw_checked += raw ? 1U : 0U;
    const std::uint8_t local =
        v["kind"] == "message" ? std::uint8_t{0} : v["destination"].get<std::uint8_t>();
    auto clean_rx = all_types_receiver(local);
    const auto clean = feed(clean_rx, frames);
    ASSERT_EQ(clean.size(), 1U);
    const auto clean_value = reserialize(as_transfer(clean[0]));
    ASSERT_TRUE(clean_value.has_value());
    for (std::size_t fi = 0; fi < frames.size(); ++fi) {
      const std::size_t data_bits = frames[fi].len * 8U;
      for (std::size_t b = 0; b < data_bits + 29U; ++b) {  // data bits, then the CAN ID's
        auto bad = frames;
        if (b < data_bits) {
          bad[fi].data[b / 8] = static_cast<std::uint8_t>(bad[fi].data[b / 8] ^ (0x80U >> (b % 8)));
        } else {
          bad[fi].id ^= 1U << (b - data_bits);
        }
        auto rx = all_types_receiver(local);
        const auto got = feed(rx, bad);
        ASSERT_LE(got.size(), 1U);
        if (got.empty()) {
          ++refused;
          continue;
        }
        const auto value = reserialize(as_transfer(got[0]));
        if (!value) {
          ++codec_refused;
        } else if (*value == *clean_value && got[0].meta.source == clean[0].meta.source &&
                   got[0].meta.data_type_id == clean[0].meta.data_type_id &&
                   got[0].meta.kind == clean[0].meta.kind &&
                   got[0].meta.transfer_id == clean[0].meta.transfer_id) {
          ++harmless;
          EXPECT_GE(b, data_bits + 24U) << "only priority bits may change unnoticed";
        } else {
          ++undetectable;
          EXPECT_TRUE(raw && fi == 0 && b == 57) << v["type"] << " frame " << fi << " bit " << b;
        }
      }
    }
  }
  std::printf(
      "bit flips: %zu refused, %zu refused by the decoder, %zu harmless, %zu undetectable\n",
      refused, codec_refused, harmless, undetectable);
  EXPECT_EQ(checked, 60U);
  EXPECT_GT(refused, 10000U);
  EXPECT_GT(codec_refused, 0U);
  EXPECT_GT(harmless, 0U);
  EXPECT_EQ(undetectable, raw_checked);
}

/// A few multi-frame transfers made by our (reference-checked) encoder.
std::vector<dc::CanFrame> esc_status_frames(std::uint8_t node, std::uint8_t tid, std::uint8_t index,
                                            std::int32_t rpm) {
  dc::EscStatusMessage st{100, 24.0F, 3.5F, 310.0F, rpm, 40, index};
  dc::TransferMeta m{};
  m.priority = 16;
  m.source = node;
  m.transfer_id = tid;
  std::array<dc::CanFrame, 4> out{};
  const std::size_t n = dc::encode_frames(st, m, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(DroneCanCorruption, TruncatedReorderedAndDuplicatedTransfers) {
  const auto f = esc_status_frames(20, 4, 1, 5000);
  ASSERT_EQ(f.size(), 3U);
  using Rx = dc::Receiver<4, 96, 4>;
  auto make = [] {
    Rx rx;
    EXPECT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
    return rx;
  };
  {  // last frame missing, then the next transfer: the first one never completes
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[1]}).empty());
    EXPECT_EQ(rx.transfers_in_flight(), 1U);
    const auto g = esc_status_frames(20, 5, 1, 5001);
    EXPECT_EQ(feed(rx, g).size(), 1U);
    EXPECT_EQ(rx.counters().abandoned, 1U);
  }
  {  // middle frame missing: toggle error, transfer dropped, end frame has no transfer
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[2]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::toggle_error), 1U);
    EXPECT_EQ(rx.transfers_in_flight(), 0U);
  }
  {  // first frame missing
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[1], f[2]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 2U);
  }
  {  // reordered
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[2], f[1]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::toggle_error), 1U);
    EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 1U);
    Rx rx2 = make();
    EXPECT_TRUE(feed(rx2, {f[1], f[0], f[2]}).empty());
  }
  {  // a repeated middle frame is a toggle error: the transfer is dropped, never mis-assembled
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[1], f[1], f[2]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::toggle_error), 1U);
  }
  {  // a repeated first frame restarts the same transfer: delivered once, correct
    Rx rx = make();
    const auto d = feed(rx, {f[0], f[0], f[1], f[2]});
    ASSERT_EQ(d.size(), 1U);
    dc::EscStatusMessage m{};
    ASSERT_EQ(dc::decode_transfer(as_transfer(d[0]), m), dc::DecodeStatus::ok);
    EXPECT_EQ(m.rpm, 5000);
  }
  {  // the whole transfer twice: delivered once; again after the 2 s TID timeout
    Rx rx = make();
    EXPECT_EQ(feed(rx, f, 0).size(), 1U);
    EXPECT_TRUE(feed(rx, f, 100'000).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::unexpected_tid), 1U);
    EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 2U);
    EXPECT_TRUE(feed(rx, f, 1'999'000).empty());  // less than 2 s after the last frame used
    EXPECT_EQ(feed(rx, f, 4'200'000).size(), 1U);
  }
  {  // a frame of another transfer (other TID) inside one: refused, the transfer goes on
    Rx rx = make();
    const auto g = esc_status_frames(20, 9, 1, 7);
    EXPECT_EQ(feed(rx, {f[0], g[1], f[1], f[2]}).size(), 1U);
    EXPECT_EQ(rx.counters().count(dc::RxError::unexpected_tid), 1U);
  }
}

TEST(DroneCanCorruption, InterleavedTransfersFromSeveralNodes) {
  // four ESCs, the AHRS and NodeStatus singles, frame by frame round robin
  std::vector<std::vector<dc::CanFrame>> streams;
  for (std::uint8_t e = 0; e < 4; ++e) {
    streams.push_back(esc_status_frames(static_cast<std::uint8_t>(20 + e), e, e, 1000 * (e + 1)));
  }
  streams.push_back(NotesFrames::solution());
  streams.push_back(NotesFrames::node_status());
  const auto ns2 = esc_status_frames(30, 2, 3, -1);  // a fifth ESC claiming index 3
  streams.push_back(ns2);
  std::vector<dc::CanFrame> mixed;
  for (std::size_t i = 0; i < 5; ++i) {
    for (const auto& s : streams) {
      if (i < s.size()) mixed.push_back(s[i]);
    }
  }
  auto rx = all_types_receiver(1);
  const auto d = feed(rx, mixed);
  ASSERT_EQ(d.size(), streams.size());
  int escs = 0;
  for (const Delivered& x : d) {
    if (x.meta.data_type_id == dc::EscStatusMessage::kType.id) {
      dc::EscStatusMessage m{};
      ASSERT_EQ(dc::decode_transfer(as_transfer(x), m), dc::DecodeStatus::ok);
      if (x.meta.source == 30) {
        EXPECT_EQ(m.rpm, -1);
      } else {
        EXPECT_EQ(m.rpm, 1000 * (x.meta.source - 20 + 1));
        EXPECT_EQ(m.esc_index, x.meta.source - 20);
      }
      ++escs;
    }
  }
  EXPECT_EQ(escs, 5);
  EXPECT_EQ(rx.counters().rejected, (std::array<std::uint32_t, dc::kRxErrorCount>{}));
}

// ---------------------------------------------------------------------------------------------
// receiver tables, timeouts, every rejection reason

TEST(DroneCanReceiver, OldestTransferInFlightIsEvictedWhenTheTableIsFull) {
  dc::Receiver<4, 96, 4> rx;
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  std::vector<std::vector<dc::CanFrame>> s;
  for (std::uint8_t n = 1; n <= 5; ++n) s.push_back(esc_status_frames(n, 0, 0, n));
  std::uint64_t t = 100;
  for (const auto& x : s) EXPECT_EQ(rx.accept(t++, x[0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(rx.counters().evicted, 1U);
  EXPECT_EQ(rx.transfers_in_flight(), 4U);
  int done = 0;
  for (std::size_t k = 1; k < 3; ++k) {
    for (const auto& x : s) done += rx.accept(t++, x[k]).status == dc::RxStatus::complete ? 1 : 0;
  }
  EXPECT_EQ(done, 4);  // node 1's transfer, the oldest, was the one lost
  EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 2U);
  EXPECT_EQ(accounted(rx, 5U + 4U), rx.counters().frames);

  // an idle session goes before a transfer in flight
  dc::Receiver<2, 96, 4> r2;
  ASSERT_TRUE(r2.subscribe(dc::EscStatusMessage::kType));
  ASSERT_TRUE(r2.subscribe(dc::NodeStatus::kType));
  EXPECT_EQ(r2.accept(1, NotesFrames::node_status()[0]).status, dc::RxStatus::complete);
  EXPECT_EQ(r2.accept(2, s[0][0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(r2.accept(3, s[1][0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(r2.counters().sessions_evicted, 1U);
  EXPECT_EQ(r2.counters().evicted, 0U);
  EXPECT_EQ(feed(r2, {s[0][1], s[0][2], s[1][1], s[1][2]}).size(), 2U);
}

TEST(DroneCanReceiver, TransferIdTimeout) {
  dc::Receiver<4, 96, 4> rx;
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  const auto f = esc_status_frames(20, 1, 0, 1);
  EXPECT_EQ(rx.accept(0, f[0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(rx.accept(1'000'000, f[1]).status, dc::RxStatus::incomplete);
  // 2 s after the first frame the transfer is abandoned, though a frame came 1 s ago
  EXPECT_EQ(rx.accept(2'000'001, f[2]).error, dc::RxError::missed_start);
  EXPECT_EQ(rx.counters().timed_out, 1U);
  // expire() frees sessions without a frame
  EXPECT_EQ(rx.accept(3'000'000, f[0]).status, dc::RxStatus::incomplete);
  rx.expire(4'000'000);
  EXPECT_EQ(rx.sessions_in_use(), 1U);
  rx.expire(5'000'001);
  EXPECT_EQ(rx.sessions_in_use(), 0U);
  EXPECT_EQ(rx.counters().timed_out, 2U);
  // a clock that goes back is not a timeout
  EXPECT_EQ(feed(rx, f, 9'000'000).size(), 1U);
  EXPECT_EQ(rx.accept(8'000'000, esc_status_frames(20, 2, 0, 1)[0]).status,
            dc::RxStatus::incomplete);
}

TEST(DroneCanReceiver, EveryRejectionReasonIsCounted) {
  dc::Receiver<4, 96, 4> rx(10);
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  ASSERT_TRUE(rx.subscribe(dc::RawCommand::kType));
  ASSERT_TRUE(rx.subscribe(dc::AhrsSolution::kType, 42));  // only from node 42
  ASSERT_TRUE(rx.subscribe(dc::GetNodeInfoRequest::kType));
  EXPECT_FALSE(rx.subscribe(dc::NodeStatus::kType));  // table full
  dc::Receiver<4, 32, 4> small;
  EXPECT_FALSE(small.subscribe(dc::AhrsSolution::kType));  // 83 bytes do not fit 32
  EXPECT_FALSE(rx.subscribe(dc::RawCommand::kType));       // twice

  auto expect = [&](dc::RxError e, std::uint32_t id, const Bytes& data) {
    const dc::RxResult r = rx.accept(1, id, data.data(), data.size());
    EXPECT_EQ(r.status, dc::RxStatus::rejected);
    EXPECT_EQ(r.error, e) << dc::to_string(r.error) << " for " << std::hex << id;
  };
  const auto st = esc_status_frames(20, 0, 0, 0);
  const Bytes d0(st[0].data.begin(), st[0].data.begin() + st[0].len);
  expect(dc::RxError::malformed_frame, st[0].id, Bytes{});
  EXPECT_EQ(rx.accept(1, st[0].id, nullptr, 3).error, dc::RxError::malformed_frame);
  expect(dc::RxError::malformed_frame, st[0].id, Bytes(9, 0xC0));
  dc::CanFrame fd = st[0];
  fd.len = 12;  // a CAN FD length: refused, and nothing beyond data[7] is read
  EXPECT_EQ(rx.accept(1, fd).error, dc::RxError::malformed_frame);
  expect(dc::RxError::malformed_frame, st[0].id | dc::kCanRtrFlag, d0);
  expect(dc::RxError::malformed_frame, st[0].id | dc::kCanErrFlag, d0);
  expect(dc::RxError::malformed_frame, st[0].id, Bytes{0x01, 0x02, 0x80});  // short first frame
  expect(dc::RxError::unknown_type, (20U << 24) | (1234U << 8) | 20U, Bytes{0xC0});
  expect(dc::RxError::wrong_source, (20U << 24) | (1034U << 8) | 10U, Bytes{0xC0});      // our ID
  expect(dc::RxError::wrong_source, (20U << 24) | (7U << 10) | (2U << 8), Bytes{0xC0});  // anon
  expect(dc::RxError::wrong_source, (20U << 24) | (1000U << 8) | 41U, Bytes{0xC0});      // not 42
  dc::TransferMeta req{};
  req.kind = dc::TransferKind::request;
  req.data_type_id = 1;
  req.source = 127;
  req.destination = 11;
  expect(dc::RxError::not_for_us, dc::make_can_id(req), Bytes{0xC0});
  req.destination = 10;
  req.source = 0;
  expect(dc::RxError::malformed_frame, dc::make_can_id(req), Bytes{0xC0});
  req.source = 127;
  expect(dc::RxError::toggle_error, dc::make_can_id(req), Bytes{0xE0});    // single frame, toggle 1
  expect(dc::RxError::too_long, dc::make_can_id(req), Bytes{0x00, 0xC0});  // request is empty
  const std::uint8_t single = 0xC1;
  EXPECT_EQ(rx.accept(1, dc::make_can_id(req), &single, 1).status, dc::RxStatus::complete);
  EXPECT_EQ(rx.accept(1, dc::make_can_id(req), &single, 1).error, dc::RxError::unexpected_tid);
  expect(dc::RxError::missed_start, st[1].id, Bytes(st[1].data.begin(), st[1].data.end()));
  // CRC: flip a payload bit of the last frame
  auto bad = st;
  bad[2].data[0] ^= 0x01;
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_EQ(rx.accept(2, bad[i]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(rx.accept(2, bad[2]).error, dc::RxError::bad_crc);
  // too long: 36 bytes of RawCommand (20 commands fill 35), with a correct CRC
  std::array<dc::CanFrame, 8> big{};
  dc::TransferMeta m{};
  m.source = 30;
  m.data_type_id = dc::RawCommand::kType.id;
  const Bytes payload(36, 0x11);
  const std::size_t n2 =
      dc::encode_transfer(m, dc::RawCommand::kType.crc_seed, payload, std::span(big));
  ASSERT_EQ(n2, 6U);  // ceil(38 / 7)
  dc::RxResult last{};
  for (std::size_t i = 0; i < n2; ++i) last = rx.accept(3, big[i]);
  EXPECT_EQ(last.error, dc::RxError::too_long);
  // with 35 bytes it goes through
  m.transfer_id = 1;
  const std::size_t n3 =
      dc::encode_transfer(m, dc::RawCommand::kType.crc_seed, Bytes(35, 0x11), std::span(big));
  ASSERT_EQ(n3, 6U);
  std::vector<dc::CanFrame> ok(big.begin(), big.begin() + static_cast<std::ptrdiff_t>(n3));
  EXPECT_EQ(feed(rx, ok).size(), 1U);

  for (std::size_t e = 1; e < dc::kRxErrorCount; ++e) {
    EXPECT_GT(rx.counters().rejected[e], 0U) << dc::kRxErrorNames[e];
  }
}

TEST(DroneCanReceiver, RandomFramesAreAllAccountedFor) {
  // a poor man's fuzzer: random IDs near the subscribed ones, random tails and lengths
  auto rx = all_types_receiver(10);
  std::mt19937 rng(12345);
  std::uint64_t incomplete = 0;
  const std::array<std::uint32_t, 5> ids{0x1404060A, 0x14040A14, 0x1403E80A, 0x1401550A,
                                         0x1E018A7F};
  for (int i = 0; i < 60000; ++i) {
    std::uint32_t id = ids[rng() % ids.size()];
    if (rng() % 4 == 0) id ^= 1U << (rng() % 32);
    if (rng() % 8 == 0) id = static_cast<std::uint32_t>(rng());
    const std::size_t len = rng() % 10;  // 9 is invalid
    Bytes data(len);                     // exactly sized
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    if (len > 0 && rng() % 2 == 0) {
      data[len - 1] = static_cast<std::uint8_t>((data[len - 1] & 0xE0U) | (rng() % 3));
    }
    const dc::RxResult r = rx.accept(static_cast<std::uint64_t>(i) * 50, id, data.data(), len);
    if (r.status == dc::RxStatus::incomplete) ++incomplete;
    if (r.status == dc::RxStatus::complete) {
      ASSERT_NE(rx.transfer().type, nullptr);
      EXPECT_LE(rx.transfer().payload.size(), rx.transfer().type->max_payload);
      (void)reserialize(rx.transfer());  // decoding garbage must be safe too
    }
  }
  EXPECT_EQ(accounted(rx, incomplete), rx.counters().frames);
  EXPECT_EQ(rx.counters().frames, 60000U);
}

// ---------------------------------------------------------------------------------------------
// AHRS parser

template <typename S>
class DroneCanScalar : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(DroneCanScalar, Scalars);

struct Quat {
  double x, y, z, w;
};
Quat quat_from_euler(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  return {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
          cr * cp * cy + sr * sp * sy};
}
using Mat = std::array<std::array<double, 3>, 3>;
Mat mat_from_euler(double r, double p, double y) {  // Rz(y) Ry(p) Rx(r)
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p),
               cy = std::cos(y), sy = std::sin(y);
  return Mat{{{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
              {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
              {-sp, cp * sr, cp * cr}}};
}
Mat mat_from_quat(Quat q) {
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  const double x = q.x / n, y = q.y / n, z = q.z / n, w = q.w / n;
  return Mat{{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
              {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
              {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}
double mat_diff(const Mat& a, const Mat& b) {
  double d = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) d = std::max(d, std::abs(a[i][j] - b[i][j]));
  }
  return d;
}

dc::AhrsSolution solution(Quat q, std::uint64_t usec,
                          std::array<float, 3> rate = {0.1F, -0.2F, 0.3F}) {
  dc::AhrsSolution m{};
  m.timestamp_usec = usec;
  m.orientation_xyzw = {static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z),
                        static_cast<float>(q.w)};
  m.angular_velocity = rate;
  return m;
}

TYPED_TEST(DroneCanScalar, EulerZyxFromQuaternion) {
  using S = TypeParam;
  const double tol = std::is_same_v<S, float> ? 3e-5 : 2e-6;  // float q in both cases
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> ang(-kPi, kPi), pit(-1.4, 1.4);
  for (int i = 0; i < 2000; ++i) {
    const double r = ang(rng), p = pit(rng), y = ang(rng);
    Quat q = quat_from_euler(r, p, y);
    if (i % 2 == 1) q = {-q.x, -q.y, -q.z, -q.w};  // the same rotation
    const auto e =
        dc::euler_zyx_from_quaternion<S>(static_cast<S>(q.x), static_cast<S>(q.y),
                                         static_cast<S>(q.z), static_cast<S>(q.w), S(1e-3));
    auto close_angle = [&](S got, double want) {
      return std::abs(std::remainder(static_cast<double>(got) - want, 2 * kPi)) < tol;
    };
    EXPECT_TRUE(close_angle(e[0], r)) << e[0] << " vs " << r;
    EXPECT_NEAR(static_cast<double>(e[1]), p, tol);
    EXPECT_TRUE(close_angle(e[2], y)) << e[2] << " vs " << y;
  }
}

TYPED_TEST(DroneCanScalar, GimbalLockGivesTheSameRotationAndNoNaN) {
  using S = TypeParam;
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-12;
  for (const double pitch :
       {kPi / 2, -kPi / 2, kPi / 2 - 1e-5, -kPi / 2 + 1e-5, kPi / 2 - 5e-3}) {
    for (const double r : {0.0, 0.4, -2.0}) {
      for (const double y : {0.0, 1.0, -3.0}) {
        const Quat q = quat_from_euler(r, pitch, y);
        bool locked = false;
        const auto e = dc::euler_zyx_from_quaternion<S>(static_cast<S>(q.x), static_cast<S>(q.y),
                                                        static_cast<S>(q.z), static_cast<S>(q.w),
                                                        S(1e-3), &locked);
        for (const S a : e) EXPECT_TRUE(std::isfinite(a));
        EXPECT_EQ(locked, std::abs(std::cos(pitch)) < 1e-3) << pitch;
        if (locked) {
          EXPECT_EQ(e[0], S(0));
        }
        const Mat got = mat_from_euler(static_cast<double>(e[0]), static_cast<double>(e[1]),
                                       static_cast<double>(e[2]));
        // forcing the lock branch at cos(pitch) = c moves the rotation by O(c)
        EXPECT_LT(mat_diff(got, mat_from_quat(q)),
                  locked ? 2 * std::abs(std::cos(pitch)) + 10 * tol : 50 * tol)
            << pitch << " " << r << " " << y;
      }
    }
  }
}

TYPED_TEST(DroneCanScalar, AcceptsGoodSamplesAndCountsEveryRejection) {
  using S = TypeParam;
  dc::AhrsSettings cfg{};
  cfg.node_id = 42;
  dc::AhrsParser<S> p(cfg);
  EXPECT_FALSE(p.sample().valid);
  const Quat q = quat_from_euler(0.1, -0.2, 0.3);
  std::uint64_t now = 1'000'000, usec = 5'000'000;
  auto good = [&](std::uint64_t age = 500) {
    usec += 2000;
    now += 2000;
    return p.accept(solution(q, usec), 42, now - age, now);
  };
  ASSERT_EQ(good(), dc::AhrsReject::none);
  EXPECT_TRUE(p.sample().valid);
  EXPECT_EQ(p.sample().t_us, now - 500);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[0]), 0.1, 1e-5);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[1]), -0.2, 1e-5);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[2]), 0.3, 1e-5);
  EXPECT_EQ(p.sample().rate[1], static_cast<S>(-0.2F));
  const lqdg::AttitudeSample<S> kept = p.sample();

  auto refused = [&](dc::AhrsReject want, dc::AhrsSolution m, std::uint8_t node = 42,
                     std::uint64_t age = 500) {
    now += 2000;
    EXPECT_EQ(p.accept(m, node, now - age, now), want) << dc::to_string(want);
    EXPECT_EQ(p.sample().t_us, kept.t_us);  // never reaches the controller
    EXPECT_EQ(p.sample().angle, kept.angle);
  };
  refused(dc::AhrsReject::wrong_node, solution(q, usec + 1), 43);
  EXPECT_EQ(p.counters().last_wrong_node, 43U);
  auto m = solution(q, usec + 1);
  m.orientation_xyzw[1] = NAN;
  refused(dc::AhrsReject::not_finite, m);
  m = solution(q, usec + 1, {0.0F, INFINITY, 0.0F});
  refused(dc::AhrsReject::not_finite, m);
  m = solution({q.x * 1.02, q.y * 1.02, q.z * 1.02, q.w * 1.02}, usec + 1);
  refused(dc::AhrsReject::bad_quaternion, m);
  refused(dc::AhrsReject::bad_quaternion, solution({0, 0, 0, 0}, usec + 1));
  refused(dc::AhrsReject::rate_out_of_range, solution(q, usec + 1, {0.0F, 0.0F, -40.0F}));
  refused(dc::AhrsReject::timestamp_not_advancing, solution(q, usec));
  refused(dc::AhrsReject::timestamp_not_advancing, solution(q, usec - 1000));
  refused(dc::AhrsReject::timestamp_not_advancing, solution(q, 0));
  refused(dc::AhrsReject::too_old, solution(q, usec + 1), 42, 10'001);
  for (std::size_t r = 1; r < dc::kAhrsRejectCount; ++r) {
    if (r == static_cast<std::size_t>(dc::AhrsReject::decode_error)) continue;
    EXPECT_GT(p.counters().rejected[r], 0U) << dc::kAhrsRejectNames[r];
  }
  // slightly off-norm (float16 rounding and more) is fine
  usec += 2000;
  now += 2000;
  EXPECT_EQ(
      p.accept(solution({q.x * 1.005, q.y * 1.005, q.z * 1.005, q.w * 1.005}, usec), 42, now, now),
      dc::AhrsReject::none);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[2]), 0.3, 1e-5);
  EXPECT_EQ(p.counters().accepted, 2U);

  // an AHRS that restarted (timestamp back to small values) is accepted again only after
  // history_reset_us of silence
  now += 500'000;
  EXPECT_EQ(p.accept(solution(q, 1000), 42, now, now), dc::AhrsReject::timestamp_not_advancing);
  now += 1'000'001;
  EXPECT_EQ(p.accept(solution(q, 2000), 42, now, now), dc::AhrsReject::none);

  // unconfigured: nobody is trusted
  dc::AhrsParser<S> none{};
  EXPECT_EQ(none.accept(solution(q, 10), 0, 5, 5), dc::AhrsReject::wrong_node);
  EXPECT_EQ(none.accept(solution(q, 10), 7, 5, 5), dc::AhrsReject::wrong_node);

  // message time base: the AHRS's own timestamp is the sample time
  dc::AhrsSettings c2 = cfg;
  c2.time_base = dc::TimeBase::message;
  dc::AhrsParser<S> p2(c2);
  EXPECT_EQ(p2.accept(solution(q, 90'000), 42, 99'990, 100'000), dc::AhrsReject::none);
  EXPECT_EQ(p2.sample().t_us, 90'000U);
  EXPECT_EQ(p2.accept(solution(q, 100'001), 42, 100'000, 100'000),
            dc::AhrsReject::too_old);  // future
  EXPECT_EQ(p2.accept(solution(q, 95'000), 42, 110'000, 110'000), dc::AhrsReject::too_old);
}

TYPED_TEST(DroneCanScalar, NotesSolutionThroughTheReceiver) {
  using S = TypeParam;
  dc::Receiver<4, 96, 4> rx(1);
  ASSERT_TRUE(rx.subscribe(dc::AhrsSolution::kType, 10));
  dc::AhrsSettings cfg{};
  cfg.node_id = 10;
  dc::AhrsParser<S> p(cfg);
  const auto d = feed(rx, NotesFrames::solution(), 7000);
  ASSERT_EQ(d.size(), 1U);
  EXPECT_EQ(p.accept(as_transfer(d[0]), 7004), dc::AhrsReject::none);
  const auto& s = p.sample();
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.t_us, 7000U);
  EXPECT_EQ(s.angle[0], S(0));
  EXPECT_EQ(s.angle[1], S(0));
  EXPECT_NEAR(static_cast<double>(s.angle[2]), kPi / 2, 1e-6);
  EXPECT_EQ(s.rate[0], static_cast<S>(dc::float_from_f16(dc::f16_saturated(0.1F))));
  EXPECT_EQ(s.rate[2], static_cast<S>(dc::float_from_f16(dc::f16_saturated(0.3F))));
  // a corrupted payload is a decode error, not a crash
  Delivered bad = d[0];
  bad.payload.resize(10);
  EXPECT_EQ(p.accept(as_transfer(bad), 7005), dc::AhrsReject::decode_error);
}

// ---------------------------------------------------------------------------------------------
// ESC tracker

TYPED_TEST(DroneCanScalar, EscTrackerSlotsAndErrors) {  // typed on S as well
  using S = TypeParam;
  dc::EscSettings cfg{};
  cfg.node_id = {20, 21, 0, 0};
  dc::EscTracker<S> t(cfg);
  auto st = [](std::uint8_t index, std::uint32_t errors, std::int32_t rpm) {
    return dc::EscStatusMessage{errors, 24.0F, 1.0F, 300.0F, rpm, 10, index};
  };
  EXPECT_EQ(t.accept(st(0, 3, 1000), 20, 100), dc::EscReject::none);
  EXPECT_EQ(t.accept(st(1, 0, 1100), 20, 100), dc::EscReject::wrong_node);
  EXPECT_EQ(t.accept(st(4, 0, 1100), 20, 100), dc::EscReject::index_out_of_range);
  EXPECT_EQ(t.accept(st(2, 7, 1200), 22, 100), dc::EscReject::none);
  auto s = t.status(200);
  EXPECT_TRUE(s[0].seen);
  EXPECT_FALSE(s[1].seen);
  EXPECT_TRUE(s[2].seen);
  EXPECT_FALSE(s[0].error);  // a non-zero count on first sight is history, not a new error
  EXPECT_EQ(s[0].rpm, S(1000));
  EXPECT_EQ(s[0].last_us, 100U);
  // error_count rises: error for error_hold_us
  EXPECT_EQ(t.accept(st(0, 4, 1000), 20, 200'000), dc::EscReject::none);
  EXPECT_TRUE(t.status(300'000)[0].error);
  EXPECT_TRUE(t.status(1'200'000)[0].error);
  EXPECT_FALSE(t.status(1'200'001)[0].error);
  EXPECT_EQ(t.counters().error_count_increases, 1U);
  // a decrease is a restart
  EXPECT_EQ(t.accept(st(0, 0, 0), 20, 1'300'000), dc::EscReject::none);
  EXPECT_FALSE(t.status(1'300'000)[0].error);
  EXPECT_EQ(t.counters().restarts, 1U);
  // two nodes on one index
  EXPECT_EQ(t.accept(st(2, 7, 1200), 23, 1'400'000), dc::EscReject::none);
  EXPECT_EQ(t.counters().conflicts, 0U);  // node 22 was last heard 1.3 s ago: a replacement
  EXPECT_EQ(t.accept(st(2, 7, 1200), 22, 1'500'000), dc::EscReject::none);
  EXPECT_EQ(t.counters().conflicts, 1U);
  EXPECT_TRUE(t.status(1'500'000)[2].error);
  // the node's own health
  dc::NodeStatus ns{};
  ns.health = dc::NodeStatus::kHealthError;
  t.on_node_status(20, ns, 2'000'000);
  EXPECT_TRUE(t.status(2'000'000)[0].error);
  EXPECT_TRUE(t.status(5'000'000)[0].error);
  EXPECT_FALSE(t.status(5'000'001)[0].error);  // that NodeStatus is older than 3 s
  ns.health = dc::NodeStatus::kHealthWarning;
  t.on_node_status(20, ns, 5'100'000);
  EXPECT_FALSE(t.status(5'100'000)[0].error);
  // through a transfer
  dc::Receiver<4, 96, 4> rx;
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  const auto d = feed(rx, NotesFrames::status());
  ASSERT_EQ(d.size(), 1U);
  dc::EscTracker<S> t2{};
  EXPECT_EQ(t2.accept(as_transfer(d[0])), dc::EscReject::none);
  EXPECT_EQ(t2.status(0)[2].rpm, S(-12000));
  Delivered bad = d[0];
  bad.payload.pop_back();
  EXPECT_EQ(t2.accept(as_transfer(bad)), dc::EscReject::decode_error);
}

TEST(DroneCanEsc, RawCommandFromLoopCommands) {
  const dc::RawCommand m = dc::make_raw_command({0, 8191, 9000, 65535});
  ASSERT_EQ(m.cmd.len, 4U);
  EXPECT_EQ(m.cmd.items[0], 0);
  EXPECT_EQ(m.cmd.items[1], 8191);
  EXPECT_EQ(m.cmd.items[2], 8191);
  EXPECT_EQ(m.cmd.items[3], 8191);
  std::array<std::uint8_t, 35> buf{};
  EXPECT_EQ(dc::serialize(m, buf), std::optional<std::size_t>(7));  // one frame
}

// ---------------------------------------------------------------------------------------------
// the controller node

TEST(DroneCanNode, NodeStatusEsCommandAndGetNodeInfo) {
  dc::ControllerNode<double>::Settings cfg{};
  cfg.node.node_id = 1;
  cfg.ahrs.node_id = 10;
  dc::ControllerNode<double> node(cfg, 1'000'000);

  // a peer that decodes everything the node sends
  dc::Receiver<8, dc::kMaxPayload, 8> peer(127);
  ASSERT_TRUE(peer.subscribe(dc::NodeStatus::kType));
  ASSERT_TRUE(peer.subscribe(dc::RawCommand::kType));
  ASSERT_TRUE(peer.subscribe(dc::GetNodeInfoResponse::kType));
  auto drain = [&](std::uint64_t t) {
    std::vector<Delivered> out;
    while (const dc::CanFrame* f = node.tx().front()) {
      if (peer.accept(t, *f).status == dc::RxStatus::complete) {
        const auto& x = peer.transfer();
        out.push_back({x.meta, x.timestamp_us, Bytes(x.payload.begin(), x.payload.end())});
      }
      node.tx().pop();
    }
    return out;
  };

  node.poll(1'000'000);
  node.poll(1'500'000);  // not yet
  auto out = drain(1);
  ASSERT_EQ(out.size(), 1U);
  dc::NodeStatus ns{};
  ASSERT_EQ(dc::decode_transfer(as_transfer(out[0]), ns), dc::DecodeStatus::ok);
  EXPECT_EQ(ns.uptime_sec, 0U);
  EXPECT_EQ(out[0].meta.priority, 31U);
  EXPECT_EQ(out[0].meta.source, 1U);
  node.set_status(dc::NodeStatus::kHealthError, dc::NodeStatus::kModeOperational, 0x1234);
  node.poll(2'000'000);
  out = drain(2);
  ASSERT_EQ(out.size(), 1U);
  ASSERT_EQ(dc::decode_transfer(as_transfer(out[0]), ns), dc::DecodeStatus::ok);
  EXPECT_EQ(ns.uptime_sec, 1U);
  EXPECT_EQ(ns.health, dc::NodeStatus::kHealthError);
  EXPECT_EQ(ns.vendor_specific_status_code, 0x1234U);
  EXPECT_EQ(out[0].meta.transfer_id, 1U);

  // the ESC command jumps ahead of a NodeStatus queued before it
  node.poll(3'000'000);
  EXPECT_TRUE(node.send_esc_command({1000, 2000, 3000, 4000}));
  ASSERT_NE(node.tx().front(), nullptr);
  EXPECT_EQ(node.tx().front()->id, (0x0004060AU & ~0x7FU) | 1U);
  // the notes' RawCommand frame, with this node's tail (TID 0)
  EXPECT_EQ(hex(*node.tx().front()), "e80f407b82e80fc0");
  out = drain(3);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0].meta.data_type_id, dc::RawCommand::kType.id);

  // GetNodeInfo from a tool at priority 0: answered at the floor priority with our name
  dc::TransferMeta req{};
  req.kind = dc::TransferKind::request;
  req.priority = 0;
  req.data_type_id = 1;
  req.source = 127;
  req.destination = 1;
  req.transfer_id = 5;
  const std::uint8_t tail = 0xC5;
  node.on_frame(4'000'000, dc::make_can_id(req), &tail, 1);
  EXPECT_EQ(node.get_node_info_answered(), 1U);
  out = drain(4);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].meta.kind, dc::TransferKind::response);
  EXPECT_EQ(out[0].meta.transfer_id, 5U);
  EXPECT_EQ(out[0].meta.priority, 24U);
  EXPECT_EQ(out[0].meta.destination, 127U);
  dc::GetNodeInfoResponse info{};
  ASSERT_EQ(dc::decode_transfer(as_transfer(out[0]), info), dc::DecodeStatus::ok);
  const auto name = info.name.view();
  EXPECT_EQ(std::string(name.begin(), name.end()), "org.lqdg.controller");
  EXPECT_EQ(info.status.uptime_sec, 3U);
  EXPECT_EQ(info.software_version.minor, 1U);
  // a request for another node is not answered
  req.destination = 2;
  node.on_frame(4'100'000, dc::make_can_id(req), &tail, 1);
  EXPECT_EQ(node.get_node_info_answered(), 1U);
}

TEST(DroneCanNode, ReceivesAhrsEscStatusAndTracksNodes) {
  dc::ControllerNode<float>::Settings cfg{};
  cfg.node.node_id = 1;
  cfg.ahrs.node_id = 10;
  dc::ControllerNode<float> node(cfg, 0);
  std::uint64_t t = 50'000'000;
  for (const auto& f : NotesFrames::solution()) node.on_frame(t++, f);
  EXPECT_TRUE(node.attitude().valid);
  EXPECT_NEAR(static_cast<double>(node.attitude().angle[2]), kPi / 2, 1e-6);
  for (const auto& f : NotesFrames::status()) node.on_frame(t++, f);
  const auto e = node.esc_status(t);
  EXPECT_TRUE(e[2].seen);
  EXPECT_EQ(e[2].rpm, -12000.0F);
  EXPECT_FALSE(e[0].seen);
  // NodeStatus from node 10 (the AHRS): alive for 3 s
  for (const auto& f : NotesFrames::node_status()) node.on_frame(t, f);
  EXPECT_TRUE(node.nodes().alive(10, t + 3'000'000));
  EXPECT_FALSE(node.nodes().alive(10, t + 3'000'001));
  EXPECT_EQ(node.nodes().record(10).status.uptime_sec, 1234U);
  EXPECT_EQ(node.nodes().alive_count(t), 1U);
  EXPECT_FALSE(node.nodes().alive(11, t));
  // MODE_OFFLINE: offline at once; an uptime that goes back is a restart
  dc::NodeStatus off{};
  off.uptime_sec = 3;
  off.mode = dc::NodeStatus::kModeOffline;
  std::array<dc::CanFrame, 1> f{};
  dc::TransferMeta m{};
  m.source = 10;
  m.transfer_id = 4;
  ASSERT_EQ(dc::encode_frames(off, m, f), 1U);
  node.on_frame(t + 10, f[0]);
  EXPECT_FALSE(node.nodes().alive(10, t + 10));
  EXPECT_EQ(node.nodes().record(10).restarts, 1U);
  // an AHRS on another node is refused before reassembly
  auto other = NotesFrames::solution();
  for (auto& x : other) x.id = (x.id & ~0x7FU) | 11U;
  for (const auto& x : other) node.on_frame(t + 20, x);
  EXPECT_EQ(node.receiver().counters().count(dc::RxError::wrong_source), other.size());
  EXPECT_EQ(node.ahrs().counters().accepted, 1U);
}

TEST(DroneCanReceiver, MonitorTakesServicesToEveryNodeAndKeepsThemApart) {
  // GetNodeInfo requests from node 5 to nodes 20 and 21, the same TID, interleaved frame by
  // frame: a node would refuse both (not_for_us); a monitor (lqdg-candump) reassembles both.
  dc::GetNodeInfoResponse info{};
  info.set_name("org.example.a.long.enough.name");
  std::array<dc::CanFrame, 18> a{}, b{};
  dc::TransferMeta m{};
  m.source = 5;
  m.transfer_id = 7;
  m.destination = 20;
  const std::size_t na = dc::encode_frames(info, m, a);
  m.destination = 21;
  const std::size_t nb = dc::encode_frames(info, m, b);
  ASSERT_GT(na, 2U);
  ASSERT_EQ(na, nb);
  dc::Receiver<4, dc::kMaxPayload, 4> node(30);
  dc::Receiver<4, dc::kMaxPayload, 4> monitor(dc::Receiver<4, dc::kMaxPayload, 4>::Monitor{});
  ASSERT_TRUE(node.subscribe(dc::GetNodeInfoResponse::kType));
  ASSERT_TRUE(monitor.subscribe(dc::GetNodeInfoResponse::kType));
  int complete = 0;
  for (std::size_t i = 0; i < na; ++i) {
    for (const dc::CanFrame* f : {&a[i], &b[i]}) {
      EXPECT_EQ(node.accept(i, *f).error, dc::RxError::not_for_us);
      const dc::RxResult r = monitor.accept(i, *f);
      EXPECT_NE(r.status, dc::RxStatus::rejected) << dc::to_string(r.error);
      if (r.status == dc::RxStatus::complete) {
        ++complete;
        EXPECT_EQ(monitor.transfer().meta.destination, f == &a[i] ? 20 : 21);
        dc::GetNodeInfoResponse got{};
        EXPECT_EQ(dc::decode_transfer(monitor.transfer(), got), dc::DecodeStatus::ok);
      }
    }
  }
  EXPECT_EQ(complete, 2);
  // anonymous messages: a node's wrong source, a monitor's unknown type
  std::uint8_t data[1] = {0xC0};
  const std::uint32_t anon = (8U << 24) | (0x155U << 10) | (1U << 8);  // source 0
  EXPECT_EQ(node.accept(100, anon, data, 1).error, dc::RxError::wrong_source);
  EXPECT_EQ(monitor.accept(100, anon, data, 1).error, dc::RxError::unknown_type);
}

TEST(DroneCanSettings, NodeSettingsFromTheRigConfig) {
  lqdg::RigConfig cfg = lqdg::default_rig_config();
  cfg.can.node_id = 12;
  cfg.can.ahrs_node_id = 33;
  cfg.can.esc_node_ids = {40, 41, 0, 43};
  cfg.can.ahrs_max_rate_dps = 1000.0;
  cfg.can.ahrs_max_norm_error = 0.02;
  cfg.can.ahrs_max_age_s = 0.004;
  cfg.can.ahrs_time_base = lqdg::AhrsTimeBase::message;
  ASSERT_TRUE(lqdg::validate(cfg).ok) << lqdg::validate(cfg).reason.c_str();
  const auto s = dc::node_settings<float>(cfg);
  EXPECT_EQ(s.node.node_id, 12);
  EXPECT_EQ(s.ahrs.node_id, 33);
  EXPECT_EQ(s.esc.node_id, (std::array<std::uint8_t, 4>{40, 41, 0, 43}));
  EXPECT_NEAR(s.ahrs.max_rate_rad_s, 1000.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(s.ahrs.max_norm_error, 0.02);
  EXPECT_EQ(s.ahrs.max_age_us, 4000U);
  EXPECT_EQ(s.ahrs.time_base, dc::TimeBase::message);
  // the shipped defaults: the controller at 10, the AHRS at 20, any ESC node
  const auto d = dc::node_settings<double>(lqdg::default_rig_config());
  EXPECT_EQ(d.node.node_id, 10);
  EXPECT_EQ(d.ahrs.node_id, 20);
  EXPECT_EQ(d.ahrs.max_age_us, 10000U);
  EXPECT_EQ(d.ahrs.time_base, dc::TimeBase::reception);
  // a node wired from the config trusts only that AHRS
  dc::ControllerNode<double> node(dc::node_settings<double>(cfg), 0);
  EXPECT_EQ(node.receiver().local_node(), 12);
  // out-of-range values (an unvalidated config) are clamped, never wrapped
  cfg.can.node_id = 300;
  cfg.can.esc_node_ids[0] = -5;
  const auto c = dc::node_settings<double>(cfg);
  EXPECT_EQ(c.node.node_id, 127);
  EXPECT_EQ(c.esc.node_id[0], 0);
}

}  // namespace
