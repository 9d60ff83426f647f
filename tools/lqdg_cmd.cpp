// lqdg-cmd: the operator's tool for lqdg-fw over LCM (lcm/command_t.lcm on LQDG_COMMAND, the
// answers on LQDG_COMMAND_ACK; src/operator_link.cpp does the work, docs/security.md says why).
//
//   lqdg-cmd keygen                       a key in ~/.config/lqdg/command.key
//   lqdg-cmd hold --arm                   heartbeats (the operator watchdog), arm; Ctrl-C disarms
//   lqdg-cmd hold --arm --excite roll:chirp:2:0.1-1.5@1:30   an identification flight
//   lqdg-cmd setpoint roll:5 pitch:-3     (degrees; axes not named are 0)
//   lqdg-cmd controller lqr | disarm | reset | console
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/host/cli.hpp"
#include "lqdg/host/command_auth.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/excitation.hpp"
#include "lqdg/host/install_paths.hpp"
#include "lqdg/host/operator_link.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/text_format.hpp"

namespace {

using lqdg::host::safe_quote;
namespace cli = lqdg::host::cli;

constexpr const char* kFooter =
    "Exit status: 0 accepted (keygen: done; --no-wait: sent), 1 refused (the reason is\n"
    "printed), 2 a bad option, setpoint, key file or state file, 3 no answer within --timeout\n"
    "or LCM unusable.\n"
    "Keys: lqdg-cmd keygen writes ~/.config/lqdg/command.key (mode 600); the board's\n"
    "lqdg-fw reads the same key from /etc/lqdg/command.key (docs/security.md). Arming needs a\n"
    "running `lqdg-cmd hold` (or console): lqdg-fw fails safe when the heartbeats stop.";

/// roll:DEG pitch:DEG yaw:DEG, each axis at most once, finite numbers (degrees).
bool parse_setpoints(const std::vector<std::string>& args, double out[3], std::string& error) {
  bool seen[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) out[i] = 0.0;
  for (const std::string& a : args) {
    const std::size_t colon = a.find(':');
    int axis = -1;
    for (int i = 0; colon != std::string::npos && i < 3; ++i) {
      if (a.compare(0, colon, lqdg::kAxisNames[static_cast<std::size_t>(i)]) == 0) axis = i;
    }
    if (axis < 0) {
      error = "setpoint " + safe_quote(a) + ": expected roll:DEG, pitch:DEG or yaw:DEG";
      return false;
    }
    if (seen[axis]) {
      error = "setpoint " + safe_quote(a) + ": " + lqdg::kAxisNames[static_cast<std::size_t>(axis)] +
              " is given twice";
      return false;
    }
    seen[axis] = true;
    const std::string v = a.substr(colon + 1);
    // As lqdg::host::cli::number(): the whole text a decimal number, no space, no hex, finite.
    double deg = 0.0;
    const char* end = v.data() + v.size();
    const auto r = std::from_chars(v.data(), end, deg);
    if (v.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(deg)) {
      error = "setpoint " + safe_quote(a) + ": " + safe_quote(v) +
              " is not a finite number of degrees (expected roll:DEG, pitch:DEG or yaw:DEG)";
      return false;
    }
    out[axis] = deg * lqdg::kRadPerDeg;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "The operator's tool for lqdg-fw: authenticated commands over LCM (LQDG_COMMAND), each\n"
      "answered by the firmware (LQDG_COMMAND_ACK); lqdg-cmd waits for the answer and prints it.",
      "lqdg-cmd"};
  app.footer(kFooter);
  lqdg::host::OperatorOptions o;
  double timeout = 1.0, resend = 0.25;
  bool no_wait = false;
  std::uint32_t key_id = 0, sender = 0;
  app.add_option("--lcm-url", o.url, "LCM URL (lqdg-fw's --lcm-url)")->capture_default_str();
  app.add_option("--prefix", o.prefix, "channel prefix (lqdg-fw's)")->capture_default_str();
  app.add_option("--key-file", o.key_file,
                 "the key (default $XDG_CONFIG_HOME/lqdg/command.key, else "
                 "~/.config/lqdg/command.key); must not be readable by others");
  app.add_option("--key-id", key_id, "which key of the file (default: its first)")
      ->check(cli::integer(1, 0x7fffffff));
  app.add_flag("--insecure", o.insecure,
               "no key, no MAC: only for lqdg-fw --insecure-commands (the SIL, tests)");
  app.add_option("--sender", sender,
                 "sender id (default: this user's, kept in the state directory)")
      ->check(cli::integer(1, 0x7fffffff));
  app.add_option("--state-dir", o.state_dir,
                 "where the sender's counter is kept (default $XDG_STATE_HOME/lqdg, else "
                 "~/.local/state/lqdg)");
  app.add_option("--timeout", timeout, "how long to wait for the answer")
      ->check(cli::number(0.05, 60.0, "s"))
      ->capture_default_str();
  app.add_option("--resend", resend,
                 "resend every this often until answered (0: never): the same datagram (a copy "
                 "is refused as a replay, never obeyed twice), a disarm as a new disarm")
      ->check(cli::number(0.0, 10.0, "s"))
      ->capture_default_str();
  app.add_flag("--no-wait", no_wait, "send once and exit 0 without waiting for the answer");
  app.require_subcommand(1);

  app.add_subcommand("arm", "arm: refused with the reason unless the AHRS and the ESCs are "
                            "healthy, the rig is at rest and a `hold` is running");
  app.add_subcommand("disarm", "disarm: rotors stop (in FAILSAFE they are stopped already)");
  app.add_subcommand("reset", "leave a latched FAILSAFE (the rig must be at rest)");
  app.add_subcommand("heartbeat", "one heartbeat (what `hold` sends 10 times a second)");
  auto* sp = app.add_subcommand("setpoint", "attitude setpoint in degrees, e.g. roll:5 pitch:-3 "
                                            "(axes not named are 0; beyond the firmware's "
                                            "control.angle_limit_deg it is refused)");
  std::vector<std::string> sp_args;
  sp->add_option("axis:deg", sp_args, "roll:DEG, pitch:DEG, yaw:DEG")->required();
  auto* ctl = app.add_subcommand("controller", "switch controller (bumpless)");
  std::string ctl_name;
  ctl->add_option("name", ctl_name, "lqdg, lqir, lqr or none")->required();

  lqdg::host::HoldOptions hold_o;
  auto* hold = app.add_subcommand(
      "hold", "send heartbeats (the operator watchdog) until Ctrl-C or --duration, then disarm");
  hold->add_option("--rate", hold_o.rate_hz, "heartbeats per second")
      ->check(cli::number(1.0, 100.0, "Hz"))
      ->capture_default_str();
  hold->add_flag("--arm", hold_o.arm, "arm once the first heartbeats are answered");
  hold->add_option("--duration", hold_o.duration_s, "stop (and disarm) after this long (0: "
                                                    "until Ctrl-C)")
      ->check(cli::number(0.0, 86400.0, "s"))
      ->capture_default_str();
  hold->add_option("--status-period", hold_o.status_period_s,
                   "time between status lines (0: none)")
      ->check(cli::number(0.0, 3600.0, "s"))
      ->capture_default_str();
  std::vector<std::string> excite_args;
  std::string excite_config = lqdg::host::default_config_path();
  auto* excite_opt = hold->add_option(
      "--excite", excite_args,
      "identification excitation on one axis' setpoint, from the first answer that reports "
      "ARMED (docs/identification.md): AXIS:chirp:AMP_DEG:F0-F1@T[:DURATION] or "
      "AXIS:prbs:AMP_DEG:BIT_S@T[:DURATION], e.g. roll:chirp:2:0.1-1.5@1:30; repeatable, one per "
      "axis; AMP in (0, 10] deg and within the --config's slew and angle limits. Every "
      "heartbeat then carries the setpoint (--rate 50 unless given)");
  hold->add_option("--config", excite_config,
                   "with --excite: the rig config the excitation is checked against (the "
                   "board's; default " + excite_config + ")")
      ->needs(excite_opt);
  std::int64_t excite_seed = 1;
  hold->add_option("--excite-seed", excite_seed, "with --excite: the PRBS bits' seed")
      ->check(CLI::Range(std::int64_t{0}, std::numeric_limits<std::int64_t>::max()))
      ->needs(excite_opt);

  lqdg::host::ConsoleOptions console_o;
  auto* console = app.add_subcommand(
      "console", std::string("interactive: heartbeats, keys and a live status line; ") +
                     lqdg::host::console_keys_help());
  console->add_option("--rate", console_o.rate_hz, "heartbeats per second")
      ->check(cli::number(1.0, 100.0, "Hz"))
      ->capture_default_str();
  console->add_option("--step", console_o.step_deg, "setpoint change per key press (yaw 5x)")
      ->check(cli::number(0.1, 10.0, "deg"))
      ->capture_default_str();

  lqdg::host::KeygenOptions kg;
  std::string mode = "600";
  auto* keygen = app.add_subcommand(
      "keygen", "write a new key file (never over an existing one without --force)");
  keygen->add_option("--out", kg.path,
                     "the file (default: the --key-file default, ~/.config/lqdg/command.key)");
  keygen->add_option("--key-id", kg.key_id, "the key's id (default: random)")
      ->check(cli::integer(1, 0x7fffffff));
  keygen->add_option("--group", kg.group, "give the file to this group (the firmware's)");
  keygen->add_option("--mode", mode, "600 or 640")->check(CLI::IsMember({"600", "640", "0600", "0640"}))
      ->capture_default_str();
  keygen->add_flag("--if-missing", kg.if_missing, "keep an existing file (exit 0): for a postinst");
  keygen->add_flag("--force", kg.force, "replace an existing file");
  // --help and --version print and exit 0 (kExitAccepted); every bad option is exit status 2
  // (kExitUsage, the same as cli::kExitUsage).
  static_assert(lqdg::host::kExitUsage == cli::kExitUsage && lqdg::host::kExitAccepted == 0);
  if (const auto rc = cli::parse(app, argc, argv)) return *rc;

  if (keygen->parsed()) {
    if (kg.path.empty()) kg.path = lqdg::host::default_operator_key_path();
    kg.mode = (mode == "640" || mode == "0640") ? 0640U : 0600U;
    const lqdg::host::Result<lqdg::host::KeygenResult> r = lqdg::host::keygen(kg);
    if (!r) {
      std::cerr << "lqdg-cmd: " << r.message() << "\n";
      return lqdg::host::kExitUsage;
    }
    std::string ids;
    for (std::uint32_t id : r->ids) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    std::cerr << "lqdg-cmd: " << kg.path << (r->created ? ": new key " : ": exists, kept; key ")
              << ids << "\n";
    return lqdg::host::kExitAccepted;
  }

  o.key_id = key_id;
  o.sender = sender;
  o.telemetry = console->parsed();
  lqdg::host::CommandFields f;
  if (app.got_subcommand("arm")) f.request = static_cast<std::int8_t>(lqdg::Request::arm);
  if (app.got_subcommand("disarm")) f.request = static_cast<std::int8_t>(lqdg::Request::disarm);
  if (app.got_subcommand("reset")) f.request = static_cast<std::int8_t>(lqdg::Request::reset);
  if (sp->parsed()) {
    std::string error;
    if (!parse_setpoints(sp_args, f.setpoint.data(), error)) {
      std::cerr << "lqdg-cmd: " << error << "\n";
      return lqdg::host::kExitUsage;
    }
    f.set_setpoint = 1;
  }
  if (ctl->parsed()) {
    lqdg::ControllerKind k{};
    if (!lqdg::controller_from_name(ctl_name.data(), ctl_name.size(), k)) {
      std::cerr << "lqdg-cmd: controller " << safe_quote(ctl_name)
                << ": expected lqdg, lqir, lqr or none\n";
      return lqdg::host::kExitUsage;
    }
    f.controller = static_cast<std::int8_t>(k);
  }

  if (hold->parsed() && !excite_args.empty()) {
    if (hold->get_option("--rate")->count() == 0) hold_o.rate_hz = 50.0;
    const auto cfg = lqdg::host::load_config_file(excite_config);
    if (!cfg) {
      std::cerr << "lqdg-cmd: --config: " << cfg.message() << "\n";
      return lqdg::host::kExitUsage;
    }
    for (const std::string& a : excite_args) {
      const auto e = lqdg::host::parse_excitation(a, "--excite");
      if (!e) {
        std::cerr << "lqdg-cmd: " << e.message() << "\n";
        return lqdg::host::kExitUsage;
      }
      lqdg::host::ExcitationCheck c = lqdg::host::check_excitation(*e, 1e300);
      if (c.ok()) c = lqdg::host::check_excitation_flight(*e, 0.0, *cfg);
      for (const lqdg::host::Excitation& x : hold_o.excite) {
        if (c.ok() && x.axis == e->axis) c = {"axis", "a second excitation on this axis"};
      }
      const bool chirp = e->kind == lqdg::host::ExcitationKind::chirp;
      if (c.ok() && chirp && 20.0 * e->f1_hz > hold_o.rate_hz) {
        c = {"f1_hz", lqdg::host::format("a %g Hz chirp needs at least %g setpoints per second "
                                         "(--rate %g)", e->f1_hz, 20.0 * e->f1_hz, hold_o.rate_hz)};
      }
      if (c.ok() && !chirp && e->bit_s * hold_o.rate_hz < 2.0) {
        c = {"bit_s", lqdg::host::format("%g s bits need at least %g setpoints per second "
                                         "(--rate %g)", e->bit_s, 2.0 / e->bit_s, hold_o.rate_hz)};
      }
      if (!c.ok()) {
        std::cerr << "lqdg-cmd: --excite " << safe_quote(a) << ": " << c.key << ": " << c.reason
                  << "\n";
        return lqdg::host::kExitUsage;
      }
      hold_o.excite.push_back(*e);
    }
    hold_o.excite_seed = static_cast<std::uint64_t>(excite_seed);
  }
  auto link = lqdg::host::OperatorLink::open(o);
  if (!link) {
    std::cerr << "lqdg-cmd: " << link.message() << "\n";
    // LCM's own failures (telemetry_lcm.cpp, operator_link.cpp) start so; a key file's
    // messages start with its path, whatever that path is (a file named "LCM..." too).
    const bool lcm = link.message().rfind("LCM URL", 0) == 0 ||
                     link.message().rfind("LCM cannot", 0) == 0;
    return lcm ? lqdg::host::kExitNoAnswer : lqdg::host::kExitUsage;
  }
  if (o.insecure) {
    std::cerr << "lqdg-cmd: warning: --insecure: unauthenticated, only a firmware started with "
                 "--insecure-commands obeys it\n";
  }
  const std::atomic<bool>& stop = lqdg::host::stop_on_signals();
  if (hold->parsed()) {
    hold_o.timeout_s = timeout;
    return lqdg::host::run_hold(**link, hold_o, stop, stderr);
  }
  if (console->parsed()) {
    console_o.timeout_s = timeout;
    return lqdg::host::run_console(**link, console_o, stop, STDIN_FILENO, stderr);
  }
  if (no_wait) {
    const lqdg::host::Result<std::uint64_t> c = (*link)->send(f);
    if (!c) {
      std::cerr << "lqdg-cmd: " << c.message() << "\n";
      return lqdg::host::kExitNoAnswer;
    }
    return lqdg::host::kExitAccepted;
  }
  const lqdg::host::Result<lqdg::host::Answer> a = (*link)->request(f, timeout, resend);
  if (!a) {
    std::cerr << "lqdg-cmd: " << a.message() << "\n";
    return lqdg::host::kExitNoAnswer;
  }
  std::string text = lqdg::host::answer_text(*a);
  if (a->received && !a->accepted && a->outcome ==
      lqdg::host::loop_outcome(lqdg::Reason::operator_lost)) {
    text += " -- start `lqdg-cmd hold` first (or use `lqdg-cmd hold --arm`)";
  }
  if (!a->received) text += lqdg::host::format(" within %g s", timeout);
  std::cerr << "lqdg-cmd: " << text << "\n";
  if ((*link)->unauthenticated_accepts() > 0) {
    std::cerr << "lqdg-cmd: warning: ignored " << (*link)->unauthenticated_accepts()
              << " unauthenticated \"accepted\" answer(s): someone else answers on "
              << o.prefix << "COMMAND_ACK\n";
  }
  return lqdg::host::answer_exit(*a);
}
