// DroneCAN (UAVCAN v0) frames on classic CAN 2.0B: the CAN ID codec, tail bytes, and splitting a
// transfer into frames. The TX queue (tx_queue.hpp) and the receiver (receiver.hpp) build on it.
//
// References: DroneCAN specification, "CAN bus transport layer" (sections "CAN ID structure",
// "Tail byte", "Multi-frame transfers", "Transfer CRC"), and the independent implementation on
// PyPI (`dronecan` 1.0.27, transport.py), against which tests/dronecan/ checks every byte
// (tests/data/dronecan_vectors.json). docs/dronecan.md explains the choices; the short version:
//
//  * CAN ID, 29 bits. Message: priority(5) | data type ID(16) | 0 | source node(7).
//    Anonymous message: priority | discriminator(14) | type ID low 2 bits | 0 | 0.
//    Service: priority | service type ID(8) | request-not-response(1) | destination(7) | 1 |
//    source(7).
//  * Tail byte, the last data byte of every frame: start of transfer (bit 7), end of transfer
//    (bit 6), toggle (bit 5, 0 on the first frame, alternating), transfer ID (bits 4..0).
//  * A payload of up to 7 bytes is a single frame. A longer one gets the transfer CRC
//    (crc.hpp) prepended, low byte first, and is cut into frames of 7 bytes + tail; every frame
//    but the last is full (8 bytes).
//
// No heap, no exceptions, every loop bounded by a frame's 8 bytes or the caller's span.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "lqdg/dronecan/crc.hpp"

