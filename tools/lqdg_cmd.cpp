// lqdg-cmd: operator commands for lqdg-fw over LCM (lcm/command_t.lcm on LQDG_COMMAND).
//
//   lqdg-cmd arm
//   lqdg-cmd disarm
//   lqdg-cmd setpoint roll:5 pitch:-3        (degrees; axes not named are 0)
//   lqdg-cmd controller lqr
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg_lcm/command_t.hpp"

namespace {

bool parse_setpoints(const std::vector<std::string>& args, double out[3], std::string& error) {
  const char* names[3] = {"roll", "pitch", "yaw"};
  for (int i = 0; i < 3; ++i) out[i] = 0.0;
  for (const std::string& a : args) {
    const std::size_t colon = a.find(':');
    bool ok = false;
    for (int i = 0; colon != std::string::npos && i < 3; ++i) {
      if (a.compare(0, colon, names[i]) != 0) continue;
      try {
        std::size_t used = 0;
        const double deg = std::stod(a.substr(colon + 1), &used);
        if (used != a.size() - colon - 1 || !std::isfinite(deg)) break;
        out[i] = deg * lqdg::kRadPerDeg;
        ok = true;
      } catch (const std::exception&) {
      }
    }
    if (!ok) {
      error = "setpoint '" + a + "': expected roll:DEG, pitch:DEG or yaw:DEG";
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Sends one operator command to lqdg-fw over LCM (channel LQDG_COMMAND).", "lqdg-cmd"};
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string prefix = "LQDG_";
  int repeat = 1;
  app.add_option("--lcm-url", url, "LCM URL (lqdg-fw's --lcm-url)")->capture_default_str();
  app.add_option("--prefix", prefix, "channel prefix")->capture_default_str();
  app.add_option("--repeat", repeat,
                 "send it this many times 20 ms apart (UDP may lose one; a repeated arm or "
                 "setpoint is harmless)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.require_subcommand(1);
  auto* arm = app.add_subcommand("arm", "arm (refused with the reason in LQDG_EVENT if unsafe)");
  auto* disarm = app.add_subcommand("disarm", "disarm: rotors stop");
  auto* sp = app.add_subcommand("setpoint", "attitude setpoint, e.g. roll:5 pitch:-3 (degrees)");
  std::vector<std::string> sp_args;
  sp->add_option("axis:deg", sp_args)->required();
  auto* ctl = app.add_subcommand("controller", "switch controller (bumpless)");
  std::string ctl_name;
  ctl->add_option("name", ctl_name, "lqdg, lqir, lqr or none")->required();
  CLI11_PARSE(app, argc, argv);

  lqdg_lcm::command_t m{};
  m.utime = std::chrono::duration_cast<std::chrono::microseconds>(
                std::chrono::system_clock::now().time_since_epoch())
                .count();
  m.controller = -1;
  if (arm->parsed()) m.request = 1;
  if (disarm->parsed()) m.request = 2;
  if (sp->parsed()) {
    std::string error;
    if (!parse_setpoints(sp_args, m.setpoint_rad, error)) {
      std::cerr << "lqdg-cmd: " << error << "\n";
      return 2;
    }
    m.set_setpoint = 1;
  }
  if (ctl->parsed()) {
    lqdg::ControllerKind k{};
    if (lqdg::controller_from_name(ctl_name.data(), ctl_name.size(), k)) {
      m.controller = static_cast<std::int8_t>(k);
    } else {
      std::cerr << "lqdg-cmd: controller '" << ctl_name << "': expected lqdg, lqir, lqr or none\n";
      return 2;
    }
  }
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::cerr << "lqdg-cmd: LCM cannot open '" << url << "'\n";
    return 3;
  }
  for (int i = 0; i < repeat; ++i) {
    if (lcm.publish(prefix + "COMMAND", &m) != 0) {
      std::cerr << "lqdg-cmd: publish failed\n";
      return 3;
    }
    if (i + 1 < repeat) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}
