// lqdg-rig-sim: the simulated rig (sil/: nonlinear plant, AHRS model, four ESCs) as DroneCAN
// devices on a real SocketCAN interface, in real time, so that lqdg-fw — the real firmware
// binary — can fly it: hardware-in-the-loop without the hardware. The VM test bench runs the
// two against each other on vcan0 (tests/vm/guest_flight.sh); on a desktop with vcan:
//
//   ip link add dev vcan0 type vcan && ip link set vcan0 up
//   lqdg-rig-sim --can vcan0 --initial roll:10 &  lqdg-fw --can vcan0 --arm-after 1
//
// The rig (sil/sim_rig.hpp, the one lqdg-sil flies) is held at its initial attitude (the gimbal
// locked) until the ESCs have spun up, then released, as in lqdg-sil. At the end it prints a JSON summary on stdout.

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lqdg/base/units.hpp"
#include "lqdg/host/cli.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/text_format.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/socketcan.hpp"
#include "sil/scenario.hpp"
#include "sil/sim_rig.hpp"

namespace {

namespace dc = lqdg::dronecan;
using lqdg::sil::Vec3;
using lqdg::sil::Vec4;


struct Options {
  std::string config;
  std::string can = "vcan0";
  std::vector<std::string> initial;
  double duration = 10.0;
  double ahrs_stop = -1.0;
  double step_s = 0.001;
  std::string csv;
  double release_speed = 0.9;
  int rt_priority = 0;
};

using TxQueue = dc::TxQueue<256>;

/// Moves the frames on the rig's bus into the SocketCAN queue a transfer at a time (up to its
/// last frame, the tail byte's end bit): a transfer that does not fit is dropped whole.
void queue_transfers(lqdg::sil::SimBus::StackPort& port, TxQueue& txq) {
  std::array<dc::CanFrame, 13> transfer{};  // an AHRS Solution with every covariance
  std::size_t n = 0;
  dc::CanFrame f{};
  std::uint64_t t_us = 0;
  while (port.receive(f, t_us)) {
    if (n < transfer.size()) transfer[n++] = f;
    if (f.len > 0 && (f.data[f.len - 1U] & dc::tail::kEnd) != 0) {
      (void)txq.push(std::span<const dc::CanFrame>(transfer.data(), n));
      n = 0;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  namespace cli = lqdg::host::cli;
  CLI::App app{"The simulated 3-DoF rig as DroneCAN devices (an AHRS, four ESCs) on a SocketCAN "
               "interface, in real time, for lqdg-fw to fly.",
               "lqdg-rig-sim"};
  app.footer("Exit status: 0 if the rig was released (the firmware armed and spun the rotors "
             "up); 1 if it\nnever was; 2 for a bad command line or configuration; 3 if the CAN "
             "interface cannot be opened.\nA JSON summary goes to stdout at the end.");
  app.add_option("--config", o.config,
                 std::string("rig configuration (TOML); default ") +
                     lqdg::host::default_config_path());
  app.add_option("--can", o.can, "SocketCAN interface")->capture_default_str();
  app.add_option("--initial", o.initial,
                 "initial attitude AXIS:DEG, e.g. roll:10 pitch:-5 (each axis once; |roll|, "
                 "|pitch| <= 60, |yaw| <= 180)");
  app.add_option("--duration", o.duration, "seconds to run, from the start")
      ->check(cli::number(0.0, 86400.0, "s", cli::Ends::open_low))
      ->capture_default_str();
  app.add_option("--ahrs-stop", o.ahrs_stop,
                 "the AHRS falls silent this many seconds after the release (failsafe test; "
                 "default: never)")
      ->check(cli::number(0.0, 86400.0, "s"));
  app.add_option("--step", o.step_s, "simulation step (real time)")
      ->check(cli::number(0.0002, 0.01, "s"))
      ->capture_default_str();
  app.add_option("--csv", o.csv, "write t, angles, rotor speeds every 10 ms to this file");
  app.add_option("--rt-priority", o.rt_priority, "SCHED_FIFO priority (0: normal scheduling)")
      ->check(cli::integer(0, 99))
      ->capture_default_str();
  if (const auto rc = cli::parse(app, argc, argv)) return *rc;

  const lqdg::host::Result<lqdg::host::ConfigFile> cfg = lqdg::host::load_config(o.config);
  if (!cfg) {
    std::cerr << "lqdg-rig-sim: " << cfg.message() << "\n";
    return 2;
  }
  lqdg::sil::Scenario initial{};  // only its initial attitude: lqdg-sil's --initial syntax
  if (const auto r = lqdg::sil::parse_initials(o.initial, initial); !r) {
    std::cerr << "lqdg-rig-sim: " << r.message() << "\n";
    return 2;
  }
  if (const lqdg::sil::ScenarioCheck c = lqdg::sil::check_scenario(initial); !c.ok()) {
    std::cerr << "lqdg-rig-sim: --initial: " << c.reason << "\n";
    return 2;
  }
  // The devices (SimRig), on an in-memory bus whose "stack side" is bridged to SocketCAN.
  lqdg::sil::SimRigParams rig_params = lqdg::sil::SimRigParams::from_config(cfg->config);
  rig_params.initial = lqdg::sil::state_from_deg(initial.initial_deg);
  const auto fw_node = static_cast<std::uint8_t>(cfg->config.can.node_id);

  // What the devices hear: RawCommand from the controller, and GetNodeInfo/NodeStatus are
  // not needed.
  dc::IdFilters filters{};
  filters.add(dc::message_filter(dc::RawCommand::kType, fw_node));
  lqdg::host::SocketCanOptions so;
  so.interface = o.can;
  lqdg::host::SocketCan can(so, filters);
  if (const lqdg::host::Result<void> opened = can.open(); !opened) {
    std::cerr << "lqdg-rig-sim: " << opened.message() << "\n";
    return 3;
  }
  const std::atomic<bool>& stop = lqdg::host::stop_on_signals();
  for (const std::string& w : lqdg::host::apply_realtime(lqdg::host::RtOptions{o.rt_priority, -1, false})) {
    std::fprintf(stderr, "lqdg-rig-sim: warning: %s\n", w.c_str());
  }

  std::ofstream csv;
  if (!o.csv.empty()) {
    csv.open(o.csv);
    csv << "t_s,released,roll_deg,pitch_deg,yaw_deg,w1,w2,w3,w4\n";
    if (!csv) {
      std::cerr << "lqdg-rig-sim: cannot write --csv " << lqdg::host::quoted_path(o.csv) << "\n";
      return 2;
    }
  }
  const auto step_us = static_cast<std::uint64_t>(std::llround(o.step_s * 1e6));
  TxQueue txq;
  lqdg::host::PeriodicTimer timer(step_us);
  const std::uint64_t t0 = lqdg::host::monotonic_us();
  // (on the heap: the bus rings are large)
  auto rig_ptr = std::make_unique<lqdg::sil::SimRig>(rig_params, t0);
  lqdg::sil::SimRig& rig = *rig_ptr;
  lqdg::sil::SimBus::StackPort& port = rig.stack_port();
  std::uint64_t prev = t0, next_row = t0;
  double max_abs_after_1s = 0.0;      // largest |roll|, |pitch| from 1 s after the release
  std::uint64_t zero_since_us = 0;    // first time all commands were zero after the AHRS stopped
  const double t_end = o.duration;
  std::uint64_t steps = 0;  // steps flown (the summary's "steps": overruns are out of these)
  while (!stop.load()) {
    const std::uint64_t now = timer.wait();
    const double t = rig.since_start_s(now);
    if (t >= t_end) break;
    ++steps;
    rig.set_time(now);
    dc::CanFrame f{};
    std::uint64_t rx_us = 0;
    while (can.receive(f, rx_us)) (void)port.send(f);
    const Vec4 w_cmd = rig.receive_escs();

    // The gimbal is released once every rotor is near hover speed (the arming ramp is done).
    if (rig.held() && rig.rotors_at(o.release_speed)) {
      rig.release();
      std::fprintf(stderr, "lqdg-rig-sim: %.3f s: rotors at hover speed, rig released\n", t);
    }
    const double dt = static_cast<double>(now - prev) * 1e-6;
    prev = now;
    rig.step_plant(std::min(dt, 0.02), w_cmd, Vec3{});
    const double since_release = rig.held() ? -1.0 : rig.flight_time_s(now);
    const bool ahrs_on = !(o.ahrs_stop >= 0.0 && since_release >= o.ahrs_stop);
    rig.set_ahrs_silent(!ahrs_on);
    (void)rig.sample_ahrs();
    rig.deliver_ahrs();
    queue_transfers(port, txq);  // the AHRS's Solutions, each queued whole or not at all
    rig.publish_escs();
    while (port.receive(f, rx_us)) (void)txq.push(std::span<const dc::CanFrame>(&f, 1));
    for (const dc::CanFrame* head = txq.front(); head != nullptr; head = txq.front()) {
      if (!can.send(*head)) break;
      txq.pop();
    }

    const Vec3& e = rig.state().euler;
    if (since_release >= 1.0 && (o.ahrs_stop < 0.0 || since_release < o.ahrs_stop)) {
      max_abs_after_1s = std::max({max_abs_after_1s, std::fabs(e[0]), std::fabs(e[1])});
    }
    if (!ahrs_on) {
      const bool zero = w_cmd[0] == 0.0 && w_cmd[1] == 0.0 && w_cmd[2] == 0.0 && w_cmd[3] == 0.0;
      if (zero && zero_since_us == 0) zero_since_us = now;
    }
    if (csv.is_open() && now >= next_row) {
      next_row = now + 10'000;
      const Vec4& w = rig.state().omega;
      csv << t << ',' << (rig.held() ? 0 : 1) << ',' << e[0] * lqdg::kDegPerRad << ','
          << e[1] * lqdg::kDegPerRad << ',' << e[2] * lqdg::kDegPerRad << ',' << w[0] << ','
          << w[1] << ',' << w[2] << ',' << w[3] << '\n';
    }
  }
  const bool released = !rig.held();
  const std::uint64_t release_us = rig.release_us();
  const Vec3& e = rig.state().euler;
  const double stop_t = o.ahrs_stop >= 0.0 && released
                            ? static_cast<double>(release_us - t0) * 1e-6 + o.ahrs_stop
                            : -1.0;
  std::printf(
      "{\"released\": %s, \"release_s\": %.3f, \"final_angle_deg\": [%.4f, %.4f, %.4f], "
      "\"max_tilt_after_1s_deg\": %.4f, \"esc_commands\": %llu, \"ahrs_stop_s\": %.3f, "
      "\"zero_commands_after_stop_s\": %.4f, \"steps\": %llu, \"overruns\": %llu, "
      "\"max_lateness_us\": %llu, \"can_aborted\": %llu}\n",
      released ? "true" : "false",
      released ? static_cast<double>(release_us - t0) * 1e-6 : -1.0, e[0] * lqdg::kDegPerRad, e[1] * lqdg::kDegPerRad,
      e[2] * lqdg::kDegPerRad, max_abs_after_1s * lqdg::kDegPerRad, static_cast<unsigned long long>(rig.escs().commands()),
      stop_t,
      zero_since_us != 0 && stop_t >= 0.0
          ? static_cast<double>(zero_since_us - t0) * 1e-6 - stop_t
          : -1.0,
      static_cast<unsigned long long>(steps), static_cast<unsigned long long>(timer.overruns()),
      static_cast<unsigned long long>(timer.max_lateness_us()),
      static_cast<unsigned long long>(can.tx_counters().transfers_aborted));
  return released ? 0 : 1;
}
