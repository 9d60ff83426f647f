// One SIL flight: the flight stack (include/lqdg/flight/stack.hpp, the firmware's node + loop)
// against the simulated rig: nonlinear plant (plant.hpp), disturbance torques
// (disturbance.hpp), the AHRS model sending uavcan.equipment.ahrs.Solution (ahrs_model.hpp)
// and four ESCs on a simulated CAN bus (sim_escs.hpp, sim_bus.hpp).
//
// Timeline (docs/sil.md):
//   t < 0   pre-roll: the rig is held at the initial attitude (as an operator holds it); the
//           AHRS and the ESCs start talking, the operator arms 0.3 s in, and the loop ramps
//           the rotors to Ω_mean (failsafe.arming_ramp_s);
//   t = 0   release, at the step the loop reaches ARMED (its controllers start there, with
//           the reference at the measured attitude): the plant is free, recording starts;
//   t = T   end (scenario.duration_s).
// Within each control period the plant is integrated piecewise between events: AHRS
// measurements, AHRS deliveries (measurement + latency) and the next control step, with the
// rotor commands and the disturbance's mean over the piece held constant.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "lqdg/base/units.hpp"
#include "lqdg/dronecan/settings.hpp"
#include "lqdg/flight/stack.hpp"
#include "sil/ahrs_model.hpp"
#include "sil/disturbance.hpp"
#include "sil/plant.hpp"
#include "sil/scenario.hpp"
#include "sil/sim_bus.hpp"
#include "sil/sim_escs.hpp"

