// lqdg-fw: the rig's flight controller on its embedded Linux board (see --help and
// docs/firmware.md). The flight stack runs in a SCHED_FIFO thread (runner.hpp: Firmware) on
// SocketCAN, with telemetry and operator commands over LCM; this main thread parses the flags,
// loads the configuration and designs the gains, starts the loop thread and only prints
// (console.hpp) until it ends on SIGINT, SIGTERM or --duration.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "firmware/console.hpp"
#include "firmware/runner.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/host/cli.hpp"
#include "lqdg/host/command_auth.hpp"
#include "lqdg/host/flight_setup.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/text_format.hpp"
#include "lqdg/host/telemetry_lcm.hpp"

namespace {

constexpr const char* kDescription =
    "The rig's flight controller: the lqdg flight stack (DroneCAN node and LQIR-DG / LQIR / LQR\n"
    "attitude loop) at the configured period on a SocketCAN interface, with telemetry on LCM\n"
    "(lcm-spy, lcm-logger) and authenticated operator commands from LCM (lqdg-cmd hold|arm|\n"
    "disarm|reset|setpoint|controller, each answered on LQDG_COMMAND_ACK). It starts DISARMED;\n"
    "SIGINT or SIGTERM disarms, sends zero ESC commands and exits with a JSON summary on stdout.";

constexpr const char* kFooter =
    "Commands (docs/security.md): only with a MAC under a key of --key-file, a counter above\n"
    "the last one accepted from that sender (kept in --counter-file across restarts) and a\n"
    "time within commands.time_window_s; the rest is refused, counted and answered. Without a\n"
    "key every command is refused. While armed, a heartbeat (lqdg-cmd hold) must arrive every\n"
    "failsafe.operator_timeout_s or the rig fails safe (operator_lost).\n"
    "Exit status: 0 stopped on a signal or --duration, 2 a bad option, configuration, key file\n"
    "or counter file, 3 LCM, the counter file or the CAN interface unusable.";

}  // namespace

