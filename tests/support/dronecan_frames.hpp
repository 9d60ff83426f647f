// Frames and receivers for the DroneCAN tests (tests/dronecan/): frame builders, a reference
// transfer of each type, a receiver subscribed to every type the rig uses, feeding frames and
// copying out what was delivered, and re-serializing a delivered transfer with our codecs.
// Test-only code.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lqdg/dronecan/can_id.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/receiver.hpp"

namespace lqdg::test {

namespace dc = lqdg::dronecan;
using Bytes = std::vector<std::uint8_t>;

/// "e80f40" -> {0xe8, 0x0f, 0x40}.
inline Bytes from_hex(const std::string& s) {
  Bytes out;
  for (std::size_t i = 0; i + 1 < s.size(); i += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
  }
  return out;
}

inline dc::CanFrame frame(std::uint32_t id, const Bytes& data) {
  dc::CanFrame f{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

/// A frame's data as lower-case hex.
inline std::string hex(const dc::CanFrame& f) {
  std::string s;
  char b[4];
  for (std::size_t i = 0; i < f.len; ++i) {
    std::snprintf(b, sizeof b, "%02x", f.data[i]);
    s += b;
  }
  return s;
}

// The reference frames quoted in the project's notes (docs/dronecan.md), one transfer of each
// type, made by the reference implementation (PyPI `dronecan`).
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

using BigReceiver = dc::Receiver<8, dc::kMaxPayload, 8>;

/// A receiver at node `local` (0: messages only) subscribed to all six types.
inline BigReceiver all_types_receiver(std::uint8_t local) {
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

/// A view of a delivered transfer as the receiver would hand it out.
inline dc::RxTransfer as_transfer(const Delivered& d) {
  dc::RxTransfer t{};
  t.meta = d.meta;
  t.timestamp_us = d.timestamp_us;
  t.payload = std::span<const std::uint8_t>(d.payload.data(), d.payload.size());
  return t;
}

/// Re-serializes a delivered transfer with our codec (for "decodes to the same value").
inline std::optional<Bytes> reserialize(const dc::RxTransfer& t) {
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

}  // namespace lqdg::test
