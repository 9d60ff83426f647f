// The DroneCAN data types the rig uses, with their serialization (DSDL definitions in
// dronecan/DSDL, uavcan/...; signatures and the layouts below checked against the PyPI
// `dronecan` 1.0.27 package, which also made tests/data/dronecan_vectors.json).
//
//   uavcan.equipment.esc.RawCommand  (1030)  saturated int14[<=20] cmd           (sent)
//   uavcan.equipment.esc.Status      (1034)  14 bytes, 3 frames                  (received)
//   uavcan.equipment.ahrs.Solution   (1000)  29..83 bytes, 5..13 frames          (received)
//   uavcan.protocol.NodeStatus       (341)   7 bytes                             (both)
//   uavcan.protocol.GetNodeInfo      (1)     service: empty request; response    (answered)
//
// Tail array optimization (DSDL, "Tail array optimization"): a dynamic array that is the last
// field of the top-level type and whose element is at least 8 bits long has no length prefix;
// its length is whatever the payload leaves. It applies to RawCommand.cmd,
// Solution.linear_acceleration_covariance and GetNodeInfo's name, not to the other
// covariances or certificate_of_authenticity (not last).
//
// serialize() returns the payload length, or nothing if a bounded array is longer than its
// type allows or `out` is too small. deserialize() never reads past `payload`; it refuses a
// payload that is shorter than the type's fixed part (truncated), a length prefix beyond the
// array's bound (bad_array_length), more bytes than the type can hold (too_long), and a tail
// array that leaves a whole byte no element uses (bad_padding). Floats are stored as float
// (every float16 is exact in float32) and written with the saturated float16 cast.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "lqdg/dronecan/bits.hpp"
#include "lqdg/dronecan/crc.hpp"
#include "lqdg/dronecan/can_id.hpp"
#include "lqdg/dronecan/receiver.hpp"

