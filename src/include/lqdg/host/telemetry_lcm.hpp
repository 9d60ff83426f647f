// LCM telemetry: the control loop's per-step records (and the simulator's ground truth) on LCM
// channels, for lcm-spy, lcm-logger and anything else that speaks LCM.
//
//   loop thread:  publish(record) / publish_truth(truth)
//                   └─> SpscQueue (fixed records, no heap, never blocks; full: drop + count)
//   drain thread:   pop ─> lqdg_lcm::*_t (lcm/*.lcm) ─> encode into a preallocated buffer
//                   ─> lcm publish(bytes) on <prefix>TELEMETRY, <prefix>EVENT (only for a step
//                      with an event), <prefix>SIL_TRUTH; <prefix>STATS once a second
//
// publish() and publish_truth() are the only calls meant for the real-time thread: they copy
// the record into the queue and return. Each record is stamped with its flight on the way in
// (begin_flight(): flight_id, and armed_us, the loop clock at the step the flight last entered
// ARMED), so every channel's messages of one flight carry the same flight_id and join on
// (flight_id, step) or (flight_id, t_us): every t_us is the loop's clock. LCM's UDP publish
// takes a mutex and can block in sendmsg, so it happens only on the drain thread (an ordinary
// std::thread). docs/telemetry.md describes the channels and how to watch, record and replay
// them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "lqdg/flight/stack.hpp"
#include "lqdg/host/latency_histogram.hpp"
#include "lqdg/host/result.hpp"
#include "lqdg/control/loop.hpp"

namespace lcm {
class LCM;
}

namespace lqdg::host {

/// The simulator's ground truth at one step (published as lqdg_lcm::sil_truth_t, with the
/// flight's flight_id and armed_us stamped by the publisher).
struct SimTruth {
  std::uint64_t t_us = 0;                 ///< the loop clock of the step (its telemetry's t_us)
  std::uint64_t step = 0;                 ///< the step's counter (its telemetry's step)
  std::array<double, 3> angle{};          ///< true roll, pitch, yaw (rad)
  std::array<double, 3> rate{};           ///< true body rates p, q, r (rad/s)
  std::array<double, 4> rotor_speed{};    ///< true rotor speeds (rad/s)
  std::array<double, 3> disturbance{};    ///< disturbance torque on the rig (N m)
};

/// Totals since construction (each read on its own: a snapshot, not one instant).
struct LcmTelemetryCounters {
  std::uint64_t pushed = 0;               ///< records accepted into the queue
  std::uint64_t dropped = 0;              ///< records refused: queue full, stopped, or not open
  std::uint64_t published = 0;            ///< telemetry + truth records LCM accepted
  std::uint64_t telemetry_published = 0;  ///< of which on <prefix>TELEMETRY
  std::uint64_t truth_published = 0;      ///< of which on <prefix>SIL_TRUTH
  std::uint64_t events_published = 0;     ///< messages on <prefix>EVENT
  std::uint64_t stats_published = 0;      ///< messages on <prefix>STATS
  std::uint64_t publish_errors = 0;       ///< encode or lcm publish failures (message lost)
  std::size_t high_water = 0;             ///< most records ever waiting in the queue
};

class LcmTelemetry final : public lqdg::TelemetrySink<double> {
 public:
  static constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";
  static constexpr const char* kDefaultPrefix = "LQDG_";
  static constexpr std::size_t kQueueCapacity = 1024;  ///< records (2 s at 500 Hz)

  /// Opens LCM at `url` and starts the drain thread; the reason instead if the URL is
  /// malformed, the prefix empty, or LCM cannot open it.
  [[nodiscard]] static Result<std::unique_ptr<LcmTelemetry>> open(
      const std::string& url = kDefaultUrl, const std::string& prefix = kDefaultPrefix);
  /// Publishes through an LCM instance the caller owns and keeps alive until stop() or
  /// destruction (for memq:// in tests, where only the same instance receives).
  [[nodiscard]] static Result<std::unique_ptr<LcmTelemetry>> attach(
      lcm::LCM& lcm, const std::string& prefix = kDefaultPrefix);

  /// Checks an LCM URL without opening it: provider://network?options, a provider liblcm
  /// knows, and for udpm a multicast IPv4 address, a port and known numeric options. An empty
  /// URL is LCM's default ($LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0). False, with
  /// the reason, when it would not work.
  [[nodiscard]] static Result<void> check_url(const std::string& url);

  /// stop().
  ~LcmTelemetry();
  LcmTelemetry(const LcmTelemetry&) = delete;
  LcmTelemetry& operator=(const LcmTelemetry&) = delete;

  /// Starts a new flight: the records published from now on carry a new flight_id (the wall
  /// clock in µs since the Unix epoch, and always larger than the previous one) and armed_us
  /// -1 until one of them enters ARMED. The constructor starts the first one; a program that
  /// flies several flight stacks in turn (lqdg-sil, one per controller) calls this before each.
  /// Call it from the thread that publishes, between records. Returns the new flight_id.
  std::int64_t begin_flight();
  /// The flight the next record will carry.
  [[nodiscard]] std::int64_t flight_id() const;

  /// Real-time safe: copies `record` into the queue (never blocks, never allocates); a full
  /// queue drops it and counts the drop. Goes to <prefix>TELEMETRY, and to <prefix>EVENT too
  /// when record.event.kind != none.
  void publish(const lqdg::Telemetry<double>& record) override;
  /// As publish(), for the simulator's ground truth (<prefix>SIL_TRUTH); false if dropped.
  bool publish_truth(const SimTruth& truth);

  /// The loop whose timing <prefix>STATS reports (its loop_* / wake_* / step_* fields; zero
  /// without one). `timing` must outlive this publisher, or be replaced by nullptr first.
  void set_loop_timing(const LoopTiming* timing);

  /// Publishes everything still queued, a last <prefix>STATS, and joins the drain thread.
  /// Idempotent; records offered afterwards count as dropped. Not real-time safe.
  void stop();

  [[nodiscard]] const std::string& url() const { return url_; }
  [[nodiscard]] const std::string& prefix() const { return prefix_; }
  [[nodiscard]] std::string channel_telemetry() const { return prefix_ + "TELEMETRY"; }
  [[nodiscard]] std::string channel_event() const { return prefix_ + "EVENT"; }
  [[nodiscard]] std::string channel_truth() const { return prefix_ + "SIL_TRUTH"; }
  [[nodiscard]] std::string channel_stats() const { return prefix_ + "STATS"; }

  [[nodiscard]] LcmTelemetryCounters counters() const;
  [[nodiscard]] std::uint64_t pushed() const;
  [[nodiscard]] std::uint64_t dropped() const;
  [[nodiscard]] std::uint64_t published() const;

 private:
  struct Impl;
  // Through open() / attach(), which refuse what these record in error_.
  LcmTelemetry(const std::string& url, const std::string& prefix);
  LcmTelemetry(lcm::LCM& lcm, const std::string& prefix);
  void start();

  std::string url_;
  std::string prefix_;
  std::string error_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lqdg::host
