// lqdg-fw: the rig's flight controller on its embedded Linux board (see --help and
// docs/firmware.md). The flight stack (include/lqdg/flight/stack.hpp: the DroneCAN node and the
// control loop) runs in a SCHED_FIFO thread on absolute deadlines, against SocketCAN
// (src/socketcan.cpp); telemetry leaves through a lock-free queue to LCM, and operator commands
// arrive from LCM (lqdg-cmd) through another. The main thread only prints status.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "lqdg/base/units.hpp"
#include "lqdg/dronecan/settings.hpp"
#include "lqdg/flight/stack.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/base/spsc_queue.hpp"
#include "lqdg/host/command_lcm.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/socketcan.hpp"
#include "lqdg/host/telemetry_lcm.hpp"

namespace {

constexpr const char* kDescription =
    "The rig's flight controller: the lqdg flight stack (DroneCAN node and LQIR-DG / LQIR / LQR\n"
    "attitude loop) at the configured period on a SocketCAN interface, with telemetry on LCM\n"
    "(lcm-spy, lcm-logger) and operator commands from LCM (lqdg-cmd arm|disarm|setpoint|\n"
    "controller). It starts DISARMED; SIGINT or SIGTERM disarms, sends zero ESC commands and\n"
    "exits with a JSON summary on stdout.";

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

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
};

/// What the loop thread shows the main thread (copied under try_lock: the loop never waits).
struct Snapshot {
  double t_s = 0.0;
  lqdg::LoopState state = lqdg::LoopState::disarmed;
  lqdg::ControllerKind controller = lqdg::ControllerKind::lqdg;
  std::array<double, 3> angle{};
  double ahrs_age_s = 0.0;
  std::uint64_t steps = 0, overruns = 0, max_late_us = 0;
  lqdg::host::SocketCanCounters can{};
  lqdg::dronecan::TxGuardCounters tx{};
  lqdg::host::BusState bus = lqdg::host::BusState::down;
  lqdg::FlightCounters flight{};
  std::uint32_t esc_replaced = 0;
  bool armed_once = false;
};

/// Passes every n-th record, and every record that carries a loop event, to the LCM
/// publisher (the full 500 Hz stream is for a wired link; a laptop on Wi-Fi may want 50 Hz).
class DecimatingSink final : public lqdg::TelemetrySink<double> {
 public:
  DecimatingSink(lqdg::TelemetrySink<double>& inner, unsigned every)
      : inner_(inner), every_(every == 0 ? 1 : every) {}
  void publish(const lqdg::Telemetry<double>& r) override {
    if (++count_ >= every_ || r.event.kind != lqdg::LoopEvent::Kind::none) {
      count_ = 0;
      inner_.publish(r);
    }
  }

 private:
  lqdg::TelemetrySink<double>& inner_;
  unsigned every_;
  unsigned count_ = 0;
};

/// A line for the log, from the loop thread.
struct LogEvent {
  std::uint64_t t_us = 0;
  bool from_can = false;
  lqdg::host::CanEvent can{};
  lqdg::LoopEvent loop{};
};

class Firmware {
 public:
  Firmware(const Options& o, const lqdg::RigConfig& cfg, const lqdg::LoopSetup<double>& setup)
      : o_(o),
        cfg_(cfg),
        stack_(setup, lqdg::dronecan::node_settings<double>(cfg), lqdg::host::monotonic_us()),
        bus_(make_can_options(o), stack_.node().receive_filters()) {}

  /// LCM first, the CAN socket last: frames queue in the socket from the moment it opens.
  bool open(std::string& error) {
    if (!o_.no_lcm) {
      tel_ = lqdg::host::LcmTelemetry::open(o_.lcm_url, lqdg::host::LcmTelemetry::kDefaultPrefix, error);
      if (!tel_) return false;
      sink_ = std::make_unique<DecimatingSink>(*tel_, o_.telemetry_every);
      cmds_ = lqdg::host::LcmCommands::open(o_.lcm_url, lqdg::host::LcmCommands::kDefaultPrefix, error);
      if (!cmds_) return false;
    }
    if (!bus_.open()) {
      error = bus_.error();
      return false;
    }
    return true;
  }