namespace lqdg::dronecan {

enum class DecodeStatus : std::uint8_t {
  ok = 0,
  truncated,         ///< shorter than the fields need
  bad_array_length,  ///< a length prefix larger than the array's bound
  too_long,          ///< more bytes than the type can hold
  bad_padding,       ///< a tail array leaving a whole byte unused
  wrong_type,        ///< a transfer of another data type
};
inline constexpr std::array<const char*, 6> kDecodeStatusNames{
    "ok", "truncated", "bad_array_length", "too_long", "bad_padding", "wrong_type"};

/// A DSDL dynamic array `T[<=N]` in fixed storage.
template <typename T, std::size_t N>
struct BoundedArray {
  std::uint16_t len = 0;
  std::array<T, N> items{};
  static constexpr std::size_t capacity() { return N; }
  [[nodiscard]] constexpr std::span<const T> view() const {
    return std::span<const T>(items.data(), len <= N ? len : N);
  }
  constexpr bool push_back(T v) {
    if (len >= N) return false;
    items[len++] = v;
    return true;
  }
};

namespace detail {
/// Bits of the length prefix of a T[<=max] array: ceil(log2(max + 1)).
constexpr unsigned length_bits(std::size_t max) {
  unsigned b = 0;
  while ((std::size_t{1} << b) <= max) ++b;
  return b;
}
static_assert(length_bits(9) == 4 && length_bits(255) == 8 && length_bits(80) == 7);

inline std::optional<std::size_t> finish(const BitWriter& w) {
  if (w.overflow()) return std::nullopt;
  return w.size_bytes();
}
/// Checks after decoding a type with no tail array: all bits used up to the padding.
inline DecodeStatus finish_fixed(const BitReader& r) {
  if (r.truncated()) return DecodeStatus::truncated;
  return r.remaining_bits() >= 8U ? DecodeStatus::too_long : DecodeStatus::ok;
}
template <std::size_t N>
void write_f16_array(BitWriter& w, const std::array<float, N>& a) {
  for (const float f : a) w.write_f16(f16_saturated(f));
}
template <std::size_t N>
void read_f16_array(BitReader& r, std::array<float, N>& a) {
  for (float& f : a) f = float_from_f16(r.read_f16());
}
/// float16[<=9] with a 4-bit length prefix.
inline void write_f16_bounded(BitWriter& w, const BoundedArray<float, 9>& a, bool& ok) {
  if (a.len > 9U) {
    ok = false;
    return;
  }
  w.write_unsigned(a.len, 4);
  for (const float f : a.view()) w.write_f16(f16_saturated(f));
}
inline DecodeStatus read_f16_bounded(BitReader& r, BoundedArray<float, 9>& a) {
  const auto n = static_cast<std::uint16_t>(r.read_unsigned(4));
  if (r.truncated()) return DecodeStatus::truncated;
  if (n > 9U) return DecodeStatus::bad_array_length;
  a.len = n;
  for (std::size_t i = 0; i < n; ++i) a.items[i] = float_from_f16(r.read_f16());
  return r.truncated() ? DecodeStatus::truncated : DecodeStatus::ok;
}
/// Tail array of `bits`-bit elements: as many as the remaining bits hold.
inline DecodeStatus tail_count(const BitReader& r, unsigned bits, std::size_t max, std::size_t& n) {
  if (r.truncated()) return DecodeStatus::truncated;
  const std::size_t left = r.remaining_bits();
  n = left / bits;
  if (n > max) return DecodeStatus::too_long;
  if (left - n * bits >= 8U) return DecodeStatus::bad_padding;
  return DecodeStatus::ok;
}
}  // namespace detail

// ----------------------------------------------------------------------------------------------
// uavcan.equipment.esc.RawCommand

struct RawCommand {
  static constexpr std::size_t kMaxCommands = 20;
  static constexpr std::int32_t kMin = -8192;
  static constexpr std::int32_t kMax = 8191;
  static constexpr DataType kType{TransferKind::message,
                                  1030,
                                  0x217F5C87D7EC951DULL,
                                  crc16_of_signature(0x217F5C87D7EC951DULL),
                                  35,
                                  "uavcan.equipment.esc.RawCommand"};
  /// Raw commands, saturated to [-8192, 8191] when serialized.
  BoundedArray<std::int32_t, kMaxCommands> cmd{};
};
static_assert(RawCommand::kType.crc_seed == 0xE4B8U);

inline std::optional<std::size_t> serialize(const RawCommand& m, std::span<std::uint8_t> out) {
  if (m.cmd.len > RawCommand::kMaxCommands) return std::nullopt;
  BitWriter w(out);
  for (const std::int32_t c : m.cmd.view()) w.write_signed(saturate_signed(c, 14), 14);  // TAO
  return detail::finish(w);
}
inline DecodeStatus deserialize(std::span<const std::uint8_t> p, RawCommand& m) {
  BitReader r(p);
  std::size_t n = 0;
  const DecodeStatus st = detail::tail_count(r, 14, RawCommand::kMaxCommands, n);
  if (st != DecodeStatus::ok) return st;
  m.cmd.len = static_cast<std::uint16_t>(n);
  for (std::size_t i = 0; i < n; ++i) m.cmd.items[i] = static_cast<std::int32_t>(r.read_signed(14));
  return DecodeStatus::ok;
}

// ----------------------------------------------------------------------------------------------
// uavcan.equipment.esc.Status

struct EscStatusMessage {
  static constexpr DataType kType{TransferKind::message,
                                  1034,
                                  0xA9AF28AEA2FBB254ULL,
                                  crc16_of_signature(0xA9AF28AEA2FBB254ULL),
                                  14,
                                  "uavcan.equipment.esc.Status"};
  std::uint32_t error_count = 0;      ///< resets when the motor restarts
  float voltage = 0.0F;               ///< V
  float current = 0.0F;               ///< A (negative when braking regeneratively)
  float temperature = 0.0F;           ///< K
  std::int32_t rpm = 0;               ///< saturated int18
  std::uint8_t power_rating_pct = 0;  ///< saturated uint7
  std::uint8_t esc_index = 0;         ///< saturated uint5; the index into RawCommand.cmd
};
static_assert(EscStatusMessage::kType.crc_seed == 0x1591U);

inline std::optional<std::size_t> serialize(const EscStatusMessage& m,
                                            std::span<std::uint8_t> out) {
  BitWriter w(out);
  w.write_unsigned(m.error_count, 32);
  w.write_f16(f16_saturated(m.voltage));
  w.write_f16(f16_saturated(m.current));
  w.write_f16(f16_saturated(m.temperature));
  w.write_signed(saturate_signed(m.rpm, 18), 18);
  w.write_unsigned(saturate_unsigned(m.power_rating_pct, 7), 7);
  w.write_unsigned(saturate_unsigned(m.esc_index, 5), 5);
  return detail::finish(w);
}
inline DecodeStatus deserialize(std::span<const std::uint8_t> p, EscStatusMessage& m) {
  BitReader r(p);
  m.error_count = static_cast<std::uint32_t>(r.read_unsigned(32));
  m.voltage = float_from_f16(r.read_f16());
  m.current = float_from_f16(r.read_f16());
  m.temperature = float_from_f16(r.read_f16());
  m.rpm = static_cast<std::int32_t>(r.read_signed(18));
  m.power_rating_pct = static_cast<std::uint8_t>(r.read_unsigned(7));
  m.esc_index = static_cast<std::uint8_t>(r.read_unsigned(5));
  return detail::finish_fixed(r);
}

// ----------------------------------------------------------------------------------------------
// uavcan.equipment.ahrs.Solution

struct AhrsSolution {
  static constexpr DataType kType{TransferKind::message,
                                  1000,
                                  0x72A63A3C6F41FA9BULL,
                                  crc16_of_signature(0x72A63A3C6F41FA9BULL),
                                  83,
                                  "uavcan.equipment.ahrs.Solution"};
  std::uint64_t timestamp_usec = 0;         ///< uavcan.Timestamp: truncated uint56; 0 = unknown
  std::array<float, 4> orientation_xyzw{};  ///< normalized quaternion, body frame
  BoundedArray<float, 9> orientation_covariance{};
  std::array<float, 3> angular_velocity{};  ///< rad/s
  BoundedArray<float, 9> angular_velocity_covariance{};
  std::array<float, 3> linear_acceleration{};               ///< m/s^2
  BoundedArray<float, 9> linear_acceleration_covariance{};  ///< tail array
};
static_assert(AhrsSolution::kType.crc_seed == 0x2055U);

inline std::optional<std::size_t> serialize(const AhrsSolution& m, std::span<std::uint8_t> out) {
  bool ok = true;
  BitWriter w(out);
  w.write_unsigned(truncate_unsigned(m.timestamp_usec, 56), 56);
  detail::write_f16_array(w, m.orientation_xyzw);
  w.skip(4);  // void4
  detail::write_f16_bounded(w, m.orientation_covariance, ok);
  detail::write_f16_array(w, m.angular_velocity);
  w.skip(4);  // void4
  detail::write_f16_bounded(w, m.angular_velocity_covariance, ok);
  detail::write_f16_array(w, m.linear_acceleration);
  if (m.linear_acceleration_covariance.len > 9U) ok = false;
  for (const float f : m.linear_acceleration_covariance.view()) w.write_f16(f16_saturated(f));
  if (!ok) return std::nullopt;
  return detail::finish(w);
}
inline DecodeStatus deserialize(std::span<const std::uint8_t> p, AhrsSolution& m) {
  BitReader r(p);
  m.timestamp_usec = r.read_unsigned(56);
  detail::read_f16_array(r, m.orientation_xyzw);
  r.skip(4);
  DecodeStatus st = detail::read_f16_bounded(r, m.orientation_covariance);
  if (st != DecodeStatus::ok) return st;
  detail::read_f16_array(r, m.angular_velocity);
  r.skip(4);
  st = detail::read_f16_bounded(r, m.angular_velocity_covariance);
  if (st != DecodeStatus::ok) return st;
  detail::read_f16_array(r, m.linear_acceleration);
  std::size_t n = 0;
  st = detail::tail_count(r, 16, 9, n);
  if (st != DecodeStatus::ok) return st;
  m.linear_acceleration_covariance.len = static_cast<std::uint16_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    m.linear_acceleration_covariance.items[i] = float_from_f16(r.read_f16());
  }
  return DecodeStatus::ok;
}

