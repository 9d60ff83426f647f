// lqdg-command-rig: the test harness of tests/net/test_command_netns.sh. The firmware's command
// path exactly as lqdg-fw runs it (src/command_lcm.cpp: LcmCommands::poll before each step,
// report after it; the same key, counter-file and --insecure-commands handling) around the
// flight stack (include/lqdg/flight/stack.hpp) flying the SIL's rig (sil/sim_rig.hpp) in-process
// in real time, with telemetry on LCM. It stands in for `lqdg-fw --sim-rig` (the board issue's
// flag, not on main when this test was written): what differs from lqdg-fw is only the bus
// (the simulated rig's instead of SocketCAN) and that the loop thread is not SCHED_FIFO.
//
// stderr: lqdg-fw's log lines for transitions and refusals, plus, for the watchdog, one line
// with the time from the last heartbeat to the failsafe and the ESC commands after it.
// stdout at the end: one line of JSON (final state, steps, lateness, the command counters).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "lqdg/base/units.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/dronecan/settings.hpp"
#include "lqdg/flight/stack.hpp"
#include "lqdg/host/command_lcm.hpp"
#include "lqdg/host/flight_setup.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/socketcan.hpp"  // monotonic_us
#include "lqdg/host/telemetry_lcm.hpp"
#include "sil/sim_rig.hpp"

namespace {

struct Options {
  std::string config;
  std::string lcm_url = lqdg::host::LcmTelemetry::kDefaultUrl;
  std::string key_file;
  std::string counter_file;
  bool insecure = false;
  double duration = 0.0;
  std::string ready;
  unsigned telemetry_every = 10;
};

/// Every n-th record (and every one with an event) to LCM.
class Decimate final : public lqdg::TelemetrySink<double> {
 public:
  Decimate(lqdg::TelemetrySink<double>& inner, unsigned n) : inner_(inner), n_(n) {}
  void publish(const lqdg::Telemetry<double>& r) override {
    if (++k_ >= n_ || r.event.kind != lqdg::LoopEvent::Kind::none) {
      k_ = 0;
      inner_.publish(r);
    }
  }

 private:
  lqdg::TelemetrySink<double>& inner_;
  unsigned n_, k_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Test harness: the firmware's command path around the flight stack flying the "
               "simulated rig in real time (tests/net/test_command_netns.sh).",
               "lqdg-command-rig"};
  app.add_option("--config", o.config, "rig configuration (default: the shipped one)");
  app.add_option("--lcm-url", o.lcm_url, "LCM URL")->capture_default_str();
  auto* key = app.add_option("--key-file", o.key_file, "command keys (as lqdg-fw's)");
  app.add_option("--counter-file", o.counter_file, "replay guard state file (as lqdg-fw's)");
  app.add_flag("--insecure-commands", o.insecure, "no MAC checked")->excludes(key);
  app.add_option("--duration", o.duration, "seconds, 0: until SIGINT")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--ready", o.ready, "file created once the command path is open");
  app.add_option("--telemetry-every", o.telemetry_every, "publish every n-th record")
      ->check(CLI::Range(1U, 1000U));
  CLI11_PARSE(app, argc, argv);

  const auto flight = lqdg::host::load_flight_setup(o.config);
  if (!flight) {
    std::cerr << "lqdg-command-rig: " << flight.message() << "\n";
    return 2;
  }
  const lqdg::RigConfig& cfg = flight->file.config;
  const lqdg::LoopSetup<double>& setup = flight->loop;

  lqdg::host::CommandReaderOptions c;
  c.url = o.lcm_url;
  c.verifier.insecure = o.insecure;
  if (!o.insecure) {
    auto keys = lqdg::host::load_key_file(o.key_file);
    if (!keys) {
      std::cerr << "lqdg-command-rig: " << keys.message() << "\n";
      return 2;
    }
    c.verifier.keys = std::move(*keys);
    c.counter_file = o.counter_file;
  }
  c.verifier.time_window_s = cfg.commands.time_window_s;
  for (std::size_t a = 0; a < 3; ++a) {
    c.verifier.angle_limit_rad[a] = cfg.control.angle_limit_deg[a] * lqdg::kRadPerDeg;
  }
  c.verifier.start_wall_us = lqdg::host::wall_clock_us();
  c.max_rate_hz = cfg.commands.max_rate_hz;
  auto cmds = lqdg::host::LcmCommands::open(std::move(c));
  if (!cmds) {
    std::cerr << "lqdg-command-rig: " << cmds.message() << "\n";
    return cmds.message().rfind(lqdg::host::kBadCounterFile, 0) == 0 ? 2 : 3;
  }
  auto tel = lqdg::host::LcmTelemetry::open(o.lcm_url, lqdg::host::LcmTelemetry::kDefaultPrefix);
  if (!tel) {
    std::cerr << "lqdg-command-rig: " << tel.message() << "\n";
    return 3;
  }
  Decimate sink(**tel, o.telemetry_every);

