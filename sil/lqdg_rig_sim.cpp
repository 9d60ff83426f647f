// lqdg-rig-sim: the simulated rig (sil/: nonlinear plant, AHRS model, four ESCs) as DroneCAN
// devices on a real SocketCAN interface, in real time, so that lqdg-fw — the real firmware
// binary — can fly it: hardware-in-the-loop without the hardware. The VM test bench runs the
// two against each other on vcan0 (tests/vm/guest_flight.sh); on a desktop with vcan:
//
//   ip link add dev vcan0 type vcan && ip link set vcan0 up
//   lqdg-rig-sim --can vcan0 --initial roll:10 &  lqdg-fw --can vcan0 --arm-after 1
//
// The rig is held at its initial attitude (the gimbal locked) until the ESCs have spun up,
// then released, as in lqdg-sil. At the end it prints a JSON summary on stdout.
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lqdg/base/units.hpp"
#include "lqdg/host/config_toml.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/socketcan.hpp"
#include "sil/ahrs_model.hpp"
#include "sil/plant.hpp"
#include "sil/scenario.hpp"
#include "sil/sim_bus.hpp"
#include "sil/sim_escs.hpp"

namespace {

namespace dc = lqdg::dronecan;
using lqdg::sil::Vec3;
using lqdg::sil::Vec4;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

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

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"The simulated 3-DoF rig as DroneCAN devices (an AHRS, four ESCs) on a SocketCAN "
               "interface, in real time, for lqdg-fw to fly.",
               "lqdg-rig-sim"};
  app.add_option("--config", o.config, "rig configuration (default: config/rig.toml)");
  app.add_option("--can", o.can, "SocketCAN interface")->capture_default_str();
  app.add_option("--initial", o.initial, "initial attitude, e.g. roll:10 pitch:-5 (degrees)");
  app.add_option("--duration", o.duration, "seconds to run")->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--ahrs-stop", o.ahrs_stop,
                 "the AHRS falls silent this many seconds after the release (failsafe test)");
  app.add_option("--step", o.step_s, "simulation step in seconds (real time)")
      ->check(CLI::Range(0.0002, 0.01))
      ->capture_default_str();
  app.add_option("--csv", o.csv, "write t, angles, rotor speeds every 10 ms to this file");
  app.add_option("--rt-priority", o.rt_priority, "SCHED_FIFO priority (0: normal scheduling)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const lqdg::host::Result<lqdg::host::ConfigFile> cfg = lqdg::host::load_config(o.config);
  if (!cfg) {
    std::cerr << "lqdg-rig-sim: " << cfg.message() << "\n";
    return 2;
  }
  lqdg::sil::Scenario initial{};  // only its initial attitude: lqdg-sil's --initial syntax
  for (const std::string& a : o.initial) {
    if (const auto r = lqdg::sil::parse_initial(a, initial); !r) {
      std::cerr << "lqdg-rig-sim: " << r.message() << "\n";
      return 2;
    }
  }
  Vec3 init_euler{};
  for (std::size_t i = 0; i < 3; ++i) init_euler[i] = initial.initial_deg[i] * lqdg::kRadPerDeg;

  // The devices, on an in-memory bus whose "stack side" is bridged to SocketCAN.
  lqdg::sil::PlantParams pp = lqdg::sil::PlantParams::from_config(cfg->config);
  lqdg::sil::PlantState init{};
  init.euler = init_euler;
  lqdg::sil::Plant plant(pp, init);
  lqdg::sil::AhrsModel ahrs(lqdg::sil::AhrsModelParams{});
  lqdg::sil::EscParams ep{};
  ep.full_scale_rad_s = cfg->config.esc.full_scale_rpm * lqdg::kRadPerSPerRpm;
  for (std::size_t i = 0; i < 4; ++i) {
    if (cfg->config.can.esc_node_ids[i] != 0) {
      ep.node_id[i] = static_cast<std::uint8_t>(cfg->config.can.esc_node_ids[i]);
    }
  }
  lqdg::sil::SimEscs escs(ep);
  lqdg::sil::SimBus sim;
  lqdg::sil::SimBus::StackPort port = sim.stack_port();
  const auto ahrs_node = static_cast<std::uint8_t>(cfg->config.can.ahrs_node_id);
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
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  for (const std::string& w : lqdg::host::apply_realtime(lqdg::host::RtOptions{o.rt_priority, -1, false})) {
    std::fprintf(stderr, "lqdg-rig-sim: warning: %s\n", w.c_str());
  }

  std::ofstream csv;
  if (!o.csv.empty()) {
    csv.open(o.csv);
    csv << "t_s,released,roll_deg,pitch_deg,yaw_deg,w1,w2,w3,w4\n";
  }
  const auto step_us = static_cast<std::uint64_t>(std::llround(o.step_s * 1e6));
  const double omega_mean = pp.omega_mean();
  dc::TxQueue<256> txq;
  std::uint8_t ahrs_tid = 0;
  lqdg::host::PeriodicTimer timer(step_us);
  const std::uint64_t t0 = lqdg::host::monotonic_us();
  std::uint64_t prev = t0, next_row = t0;
  std::uint64_t release_us = 0;
  bool released = false;
  double max_abs_after_1s = 0.0;      // largest |roll|, |pitch| from 1 s after the release
  std::uint64_t zero_since_us = 0;    // first time all commands were zero after the AHRS stopped
  const double t_end = o.duration;
  while (!g_stop.load()) {
    const std::uint64_t now = timer.wait();
    const double t = static_cast<double>(now - t0) * 1e-6;
    if (t >= t_end) break;
    sim.set_time(now);
    dc::CanFrame f{};
    std::uint64_t rx_us = 0;
    while (can.receive(f, rx_us)) (void)port.send(f);
    escs.receive(sim);
    const Vec4 w_cmd = escs.omega_command(now);

    // The gimbal is released once every rotor is near hover speed (the arming ramp is done).
    if (!released) {
      bool spun_up = true;
      for (double w : plant.state().omega) spun_up = spun_up && w >= o.release_speed * omega_mean;
      if (spun_up) {
        released = true;
        release_us = now;
        std::fprintf(stderr, "lqdg-rig-sim: %.3f s: rotors at hover speed, rig released\n", t);
      }
    }
    const double dt = static_cast<double>(now - prev) * 1e-6;
    prev = now;
    plant.step(std::min(dt, 0.02), w_cmd, Vec3{});
    if (!released) {
      lqdg::sil::PlantState s = plant.state();
      s.euler = init.euler;
      s.rate = Vec3{};
      plant.set_state(s);
    }
    const double since_release = released ? static_cast<double>(now - release_us) * 1e-6 : -1.0;
    const bool ahrs_on = !(o.ahrs_stop >= 0.0 && since_release >= o.ahrs_stop);
    (void)ahrs.sample(t, plant.state());
    dc::AhrsSolution m{};
    while (ahrs.pop(t, m)) {
      if (!ahrs_on) continue;
      std::array<dc::CanFrame, 13> frames{};
      const std::size_t n = lqdg::sil::solution_frames(m, ahrs_node, ahrs_tid, frames);
      (void)txq.push(std::span<const dc::CanFrame>(frames.data(), n));
    }
    escs.publish(sim, now, plant.state().omega);
    while (port.receive(f, rx_us)) (void)txq.push(std::span<const dc::CanFrame>(&f, 1));
    for (const dc::CanFrame* head = txq.front(); head != nullptr; head = txq.front()) {
      if (!can.send(*head)) break;
      txq.pop();
    }

    const Vec3& e = plant.state().euler;
    if (since_release >= 1.0 && (o.ahrs_stop < 0.0 || since_release < o.ahrs_stop)) {
      max_abs_after_1s = std::max({max_abs_after_1s, std::fabs(e[0]), std::fabs(e[1])});
    }
    if (!ahrs_on) {
      const bool zero = w_cmd[0] == 0.0 && w_cmd[1] == 0.0 && w_cmd[2] == 0.0 && w_cmd[3] == 0.0;
      if (zero && zero_since_us == 0) zero_since_us = now;
    }
    if (csv.is_open() && now >= next_row) {
      next_row = now + 10'000;
      const Vec4& w = plant.state().omega;
      csv << t << ',' << (released ? 1 : 0) << ',' << e[0] * lqdg::kDegPerRad << ',' << e[1] * lqdg::kDegPerRad << ','
          << e[2] * lqdg::kDegPerRad << ',' << w[0] << ',' << w[1] << ',' << w[2] << ',' << w[3] << '\n';
    }
  }
  const Vec3& e = plant.state().euler;
  const double stop_t = o.ahrs_stop >= 0.0 && released
                            ? static_cast<double>(release_us - t0) * 1e-6 + o.ahrs_stop
                            : -1.0;
  std::printf(
      "{\"released\": %s, \"release_s\": %.3f, \"final_angle_deg\": [%.4f, %.4f, %.4f], "
      "\"max_tilt_after_1s_deg\": %.4f, \"esc_commands\": %llu, \"ahrs_stop_s\": %.3f, "
      "\"zero_commands_after_stop_s\": %.4f, \"overruns\": %llu, \"can_aborted\": %llu}\n",
      released ? "true" : "false",
      released ? static_cast<double>(release_us - t0) * 1e-6 : -1.0, e[0] * lqdg::kDegPerRad, e[1] * lqdg::kDegPerRad,
      e[2] * lqdg::kDegPerRad, max_abs_after_1s * lqdg::kDegPerRad, static_cast<unsigned long long>(escs.commands()),
      stop_t,
      zero_since_us != 0 && stop_t >= 0.0
          ? static_cast<double>(zero_since_us - t0) * 1e-6 - stop_t
          : -1.0,
      static_cast<unsigned long long>(timer.overruns()),
      static_cast<unsigned long long>(can.tx_counters().transfers_aborted));
  return released ? 0 : 1;
}