// ----------------------------------------------------------------------------------------------
// uavcan.protocol.NodeStatus

struct NodeStatus {
  static constexpr DataType kType{TransferKind::message,
                                  341,
                                  0x0F0868D0C1A7C6F1ULL,
                                  crc16_of_signature(0x0F0868D0C1A7C6F1ULL),
                                  7,
                                  "uavcan.protocol.NodeStatus"};
  static constexpr std::uint64_t kMaxBroadcastPeriodUs = 1'000'000;
  static constexpr std::uint64_t kOfflineTimeoutUs = 3'000'000;  ///< OFFLINE_TIMEOUT_MS
  static constexpr std::uint8_t kHealthOk = 0, kHealthWarning = 1, kHealthError = 2,
                                kHealthCritical = 3;
  static constexpr std::uint8_t kModeOperational = 0, kModeInitialization = 1, kModeMaintenance = 2,
                                kModeSoftwareUpdate = 3, kModeOffline = 7;
  std::uint32_t uptime_sec = 0;
  std::uint8_t health = 0;    ///< saturated uint2
  std::uint8_t mode = 0;      ///< saturated uint3
  std::uint8_t sub_mode = 0;  ///< saturated uint3
  std::uint16_t vendor_specific_status_code = 0;
  constexpr bool operator==(const NodeStatus&) const = default;
};
static_assert(NodeStatus::kType.crc_seed == 0xBE5FU);

