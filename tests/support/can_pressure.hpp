// The pressure test's transfers and their checker, shared by the host tests (which prove the
// checker fails on a lost, cut, reordered or corrupted transfer) and the VM test (which runs it
// on candump's log of the real kernel's bus).
//
// Each test transfer is a 40-byte message (6 frames) from the controller's node whose payload
// starts with its sequence number; the rest is a pattern of the sequence number, so a frame
// from another transfer cannot complete it with a valid CRC by accident.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "lqdg/dronecan/crc.hpp"
#include "lqdg/dronecan/can_id.hpp"

namespace lqdg::test {

namespace dc = lqdg::dronecan;

inline constexpr std::uint64_t kPressureSignature = 0x6C7164672D767321ULL;  // "lqdg-vs!"
inline constexpr dc::DataType kPressureType{dc::TransferKind::message, 20100,
                                            kPressureSignature,
                                            dc::crc16_of_signature(kPressureSignature), 40,
                                            "lqdg.test.Pressure"};
inline constexpr std::size_t kPressurePayload = 40;
inline constexpr std::size_t kPressureFrames = dc::frames_needed(kPressurePayload);
static_assert(kPressureFrames == 6);

inline std::array<std::uint8_t, kPressurePayload> pressure_payload(std::uint32_t seq) {
  std::array<std::uint8_t, kPressurePayload> p{};
  for (std::size_t i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(seq >> (8 * i));
  for (std::size_t i = 4; i < p.size(); ++i) {
    p[i] = static_cast<std::uint8_t>(seq * 31U + i * 7U + (seq >> 8));
  }
  return p;
}

/// The sequence number in the start frame of a test transfer (its data: 2 CRC bytes, then the
/// payload, which begins with the sequence number, little-endian).
inline std::uint32_t pressure_seq(const std::uint8_t* start_frame_data) {
  const std::uint8_t* p = start_frame_data + 2;
  return p[0] | static_cast<std::uint32_t>(p[1]) << 8 | static_cast<std::uint32_t>(p[2]) << 16 |
         static_cast<std::uint32_t>(p[3]) << 24;
}

/// The frames of test transfer `seq` from `source` (TID = seq mod 32).
inline std::array<dc::CanFrame, kPressureFrames> pressure_frames(std::uint32_t seq,
                                                                 std::uint8_t source,
                                                                 std::uint8_t priority = 16) {
  dc::TransferMeta m{};
  m.priority = priority;
  m.data_type_id = kPressureType.id;
  m.source = source;
  m.transfer_id = static_cast<std::uint8_t>(seq & dc::tail::kTransferIdMask);
  const auto p = pressure_payload(seq);
  std::array<dc::CanFrame, kPressureFrames> f{};
  (void)dc::encode_transfer(m, kPressureType.crc_seed, p, f);
  return f;
}

/// Checks the test transfers of one source in a frame stream (the bus as candump saw it),
/// frame by frame against what each transfer must be: a start frame names its sequence
/// number, and the transfer is complete when its frames follow byte for byte, in order. This
/// does not rely on a DroneCAN receiver's transfer-ID rules, which (rightly) take a transfer
/// whose TID repeats the last delivered one within 2 s as a duplicate — after 31 aborted
/// transfers in a row the next one does.
class PressureChecker {
 public:
  explicit PressureChecker(std::uint8_t source, std::uint8_t priority = 16)
      : source_(source), priority_(priority) {}

  /// One frame from the bus.
  void frame(std::uint32_t id, const std::uint8_t* data, std::size_t len) {
    const dc::TransferMeta m = dc::parse_can_id(id);
    if (m.kind != dc::TransferKind::message || m.data_type_id != kPressureType.id ||
        m.source != source_ || len == 0 || len > dc::kFrameDataMax) {
      return;
    }
    ++frames_;
    dc::CanFrame f{};
    f.id = id & dc::kCanExtendedIdMask;
    f.len = static_cast<std::uint8_t>(len);
    std::copy_n(data, len, f.data.begin());
    if ((f.data[len - 1U] & dc::tail::kStart) != 0U) {
      if (in_progress_) ++cut_;  // the previous one never reached its end
      in_progress_ = len >= 6;
      if (!in_progress_) {
        ++bad_frames_;
        return;
      }
      seq_ = pressure_seq(f.data.data());
      expected_ = pressure_frames(seq_, source_, priority_);
      next_ = 0;
    } else if (!in_progress_) {
      ++orphans_;  // a frame after its transfer's start was lost, or after a bad frame
      return;
    }
    if (!(f == expected_[next_])) {
      ++bad_frames_;
      in_progress_ = false;
      return;
    }
    if (++next_ < kPressureFrames) return;
    in_progress_ = false;
    if (!complete_.empty() && seq_ <= complete_.back()) ++out_of_order_;
    complete_.push_back(seq_);
  }

  /// Sequence numbers of the complete transfers, in bus order.
  [[nodiscard]] const std::vector<std::uint32_t>& complete() const { return complete_; }
  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  /// Transfers complete but out of sequence order (a reordering of whole transfers).
  [[nodiscard]] std::uint64_t out_of_order() const { return out_of_order_; }
  /// Frames not the one their transfer needed next (lost, swapped, repeated or corrupted).
  [[nodiscard]] std::uint64_t bad_frames() const { return bad_frames_; }
  /// Continuation frames with no transfer in progress.
  [[nodiscard]] std::uint64_t orphans() const { return orphans_; }
  /// Transfers whose frames stopped before the end (what an aborted transfer looks like).
  [[nodiscard]] std::uint64_t cut() const { return cut_ + (in_progress_ ? 1U : 0U); }

 private:
  std::uint8_t source_;
  std::uint8_t priority_;
  bool in_progress_ = false;
  std::uint32_t seq_ = 0;
  std::size_t next_ = 0;
  std::array<dc::CanFrame, kPressureFrames> expected_{};
  std::vector<std::uint32_t> complete_;
  std::uint64_t frames_ = 0, out_of_order_ = 0, bad_frames_ = 0, orphans_ = 0, cut_ = 0;
};

}  // namespace lqdg::test
