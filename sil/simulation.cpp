// One SIL flight (simulation.hpp): set-up, the step loop, the recording.
#include "sil/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include <time.h>  // clock_gettime(CLOCK_THREAD_CPUTIME_ID) (POSIX)

#include "lqdg/dronecan/settings.hpp"

namespace lqdg::sil {

// ----------------------------------------------------------------------------------------------
// Set-up

static_assert(kMaxDisturbancesPerKind == DisturbanceSpec::kMaxPerKind,
              "check_scenario() refuses what the disturbance lists cannot hold");

DisturbanceSpec disturbance_spec(const Scenario& sc, double period_s) {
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

SimRigParams rig_params(const RigConfig& cfg, const Scenario& sc) {
  SimRigParams p = SimRigParams::from_config(cfg);
  p.plant.rotor_tau_s = sc.plant.rotor_tau_s;
  p.plant.substeps = sc.plant.substeps;
  p.plant.viscous_nms_per_rad = sc.plant.viscous_nm_s;
  p.plant.coulomb_nm = sc.plant.coulomb_nm;
  p.plant.rotor_reaction = sc.plant.rotor_reaction;
  // The rig as it really is (1 = as configured): the plant's physics, not the loop's model.
  p.plant.rig.ixx *= sc.plant.inertia_scale[0];
  p.plant.rig.iyy *= sc.plant.inertia_scale[1];
  p.plant.rig.izz *= sc.plant.inertia_scale[2];
  p.plant.rig.thrust_coeff *= sc.plant.thrust_coeff_scale;
  p.plant.rig.drag_coeff *= sc.plant.drag_coeff_scale;
  p.plant.cg_offset_m = sc.plant.cg_offset_m;
  p.plant.mass_kg = sc.plant.mass_kg > 0.0 ? sc.plant.mass_kg : p.plant.hover_mass_kg();
  p.escs.full_scale_rad_s *= sc.plant.esc_full_scale_scale;  // the ESCs' real calibration
  p.plant.omega_max *= sc.plant.esc_full_scale_scale;
  p.initial = state_from_deg(sc.initial_deg, sc.initial_rate_dps);

  p.ahrs.rate_hz = sc.sensor.rate_hz;
  p.ahrs.latency_s = sc.sensor.latency_s;
  for (std::size_t a = 0; a < 3; ++a) {
    p.ahrs.angle_noise_rad[a] = sc.sensor.angle_noise_deg * kRadPerDeg;
    p.ahrs.rate_noise_rad_s[a] = sc.sensor.rate_noise_dps * kRadPerDeg;
    p.ahrs.gyro_bias_rad_s[a] = sc.sensor.gyro_bias_dps[a] * kRadPerDeg;
  }
  p.ahrs.seed = sc.seed;
  if (sc.sensor.node_id != 0) p.ahrs_node_id = static_cast<std::uint8_t>(sc.sensor.node_id);
  return p;
}

namespace {

/// The loop's µs counter at the start of a run (the rig's start).
constexpr std::uint64_t kStartUs = 10'000'000;

/// The run's step counts: the control period, when the operator arms, how long the pre-roll
/// may take, how many steps are flown after the release.
struct RunPlan {
  std::uint64_t dt_us = 0;
  double dt = 0.0;
  std::uint64_t arm_step = 0;       ///< the operator's arm request, 0.3 s into the pre-roll
  std::uint64_t heartbeat_every = 1;  ///< steps between the operator's heartbeats (0.1 s)
  std::uint64_t max_pre_steps = 0;  ///< not released by then: the loop did not arm
  std::uint64_t flight_steps = 0;   ///< steps recorded after the release step
  std::uint64_t total_steps = 0;    ///< about, for the progress
  std::uint64_t progress_every = 1;

  RunPlan(const LoopSetup<double>& setup, const Scenario& sc)
      : dt_us(setup.period_us), dt(static_cast<double>(dt_us) * 1e-6) {
    arm_step = static_cast<std::uint64_t>(std::llround(0.3 / dt));
    heartbeat_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(0.1 / dt)));
    max_pre_steps = arm_step + setup.arming_steps + static_cast<std::uint64_t>(std::llround(1.0 / dt));
    flight_steps = sil::flight_steps(sc, dt);
    total_steps = arm_step + setup.arming_steps + flight_steps;
    progress_every = std::max<std::uint64_t>(1, total_steps / 100);
  }
};

// ----------------------------------------------------------------------------------------------
// Recording

/// One Row per control step from the release on, and the checks on it (left ARMED, diverged).
class Recorder {
 public:
  Recorder(RunResult& res, const RunHooks& hooks, std::uint64_t flight_steps)
      : res_(res), hooks_(hooks) {
    res_.rows.reserve(static_cast<std::size_t>(flight_steps + 1));
  }

