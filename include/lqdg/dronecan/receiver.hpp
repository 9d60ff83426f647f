// The DroneCAN receiver: reassembles transfers in fixed-size tables (DroneCAN specification, "CAN
// bus transport layer", sections "Multi-frame transfers", "Transfer CRC", "Transfer reception").
//
// Reception keeps one session per (subscribed data type, source node) in a fixed table of
// `Sessions` entries, each with a buffer of `MaxPayload` bytes. Every frame that is not used is
// counted by reason (RxError); nothing is ever read beyond the frame's `len` bytes or written
// beyond a buffer. The entry point, `Receiver::accept(timestamp_us, can_id, data, len)`, is
// what a fuzzer or a benchmark drives.
//
// No heap, no exceptions, every loop bounded by a table size or a frame's 8 bytes.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "lqdg/dronecan/can_id.hpp"
#include "lqdg/dronecan/crc.hpp"

namespace lqdg::dronecan {

/// Why a frame was not used. Every frame given to Receiver::accept() either completes a
/// transfer, is kept as part of one, or is counted under exactly one of these.
enum class RxError : std::uint8_t {
  none = 0,
  malformed_frame,  ///< no tail byte, > 8 bytes, RTR/error frame, a non-last frame not full,
                    ///< a service frame without a source node
  not_for_us,       ///< a service transfer addressed to another node
  unknown_type,     ///< no subscription for this (kind, data type ID)
  wrong_source,     ///< anonymous, from our own node ID, or not the node subscribed for the type
  missed_start,     ///< a continuation frame with no transfer of its source in progress
  toggle_error,     ///< toggle bit not the expected one (a lost or repeated frame)
  unexpected_tid,   ///< a frame of another transfer, a repeat of the last delivered one, or a
                    ///< start frame with the TID of the transfer in progress
  too_long,         ///< longer than the data type's largest payload
  bad_crc,          ///< multi-frame transfer whose CRC does not match ("crc_mismatch")
};
inline constexpr std::size_t kRxErrorCount = 10;
inline constexpr std::array<const char*, kRxErrorCount> kRxErrorNames{
    "none",         "malformed_frame", "not_for_us",     "unknown_type", "wrong_source",
    "missed_start", "toggle_error",    "unexpected_tid", "too_long",     "crc_mismatch"};
[[nodiscard]] constexpr const char* to_string(RxError e) {
  const auto i = static_cast<std::size_t>(e);
  return i < kRxErrorNames.size() ? kRxErrorNames[i] : "unknown";
}

enum class RxStatus : std::uint8_t {
  incomplete = 0,  ///< frame kept: part of a transfer in progress
  complete = 1,    ///< this frame completed a transfer: Receiver::transfer() holds it
  rejected = 2,    ///< frame not used; the reason is in RxResult::error and counted
};
struct RxResult {
  RxStatus status = RxStatus::rejected;
  RxError error = RxError::none;
};

struct RxCounters {
  std::uint32_t frames = 0;                             ///< frames given to accept()
  std::uint32_t transfers = 0;                          ///< transfers delivered
  std::array<std::uint32_t, kRxErrorCount> rejected{};  ///< frames refused, by RxError
  std::uint32_t evicted = 0;           ///< transfers in flight dropped for room, oldest first
  std::uint32_t sessions_evicted = 0;  ///< idle sessions (only their TID history) dropped for room
  std::uint32_t timed_out = 0;         ///< transfers in flight abandoned after 2 s
  std::uint32_t abandoned = 0;  ///< transfers in flight replaced by another start frame from their source
  [[nodiscard]] std::uint32_t count(RxError e) const {
    return rejected[static_cast<std::size_t>(e)];
  }
};

/// A complete transfer. `payload` points into the receiver and stays valid until the next call
/// to accept() or expire().
struct RxTransfer {
  TransferMeta meta{};
  std::uint64_t timestamp_us = 0;  ///< when its first frame arrived
  const DataType* type = nullptr;  ///< the subscription it matched
  std::span<const std::uint8_t> payload{};
};

/// Reassembles transfers for up to `MaxTypes` subscribed data types from any number of nodes,
/// with at most `Sessions` (data type, source node) pairs tracked at once, each with a buffer of
/// `MaxPayload` bytes.
template <std::size_t Sessions = 16, std::size_t MaxPayload = 96, std::size_t MaxTypes = 8>
class Receiver {
  static_assert(Sessions > 0 && Sessions <= 255 && MaxTypes > 0 && MaxTypes <= 255);
  static_assert(MaxPayload >= kFramePayloadMax && MaxPayload <= 0xFFFF);

