// The DroneCAN TX queue: frames waiting for the bus in arbitration order, a transfer queued whole
// or not at all, never reordered within a transfer (docs/dronecan.md, "Transmission").
// No heap, no exceptions, every loop bounded by the queue's capacity.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "lqdg/dronecan/can_id.hpp"

namespace lqdg::dronecan {

/// Frames waiting for the bus, highest priority (lowest CAN ID, the one that wins arbitration)
/// first and first-in first-out among equal IDs. All frames of one transfer share one CAN ID, so
/// they stay in order; a transfer is queued whole or not at all.
///
/// The driver contract (docs/socketcan.md, "Transmit": a SocketCAN port that dropped a failed
/// send lost or reordered most 6-frame transfers): send `front()`, and `pop()` it only once the
/// controller or the socket has accepted it. If the send fails, retry the same frame later —
/// never skip to the next one. With several hardware mailboxes, frames of one CAN ID must use one
/// mailbox (or a FIFO mode), or the hardware may reorder them.
template <std::size_t Capacity>
class TxQueue {
  static_assert(Capacity > 0);

 public:
  /// Queues all `frames` (one transfer, in order). False, with nothing queued and the refusal
  /// counted, if they do not all fit.
  bool push(std::span<const CanFrame> frames) {
    if (frames.empty()) return true;
    if (frames.size() > Capacity - size_) {
      ++refused_transfers_;
      return false;
    }
    const std::uint32_t id = frames[0].id;
    // after every queued frame with an ID <= id: equal IDs keep their order
    std::size_t p = size_;
    while (p > 0 && frames_[p - 1U].id > id) --p;
    std::copy_backward(frames_.begin() + static_cast<std::ptrdiff_t>(p),
                       frames_.begin() + static_cast<std::ptrdiff_t>(size_),
                       frames_.begin() + static_cast<std::ptrdiff_t>(size_ + frames.size()));
    std::copy(frames.begin(), frames.end(), frames_.begin() + static_cast<std::ptrdiff_t>(p));
    size_ += frames.size();
    return true;
  }
  /// Queues a single-frame transfer that supersedes any unsent one with the same CAN ID (the
  /// ESC command: a newer setpoint replaces a stale one that is still waiting, so the ESCs are
  /// never fed old commands after the bus was busy). It takes the older one's place in the
  /// queue; `replaced()` counts these. Otherwise like push().
  bool push_latest(const CanFrame& frame) {
    for (std::size_t i = 0; i < size_; ++i) {
      CanFrame& q = frames_[i];
      if (q.id == frame.id && q.len > 0 &&
          (q.data[q.len - 1U] & (tail::kStart | tail::kEnd)) == (tail::kStart | tail::kEnd)) {
        q = frame;
        ++replaced_;
        return true;
      }
    }
    return push(std::span<const CanFrame>(&frame, 1));
  }
  /// The next frame to send, or nullptr when empty.
  [[nodiscard]] const CanFrame* front() const { return size_ == 0 ? nullptr : &frames_[0]; }
  /// Removes the front frame (after the bus accepted it).
  void pop() {
    if (size_ == 0) return;
    std::copy(frames_.begin() + 1, frames_.begin() + static_cast<std::ptrdiff_t>(size_),
              frames_.begin());
    --size_;
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] static constexpr std::size_t capacity() { return Capacity; }
  /// Transfers refused because the queue was full.
  [[nodiscard]] std::uint32_t refused_transfers() const { return refused_transfers_; }
  /// Unsent frames superseded by push_latest().
  [[nodiscard]] std::uint32_t replaced() const { return replaced_; }

 private:
  std::array<CanFrame, Capacity> frames_{};
  std::size_t size_ = 0;
  std::uint32_t refused_transfers_ = 0;
  std::uint32_t replaced_ = 0;
};

}  // namespace lqdg::dronecan
