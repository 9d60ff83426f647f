// Real-time set-up for the firmware's control thread on Linux: SCHED_FIFO, CPU affinity,
// locked and pre-faulted memory, and a periodic wake-up on absolute CLOCK_MONOTONIC deadlines.
// Each step is refused softly: a board without the privilege still flies (with a warning that
// says how to grant it), because a test bench or a desktop SIL run must work without root.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace lqdg::host {

struct RtOptions {
  int priority = 80;       ///< SCHED_FIFO priority 1..99; 0 keeps SCHED_OTHER
  int cpu = -1;            ///< pin the calling thread to this CPU; -1 leaves it free
  bool lock_memory = true; ///< mlockall(MCL_CURRENT | MCL_FUTURE) and pre-fault the stack
};

/// Applies `o` to the calling thread and process. Returns one line per step that could not be
/// applied, each saying why and how to allow it (empty: all applied).
std::vector<std::string> apply_realtime(const RtOptions& o);

/// Installs handlers for SIGINT and SIGTERM (once per process) that set the returned flag:
/// the programs' one way to be asked to stop. The flag is lock-free, so a handler may set it.
const std::atomic<bool>& stop_on_signals();

/// CLOCK_MONOTONIC in nanoseconds.
std::uint64_t monotonic_ns();

/// Wakes up every `period_us` on absolute deadlines (no drift). A wake-up later than one whole
/// period counts as an overrun and the schedule skips ahead instead of bursting to catch up.
/// Each wake-up's latency (the monotonic clock on waking minus the deadline, in ns: what
/// cyclictest measures) is kept for the caller's histogram.
class PeriodicTimer {
 public:
  explicit PeriodicTimer(std::uint64_t period_us);
  /// Sleeps until the next deadline; returns the monotonic time on waking (µs).
  std::uint64_t wait();
  [[nodiscard]] std::uint64_t overruns() const { return overruns_; }
  [[nodiscard]] std::uint64_t max_lateness_us() const { return max_late_us_; }
  [[nodiscard]] std::uint64_t period_us() const { return period_us_; }
  /// The last wait()'s wake-up latency (ns; 0 if it woke before its deadline).
  [[nodiscard]] std::uint64_t last_latency_ns() const { return last_latency_ns_; }
  /// The monotonic clock at the last wake-up (ns).
  [[nodiscard]] std::uint64_t last_wake_ns() const { return last_wake_ns_; }

 private:
  std::uint64_t period_us_;
  std::uint64_t next_us_;
  std::uint64_t overruns_ = 0;
  std::uint64_t max_late_us_ = 0;
  std::uint64_t last_latency_ns_ = 0;
  std::uint64_t last_wake_ns_ = 0;
};

}  // namespace lqdg::host
