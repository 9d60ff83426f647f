// The transmit side of a CAN driver whose writes can be refused for a while (SocketCAN: ENOBUFS
// when the interface queue is full, EAGAIN when the socket's send buffer is; a bxCAN or FDCAN
// with all mailboxes busy).
//
// The rule it enforces (docs/socketcan.md): a frame of a transfer is never skipped and never
// overtaken by a later frame of the same transfer. A refused frame is offered again (the caller
// keeps it at the head of its TxQueue). If the bus keeps refusing for longer than the retry
// budget, the frame and every remaining frame of its transfer are dropped and the transfer is
// counted as aborted — receivers see a transfer cut short (its CRC or its end never arrives),
// never a wrong one. PX4's first SocketCAN port dropped the one failed frame and went on with
// the next, which lost or reordered most 6-frame transfers under load.
//
// Accounting: a transfer is `started` when its first frame has been written or dropped. Each
// started transfer ends as `sent` (its last frame written) or `aborted`; `in_flight()` are the
// multi-frame transfers between the two. started = sent + aborted + in_flight, always.
//
// Portable (no OS calls): the driver passes its clock and a write function. No heap.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "lqdg/dronecan/can_id.hpp"

namespace lqdg::dronecan {

/// What a driver's write of one frame did.
enum class WriteResult : std::uint8_t {
  ok,      ///< the frame is on its way
  busy,    ///< refused for now (queue full); the same frame may be offered again
  failed,  ///< the bus cannot take frames (interface down, no device): abort the transfer
};

struct TxGuardCounters {
  std::uint64_t transfers_started = 0;
  std::uint64_t transfers_sent = 0;
  std::uint64_t transfers_aborted = 0;
  std::uint64_t frames_written = 0;
  std::uint64_t frames_dropped = 0;    ///< frames of aborted transfers, not written
  std::uint64_t busy_refusals = 0;     ///< writes refused with `busy` (each retry counts)
  std::uint64_t aborts_on_budget = 0;  ///< aborts because the bus refused for the whole budget
  std::uint64_t aborts_on_failure = 0;  ///< aborts because a write `failed`
  std::uint64_t abort_table_full = 0;  ///< aborted transfers that could not be remembered
};

class TxGuard {
 public:
  /// Aborted multi-frame transfers remembered at once (until their last frame has been
  /// dropped). A TxQueue interleaves transfers only when a higher-priority one is queued in the
  /// middle of a lower one, so a handful is plenty.
  static constexpr std::size_t kAbortSlots = 8;

  /// `retry_budget_us`: how long the bus may refuse frames before the transfer at the head is
  /// aborted.
  explicit TxGuard(std::uint64_t retry_budget_us) : budget_us_(retry_budget_us) {}

  /// Offers `f` at time `now_us`; `write(f)` returns a WriteResult. True when the caller is done
  /// with the frame (written, or dropped as part of an aborted transfer: pop it from the
  /// queue); false when it was refused and must be offered again later, before any other frame
  /// of its transfer.
  template <typename Write>
  bool offer(const CanFrame& f, std::uint64_t now_us, Write&& write) {
    const std::uint8_t tb = f.len > 0 ? f.data[f.len - 1U] : tail::make(true, true, false, 0);
    const bool sot = (tb & tail::kStart) != 0U;
    const bool eot = (tb & tail::kEnd) != 0U;
    const std::uint8_t tid = tb & tail::kTransferIdMask;

    // The rest of a transfer aborted earlier: dropped without a write.
    if (!sot) {
      if (const std::size_t slot = find_aborted(f.id, tid); slot != kAbortSlots) {
        ++counters_.frames_dropped;
        if (eot) aborted_[slot].used = false;
        return true;
      }
    }

    const WriteResult r = write(f);
    if (r == WriteResult::ok) {
      refusing_ = false;
      ++counters_.frames_written;
      if (sot) ++counters_.transfers_started;
      if (eot) ++counters_.transfers_sent;
      return true;
    }
    if (r == WriteResult::busy) {
      ++counters_.busy_refusals;
      if (!refusing_) {
        refusing_ = true;
        refusing_since_us_ = now_us;
      }
      if (now_us - refusing_since_us_ < budget_us_) return false;
      ++counters_.aborts_on_budget;
    } else {
      ++counters_.aborts_on_failure;
    }
    abort(f, sot, eot, tid);
    return true;
  }

  [[nodiscard]] const TxGuardCounters& counters() const { return counters_; }
  /// Multi-frame transfers started and neither sent nor aborted yet.
  [[nodiscard]] std::uint64_t in_flight() const {
    return counters_.transfers_started - counters_.transfers_sent - counters_.transfers_aborted;
  }
  /// True while the bus has been refusing since the last write that went through.
  [[nodiscard]] bool refusing() const { return refusing_; }
  [[nodiscard]] std::uint64_t retry_budget_us() const { return budget_us_; }

 private:
  struct Aborted {
    bool used = false;
    std::uint32_t id = 0;
    std::uint8_t tid = 0;
  };

  [[nodiscard]] std::size_t find_aborted(std::uint32_t id, std::uint8_t tid) const {
    for (std::size_t i = 0; i < kAbortSlots; ++i) {
      if (aborted_[i].used && aborted_[i].id == id && aborted_[i].tid == tid) return i;
    }
    return kAbortSlots;
  }

  void abort(const CanFrame& f, bool sot, bool eot, std::uint8_t tid) {
    ++counters_.frames_dropped;
    if (sot) ++counters_.transfers_started;  // dropped at its first frame: started and aborted
    ++counters_.transfers_aborted;
    if (eot) return;  // nothing of it left to drop
    for (Aborted& a : aborted_) {
      if (!a.used) {
        a = Aborted{true, f.id, tid};
        return;
      }
    }
    // Unreachable with a TxQueue; if it happens, the rest of that transfer is written and
    // receivers drop it (no start frame), so nothing wrong is delivered.
    ++counters_.abort_table_full;
  }

  std::uint64_t budget_us_;
  bool refusing_ = false;
  std::uint64_t refusing_since_us_ = 0;
  std::array<Aborted, kAbortSlots> aborted_{};
  TxGuardCounters counters_{};
};

}  // namespace lqdg::dronecan