 public:
  /// `local_node`: this node's ID (1..127), for services addressed to it; 0 if it has none
  /// (then every service transfer is not_for_us).
  explicit Receiver(std::uint8_t local_node = 0) : local_node_(local_node) {}

  /// A bus monitor (lqdg-candump): takes service transfers to any destination, keeping one
  /// session per (type, source, destination), and nothing is from "our own" node.
  struct Monitor {};
  explicit Receiver(Monitor) : monitor_(true) {}

  /// Accept transfers of `type`; `source` 0 from any node, else only from that node (others are
  /// wrong_source). False if the table is full, the type is already there, or its largest
  /// payload does not fit MaxPayload.
  bool subscribe(const DataType& type, std::uint8_t source = 0) {
    if (type_count_ >= MaxTypes || type.max_payload > MaxPayload) return false;
    if (find_type(type.kind, type.id) >= 0) return false;
    types_[type_count_] = Subscription{type, source};
    ++type_count_;
    return true;
  }

  /// One received frame: `can_id` is the 29-bit identifier (SocketCAN's CAN_EFF_FLAG may be
  /// set), `data`/`len` its data field. The fuzzer's and the benchmark's entry point.
  RxResult accept(std::uint64_t timestamp_us, std::uint32_t can_id, const std::uint8_t* data,
                  std::size_t len) {
    ++counters_.frames;
    if (data == nullptr || len == 0 || len > kFrameDataMax ||
        (can_id & (kCanRtrFlag | kCanErrFlag)) != 0U) {
      return reject(RxError::malformed_frame);
    }
    TransferMeta m = parse_can_id(can_id);
    const std::uint8_t tb = data[len - 1U];
    const bool sot = (tb & tail::kStart) != 0U;
    const bool eot = (tb & tail::kEnd) != 0U;
    const std::uint8_t toggle = (tb & tail::kToggle) != 0U ? 1U : 0U;
    m.transfer_id = tb & tail::kTransferIdMask;

    if (m.kind != TransferKind::message) {
      if (m.source == 0U) return reject(RxError::malformed_frame);
      if (!monitor_ && (local_node_ == 0U || m.destination != local_node_)) {
        return reject(RxError::not_for_us);
      }
    } else if (m.anonymous) {
      // no anonymous type is subscribed: for a node it is a wrong source, for a monitor a type
      // it does not know
      return reject(monitor_ ? RxError::unknown_type : RxError::wrong_source);
    }
    if (!monitor_ && local_node_ != 0U && m.source == local_node_) {
      return reject(RxError::wrong_source);
    }
    const int ti = find_type(m.kind, m.data_type_id);
    if (ti < 0) return reject(RxError::unknown_type);
    const Subscription& sub = types_[static_cast<std::size_t>(ti)];
    if (sub.source != 0U && sub.source != m.source) return reject(RxError::wrong_source);

    // The frame's shape, before any state changes.
    if (!eot && len != kFrameDataMax) return reject(RxError::malformed_frame);
    if (sot && toggle != 0U) return reject(RxError::toggle_error);

    const auto type_index = static_cast<std::uint8_t>(ti);
    Session* s = find_session(type_index, m.source, m.destination);
    if (s != nullptr && expired(*s, timestamp_us)) {
      release(*s);
      s = nullptr;
    }
    const std::size_t n = len - 1U;  // data bytes besides the tail

    if (!sot) {
      if (s == nullptr || !s->in_progress) return reject(RxError::missed_start);
      if (m.transfer_id != s->tid) return reject(RxError::unexpected_tid);
      if (toggle != s->next_toggle) {
        s->in_progress = false;  // a frame was lost or repeated: drop the transfer (docs)
        return reject(RxError::toggle_error);
      }
      if (n > static_cast<std::size_t>(sub.type.max_payload) - s->len) {
        s->in_progress = false;
        return reject(RxError::too_long);
      }
      copy_bytes(data, n, s->buf.data() + s->len);
      s->len = static_cast<std::uint16_t>(s->len + n);
      s->last_us = timestamp_us;
      s->next_toggle ^= 1U;
      if (!eot) return {RxStatus::incomplete, RxError::none};
      s->in_progress = false;
      const std::uint16_t crc =
          crc16_add(sub.type.crc_seed, std::span<const std::uint8_t>(s->buf.data(), s->len));
      if (crc != s->crc) return reject(RxError::bad_crc);
      return deliver(*s, sub, m, s->start_us);
    }

    // Start of a transfer.
    if (s != nullptr && s->delivered && m.transfer_id == s->last_tid) {
      return reject(RxError::unexpected_tid);  // the transfer we delivered last, again
    }
    if (s != nullptr && s->in_progress && m.transfer_id == s->tid) {
      // A start frame with the TID of the transfer in progress. A sender gives every transfer
      // its own TID, so this is either the first frame again (a duplicate: ignored, the
      // transfer goes on) or a later frame whose start bit was corrupted (the last frame with
      // SOT flipped would otherwise be delivered as a CRC-less single-frame transfer): the
      // transfer in progress is then dropped.
      if (!eot && is_first_frame(*s, data)) return reject(RxError::unexpected_tid);
      s->in_progress = false;
      ++counters_.abandoned;
      return reject(RxError::unexpected_tid);
    }
    const std::size_t first = eot ? n : n - 2U;  // payload bytes in this frame (CRC aside)
    if (first > sub.type.max_payload) return reject(RxError::too_long);
    if (s == nullptr) {
      s = allocate(type_index, m.source, m.destination, timestamp_us);
    } else if (s->in_progress) {
      ++counters_.abandoned;  // its end never came; the source has moved on
      s->in_progress = false;
    }
    s->tid = m.transfer_id;
    s->priority = m.priority;
    s->start_us = timestamp_us;
    s->last_us = timestamp_us;
    if (eot) {
      copy_bytes(data, n, s->buf.data());
      s->len = static_cast<std::uint16_t>(n);
      return deliver(*s, sub, m, timestamp_us);
    }
    s->crc = static_cast<std::uint16_t>(data[0] | (data[1] << 8));
    std::copy_n(data + 2, kFramePayloadMax - 2U, s->buf.begin());  // a full frame: 5 bytes
    s->len = static_cast<std::uint16_t>(first);
    s->in_progress = true;
    s->next_toggle = 1U;
    return {RxStatus::incomplete, RxError::none};
  }