int main(int argc, char** argv) {
  namespace cli = lqdg::host::cli;
  lqdg::firmware::Options o;
  CLI::App app{kDescription, "lqdg-fw"};
  app.footer("Exit status: 0 after SIGINT, SIGTERM or --duration (the rig disarmed, the JSON "
             "summary printed);\n2 for a bad command line, configuration or design; 3 if the "
             "CAN interface or LCM cannot be opened.");
  app.add_option("--config", o.config, "rig configuration (default: the shipped config/rig.toml)");
  app.add_option("--can", o.can, "SocketCAN interface to the ESCs and the AHRS")
      ->capture_default_str();
  app.add_option("--lcm-url", o.lcm_url, "LCM URL for telemetry and commands")
      ->capture_default_str();
  app.add_flag("--no-lcm", o.no_lcm, "no telemetry, no commands (then only --arm-after arms)");
  app.add_option("--controller", o.controller,
                 "controller at start: lqdg, lqir, lqr or none (default: control.controller)");
  app.add_option("--rt-priority", o.rt_priority, "SCHED_FIFO priority of the loop, 0 = none")
      ->check(cli::integer(0, 99))
      ->capture_default_str();
  app.add_option("--cpu", o.cpu, "pin the loop thread to this CPU (-1: any)")
      ->check(cli::integer(-1, 1023))
      ->capture_default_str();
  app.add_flag("--no-mlock", o.no_mlock, "do not lock memory (mlockall)");
  app.add_option("--duration", o.duration, "stop after this many seconds (0: run until SIGINT)")
      ->check(cli::number(0.0, 1e7, "s"));
  app.add_option("--arm-after", o.arm_after,
                 "arm this many seconds after start, retrying until armed (bench tests; "
                 "normally arm with `lqdg-cmd arm`; default: never)")
      ->check(cli::number(0.0, 1e7, "s"));
  app.add_option("--status-period", o.status_period, "seconds between status lines (0: none)")
      ->check(cli::number(0.0, 3600.0, "s"))
      ->capture_default_str();
  app.add_option("--telemetry-every", o.telemetry_every,
                 "publish every N-th step's telemetry record (steps with a loop event always)")
      ->check(cli::integer(1, 1000))
      ->capture_default_str();
  app.add_option("--tx-retry-budget-us", o.tx_budget_us,
                 "how long the bus may refuse frames before a transfer is aborted")
      ->check(cli::integer(0, 10'000'000, "us"))
      ->capture_default_str();
  auto* key_opt = app.add_option("--key-file", o.key_file,
                                 "operator command keys (lqdg-cmd keygen); mode 640 or 600, "
                                 "never readable by others. Missing at the default path: every "
                                 "command is refused")
                      ->capture_default_str();
  app.add_option("--counter-file", o.counter_file,
                 "the last command counter accepted per sender, kept across restarts (written "
                 "at most once a second by its own thread)")
      ->capture_default_str();
  app.add_flag("--insecure-commands", o.insecure_commands,
               "accept commands without a MAC (the SIL and tests on a private network only; "
               "warned at start and once a second)")
      ->excludes(key_opt);
  app.footer(kFooter);
  app.set_version_flag("--version", "lqdg-fw " LQDG_VERSION);
  if (const auto rc = cli::parse(app, argc, argv)) return *rc;

  const lqdg::host::Result<lqdg::host::FlightSetup> flight = lqdg::host::load_flight_setup(o.config);
  if (!flight) {
    std::cerr << "lqdg-fw: " << flight.message() << "\n";
    return 2;
  }
  const lqdg::host::ConfigFile* cfg = &flight->file;
  const lqdg::LoopSetup<double>& setup = flight->loop;
  for (const std::string& w : flight->warnings) std::cerr << "lqdg-fw: warning: " << w << "\n";
  lqdg::ControllerKind controller = cfg->config.control.controller;
  if (!o.controller.empty()) {
    if (!lqdg::controller_from_name(o.controller.data(), o.controller.size(), controller)) {
      std::cerr << "lqdg-fw: --controller " << lqdg::host::quoted_prefix(o.controller)
                << ": expected lqdg, lqir, lqr or none\n";
      return 2;
    }
  }

  // The command keys: an explicit --key-file must be usable; the default one may be missing
  // (then nothing is obeyed), but not unreadable, open to others or malformed.
  lqdg::firmware::CommandMode mode = lqdg::firmware::CommandMode::off;
  if (!o.no_lcm) {
    if (o.insecure_commands) {
      mode = lqdg::firmware::CommandMode::insecure;
    } else {
      std::error_code ec;
      if (key_opt->count() == 0 && !std::filesystem::exists(o.key_file, ec)) {
        mode = lqdg::firmware::CommandMode::no_key;
      } else {
        auto keys = lqdg::host::load_key_file(o.key_file);
        if (!keys) {
          std::cerr << "lqdg-fw: " << keys.message() << "\n";
          return 2;
        }
        o.keys = std::move(*keys);
        mode = lqdg::firmware::CommandMode::authenticated;
      }
    }
  }

  const auto insecure_warning = [] {
    std::fprintf(stderr,
                 "lqdg-fw: warning: --insecure-commands: operator commands are NOT "
                 "authenticated; anyone on the network can arm the rig\n");
  };
  switch (mode) {
    case lqdg::firmware::CommandMode::authenticated:
      std::fprintf(stderr, "lqdg-fw: commands: %zu key(s) from %s, counters in %s\n",
                   o.keys.size(), o.key_file.c_str(), o.counter_file.c_str());
      break;
    case lqdg::firmware::CommandMode::no_key:
      std::fprintf(stderr,
                   "lqdg-fw: warning: no command key at %s: every command is refused (no_key). "
                   "Make one: lqdg-cmd keygen --out %s --group <the firmware's group> --mode 640\n",
                   o.key_file.c_str(), o.key_file.c_str());
      break;
    case lqdg::firmware::CommandMode::insecure:
      insecure_warning();
      break;
    case lqdg::firmware::CommandMode::off:
      break;
  }
  if (o.arm_after >= 0.0) {
    std::fprintf(stderr,
                 "lqdg-fw: warning: --arm-after: the firmware arms itself and feeds its own "
                 "operator watchdog (bench tests only: no operator can be lost)\n");
  }

  auto fw = std::make_unique<lqdg::firmware::Firmware>(o, cfg->config, setup, lqdg::host::stop_on_signals());
  fw->set_controller(controller);
  if (const lqdg::host::Result<void> opened = fw->open(); !opened) {
    std::cerr << "lqdg-fw: " << opened.message() << "\n";
    // A counter file that is there but not one is a bad input (2); the rest is an unusable
    // resource (3).
    return opened.message().rfind(lqdg::host::kBadCounterFile, 0) == 0 ? 2 : 3;
  }

  std::fprintf(stderr, "lqdg-fw: %s, %s at %.0f Hz on %s, %s\n", cfg->path.c_str(),
               lqdg::to_string(controller), 1.0 / cfg->config.loop.period_s, o.can.c_str(),
               o.no_lcm ? "no LCM" : o.lcm_url.c_str());

  const std::uint64_t t0 = lqdg::host::monotonic_us();
  std::thread loop([&fw] { fw->run(); });
  bool warned = false;
  std::uint64_t next_status = t0;
  std::uint64_t next_insecure_warning = t0 + 1'000'000;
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
    lqdg::firmware::LogEvent e;
    while (fw->pop_event(e)) lqdg::firmware::print_event(e, t0);
    const std::uint64_t now = lqdg::host::monotonic_us();
    if (o.status_period > 0.0 && now >= next_status) {
      lqdg::firmware::print_status(fw->snapshot(), fw->command_counters(), mode);
      next_status = now + static_cast<std::uint64_t>(o.status_period * 1e6);
    }
    // Unauthenticated commands are said once a second, whatever the status period.
    if (mode == lqdg::firmware::CommandMode::insecure && now >= next_insecure_warning) {
      if (!(o.status_period > 0.0 && o.status_period <= 1.0)) insecure_warning();
      next_insecure_warning = now + 1'000'000;
    }
  }
  loop.join();
  lqdg::firmware::LogEvent e;
  while (fw->pop_event(e)) lqdg::firmware::print_event(e, t0);
  const lqdg::firmware::Snapshot s = fw->snapshot();
  lqdg::firmware::print_status(s, fw->command_counters(), mode);
  lqdg::firmware::print_summary(s, fw->command_counters(), mode, fw->telemetry_dropped());
  return 0;
}
