// ESC side of the bus: the RawCommand the loop's four commands become, and the tracker that
// turns uavcan.equipment.esc.Status messages into the loop's four EscStatus.
//
// Commands. The loop emits 0..8191 per rotor (mixer.hpp's raw-command map). All four go out in
// every RawCommand, zeros included: PX4 trims trailing zero channels, but an ESC that receives
// no entry keeps its last setpoint until its own command timeout, while an explicit 0 stops it
// now. Four int14 values are 7 bytes: one frame.
//
// Status. esc_index (0..3) selects the slot; indices ≥ 4 are counted and ignored. Optionally a
// slot is bound to a node ID (EscSettings::node_id), and a status for that index from another
// node is refused. The loop's EscStatus::error is decided here (and documented in
// docs/dronecan.md):
//   * error_count rose between two consecutive messages from the same node (a decrease means
//     the ESC restarted: counted, not an error), or
//   * two different nodes reported the same esc_index within esc_conflict_us (two ESCs would
//     act on one command index — a wiring or configuration fault), or
//   * the ESC node's own NodeStatus says HEALTH_ERROR or HEALTH_CRITICAL (and that NodeStatus
//     is not older than the 3 s offline timeout). esc.Status itself has no status-flag field;
//     the node's health is DroneCAN's status flag.
// An error raised by the first two stays raised for error_hold_us, so a single event is seen by
// the loop (and by a person looking at the arming refusal) whatever the sample timing; the
// loop's FAILSAFE latches it anyway once armed.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/can_id.hpp"
#include "lqdg/control/inputs.hpp"

namespace lqdg::dronecan {

inline constexpr std::size_t kEscCount = static_cast<std::size_t>(kRotorCount);

/// The loop's commands (0..8191) as a RawCommand: all four, values above 8191 saturated.
[[nodiscard]] constexpr RawCommand make_raw_command(
    const std::array<std::uint16_t, kEscCount>& cmd) {
  RawCommand m{};
  m.cmd.len = static_cast<std::uint16_t>(kEscCount);
  for (std::size_t i = 0; i < kEscCount; ++i) {
    m.cmd.items[i] = std::min<std::int32_t>(cmd[i], RawCommand::kMax);
  }
  return m;
}

struct EscSettings {
  /// Node ID expected for each esc_index; 0 = any node.
  std::array<std::uint8_t, kEscCount> node_id{};
  std::uint64_t error_hold_us = 1'000'000;
  std::uint64_t esc_conflict_us = 1'000'000;
};

enum class EscReject : std::uint8_t {
  none = 0,
  decode_error,
  index_out_of_range,
  wrong_node,
};
inline constexpr std::size_t kEscRejectCount = 4;
inline constexpr std::array<const char*, kEscRejectCount> kEscRejectNames{
    "none", "decode_error", "index_out_of_range", "wrong_node"};

struct EscCounters {
  std::uint32_t accepted = 0;
  std::array<std::uint32_t, kEscRejectCount> rejected{};
  std::uint32_t error_count_increases = 0;
  std::uint32_t restarts = 0;   ///< error_count went down: the ESC restarted
  std::uint32_t conflicts = 0;  ///< two nodes reporting one esc_index
  [[nodiscard]] std::uint32_t count(EscReject r) const {
    return rejected[static_cast<std::size_t>(r)];
  }
};

/// Everything kept about one ESC slot, beyond what the loop sees.
struct EscSlot {
  bool seen = false;
  std::uint8_t node = 0;
  std::uint64_t last_us = 0;
  EscStatusMessage last{};
  bool error_latched = false;  ///< an error event within error_hold_us of error_us
  std::uint64_t error_us = 0;
  bool health_known = false;
  std::uint8_t health = 0;  ///< the node's NodeStatus health
  std::uint64_t health_us = 0;
};

template <typename S>
class EscTracker {
 public:
  explicit EscTracker(const EscSettings& settings = {}) : settings_(settings) {}

  EscReject accept(const RxTransfer& t) {
    EscStatusMessage m{};
    if (decode_transfer(t, m) != DecodeStatus::ok) return reject(EscReject::decode_error);
    return accept(m, t.meta.source, t.timestamp_us);
  }

  /// A decoded esc.Status from node `source`, received at `rx_us`.
  EscReject accept(const EscStatusMessage& m, std::uint8_t source, std::uint64_t rx_us) {
    if (m.esc_index >= kEscCount) return reject(EscReject::index_out_of_range);
    const std::uint8_t want = settings_.node_id[m.esc_index];
    if (want != 0U && want != source) return reject(EscReject::wrong_node);
    EscSlot& s = slots_[m.esc_index];
    if (s.seen && s.node != source) {
      if (elapsed(s.last_us, rx_us) <= settings_.esc_conflict_us) {
        ++counters_.conflicts;
        raise(s, rx_us);
      }
      s.health_known = false;  // another node now: its health is not known yet
    } else if (s.seen) {
      if (m.error_count > s.last.error_count) {
        ++counters_.error_count_increases;
        raise(s, rx_us);
      } else if (m.error_count < s.last.error_count) {
        ++counters_.restarts;
      }
    }
    s.seen = true;
    s.node = source;
    s.last_us = rx_us;
    s.last = m;
    ++counters_.accepted;
    return EscReject::none;
  }

  /// NodeStatus of any node: kept for the slots that node reports for.
  void on_node_status(std::uint8_t source, const NodeStatus& st, std::uint64_t rx_us) {
    for (EscSlot& s : slots_) {
      if (s.seen && s.node == source) {
        s.health_known = true;
        s.health = st.health;
        s.health_us = rx_us;
      }
    }
  }

  /// What the loop gets at `now_us`.
  [[nodiscard]] std::array<EscStatus<S>, kEscCount> status(std::uint64_t now_us) const {
    std::array<EscStatus<S>, kEscCount> out{};
    for (std::size_t i = 0; i < kEscCount; ++i) {
      const EscSlot& s = slots_[i];
      out[i].seen = s.seen;
      out[i].last_us = s.last_us;
      out[i].rpm = static_cast<S>(s.last.rpm);
      out[i].error = s.seen && in_error(s, now_us);
    }
    return out;
  }

  [[nodiscard]] const EscSlot& slot(std::size_t i) const { return slots_[i < kEscCount ? i : 0]; }
  [[nodiscard]] const EscCounters& counters() const { return counters_; }

 private:
  static std::uint64_t elapsed(std::uint64_t since, std::uint64_t now) {
    return now >= since ? now - since : 0U;
  }
  void raise(EscSlot& s, std::uint64_t t) {
    s.error_latched = true;
    s.error_us = t;
  }
  [[nodiscard]] bool in_error(const EscSlot& s, std::uint64_t now) const {
    const bool event = s.error_latched && elapsed(s.error_us, now) <= settings_.error_hold_us;
    const bool health = s.health_known && s.health >= NodeStatus::kHealthError &&
                        elapsed(s.health_us, now) <= NodeStatus::kOfflineTimeoutUs;
    return event || health;
  }
  EscReject reject(EscReject r) {
    ++counters_.rejected[static_cast<std::size_t>(r)];
    return r;
  }

  EscSettings settings_;
  std::array<EscSlot, kEscCount> slots_{};
  EscCounters counters_{};
};

}  // namespace lqdg::dronecan
