// One SIL flight: the flight stack (include/lqdg/flight/stack.hpp, the firmware's node + loop)
// against the simulated rig (sim_rig.hpp): nonlinear plant (plant.hpp), disturbance torques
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
// rotor commands and the disturbance's mean over the piece held constant (SimRig::advance).
//
// simulation.cpp has the three parts: the set-up (rig_params, disturbance_spec and the run's
// step counts), the step loop (one control period of stack and rig per step) and the
// recording (a Row per step from the release on, and the checks on it).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lqdg/base/units.hpp"
#include "lqdg/control/loop.hpp"
#include "lqdg/flight/stack.hpp"
#include "sil/disturbance.hpp"
#include "sil/plant.hpp"
#include "sil/scenario.hpp"
#include "sil/sim_rig.hpp"

namespace lqdg::sil {

/// One recorded control step (t >= 0).
struct Row {
  double t = 0.0;                  ///< s since the release: (t_us - release_us) 1e-6
  std::uint64_t t_us = 0;          ///< the loop clock of the step (its telemetry's t_us)
  std::uint64_t step = 0;          ///< the loop's step counter (its telemetry's step)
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
  /// CPU time of the thread that flew it (set-up and step loop, not the outputs): the speed
  /// a loaded machine does not blur, sim_seconds / cpu_seconds is the real-time factor on a
  /// core of its own.
  double cpu_seconds = 0.0;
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

/// The scenario's disturbances for Disturbance; random ones sampled every `period_s`, seeded
/// from the scenario's seed.
DisturbanceSpec disturbance_spec(const Scenario& sc, double period_s);

/// The rig of `cfg` with the scenario's plant, sensor and initial state.
SimRigParams rig_params(const RigConfig& cfg, const Scenario& sc);

/// Flies one controller through the scenario. `setup` must have valid gains (make_loop_setup
/// of `cfg`).
RunResult run_scenario(const RigConfig& cfg, const LoopSetup<double>& setup, const Scenario& sc,
                       ControllerKind controller, const RunHooks& hooks = {});

}  // namespace lqdg::sil
