// Shared by bench_can.cpp (Google Benchmark) and can_count.cpp (callgrind): a stream of
// uavcan.equipment.ahrs.Solution transfers as an AHRS sends them (29 bytes, no covariances:
// 5 frames; transfer IDs 0..31 in turn, 2 ms apart) and the ESC command the loop sends.
#pragma once

#include <array>
#include <cstdint>

#include "lqdg/dronecan/node.hpp"

namespace lqdg::bench {

inline constexpr std::uint8_t kAhrsNode = 20;
inline constexpr std::uint64_t kAhrsPeriodUs = 2000;

struct SolutionStream {
  static constexpr std::size_t kFrames = 5;
  std::array<std::array<dronecan::CanFrame, kFrames>, 32> frames{};
  bool ok = true;

  SolutionStream() {
    dronecan::AhrsSolution m{};
    m.timestamp_usec = 1'000'000;
    m.orientation_xyzw = {0.0499792F, 0.0249896F, 0.0012497F, 0.9984373F};  // 5.7°, 2.9°, 0°
    m.angular_velocity = {0.1F, -0.05F, 0.02F};
    m.linear_acceleration = {0.0F, 0.0F, -9.81F};
    for (std::uint8_t k = 0; k < 32; ++k) {
      dronecan::TransferMeta meta{};
      meta.priority = 8;
      meta.source = kAhrsNode;
      meta.transfer_id = k;
      ok = ok && dronecan::encode_frames(m, meta, frames[k]) == kFrames;
    }
  }
};

/// A bare receiver subscribed as the controller node's is, for transport + decode alone.
using SolutionReceiver = dronecan::Receiver<16, dronecan::AhrsSolution::kType.max_payload, 4>;

inline SolutionReceiver make_solution_receiver() {
  SolutionReceiver rx(10);
  (void)rx.subscribe(dronecan::AhrsSolution::kType, kAhrsNode);
  (void)rx.subscribe(dronecan::EscStatusMessage::kType);
  (void)rx.subscribe(dronecan::NodeStatus::kType);
  (void)rx.subscribe(dronecan::GetNodeInfoRequest::kType);
  return rx;
}

/// Reassembles transfer `k` of the stream at time `t_us` and decodes it; true if it decoded.
inline bool receive_solution(SolutionReceiver& rx, const SolutionStream& s, std::size_t k,
                             std::uint64_t t_us, dronecan::AhrsSolution& out) {
  dronecan::RxResult r{};
  for (const dronecan::CanFrame& f : s.frames[k & 31U]) {
    r = rx.accept(t_us, f.id, f.data.data(), f.len);
    t_us += 50;
  }
  return r.status == dronecan::RxStatus::complete &&
         dronecan::decode_transfer(rx.transfer(), out) == dronecan::DecodeStatus::ok;
}

inline dronecan::ControllerNode<double>::Settings node_settings() {
  dronecan::ControllerNode<double>::Settings s{};
  s.node.node_id = 10;
  s.ahrs.node_id = kAhrsNode;
  return s;
}

}  // namespace lqdg::bench