  /// Records the step at t: the true state the step saw, the loop's telemetry and the
  /// disturbance's mean over the step. False if the rig diverged (the run ends).
  /// (not inlined: tools/scripts/bench-sil.sh counts it as a part of its own)
  [[gnu::noinline]] bool record(double t, const PlantState& truth, const Telemetry<double>& tm,
                                const Vec3& d_mean) {
    Row r;
    r.t = t;
    r.t_us = tm.t_us;
    r.step = tm.step;
    r.angle = truth.euler;
    r.rate = truth.rate;
    r.angle_meas = tm.angle;
    r.rate_meas = tm.rate;
    r.setpoint = tm.setpoint;
    r.reference = tm.reference;
    r.integrator = tm.integrator;
    r.torque_demand = tm.torque_demand;
    r.torque = tm.torque;
    r.omega_cmd = tm.omega;
    r.omega = truth.omega;
    r.disturbance = d_mean;
    r.saturated = static_cast<std::uint8_t>((tm.saturation.any(0) ? 1U : 0U) |
                                            (tm.saturation.any(1) ? 2U : 0U) |
                                            (tm.saturation.any(2) ? 4U : 0U));
    r.state = tm.state;
    res_.rows.push_back(r);
    if (hooks_.on_row) hooks_.on_row(r);
    if (tm.state != LoopState::armed && res_.failure.empty()) {
      res_.failure = std::string("the loop left ARMED at t = ") + std::to_string(t) + " s (" +
                     to_string(tm.event.reason) + ")";
    }
    const bool diverged = std::any_of(r.angle.begin(), r.angle.end(), [](double x) {
      return !std::isfinite(x) || std::abs(x) > 10.0 * kPi;
    });
    if (diverged) {
      res_.failure = "the rig diverged at t = " + std::to_string(t) + " s";
      return false;
    }
    return true;
  }

 private:
  RunResult& res_;
  const RunHooks& hooks_;
};

// ----------------------------------------------------------------------------------------------
// The step loop

/// The flight stack against the rig, one control period per step(). The loop's µs clock
/// starts at kStartUs with the rig; t = 0 is the release, the step in which the loop reaches
/// ARMED.
class ScenarioFlight {
 public:
  using Clock = std::chrono::steady_clock;

  ScenarioFlight(const RigConfig& cfg, const LoopSetup<double>& setup, const Scenario& sc,
                 ControllerKind controller, const RunHooks& hooks, Clock::time_point wall0,
                 RunResult& res)
      : sc_(sc),
        controller_(controller),
        hooks_(hooks),
        wall0_(wall0),
        res_(res),
        plan_(setup, sc),
        rig_(rig_params(cfg, sc), kStartUs),
        dist_(disturbance_spec(sc, plan_.dt)),
        stack_(setup, dronecan::node_settings<double>(cfg), kStartUs),
        recorder_(res, hooks, plan_.flight_steps) {}

  /// Steps until the run ends (flown, failed to arm, diverged), then fills in the result.
  void run() {
    while (step()) {
      ++k_;
      now_ += plan_.dt_us;
    }
    res_.ok = res_.failure.empty();
    res_.counters = stack_.counters();
    res_.ahrs_accepted = stack_.node().ahrs().counters().accepted;
    for (const std::uint32_t c : stack_.node().ahrs().counters().rejected) res_.ahrs_rejected += c;
    res_.bus_frames = rig_.bus().stack_frames() + rig_.bus().device_frames();
    res_.sim_seconds = static_cast<double>(k_) * plan_.dt;
  }

