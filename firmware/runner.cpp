// lqdg-fw's runner (runner.hpp).
#include "firmware/runner.hpp"

#include <cstdint>

#include "lqdg/base/units.hpp"
#include "lqdg/dronecan/settings.hpp"

namespace lqdg::firmware {

void DecimatingSink::publish(const Telemetry<double>& r) {
  if (++count_ >= every_ || r.event.kind != LoopEvent::Kind::none) {
    count_ = 0;
    inner_.publish(r);
  }
}

Firmware::Firmware(const Options& o, const RigConfig& cfg, const LoopSetup<double>& setup,
                   const std::atomic<bool>& stop)
    : o_(o),
      cfg_(cfg),
      stop_(stop),
      period_us_(setup.period_us),
      stack_(setup, dronecan::node_settings<double>(cfg), host::monotonic_us()),
      bus_(make_can_options(o), stack_.node().receive_filters()),
      port_(&bus_) {
  if (o.sim_rig) sim_ = std::make_unique<SimRigDriver>(cfg, o.sim, period_us_);
  snap_.sim = o.sim_rig;
}

Firmware::~Firmware() {
  cmds_.reset();
  sink_.reset();
  tel_.reset();  // joins the thread that reads *timing_
}

host::Result<void> Firmware::open() {
  if (!o_.no_lcm) {
    auto tel = host::LcmTelemetry::open(o_.lcm_url, host::LcmTelemetry::kDefaultPrefix);
    if (!tel) return tel.error();
    tel_ = std::move(*tel);
    tel_->set_loop_timing(timing_.get());  // LQDG_STATS reports the loop's timing
    sink_ = std::make_unique<DecimatingSink>(*tel_, o_.telemetry_every);
    host::CommandReaderOptions c;
    c.url = o_.lcm_url;
    c.prefix = host::LcmCommands::kDefaultPrefix;
    c.verifier.insecure = o_.insecure_commands;
    c.verifier.keys = o_.keys;
    c.verifier.time_window_s = cfg_.commands.time_window_s;
    for (std::size_t a = 0; a < 3; ++a) {
      c.verifier.angle_limit_rad[a] = cfg_.control.angle_limit_deg[a] * kRadPerDeg;
    }
    c.verifier.start_wall_us = host::wall_clock_us();
    // No key, no state worth keeping: every command is refused (no_key) or none is checked.
    if (!o_.insecure_commands && !o_.keys.empty()) c.counter_file = o_.counter_file;
    c.max_rate_hz = cfg_.commands.max_rate_hz;
    auto cmds = host::LcmCommands::open(std::move(c));
    if (!cmds) return cmds.error();
    cmds_ = std::move(*cmds);
  }
  if (sim_) return {};
  return bus_.open();
}

void Firmware::run() {
  host::RtOptions rt;
  rt.priority = o_.rt_priority;
  rt.cpu = o_.cpu;
  rt.lock_memory = !o_.no_mlock;
  rt_warnings_ = host::apply_realtime(rt);
  if (sim_) {
    sim_->start(host::monotonic_us());  // the rig's clock starts one period before the loop's
    port_ = &sim_->port();
  } else {
    discarded_at_start_ = bus_.discard_backlog();
  }

  host::PeriodicTimer timer(period_us_);
  OperatorCommand<double> cmd{};
  cmd.controller = controller_;
  const std::uint64_t t0 = host::monotonic_us();
  const auto at = [t0](double s) { return t0 + static_cast<std::uint64_t>(s * 1e6); };
  std::uint64_t next_arm_try = o_.arm_after >= 0.0 ? at(o_.arm_after) : UINT64_MAX;
  std::uint64_t stop_at = UINT64_MAX;
  std::uint64_t next_snapshot = 0;
  bool stopping = false;
  for (;;) {
    const std::uint64_t now = timer.wait();
    timing_->wake.record(timer.last_latency_ns());
    timing_->overruns.store(timer.overruns(), std::memory_order_relaxed);
    if (sim_) sim_->before_step(now);  // the simulated rig's work is not the firmware's
    const std::uint64_t work_start_ns = sim_ ? host::monotonic_ns() : timer.last_wake_ns();
    if (cmds_) (void)cmds_->poll(cmd);
    // --arm-after: ask once, and again every 0.5 s while the loop refuses (AHRS or ESCs not
    // there yet) and stays DISARMED, until it has armed once. A bench test has no operator: the
    // firmware feeds its own operator watchdog (main prints that at start).
    if (o_.arm_after >= 0.0) cmd.heartbeat = true;
    if (!armed_once_ && now >= next_arm_try && !stopping &&
        stack_.loop().state() == LoopState::disarmed) {
      cmd.request = Request::arm;
      next_arm_try = now + 500'000;
    }
    if (!stopping && (stop_.load(std::memory_order_relaxed) ||
                      (o_.duration > 0.0 && now >= at(o_.duration)))) {
      // Disarm, then keep stepping 0.1 s so the ESCs get zero commands and the queue drains.
      stopping = true;
      stop_at = now + 100'000;
    }
    if (stopping) cmd.request = Request::disarm;
    stack_.step(now, cmd, *port_, sink_.get());
    stack_.flush(*port_);
    if (cmds_) cmds_->report(stack_.outputs().telemetry.event, stack_.loop().state());
    timing_->step.record(host::monotonic_ns() - work_start_ns);  // the firmware's work only
    if (sim_) sim_->after_step();
    cmd.request = Request::none;
    if (stack_.loop().state() == LoopState::armed) armed_once_ = true;

    const LoopEvent& ev = stack_.outputs().telemetry.event;
    if (ev.kind != LoopEvent::Kind::none) {
      LogEvent e{};
      e.t_us = now;
      e.loop = ev;
      (void)events_.try_push(e);
    }
    if (sim_) {
      if (const char* text = sim_->take_event(); text != nullptr) {
        LogEvent e{};
        e.t_us = now;
        e.text = text;
        (void)events_.try_push(e);
      }
    }
    host::CanEvent ce{};
    while (!sim_ && bus_.pop_event(ce)) {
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
  publish_snapshot(host::monotonic_us() - t0, timer, true);
  if (tel_) {
    tel_->stop();  // its last LQDG_STATS has the final timing
    tel_->set_loop_timing(nullptr);
  }
  if (cmds_) cmds_->stop();
  done_.store(true);
}

Snapshot Firmware::snapshot() {
  std::lock_guard<std::mutex> lock(snap_mutex_);
  return snap_;
}

host::SocketCanOptions Firmware::make_can_options(const Options& o) {
  host::SocketCanOptions c;
  c.interface = o.can;
  c.tx_retry_budget_us = o.tx_budget_us;
  return c;
}

void Firmware::publish_snapshot(std::uint64_t t_us, const host::PeriodicTimer& timer, bool wait) {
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
  snap_.sim = sim_ != nullptr;
  if (sim_) snap_.sim_rig = sim_->status();
}

}  // namespace lqdg::firmware
