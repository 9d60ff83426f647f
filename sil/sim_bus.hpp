// The simulated rig's CAN bus: an in-memory, fixed-capacity, loss-free bus between the flight
// stack and the simulated devices (AHRS, ESCs). Frames carry the time they appear on the bus;
// the stack receives a frame only once the simulation clock has reached that time, so device
// latency is modelled by when the device puts its frames on the bus. Every frame sent by any
// side is seen by every other side, in bus order, as on a real CAN bus (the stack never sees
// its own frames, like SocketCAN without CAN_RAW_RECV_OWN_MSGS).
//
// Bus bandwidth and arbitration are not modelled: at the rig's traffic (≈ 3,000 frames/s on a
// 1 Mbit/s bus, under half its capacity) queueing delays are tens of µs.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "lqdg/flight/stack.hpp"

namespace lqdg::sil {

/// A ring of timestamped frames.
template <std::size_t N>
class FrameRing {
 public:
  bool push(const dronecan::CanFrame& f, std::uint64_t t_us) {
    if (size_ == N) {
      ++dropped_;
      return false;
    }
    items_[(head_ + size_) % N] = Item{f, t_us};
    ++size_;
    return true;
  }
  /// The oldest frame if it is due by `now_us`.
  bool pop_due(std::uint64_t now_us, dronecan::CanFrame& f, std::uint64_t& t_us) {
    if (size_ == 0 || items_[head_].t_us > now_us) return false;
    f = items_[head_].frame;
    t_us = items_[head_].t_us;
    head_ = (head_ + 1) % N;
    --size_;
    return true;
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }

 private:
  struct Item {
    dronecan::CanFrame frame{};
    std::uint64_t t_us = 0;
  };
  std::array<Item, N> items_{};
  std::size_t head_ = 0, size_ = 0;
  std::uint64_t dropped_ = 0;
};

/// The bus. `stack_port()` is what the flight stack is given; the devices use
/// `device_send()` and `device_receive()`.
class SimBus {
 public:
  static constexpr std::size_t kCapacity = 4096;

  /// Sets the simulation clock: frames stamped later than this are not yet visible.
  void set_time(std::uint64_t now_us) { now_us_ = now_us; }
  [[nodiscard]] std::uint64_t now() const { return now_us_; }

  /// A device puts a frame on the bus at `t_us` (>= the previous one it sent).
  bool device_send(const dronecan::CanFrame& f, std::uint64_t t_us) {
    ++device_frames_;
    return to_stack_.push(f, t_us);
  }
  /// The next frame the stack sent, for the devices.
  bool device_receive(dronecan::CanFrame& f, std::uint64_t& t_us) {
    return to_devices_.pop_due(now_us_, f, t_us);
  }

  class StackPort final : public CanBus {
   public:
    explicit StackPort(SimBus& bus) : bus_(bus) {}
    bool receive(dronecan::CanFrame& f, std::uint64_t& rx_us) override {
      return bus_.to_stack_.pop_due(bus_.now_us_, f, rx_us);
    }
    bool send(const dronecan::CanFrame& f) override {
      ++bus_.stack_frames_;
      return bus_.to_devices_.push(f, bus_.now_us_);
    }

   private:
    SimBus& bus_;
  };
  StackPort stack_port() { return StackPort(*this); }

  [[nodiscard]] std::uint64_t stack_frames() const { return stack_frames_; }
  [[nodiscard]] std::uint64_t device_frames() const { return device_frames_; }
  [[nodiscard]] std::uint64_t dropped() const {
    return to_stack_.dropped() + to_devices_.dropped();
  }

 private:
  FrameRing<kCapacity> to_stack_;
  FrameRing<kCapacity> to_devices_;
  std::uint64_t now_us_ = 0;
  std::uint64_t stack_frames_ = 0, device_frames_ = 0;
};

}  // namespace lqdg::sil