namespace detail {
inline void write_node_status(BitWriter& w, const NodeStatus& m) {
  w.write_unsigned(m.uptime_sec, 32);
  w.write_unsigned(saturate_unsigned(m.health, 2), 2);
  w.write_unsigned(saturate_unsigned(m.mode, 3), 3);
  w.write_unsigned(saturate_unsigned(m.sub_mode, 3), 3);
  w.write_unsigned(m.vendor_specific_status_code, 16);
}
inline void read_node_status(BitReader& r, NodeStatus& m) {
  m.uptime_sec = static_cast<std::uint32_t>(r.read_unsigned(32));
  m.health = static_cast<std::uint8_t>(r.read_unsigned(2));
  m.mode = static_cast<std::uint8_t>(r.read_unsigned(3));
  m.sub_mode = static_cast<std::uint8_t>(r.read_unsigned(3));
  m.vendor_specific_status_code = static_cast<std::uint16_t>(r.read_unsigned(16));
}
}  // namespace detail

inline std::optional<std::size_t> serialize(const NodeStatus& m, std::span<std::uint8_t> out) {
  BitWriter w(out);
  detail::write_node_status(w, m);
  return detail::finish(w);
}
inline DecodeStatus deserialize(std::span<const std::uint8_t> p, NodeStatus& m) {
  BitReader r(p);
  detail::read_node_status(r, m);
  return detail::finish_fixed(r);
}

// ----------------------------------------------------------------------------------------------
// uavcan.protocol.GetNodeInfo (service 1): what GUI tools ask every node they see.

inline constexpr std::uint64_t kGetNodeInfoSignature = 0xEE468A8121C46A9EULL;

struct GetNodeInfoRequest {
  static constexpr DataType kType{TransferKind::request,
                                  1,
                                  kGetNodeInfoSignature,
                                  crc16_of_signature(kGetNodeInfoSignature),
                                  0,
                                  "uavcan.protocol.GetNodeInfo.Request"};
};
inline std::optional<std::size_t> serialize(const GetNodeInfoRequest&, std::span<std::uint8_t>) {
  return std::size_t{0};  // no fields
}
inline DecodeStatus deserialize(std::span<const std::uint8_t> p, GetNodeInfoRequest&) {
  return p.empty() ? DecodeStatus::ok : DecodeStatus::too_long;
}

struct SoftwareVersion {
  static constexpr std::uint8_t kFlagVcsCommit = 1, kFlagImageCrc = 2;
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::uint8_t optional_field_flags = 0;
  std::uint32_t vcs_commit = 0;
  std::uint64_t image_crc = 0;
};
struct HardwareVersion {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::array<std::uint8_t, 16> unique_id{};  ///< all zeros: undefined
  BoundedArray<std::uint8_t, 255> certificate_of_authenticity{};
};

struct GetNodeInfoResponse {
  static constexpr std::size_t kMaxName = 80;
  // 7 (status) + 15 (software) + 18 + 1 + 255 (hardware) + 80 (name, tail array)
  static constexpr DataType kType{TransferKind::response,
                                  1,
                                  kGetNodeInfoSignature,
                                  crc16_of_signature(kGetNodeInfoSignature),
                                  376,
                                  "uavcan.protocol.GetNodeInfo.Response"};
  NodeStatus status{};
  SoftwareVersion software_version{};
  HardwareVersion hardware_version{};
  BoundedArray<std::uint8_t, kMaxName> name{};  ///< e.g. "org.lqdg.controller"; not empty

  /// Sets the name (truncated to 80 characters).
  constexpr void set_name(std::string_view s) {  // a view, copied into name: allowed
    name.len = 0;
    for (const char c : s.substr(0, kMaxName)) (void)name.push_back(static_cast<std::uint8_t>(c));
  }
};