  RxResult accept(std::uint64_t timestamp_us, const CanFrame& f) {
    return accept(timestamp_us, f.id, f.data.data(), f.len);  // len > 8 is refused, not read
  }

  /// Frees the sessions whose 2 s timeout has passed (counting abandoned transfers). Optional:
  /// accept() does the same lazily; call this now and then to see timeouts promptly.
  void expire(std::uint64_t now_us) {
    for (Session& s : sessions_) {
      if (s.used && expired(s, now_us)) release(s);
    }
  }

  /// The transfer the last accept() completed (valid until the next accept() or expire()).
  [[nodiscard]] const RxTransfer& transfer() const { return transfer_; }
  [[nodiscard]] const RxCounters& counters() const { return counters_; }
  [[nodiscard]] std::uint8_t local_node() const { return local_node_; }
  /// Sessions in use / transfers being reassembled right now.
  [[nodiscard]] std::size_t sessions_in_use() const {
    return static_cast<std::size_t>(
        std::count_if(sessions_.begin(), sessions_.end(), [](const Session& s) { return s.used; }));
  }
  [[nodiscard]] std::size_t transfers_in_flight() const {
    return static_cast<std::size_t>(
        std::count_if(sessions_.begin(), sessions_.end(),
                      [](const Session& s) { return s.used && s.in_progress; }));
  }

 private:
  struct Subscription {
    DataType type{};
    std::uint8_t source = 0;
  };
  struct Session {
    bool used = false;
    bool in_progress = false;  ///< reassembling transfer `tid`
    bool delivered = false;    ///< `last_tid` is the TID of a transfer delivered from it
    std::uint8_t type = 0;     ///< index into types_
    std::uint8_t source = 0;
    std::uint8_t destination = 0;  ///< services in monitor mode; else 0
    std::uint8_t tid = 0;
    std::uint8_t last_tid = 0;
    std::uint8_t next_toggle = 0;
    std::uint8_t priority = 0;
    std::uint16_t crc = 0;       ///< as transmitted
    std::uint16_t len = 0;       ///< payload bytes so far (CRC not included)
    std::uint64_t start_us = 0;  ///< first frame of the transfer in progress / the last one
    std::uint64_t last_us = 0;   ///< last frame used
    std::array<std::uint8_t, MaxPayload> buf{};
  };

  static std::uint64_t elapsed(std::uint64_t since, std::uint64_t now) {
    return now >= since ? now - since : 0U;  // a clock that went back is not a timeout
  }
  /// The spec's transfer-ID timeout: a transfer in flight for longer than 2 s is abandoned,
  /// and 2 s after its last frame a source's TID history is forgotten (any TID starts anew).
  static bool expired(const Session& s, std::uint64_t now) {
    return s.in_progress ? elapsed(s.start_us, now) > kTransferIdTimeoutUs
                         : elapsed(s.last_us, now) > kTransferIdTimeoutUs;
  }
  void release(Session& s) {
    if (s.in_progress) ++counters_.timed_out;
    s.used = false;
    s.in_progress = false;
    s.delivered = false;
  }