  const std::uint64_t t0 = lqdg::host::monotonic_us();
  auto rig = std::make_unique<lqdg::sil::SimRig>(lqdg::sil::SimRigParams::from_config(cfg), t0);
  auto stack = std::make_unique<lqdg::FlightStack<double>>(
      setup, lqdg::dronecan::node_settings<double>(cfg), t0);
  const std::atomic<bool>& stop = lqdg::host::stop_on_signals();
  if (!o.ready.empty()) std::ofstream(o.ready) << "ready\n";
  std::fprintf(stderr, "lqdg-command-rig: ready on %s, %s commands, %.0f Hz\n", o.lcm_url.c_str(),
               o.insecure ? "INSECURE" : "authenticated", 1.0 / cfg.loop.period_s);

  lqdg::host::PeriodicTimer timer(setup.period_us);
  lqdg::OperatorCommand<double> cmd{};
  cmd.controller = cfg.control.controller;
  std::uint64_t prev = t0, last_heartbeat = 0, failsafe_at = 0, prev_step = t0;
  bool have_heartbeat = false, lost = false;
  int watch_zero = -1;  // steps left before the ESC commands after a failsafe are printed
  const auto secs = [t0](std::uint64_t us) { return static_cast<double>(us - t0) * 1e-6; };
  for (;;) {
    const std::uint64_t now = timer.wait();
    if (stop.load() || (o.duration > 0 && now - t0 >= static_cast<std::uint64_t>(o.duration * 1e6))) {
      break;
    }
    rig->set_time(now);
    rig->deliver_ahrs();
    rig->publish_escs();
    (void)(*cmds)->poll(cmd);
    stack->step(now, cmd, rig->stack_port(), &sink);
    const lqdg::LoopEvent& ev = stack->outputs().telemetry.event;
    (*cmds)->report(ev, stack->loop().state());
    if (cmd.heartbeat) {
      last_heartbeat = now;
      have_heartbeat = true;
    }
    cmd.request = lqdg::Request::none;
    if (ev.kind == lqdg::LoopEvent::Kind::transition) {
      std::fprintf(stderr, "lqdg-command-rig: %8.3f s  %s -> %s (%s)\n", secs(now),
                   lqdg::to_string(ev.from), lqdg::to_string(ev.to), lqdg::to_string(ev.reason));
      if (ev.reason == lqdg::Reason::operator_lost) {
        failsafe_at = now;
        lost = true;
        const double gap_ms = have_heartbeat ? static_cast<double>(now - last_heartbeat) * 1e-3 : -1;
        const double step_ms = static_cast<double>(now - prev_step) * 1e-3;
        const double timeout_ms = cfg.failsafe.operator_timeout_s * 1e3;
        std::fprintf(stderr,
                     "lqdg-command-rig: operator_lost: last heartbeat %.1f ms before the "
                     "failsafe (timeout %.1f ms, this step came %.1f ms after the previous): "
                     "%s\n",
                     gap_ms, timeout_ms, step_ms,
                     gap_ms > timeout_ms && gap_ms <= timeout_ms + step_ms + 1e-6
                         ? "within timeout + one period"
                         : "NOT within timeout + one period");
        watch_zero = 50;  // 0.1 s at 500 Hz
      }
    } else if (ev.kind == lqdg::LoopEvent::Kind::refusal) {
      std::fprintf(stderr, "lqdg-command-rig: %8.3f s  refused in %s: %s\n", secs(now),
                   lqdg::to_string(ev.from), lqdg::to_string(ev.reason));
    }
    prev_step = now;
    const lqdg::sil::Vec4 w = rig->receive_escs();
    if (watch_zero >= 0 && watch_zero-- == 0) {
      const auto& e = stack->outputs().esc_command;
      std::fprintf(stderr,
                   "lqdg-command-rig: ESC commands %.3f s after operator_lost: [%u, %u, %u, %u]; "
                   "rotor commands [%.1f, %.1f, %.1f, %.1f] rad/s\n",
                   static_cast<double>(now - failsafe_at) * 1e-6, e[0], e[1], e[2], e[3], w[0],
                   w[1], w[2], w[3]);
    }
    if (rig->held() && rig->rotors_at(0.9)) {
      rig->release();
      std::fprintf(stderr, "lqdg-command-rig: %8.3f s  rotors at hover speed, rig released\n",
                   secs(now));
    }
    const double dt = static_cast<double>(now - prev) * 1e-6;
    prev = now;
    rig->step_plant(std::min(dt, 0.02), w, lqdg::sil::Vec3{});
    (void)rig->sample_ahrs();
  }
  (*cmds)->stop();
  (*tel)->stop();
  const auto& t = stack->outputs().telemetry;
  std::printf(
      "{\"final_state\": \"%s\", \"steps\": %llu, \"overruns\": %llu, \"max_lateness_us\": %llu, "
      "\"operator_lost\": %s, \"final_angle_deg\": [%.3f, %.3f, %.3f], \"commands\": %s}\n",
      lqdg::to_string(t.state), static_cast<unsigned long long>(stack->counters().steps),
      static_cast<unsigned long long>(timer.overruns()),
      static_cast<unsigned long long>(timer.max_lateness_us()), lost ? "true" : "false",
      rig->state().euler[0] * lqdg::kDegPerRad, rig->state().euler[1] * lqdg::kDegPerRad,
      rig->state().euler[2] * lqdg::kDegPerRad,
      lqdg::host::counters_json((*cmds)->counters()).c_str());
  return 0;
}