  /// The control thread's body.
  void run() {
    lqdg::host::RtOptions rt;
    rt.priority = o_.rt_priority;
    rt.cpu = o_.cpu;
    rt.lock_memory = !o_.no_mlock;
    rt_warnings_ = lqdg::host::apply_realtime(rt);
    discarded_at_start_ = bus_.discard_backlog();

    const auto dt_us = static_cast<std::uint64_t>(std::llround(cfg_.loop.period_s * 1e6));
    lqdg::host::PeriodicTimer timer(dt_us);
    lqdg::OperatorCommand<double> cmd{};
    cmd.controller = controller_;
    const std::uint64_t t0 = lqdg::host::monotonic_us();
    const auto at = [t0](double s) { return t0 + static_cast<std::uint64_t>(s * 1e6); };
    std::uint64_t next_arm_try = o_.arm_after >= 0.0 ? at(o_.arm_after) : UINT64_MAX;
    std::uint64_t stop_at = UINT64_MAX;
    std::uint64_t next_snapshot = 0;
    bool stopping = false;
    for (;;) {
      const std::uint64_t now = timer.wait();
      if (cmds_) (void)cmds_->poll(cmd);
      // --arm-after: ask once, and again every 0.5 s while the loop refuses (AHRS or ESCs not
      // there yet), until it has armed once.
      if (!armed_once_ && now >= next_arm_try && !stopping) {
        cmd.request = lqdg::Request::arm;
        next_arm_try = now + 500'000;
      }
      if (!stopping && (g_stop.load(std::memory_order_relaxed) ||
                        (o_.duration > 0.0 && now >= at(o_.duration)))) {
        // Disarm, then keep stepping 0.1 s so the ESCs get zero commands and the queue drains.
        stopping = true;
        stop_at = now + 100'000;
      }
      if (stopping) cmd.request = lqdg::Request::disarm;
      stack_.step(now, cmd, bus_, sink_.get());
      stack_.flush(bus_);
      cmd.request = lqdg::Request::none;
      if (stack_.loop().state() == lqdg::LoopState::armed) armed_once_ = true;

      const lqdg::LoopEvent& ev = stack_.outputs().telemetry.event;
      if (ev.kind != lqdg::LoopEvent::Kind::none) {
        LogEvent e{};
        e.t_us = now;
        e.loop = ev;
        (void)events_.try_push(e);
      }
      lqdg::host::CanEvent ce{};
      while (bus_.pop_event(ce)) {
        LogEvent e{};
        e.t_us = ce.t_us;
        e.from_can = true;
        e.can = ce;
        (void)events_.try_push(e);
      }
      if (now >= next_snapshot || stopping) {
        next_snapshot = now + 50'000;
        publish_snapshot(now - t0, timer);
      }
      if (stopping && now >= stop_at) break;
    }
    publish_snapshot(lqdg::host::monotonic_us() - t0, timer, true);
    if (tel_) tel_->stop();
    if (cmds_) cmds_->stop();
    done_.store(true);
  }

  void set_controller(lqdg::ControllerKind k) { controller_ = k; }
  [[nodiscard]] bool done() const { return done_.load(); }
  [[nodiscard]] const std::vector<std::string>& rt_warnings() const { return rt_warnings_; }
  [[nodiscard]] std::size_t discarded_at_start() const { return discarded_at_start_; }
  [[nodiscard]] const lqdg::host::SocketCan& bus() const { return bus_; }

  Snapshot snapshot() {
    std::lock_guard<std::mutex> lock(snap_mutex_);
    return snap_;
  }
  bool pop_event(LogEvent& e) { return events_.try_pop(e); }
  [[nodiscard]] lqdg::host::LcmCommandCounters command_counters() const {
    return cmds_ ? cmds_->counters() : lqdg::host::LcmCommandCounters{};
  }
  [[nodiscard]] std::uint64_t telemetry_dropped() const { return tel_ ? tel_->dropped() : 0; }

 private:
  static lqdg::host::SocketCanOptions make_can_options(const Options& o) {
    lqdg::host::SocketCanOptions c;
    c.interface = o.can;
    c.tx_retry_budget_us = o.tx_budget_us;
    return c;
  }

  void publish_snapshot(std::uint64_t t_us, const lqdg::host::PeriodicTimer& timer,
                        bool wait = false) {
    std::unique_lock<std::mutex> lock(snap_mutex_, std::defer_lock);
    if (wait) {
      lock.lock();
    } else if (!lock.try_lock()) {
      return;  // the main thread is reading; next time
    }
    const auto& t = stack_.outputs().telemetry;
    snap_.t_s = static_cast<double>(t_us) * 1e-6;
    snap_.state = t.state;
    snap_.controller = t.controller;
    snap_.angle = t.angle;
    snap_.ahrs_age_s = t.ahrs_age_s;
    snap_.steps = stack_.counters().steps;
    snap_.overruns = timer.overruns();
    snap_.max_late_us = timer.max_lateness_us();
    snap_.can = bus_.counters();
    snap_.tx = bus_.tx_counters();
    snap_.bus = bus_.state();
    snap_.flight = stack_.counters();
    snap_.esc_replaced = stack_.node().tx().replaced();
    snap_.armed_once = armed_once_;
  }