namespace lqdg::sil {

/// One recorded control step (t >= 0).
struct Row {
  double t = 0.0;
  Vec3 angle{}, rate{};            ///< true (rad, rad/s)
  Vec3 angle_meas{}, rate_meas{};  ///< what the loop used
  Vec3 setpoint{}, reference{}, integrator{};
  Vec3 torque_demand{}, torque{};  ///< controllers, allocated (N m)
  Vec4 omega_cmd{};                ///< the loop's rotor commands (rad/s)
  Vec4 omega{};                    ///< the plant's rotor speeds (rad/s)
  Vec3 disturbance{};              ///< N m, mean over the step
  std::uint8_t saturated = 0;      ///< bit a: axis a saturated (either direction)
  LoopState state = LoopState::disarmed;
};

struct RunResult {
  ControllerKind controller = ControllerKind::lqdg;
  bool ok = false;
  std::string failure;  ///< why it is not ok (did not arm, left ARMED, diverged)
  std::vector<Row> rows;
  FlightCounters counters{};
  std::uint64_t ahrs_accepted = 0, ahrs_rejected = 0;
  std::uint64_t bus_frames = 0;
  double sim_seconds = 0.0;   ///< simulated, pre-roll included
  double wall_seconds = 0.0;
};

/// Sinks the runner also feeds, for live telemetry (LCM); optional.
struct RunHooks {
  TelemetrySink<double>* telemetry = nullptr;
  /// Called once per recorded step with the row (e.g. to publish the ground truth).
  std::function<void(const Row&)> on_row;
  /// Called now and then with the fraction done (0..1).
  std::function<void(double)> progress;
  bool realtime = false;  ///< pace the simulation to the wall clock
};

inline DisturbanceSpec disturbance_spec(const Scenario& sc, double period_s) {
  DisturbanceSpec spec;
  std::uint64_t n = 0;
  for (const ScenarioDisturbance& d : sc.disturbances) {
    const auto axis = static_cast<Axis>(d.axis);
    switch (d.kind) {
      case DisturbanceKind::step:
        (void)spec.add(StepDisturbance{axis, d.value, d.t_s, d.duration_s});
        break;
      case DisturbanceKind::impulse:
        (void)spec.add(ImpulseDisturbance{axis, d.value, d.t_s, d.width_s});
        break;
      case DisturbanceKind::sine:
        (void)spec.add(
            SineDisturbance{axis, d.value, d.freq_hz, d.phase_deg * kRadPerDeg, d.t_s, d.duration_s});
        break;
      case DisturbanceKind::random: {
        RandomDisturbance r{};
        r.axis = axis;
        r.rms_nm = d.value;
        r.cutoff_hz = d.cutoff_hz;
        r.seed = sc.seed * 1000003ULL + (++n);
        r.sample_period_s = period_s;
        r.t0_s = d.t_s;
        r.duration_s = d.duration_s;
        (void)spec.add(r);
        break;
      }
    }
  }
  return spec;
}

/// Flies one controller through the scenario. `setup` must have valid gains.
inline RunResult run_scenario(const RigConfig& cfg, const LoopSetup<double>& setup,
                              const Scenario& sc, ControllerKind controller,
                              const RunHooks& hooks = {}) {
  RunResult res;
  res.controller = controller;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::uint64_t dt_us = static_cast<std::uint64_t>(std::llround(cfg.loop.period_s * 1e6));
  const double dt = static_cast<double>(dt_us) * 1e-6;

  // The clock: the loop's µs counter starts at `start_us`; t = 0 is the release, the step in
  // which the loop reaches ARMED (known only then: `origin_us`).
  const std::uint64_t start_us = 10'000'000;
  std::uint64_t origin_us = start_us;
  const std::uint64_t arm_step = static_cast<std::uint64_t>(std::llround(0.3 / dt));
  const std::uint64_t max_pre_steps =
      arm_step + setup.arming_steps + static_cast<std::uint64_t>(std::llround(1.0 / dt));
  const std::uint64_t flight_steps = static_cast<std::uint64_t>(std::llround(sc.duration_s / dt));
  auto t_of = [&](std::uint64_t us) {
    return (static_cast<double>(us) - static_cast<double>(origin_us)) * 1e-6;
  };
  // The AHRS model's own clock starts with the run (its grid and timestamps need t >= 0).
  auto ahrs_t = [&](std::uint64_t us) { return static_cast<double>(us - start_us) * 1e-6; };

  PlantParams pp = PlantParams::from_config(cfg);
  pp.rotor_tau_s = sc.plant.rotor_tau_s;
  pp.substeps = sc.plant.substeps;
  pp.viscous_nms_per_rad = sc.plant.viscous_nm_s;
  pp.coulomb_nm = sc.plant.coulomb_nm;
  PlantState init{};
  for (std::size_t a = 0; a < 3; ++a) {
    init.euler[a] = sc.initial_deg[a] * kRadPerDeg;
    init.rate[a] = sc.initial_rate_dps[a] * kRadPerDeg;
  }
  Plant plant(pp, init);

  AhrsModelParams ap{};
  ap.rate_hz = sc.sensor.rate_hz;
  ap.latency_s = sc.sensor.latency_s;
  for (std::size_t a = 0; a < 3; ++a) {
    ap.angle_noise_rad[a] = sc.sensor.angle_noise_deg * kRadPerDeg;
    ap.rate_noise_rad_s[a] = sc.sensor.rate_noise_dps * kRadPerDeg;
    ap.gyro_bias_rad_s[a] = sc.sensor.gyro_bias_dps[a] * kRadPerDeg;
  }
  ap.seed = sc.seed;
  AhrsModel ahrs(ap);
  const std::uint64_t ahrs_period_us =
      static_cast<std::uint64_t>(std::llround(1e6 / sc.sensor.rate_hz));
  const std::uint64_t latency_us =
      static_cast<std::uint64_t>(std::llround(sc.sensor.latency_s * 1e6));

  Disturbance dist(disturbance_spec(sc, dt));

  EscParams ep{};
  ep.full_scale_rad_s = cfg.esc.full_scale_rpm * kRadPerSPerRpm;
  for (std::size_t i = 0; i < 4; ++i) {
    if (cfg.can.esc_node_ids[i] != 0) ep.node_id[i] = static_cast<std::uint8_t>(cfg.can.esc_node_ids[i]);
  }
  SimEscs escs(ep);
  SimBus bus;
  SimBus::StackPort port = bus.stack_port();
  auto node_settings = dronecan::node_settings<double>(cfg);
  FlightStack<double> stack(setup, node_settings, start_us);
  std::uint8_t ahrs_tid = 0;
  const auto ahrs_node = static_cast<std::uint8_t>(
      sc.sensor.node_id != 0 ? sc.sensor.node_id : cfg.can.ahrs_node_id);

  // Puts the AHRS messages due by `us` on the bus, stamped with their delivery time.
  auto deliver_ahrs = [&](std::uint64_t us) {
    dronecan::AhrsSolution m{};
    while (ahrs.pop(ahrs_t(us), m)) {
      std::array<dronecan::CanFrame, 13> frames{};
      const std::size_t n = solution_frames(m, ahrs_node, ahrs_tid, frames);
      for (std::size_t k = 0; k < n; ++k) (void)bus.device_send(frames[k], us);
    }
  };

  const std::uint64_t total_steps = arm_step + setup.arming_steps + flight_steps;  // about
  const std::uint64_t progress_every = std::max<std::uint64_t>(1, total_steps / 100);
  res.rows.reserve(static_cast<std::size_t>(flight_steps + 1));
  std::uint64_t now = start_us;
  std::uint64_t next_sample = now;  // AHRS measurement grid
  bool released = false;
  std::uint64_t release_step = 0;
  Reason refused = Reason::none;
  std::uint64_t k = 0;
  for (;; ++k, now += dt_us) {
    bool held = !released;
    // 1. The devices' frames due by now, then one step of the flight stack.
    bus.set_time(now);
    deliver_ahrs(now);
    escs.publish(bus, now, plant.state().omega);
    OperatorCommand<double> cmd{};
    cmd.controller = controller;
    if (k == arm_step) cmd.request = Request::arm;
    for (int a = 0; a < 3; ++a) {
      cmd.setpoint[static_cast<std::size_t>(a)] = held ? 0.0 : setpoint_at(sc, a, t_of(now)) * kRadPerDeg;
    }
    stack.step(now, cmd, port, hooks.telemetry);
    if (stack.outputs().telemetry.event.kind == LoopEvent::Kind::refusal) {
      refused = stack.outputs().telemetry.event.reason;
    }
    if (held && stack.loop().state() == LoopState::armed) {  // release
      released = true;
      held = false;
      origin_us = now;
      release_step = k;
    }
    const double t = t_of(now);
    const bool last = released && k - release_step >= flight_steps;
    escs.receive(bus);
    const Vec4 omega_cmd = escs.omega_command(now);
    const LoopOutputs<double>& out = stack.outputs();
    const PlantState s_now = plant.state();  // the true state this step saw
    if (held && k >= max_pre_steps) {
      res.failure = std::string("the loop did not arm (it is ") + to_string(stack.loop().state()) +
                    "; arming refused: " + to_string(refused) + "), so the rig was never released";
      break;
    }
    // 2. The plant over [now, now + dt], piecewise between AHRS events.
    Vec3 d_mean{};
    if (last) d_mean = dist.at(t);  // nothing is integrated after the last row
    if (!last) {
      const std::uint64_t end = now + dt_us;
      std::uint64_t cur = now;
      while (cur < end) {
        if (next_sample <= cur) {
          (void)ahrs.sample(ahrs_t(cur), plant.state());
          next_sample += ahrs_period_us;
        }
        std::uint64_t next = std::min(end, next_sample);
        // the newest sample's delivery inside the piece: stop there to put its frames on the
        // bus on time (a sample delivered later than the next measurement, latency > 1/rate,
        // goes out at the first control step after its delivery time instead)
        const std::uint64_t last_sample = next_sample - ahrs_period_us;
        const std::uint64_t delivery = last_sample + latency_us;
        if (latency_us > 0 && delivery > cur && delivery < next) next = delivery;
        const double a = t_of(cur), b = t_of(next);
        const Vec3 d = held ? Vec3{} : dist.mean(a, b);
        // scenario.plant.substeps RK4 steps per control period, shared out over the pieces
        plant.set_substeps(static_cast<int>(std::lround(
            sc.plant.substeps * static_cast<double>(next - cur) / static_cast<double>(dt_us))));
        plant.step(b - a, omega_cmd, d);
        if (held) {
          PlantState s = plant.state();
          s.euler = init.euler;
          s.rate = Vec3{};
          plant.set_state(s);
        }
        for (std::size_t i = 0; i < 3; ++i) d_mean[i] += d[i] * (b - a) / dt;
        cur = next;
        if (cur == delivery) {
          bus.set_time(cur);
          deliver_ahrs(cur);
        }
      }
    }
    if (hooks.realtime) {  // the pre-roll too: the telemetry comes at the loop's rate
      std::this_thread::sleep_until(wall0 + std::chrono::microseconds(now + dt_us - start_us));
    }
    if (held) continue;
    // 3. Record.
    const Telemetry<double>& tm = out.telemetry;
    Row r;
    r.t = t;
    r.angle = s_now.euler;
    r.rate = s_now.rate;
    r.angle_meas = tm.angle;
    r.rate_meas = tm.rate;
    r.setpoint = tm.setpoint;
    r.reference = tm.reference;
    r.integrator = tm.integrator;
    r.torque_demand = tm.torque_demand;
    r.torque = tm.torque;
    r.omega_cmd = tm.omega;
    r.omega = s_now.omega;
    r.disturbance = d_mean;
    r.saturated = static_cast<std::uint8_t>((tm.saturation.any(0) ? 1U : 0U) |
                                            (tm.saturation.any(1) ? 2U : 0U) |
                                            (tm.saturation.any(2) ? 4U : 0U));
    r.state = tm.state;
    res.rows.push_back(r);
    if (hooks.on_row) hooks.on_row(r);
    if (tm.state != LoopState::armed && res.failure.empty()) {
      res.failure = std::string("the loop left ARMED at t = ") + std::to_string(t) + " s (" +
                    to_string(tm.event.reason) + ")";
    }
    const bool diverged = std::any_of(r.angle.begin(), r.angle.end(), [](double x) {
      return !std::isfinite(x) || std::abs(x) > 10.0 * kPi;
    });
    if (diverged) {
      res.failure = "the rig diverged at t = " + std::to_string(t) + " s";
      break;
    }
    if (last) break;
    if (hooks.progress && k % progress_every == 0) {
      hooks.progress(static_cast<double>(k) / static_cast<double>(total_steps));
    }
  }
  res.ok = res.failure.empty();
  res.counters = stack.counters();
  res.ahrs_accepted = stack.node().ahrs().counters().accepted;
  for (const std::uint32_t c : stack.node().ahrs().counters().rejected) res.ahrs_rejected += c;
  res.bus_frames = bus.stack_frames() + bus.device_frames();
  res.sim_seconds = static_cast<double>(k) * dt;
  res.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace lqdg::sil