inline std::optional<std::size_t> serialize(const GetNodeInfoResponse& m,
                                            std::span<std::uint8_t> out) {
  const auto& coa = m.hardware_version.certificate_of_authenticity;
  if (coa.len > 255U || m.name.len > GetNodeInfoResponse::kMaxName) return std::nullopt;
  BitWriter w(out);
  detail::write_node_status(w, m.status);
  const SoftwareVersion& sw = m.software_version;
  w.write_unsigned(sw.major, 8);
  w.write_unsigned(sw.minor, 8);
  w.write_unsigned(sw.optional_field_flags, 8);
  w.write_unsigned(sw.vcs_commit, 32);
  w.write_unsigned(sw.image_crc, 64);
  const HardwareVersion& hw = m.hardware_version;
  w.write_unsigned(hw.major, 8);
  w.write_unsigned(hw.minor, 8);
  for (const std::uint8_t b : hw.unique_id) w.write_unsigned(b, 8);
  w.write_unsigned(coa.len, 8);  // not the last field: length prefix kept
  for (const std::uint8_t b : coa.view()) w.write_unsigned(b, 8);
  for (const std::uint8_t b : m.name.view()) w.write_unsigned(b, 8);  // tail array
  return detail::finish(w);
}
inline DecodeStatus deserialize(std::span<const std::uint8_t> p, GetNodeInfoResponse& m) {
  BitReader r(p);
  detail::read_node_status(r, m.status);
  SoftwareVersion& sw = m.software_version;
  sw.major = static_cast<std::uint8_t>(r.read_unsigned(8));
  sw.minor = static_cast<std::uint8_t>(r.read_unsigned(8));
  sw.optional_field_flags = static_cast<std::uint8_t>(r.read_unsigned(8));
  sw.vcs_commit = static_cast<std::uint32_t>(r.read_unsigned(32));
  sw.image_crc = r.read_unsigned(64);
  HardwareVersion& hw = m.hardware_version;
  hw.major = static_cast<std::uint8_t>(r.read_unsigned(8));
  hw.minor = static_cast<std::uint8_t>(r.read_unsigned(8));
  for (std::uint8_t& b : hw.unique_id) b = static_cast<std::uint8_t>(r.read_unsigned(8));
  const auto coa_len = static_cast<std::uint16_t>(r.read_unsigned(8));
  hw.certificate_of_authenticity.len = coa_len;  // <= 255: an 8-bit prefix cannot exceed it
  for (std::size_t i = 0; i < coa_len; ++i) {
    hw.certificate_of_authenticity.items[i] = static_cast<std::uint8_t>(r.read_unsigned(8));
  }
  std::size_t n = 0;
  const DecodeStatus st = detail::tail_count(r, 8, GetNodeInfoResponse::kMaxName, n);
  if (st != DecodeStatus::ok) return st;
  m.name.len = static_cast<std::uint16_t>(n);
  for (std::size_t i = 0; i < n; ++i)
    m.name.items[i] = static_cast<std::uint8_t>(r.read_unsigned(8));
  return DecodeStatus::ok;
}

// ----------------------------------------------------------------------------------------------
// Generic helpers

/// Largest payload of the types above.
inline constexpr std::size_t kMaxPayload = GetNodeInfoResponse::kType.max_payload;

/// Serializes `m` and splits it into frames for the bus (`meta.kind` and the data type ID
/// are taken from M). Returns the frame count; 0 if it cannot be sent.
template <typename M>
[[nodiscard]] std::size_t encode_frames(const M& m, TransferMeta meta, std::span<CanFrame> out) {
  std::array<std::uint8_t, M::kType.max_payload == 0 ? 1 : M::kType.max_payload> buf{};
  const std::optional<std::size_t> n = serialize(m, std::span<std::uint8_t>(buf));
  if (!n) return 0;
  meta.kind = M::kType.kind;
  meta.data_type_id = M::kType.id;
  return encode_transfer(meta, M::kType.crc_seed, std::span<const std::uint8_t>(buf.data(), *n),
                         out);
}

/// Decodes a received transfer as M (wrong_type if it is of another data type).
template <typename M>
[[nodiscard]] DecodeStatus decode_transfer(const RxTransfer& t, M& m) {
  if (t.meta.kind != M::kType.kind || t.meta.data_type_id != M::kType.id) {
    return DecodeStatus::wrong_type;
  }
  return deserialize(t.payload, m);
}

}  // namespace lqdg::dronecan
