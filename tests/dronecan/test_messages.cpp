// The message codecs (include/lqdg/dronecan/messages.hpp) bit-exact against the reference
// implementation: tests/data/dronecan_vectors.json, made by tools/python/make_dronecan_vectors.py
// (tools/scripts/make-dronecan-vectors.sh) with the PyPI `dronecan` package. Our encoder makes
// the reference's frames, our receiver and decoders give the reference's fields, the types'
// IDs, signatures and seeds match, and no decoder reads beyond its payload. Also the reference
// frames quoted in the project's notes (docs/dronecan.md), both ways.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lqdg/dronecan/esc.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "support/dronecan_frames.hpp"
#include "support/dronecan_vectors.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)

// ---------------------------------------------------------------------------------------------
// the vectors' inputs as our messages, and our decoded fields against the reference's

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

// ---------------------------------------------------------------------------------------------
// the notes' reference frames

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

}  // namespace