  [[nodiscard]] int find_type(TransferKind kind, std::uint16_t id) const {
    for (std::size_t i = 0; i < type_count_; ++i) {
      if (types_[i].type.kind == kind && types_[i].type.id == id) return static_cast<int>(i);
    }
    return -1;
  }
  /// The session of (type, source, destination), if there is one. A (type, source,
  /// destination) has at most one session (allocate() is only called when this found none), so
  /// the session the last lookup or allocation returned is tried first: the frames of a
  /// multi-frame transfer come one after the other, and each then costs one comparison instead
  /// of a scan of the table.
  Session* find_session(std::uint8_t type, std::uint8_t source, std::uint8_t destination) {
    const std::uint8_t dst = monitor_ ? destination : 0U;
    const auto is = [&](const Session& s) {
      return s.used && s.type == type && s.source == source && s.destination == dst;
    };
    if (is(sessions_[recent_])) return &sessions_[recent_];
    for (std::size_t i = 0; i < Sessions; ++i) {
      if (is(sessions_[i])) {
        recent_ = i;
        return &sessions_[i];
      }
    }
    return nullptr;
  }
  /// A free session: an unused or timed-out one; else the idle session used longest ago; else
  /// the transfer in flight that started first (the oldest), which is lost and counted.
  Session* allocate(std::uint8_t type, std::uint8_t source, std::uint8_t destination,
                    std::uint64_t now) {
    Session* idle = nullptr;
    Session* busy = nullptr;
    Session* pick = nullptr;
    for (Session& s : sessions_) {
      if (!s.used || expired(s, now)) {
        pick = &s;
        break;
      }
      if (!s.in_progress) {
        if (idle == nullptr || s.last_us < idle->last_us) idle = &s;
      } else if (busy == nullptr || s.start_us < busy->start_us) {
        busy = &s;
      }
    }
    if (pick != nullptr) {
      if (pick->used) release(*pick);
    } else if (idle != nullptr) {
      pick = idle;
      ++counters_.sessions_evicted;
    } else {
      pick = busy;  // Sessions > 0, so one of the three is set
      ++counters_.evicted;
    }
    *pick = Session{};
    recent_ = static_cast<std::size_t>(pick - sessions_.data());
    pick->used = true;
    pick->type = type;
    pick->source = source;
    pick->destination = monitor_ ? destination : 0U;
    return pick;
  }

  /// `data` (8 bytes) is the first frame of the transfer in progress: its CRC and its first
  /// 5 payload bytes, which stay at the start of the buffer.
  static bool is_first_frame(const Session& s, const std::uint8_t* data) {
    return s.len >= 5U && data[0] == (s.crc & 0xFFU) && data[1] == (s.crc >> 8) &&
           std::equal(data + 2, data + 7, s.buf.begin());
  }

  /// n (0..7) data bytes of a frame into a session's buffer: a full frame's 7 as one
  /// fixed-size copy (inlined, no call), a shorter last frame's as they come.
  static void copy_bytes(const std::uint8_t* from, std::size_t n, std::uint8_t* to) {
    if (n == kFramePayloadMax) {
      std::copy_n(from, kFramePayloadMax, to);
    } else {
      std::copy_n(from, n, to);
    }
  }

  RxResult reject(RxError e) {
    ++counters_.rejected[static_cast<std::size_t>(e)];
    return {RxStatus::rejected, e};
  }
  RxResult deliver(Session& s, const Subscription& sub, const TransferMeta& m, std::uint64_t t0) {
    s.delivered = true;
    s.last_tid = m.transfer_id;
    ++counters_.transfers;
    transfer_.meta = m;
    transfer_.meta.priority = s.priority;  // the first frame's
    transfer_.timestamp_us = t0;
    transfer_.type = &sub.type;
    transfer_.payload = std::span<const std::uint8_t>(s.buf.data(), s.len);
    return {RxStatus::complete, RxError::none};
  }

  std::uint8_t local_node_ = 0;
  bool monitor_ = false;
  std::array<Subscription, MaxTypes> types_{};
  std::size_t type_count_ = 0;
  std::array<Session, Sessions> sessions_{};
  std::size_t recent_ = 0;  ///< index of the session find_session() tries first (< Sessions)
  RxCounters counters_{};
  RxTransfer transfer_{};
};

}  // namespace lqdg::dronecan