  Options o_;
  lqdg::RigConfig cfg_;
  lqdg::FlightStack<double> stack_;
  lqdg::host::SocketCan bus_;
  std::unique_ptr<lqdg::host::LcmTelemetry> tel_;
  std::unique_ptr<DecimatingSink> sink_;
  std::unique_ptr<lqdg::host::LcmCommands> cmds_;
  lqdg::ControllerKind controller_ = lqdg::ControllerKind::lqdg;
  std::vector<std::string> rt_warnings_;
  bool armed_once_ = false;
  std::size_t discarded_at_start_ = 0;
  std::atomic<bool> done_{false};
  std::mutex snap_mutex_;
  Snapshot snap_{};
  lqdg::SpscQueue<LogEvent, 256> events_;
};

void print_event(const LogEvent& e, std::uint64_t t0) {
  const double t = static_cast<double>(e.t_us > t0 ? e.t_us - t0 : 0) * 1e-6;
  if (e.from_can) {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  CAN %s (detail %u)\n", t,
                 lqdg::host::to_string(e.can.kind), e.can.detail);
  } else if (e.loop.kind == lqdg::LoopEvent::Kind::transition) {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  %s -> %s (%s)\n", t, lqdg::to_string(e.loop.from),
                 lqdg::to_string(e.loop.to), lqdg::to_string(e.loop.reason));
  } else {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  refused in %s: %s\n", t, lqdg::to_string(e.loop.from),
                 lqdg::to_string(e.loop.reason));
  }
}

void print_status(const Snapshot& s) {
  std::fprintf(stderr,
               "lqdg-fw: %8.3f s  %-8s %-4s roll %+7.2f pitch %+7.2f yaw %+7.2f deg  ahrs age "
               "%5.1f ms | can rx %llu tx %llu aborted %llu %s | overruns %llu\n",
               s.t_s, lqdg::to_string(s.state), lqdg::to_string(s.controller), s.angle[0] * lqdg::kDegPerRad,
               s.angle[1] * lqdg::kDegPerRad, s.angle[2] * lqdg::kDegPerRad, s.ahrs_age_s * 1e3,
               static_cast<unsigned long long>(s.can.rx_frames),
               static_cast<unsigned long long>(s.tx.frames_written),
               static_cast<unsigned long long>(s.tx.transfers_aborted), lqdg::host::to_string(s.bus),
               static_cast<unsigned long long>(s.overruns));
}