 private:
  /// One control period: false when the run ends.
  bool step() {
    // 1. The devices' frames due by now, then one step of the flight stack.
    rig_.set_time(now_);
    rig_.deliver_ahrs();
    rig_.publish_escs();
    const bool was_held = rig_.held();
    stack_.step(now_, command(was_held), rig_.stack_port(), hooks_.telemetry);
    if (stack_.outputs().telemetry.event.kind == LoopEvent::Kind::refusal) {
      refused_ = stack_.outputs().telemetry.event.reason;
    }
    if (was_held && stack_.loop().state() == LoopState::armed) {  // release
      rig_.release();
      release_step_ = k_;
    }
    const double t = rig_.flight_time_s(now_);
    const bool last = !rig_.held() && k_ - release_step_ >= plan_.flight_steps;
    const Vec4 omega_cmd = rig_.receive_escs();
    const PlantState s_now = rig_.state();  // the true state this step saw
    if (rig_.held() && k_ >= plan_.max_pre_steps) {
      res_.failure = std::string("the loop did not arm (it is ") +
                     to_string(stack_.loop().state()) + "; arming refused: " + to_string(refused_) +
                     "), so the rig was never released";
      return false;
    }
    // 2. The plant over [now, now + dt] (nothing is integrated after the last row).
    const Vec3 d_mean =
        last ? dist_.at(t) : rig_.advance(now_ + plan_.dt_us, omega_cmd, dist_, sc_.plant.substeps);
    if (hooks_.realtime) {  // the pre-roll too: the telemetry comes at the loop's rate
      std::this_thread::sleep_until(wall0_ +
                                    std::chrono::microseconds(now_ + plan_.dt_us - kStartUs));
    }
    if (rig_.held()) return true;
    // 3. Record.
    if (!recorder_.record(t, s_now, stack_.outputs().telemetry, d_mean)) return false;
    if (last) return false;
    if (hooks_.progress && k_ % plan_.progress_every == 0) {
      hooks_.progress(static_cast<double>(k_) / static_cast<double>(plan_.total_steps));
    }
    return true;
  }

  /// The operator: heartbeats every 0.1 s from the start, as `lqdg-cmd hold` sends them (the
  /// loop's operator watchdog stays on in the SIL); arms once, 0.3 s in; the scenario's
  /// setpoints from the release on.
  OperatorCommand<double> command(bool held) const {
    OperatorCommand<double> cmd{};
    cmd.controller = controller_;
    cmd.heartbeat = k_ % plan_.heartbeat_every == 0;
    if (k_ == plan_.arm_step) cmd.request = Request::arm;
    for (int a = 0; a < 3; ++a) {
      cmd.setpoint[static_cast<std::size_t>(a)] =
          held ? 0.0 : setpoint_at(sc_, a, rig_.flight_time_s(now_)) * kRadPerDeg;
    }
    return cmd;
  }

  const Scenario& sc_;
  ControllerKind controller_;
  const RunHooks& hooks_;
  Clock::time_point wall0_;
  RunResult& res_;
  RunPlan plan_;
  SimRig rig_;
  Disturbance dist_;
  FlightStack<double> stack_;
  Recorder recorder_;
  Reason refused_ = Reason::none;
  std::uint64_t k_ = 0;            ///< the step
  std::uint64_t now_ = kStartUs;   ///< the loop's clock (µs)
  std::uint64_t release_step_ = 0;
};

/// The calling thread's CPU time (s); 0 if the clock is not there.
double thread_cpu_seconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace

RunResult run_scenario(const RigConfig& cfg, const LoopSetup<double>& setup, const Scenario& sc,
                       ControllerKind controller, const RunHooks& hooks) {
  const auto wall0 = ScenarioFlight::Clock::now();
  const double cpu0 = thread_cpu_seconds();
  RunResult res;
  res.controller = controller;
  if (setup.period_us == 0) {
    res.failure = std::string("the loop setup has no control period (") + setup.reason.c_str() + ")";
    return res;
  }
  // Never fly what the scenario does not say (check_scenario, check_flight): the metrics are
  // computed against the scenario as flown.
  for (const ScenarioCheck& c : {check_scenario(sc), check_flight(sc, cfg)}) {
    if (!c.ok()) {
      res.failure = "the scenario cannot be flown as given: " + c.key + ": " + c.reason;
      return res;
    }
  }
  // (on the heap: the rig's bus rings and the flight stack are large)
  auto flight = std::make_unique<ScenarioFlight>(cfg, setup, sc, controller, hooks, wall0, res);
  flight->run();
  res.wall_seconds =
      std::chrono::duration<double>(ScenarioFlight::Clock::now() - wall0).count();
  res.cpu_seconds = thread_cpu_seconds() - cpu0;
  return res;
}

}  // namespace lqdg::sil
