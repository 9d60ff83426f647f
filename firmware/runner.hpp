// lqdg-fw's runner: the flight stack (include/lqdg/flight/stack.hpp: the DroneCAN node and the
// control loop) in a SCHED_FIFO thread on absolute deadlines, one step per LoopSetup period,
// against SocketCAN (src/socketcan.cpp); telemetry leaves through a lock-free queue to LCM, and
// operator commands arrive from LCM (lqdg-cmd) through another. The main thread reads what the
// loop shows it (snapshot(), pop_event()) and prints it (console.hpp).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "firmware/sim_rig_driver.hpp"
#include "lqdg/base/spsc_queue.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/control/loop.hpp"
#include "lqdg/flight/stack.hpp"
#include "lqdg/host/command_lcm.hpp"
#include "lqdg/host/latency_histogram.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/socketcan.hpp"
#include "lqdg/host/telemetry_lcm.hpp"

namespace lqdg::firmware {

/// What the runner is told on the command line (main.cpp's flags).
struct Options {
  std::string config;
  std::string can = "can0";
  std::string lcm_url = lqdg::host::LcmTelemetry::kDefaultUrl;
  bool no_lcm = false;
  std::string controller;
  int rt_priority = 80;
  int cpu = -1;
  bool no_mlock = false;
  double duration = 0.0;
  double arm_after = -1.0;
  double status_period = 1.0;
  unsigned telemetry_every = 1;
  std::uint64_t tx_budget_us = lqdg::host::SocketCanOptions{}.tx_retry_budget_us;
  bool sim_rig = false;  ///< fly the SIL's rig in-process instead of SocketCAN (--sim-rig)
  SimRigOptions sim{};
  /// Operator commands (docs/security.md): the keys (loaded by main from --key-file), the
  /// replay guard's state file, or no authentication at all (--insecure-commands).
  std::string key_file = "/etc/lqdg/command.key";
  std::string counter_file = "/var/lib/lqdg/command-counters";
  bool insecure_commands = false;
  std::vector<lqdg::host::CommandKey> keys;
};

/// What the loop thread shows the main thread (copied under try_lock: the loop never waits).
struct Snapshot {
  double t_s = 0.0;
  LoopState state = LoopState::disarmed;
  ControllerKind controller = ControllerKind::lqdg;
  std::array<double, 3> angle{};
  double ahrs_age_s = 0.0;
  std::uint64_t steps = 0, overruns = 0, max_late_us = 0;
  host::SocketCanCounters can{};
  dronecan::TxGuardCounters tx{};
  host::BusState bus = host::BusState::down;
  FlightCounters flight{};
  std::uint32_t esc_replaced = 0;
  bool armed_once = false;
  bool sim = false;        ///< flying the in-process simulated rig (--sim-rig)
  SimRigStatus sim_rig{};  ///< its state, when `sim`
};

/// Passes every n-th record, and every record that carries a loop event, to the LCM
/// publisher (the full 500 Hz stream is for a wired link; a laptop on Wi-Fi may want 50 Hz).
class DecimatingSink final : public TelemetrySink<double> {
 public:
  DecimatingSink(TelemetrySink<double>& inner, unsigned every)
      : inner_(inner), every_(every == 0 ? 1 : every) {}
  void publish(const Telemetry<double>& r) override;

 private:
  TelemetrySink<double>& inner_;
  unsigned every_;
  unsigned count_ = 0;
};

/// A line for the log, from the loop thread: a CAN event, a loop event, or (text != nullptr) a
/// line of the simulated rig's.
struct LogEvent {
  std::uint64_t t_us = 0;
  bool from_can = false;
  host::CanEvent can{};
  LoopEvent loop{};
  const char* text = nullptr;  ///< a string literal
};

class Firmware {
 public:
  /// `stop` (set by a signal handler) ends run(): disarm, zero commands, drain, return.
  Firmware(const Options& o, const RigConfig& cfg, const LoopSetup<double>& setup,
           const std::atomic<bool>& stop);
  /// Stops the LCM threads first: the telemetry thread reads timing_ (LQDG_STATS), which
  /// members' reverse order would free before it.
  ~Firmware();
  Firmware(const Firmware&) = delete;
  Firmware& operator=(const Firmware&) = delete;

  /// LCM first, the CAN socket last: frames queue in the socket from the moment it opens.
  /// With --sim-rig there is no socket: the rig is built when run() starts.
  host::Result<void> open();

  /// The control thread's body.
  void run();

  void set_controller(ControllerKind k) { controller_ = k; }
  [[nodiscard]] bool done() const { return done_.load(); }
  [[nodiscard]] const std::vector<std::string>& rt_warnings() const { return rt_warnings_; }
  [[nodiscard]] std::size_t discarded_at_start() const { return discarded_at_start_; }
  [[nodiscard]] const host::SocketCan& bus() const { return bus_; }

  Snapshot snapshot();
  bool pop_event(LogEvent& e) { return events_.try_pop(e); }
  [[nodiscard]] host::LcmCommandCounters command_counters() const {
    return cmds_ ? cmds_->counters() : host::LcmCommandCounters{};
  }
  [[nodiscard]] bool commands_open() const { return cmds_ != nullptr; }
  [[nodiscard]] std::uint64_t telemetry_dropped() const { return tel_ ? tel_->dropped() : 0; }
  /// The loop's wake-up latency and step run time (any thread may read it at any time).
  [[nodiscard]] const host::LoopTiming& timing() const { return *timing_; }

 private:
  static host::SocketCanOptions make_can_options(const Options& o);
  void publish_snapshot(std::uint64_t t_us, const host::PeriodicTimer& timer, bool wait = false);

  Options o_;
  const RigConfig cfg_;
  const std::atomic<bool>& stop_;
  std::uint64_t period_us_;  ///< LoopSetup::period_us
  FlightStack<double> stack_;
  host::SocketCan bus_;
  std::unique_ptr<SimRigDriver> sim_;  ///< --sim-rig
  CanBus* port_;                       ///< what the stack steps on: &bus_ or sim_->port()
  std::unique_ptr<host::LcmTelemetry> tel_;
  std::unique_ptr<DecimatingSink> sink_;
  std::unique_ptr<host::LcmCommands> cmds_;
  std::unique_ptr<host::LoopTiming> timing_ = std::make_unique<host::LoopTiming>();  // 66 KB
  ControllerKind controller_ = ControllerKind::lqdg;
  std::vector<std::string> rt_warnings_;
  bool armed_once_ = false;
  std::size_t discarded_at_start_ = 0;
  std::atomic<bool> done_{false};
  std::mutex snap_mutex_;
  Snapshot snap_{};
  SpscQueue<LogEvent, 256> events_;
};

}  // namespace lqdg::firmware