void print_summary(const Snapshot& s, const lqdg::host::LcmCommandCounters& cc,
                   std::uint64_t tel_dropped) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf(
      "{\"duration_s\": %.3f, \"steps\": %llu, \"overruns\": %llu, \"max_lateness_us\": %llu, "
      "\"final_state\": \"%s\", \"armed\": %s, \"final_angle_deg\": [%.4f, %.4f, %.4f], "
      "\"can\": {\"rx_frames\": %llu, \"rx_kernel_drops\": %llu, \"error_frames\": %llu, "
      "\"outages\": %llu, \"reopens\": %llu, \"frames_written\": %llu, \"transfers_sent\": %llu, "
      "\"transfers_aborted\": %llu, \"busy_refusals\": %llu, \"esc_commands_replaced\": %u, "
      "\"bus\": \"%s\"}, \"tx_refusals\": %llu, \"rx_budget_hits\": %llu, "
      "\"commands\": {\"received\": %llu, \"invalid\": %llu, \"applied\": %llu}, "
      "\"telemetry_dropped\": %llu}\n",
      s.t_s, u(s.steps), u(s.overruns), u(s.max_late_us), lqdg::to_string(s.state),
      s.armed_once ? "true" : "false", s.angle[0] * lqdg::kDegPerRad, s.angle[1] * lqdg::kDegPerRad, s.angle[2] * lqdg::kDegPerRad,
      u(s.can.rx_frames), u(s.can.rx_kernel_drops), u(s.can.error_frames), u(s.can.outages),
      u(s.can.reopens), u(s.tx.frames_written), u(s.tx.transfers_sent), u(s.tx.transfers_aborted),
      u(s.tx.busy_refusals), s.esc_replaced, lqdg::host::to_string(s.bus), u(s.flight.tx_refusals),
      u(s.flight.rx_budget_hits), u(cc.received), u(cc.invalid), u(cc.applied), u(tel_dropped));
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{kDescription, "lqdg-fw"};
  app.add_option("--config", o.config, "rig configuration (default: the shipped config/rig.toml)");
  app.add_option("--can", o.can, "SocketCAN interface to the ESCs and the AHRS")
      ->capture_default_str();
  app.add_option("--lcm-url", o.lcm_url, "LCM URL for telemetry and commands")
      ->capture_default_str();
  app.add_flag("--no-lcm", o.no_lcm, "no telemetry, no commands (then only --arm-after arms)");
  app.add_option("--controller", o.controller,
                 "controller at start: lqdg, lqir, lqr or none (default: control.controller)");
  app.add_option("--rt-priority", o.rt_priority, "SCHED_FIFO priority of the loop, 0 = none")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_option("--cpu", o.cpu, "pin the loop thread to this CPU (-1: any)")->capture_default_str();
  app.add_flag("--no-mlock", o.no_mlock, "do not lock memory (mlockall)");
  app.add_option("--duration", o.duration, "stop after this many seconds (0: run until SIGINT)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--arm-after", o.arm_after,
                 "arm this many seconds after start, retrying until armed (bench tests; "
                 "normally arm with `lqdg-cmd arm`)");
  app.add_option("--status-period", o.status_period, "seconds between status lines (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--telemetry-every", o.telemetry_every,
                 "publish every N-th step's telemetry record (steps with a loop event always)")
      ->check(CLI::Range(1U, 1000U))
      ->capture_default_str();
  app.add_option("--tx-retry-budget-us", o.tx_budget_us,
                 "how long the bus may refuse frames before a transfer is aborted")
      ->capture_default_str();
  app.set_version_flag("--version", "lqdg-fw " LQDG_VERSION);
  CLI11_PARSE(app, argc, argv);

  const std::string cfg_path = o.config.empty() ? lqdg::host::default_config_path() : o.config;
  const lqdg::host::ConfigResult cfg = lqdg::host::load_config_file(cfg_path);
  if (!cfg.ok) {
    std::cerr << "lqdg-fw: " << cfg.error << "\n";
    return 2;
  }
  const lqdg::LoopSetup<double> setup = lqdg::make_loop_setup<double>(cfg.config);
  if (!setup.gains_ok) {
    std::cerr << "lqdg-fw: " << cfg_path << ": no valid gains: " << setup.reason.c_str() << "\n";
    return 2;
  }
  lqdg::ControllerKind controller = cfg.config.control.controller;
  if (!o.controller.empty()) {
    if (!lqdg::controller_from_name(o.controller.data(), o.controller.size(), controller)) {
      std::cerr << "lqdg-fw: --controller " << o.controller << ": expected lqdg, lqir, lqr or none\n";
      return 2;
    }
  }

  auto fw = std::make_unique<Firmware>(o, cfg.config, setup);
  fw->set_controller(controller);
  std::string error;
  if (!fw->open(error)) {
    std::cerr << "lqdg-fw: " << error << "\n";
    return 3;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::fprintf(stderr, "lqdg-fw: %s, %s at %.0f Hz on %s, %s\n", cfg_path.c_str(),
               lqdg::to_string(controller), 1.0 / cfg.config.loop.period_s, o.can.c_str(),
               o.no_lcm ? "no LCM" : o.lcm_url.c_str());
  const std::uint64_t t0 = lqdg::host::monotonic_us();
  std::thread loop([&fw] { fw->run(); });
  bool warned = false;
  std::uint64_t next_status = t0;
  while (!fw->done()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!warned && fw->snapshot().steps > 0) {
      for (const std::string& w : fw->rt_warnings()) {
        std::fprintf(stderr, "lqdg-fw: warning: %s\n", w.c_str());
      }
      if (fw->discarded_at_start() > 0) {
        std::fprintf(stderr, "lqdg-fw: dropped %zu frames queued during start-up (stale)\n",
                     fw->discarded_at_start());
      }
      warned = true;
    }
    LogEvent e;
    while (fw->pop_event(e)) print_event(e, t0);
    const std::uint64_t now = lqdg::host::monotonic_us();
    if (o.status_period > 0.0 && now >= next_status) {
      print_status(fw->snapshot());
      next_status = now + static_cast<std::uint64_t>(o.status_period * 1e6);
    }
  }
  loop.join();
  LogEvent e;
  while (fw->pop_event(e)) print_event(e, t0);
  const Snapshot s = fw->snapshot();
  print_status(s);
  print_summary(s, fw->command_counters(), fw->telemetry_dropped());
  return 0;
}