namespace lqdg::dronecan {

inline constexpr std::size_t kFrameDataMax = 8;     ///< classic CAN
inline constexpr std::size_t kFramePayloadMax = 7;  ///< data bytes per frame besides the tail
inline constexpr std::uint64_t kTransferIdTimeoutUs = 2'000'000;  ///< spec: 2 s

/// SocketCAN's flags, for runners that pass its can_id unchanged: an extended data frame may
/// carry CAN_EFF_FLAG; remote (RTR) and error frames are refused.
inline constexpr std::uint32_t kCanEffFlag = 0x80000000U;
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000U;
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;
inline constexpr std::uint32_t kCanExtendedIdMask = 0x1FFFFFFFU;

/// One classic CAN frame with a 29-bit extended ID. Bytes past `len` are zero in every frame
/// this code makes.
struct CanFrame {
  std::uint32_t id = 0;
  std::uint8_t len = 0;
  std::array<std::uint8_t, kFrameDataMax> data{};
  constexpr bool operator==(const CanFrame&) const = default;
};

enum class TransferKind : std::uint8_t { message = 0, request = 1, response = 2 };

/// Everything in a transfer's CAN ID and tail byte.
struct TransferMeta {
  TransferKind kind = TransferKind::message;
  std::uint8_t priority = 31;       ///< 0 (highest) .. 31 (lowest)
  std::uint16_t data_type_id = 0;   ///< 16 bits for messages, 8 bits for services
  std::uint8_t source = 0;          ///< 1..127; 0 only for anonymous messages
  std::uint8_t destination = 0;     ///< services only, 1..127
  std::uint8_t transfer_id = 0;     ///< 0..31
  bool anonymous = false;           ///< message from a node without an ID (received only)
  std::uint16_t discriminator = 0;  ///< anonymous messages only
  constexpr bool operator==(const TransferMeta&) const = default;
};

/// A data type as the transport needs it: its ID, the signature that seeds the transfer CRC,
/// and the largest serialized payload (longer transfers are refused as too long).
struct DataType {
  TransferKind kind = TransferKind::message;
  std::uint16_t id = 0;
  std::uint64_t signature = 0;
  std::uint16_t crc_seed = kCrcInitial;  ///< crc16_of_signature(signature)
  std::uint16_t max_payload = 0;         ///< bytes
  const char* name = "";
};

namespace tail {
inline constexpr std::uint8_t kStart = 0x80U;
inline constexpr std::uint8_t kEnd = 0x40U;
inline constexpr std::uint8_t kToggle = 0x20U;
inline constexpr std::uint8_t kTransferIdMask = 0x1FU;
[[nodiscard]] constexpr std::uint8_t make(bool start, bool end, bool toggle, std::uint8_t tid) {
  return static_cast<std::uint8_t>((start ? kStart : 0U) | (end ? kEnd : 0U) |
                                   (toggle ? kToggle : 0U) | (tid & kTransferIdMask));
}
}  // namespace tail

[[nodiscard]] constexpr std::uint32_t make_can_id(const TransferMeta& m) {
  std::uint32_t id = (static_cast<std::uint32_t>(m.priority) & 0x1FU) << 24;
  id |= static_cast<std::uint32_t>(m.source) & 0x7FU;
  if (m.kind == TransferKind::message) {
    if (m.anonymous) {
      id |= (static_cast<std::uint32_t>(m.discriminator) & 0x3FFFU) << 10;
      id |= (static_cast<std::uint32_t>(m.data_type_id) & 0x3U) << 8;
    } else {
      id |= static_cast<std::uint32_t>(m.data_type_id) << 8;
    }
  } else {
    id |= 0x80U;  // service not message
    id |= (static_cast<std::uint32_t>(m.data_type_id) & 0xFFU) << 16;
    if (m.kind == TransferKind::request) id |= 0x8000U;
    id |= (static_cast<std::uint32_t>(m.destination) & 0x7FU) << 8;
  }
  return id;
}

/// The CAN ID's fields (transfer_id is left 0: it is in the tail byte).
[[nodiscard]] constexpr TransferMeta parse_can_id(std::uint32_t can_id) {
  const std::uint32_t id = can_id & kCanExtendedIdMask;
  TransferMeta m{};
  m.priority = static_cast<std::uint8_t>((id >> 24) & 0x1FU);
  m.source = static_cast<std::uint8_t>(id & 0x7FU);
  if ((id & 0x80U) != 0U) {
    m.kind = (id & 0x8000U) != 0U ? TransferKind::request : TransferKind::response;
    m.data_type_id = static_cast<std::uint16_t>((id >> 16) & 0xFFU);
    m.destination = static_cast<std::uint8_t>((id >> 8) & 0x7FU);
  } else if (m.source == 0U) {
    m.anonymous = true;
    m.discriminator = static_cast<std::uint16_t>((id >> 10) & 0x3FFFU);
    m.data_type_id = static_cast<std::uint16_t>((id >> 8) & 0x3U);
  } else {
    m.data_type_id = static_cast<std::uint16_t>((id >> 8) & 0xFFFFU);
  }
  return m;
}

/// Frames a payload of `payload_len` bytes takes: 1 up to 7 bytes, else ceil((len + 2) / 7).
[[nodiscard]] constexpr std::size_t frames_needed(std::size_t payload_len) {
  return payload_len <= kFramePayloadMax
             ? 1U
             : (payload_len + 2U + kFramePayloadMax - 1U) / kFramePayloadMax;
}

/// What this node may send: a named source, a 5-bit priority and TID, services to a named
/// destination with an 8-bit ID. (Anonymous transfers are not sent: the controller has a
/// static node ID.)
[[nodiscard]] constexpr bool valid_for_tx(const TransferMeta& m) {
  if (m.priority > 31U || m.transfer_id > 31U || m.anonymous) return false;
  if (m.source < 1U || m.source > 127U) return false;
  if (m.kind != TransferKind::message) {
    if (m.data_type_id > 0xFFU || m.destination < 1U || m.destination > 127U) return false;
  }
  return true;
}

/// Splits one transfer into frames, in the order they must go on the bus, into `out`.
/// Returns the frame count, or 0 (and writes nothing meaningful) if `meta` is not sendable or
/// `out` is too small — never a partial transfer.
[[nodiscard]] constexpr std::size_t encode_transfer(const TransferMeta& meta,
                                                    std::uint16_t crc_seed,
                                                    std::span<const std::uint8_t> payload,
                                                    std::span<CanFrame> out) {
  if (!valid_for_tx(meta)) return 0;
  const std::size_t n = frames_needed(payload.size());
  if (n > out.size()) return 0;
  const std::uint32_t id = make_can_id(meta);
  if (n == 1U) {
    CanFrame& f = out[0];
    f = CanFrame{};
    f.id = id;
    std::copy(payload.begin(), payload.end(), f.data.begin());
    f.data[payload.size()] = tail::make(true, true, false, meta.transfer_id);
    f.len = static_cast<std::uint8_t>(payload.size() + 1U);
    return 1;
  }
  // Multi-frame: the stream is CRC (low byte first) followed by the payload. The payload is
  // longer than 7 bytes, so the first frame is the CRC and 5 payload bytes, and every frame
  // but the last is full: whole 7-byte copies (fixed size, no call), the last one shorter.
  const std::uint16_t crc = crc16_add(crc_seed, payload);
  const std::uint8_t* p = payload.data();
  std::size_t left = payload.size();  // payload bytes not yet framed
  for (std::size_t i = 0; i < n; ++i) {
    CanFrame& f = out[i];
    f = CanFrame{};
    f.id = id;
    std::size_t k = 0;  // stream bytes in this frame
    if (i == 0U) {
      f.data[0] = static_cast<std::uint8_t>(crc & 0xFFU);
      f.data[1] = static_cast<std::uint8_t>(crc >> 8);
      std::copy_n(p, kFramePayloadMax - 2U, f.data.begin() + 2);
      k = kFramePayloadMax;
      p += kFramePayloadMax - 2U;
      left -= kFramePayloadMax - 2U;
    } else if (left >= kFramePayloadMax) {
      std::copy_n(p, kFramePayloadMax, f.data.begin());
      k = kFramePayloadMax;
      p += kFramePayloadMax;
      left -= kFramePayloadMax;
    } else {
      std::copy_n(p, left, f.data.begin());
      k = left;
      left = 0;
    }
    f.data[k] = tail::make(i == 0U, i + 1U == n, (i & 1U) != 0U, meta.transfer_id);
    f.len = static_cast<std::uint8_t>(k + 1U);
  }
  return n;
}

}  // namespace lqdg::dronecan
