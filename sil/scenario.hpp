// SIL scenarios: what to fly (initial attitude, setpoint changes, disturbance torques, sensor
// and plant details, which controllers), read from a TOML file (sil/scenarios/*.toml) and/or
// the command line. docs/sil.md documents the format; sil/scenarios/default.toml is the
// reference example.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/host/excitation.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::sil {

struct SetpointChange {
  int axis = 0;          ///< 0 roll, 1 pitch, 2 yaw
  double deg = 0.0;      ///< new setpoint
  double t_s = 0.0;      ///< from this time on
};

enum class DisturbanceKind : std::uint8_t { step, impulse, sine, random };
inline constexpr std::array<const char*, 4> kDisturbanceKindNames{"step", "impulse", "sine",
                                                                  "random"};

struct ScenarioDisturbance {
  int axis = 0;
  DisturbanceKind kind = DisturbanceKind::step;
  /// step: torque (N m); impulse: area (N m s); sine: amplitude (N m); random: RMS (N m).
  double value = 0.0;
  double t_s = 0.0;                                          ///< start
  double duration_s = std::numeric_limits<double>::infinity();  ///< step, sine, random
  double width_s = 0.01;     ///< impulse: the pulse's width (height = value / width)
  double freq_hz = 1.0;      ///< sine
  double phase_deg = 0.0;    ///< sine
  double cutoff_hz = 5.0;    ///< random: band limit
};

/// A bounded excitation added to one axis' setpoint (for identification; the signal, its
/// text form and its checks are lqdg/host/excitation.hpp, shared with `lqdg-cmd hold --excite`).
using host::Excitation;
using host::excitation_at;
using host::ExcitationKind;
using host::kExcitationKindNames;
using host::kMaxExcitationDeg;
using host::parse_excitation;

struct SensorSpec {
  double angle_noise_deg = 0.05;  ///< 1 sigma, per axis
  double rate_noise_dps = 0.2;    ///< 1 sigma, per axis
  std::array<double, 3> gyro_bias_dps{0.0, 0.0, 0.0};
  double latency_s = 0.001;       ///< measurement -> first frame on the bus
  double rate_hz = 500.0;         ///< ahrs.Solution messages per second
  int node_id = 0;                ///< the simulated AHRS's node ID; 0: can.ahrs_node_id
};

struct PlantSpec {
  double rotor_tau_s = 0.02;  ///< rotor speed lag
  int substeps = 4;           ///< RK4 steps per control period
  std::array<double, 3> viscous_nm_s{0.0, 0.0, 0.0};  ///< bearing friction, N m s/rad
  std::array<double, 3> coulomb_nm{0.0, 0.0, 0.0};    ///< bearing friction, N m
  bool rotor_reaction = false;  ///< the yaw reaction of the rotors' acceleration (plant.hpp)
  double cg_offset_m = 0.0;     ///< centre of gravity below the gimbal centre (m): pendulum torque
  double mass_kg = 0.0;         ///< the mass it acts on; 0: the hover mass 4 b Ω_mean² / g
  // How the real rig differs from the configuration the gains were designed for (lqdg-sweep
  // draws these; 1 = as configured).
  std::array<double, 3> inertia_scale{1.0, 1.0, 1.0};  ///< × rig.ixx, iyy, izz
  double thrust_coeff_scale = 1.0;                     ///< × rig.thrust_coeff
  double drag_coeff_scale = 1.0;                       ///< × rig.drag_coeff
  double esc_full_scale_scale = 1.0;                   ///< × esc.full_scale_rpm (the ESCs' real one)
};

struct Scenario {
  std::string name = "default";
  std::string description;
  double duration_s = 10.0;
  std::vector<ControllerKind> controllers{ControllerKind::lqdg, ControllerKind::lqir,
                                          ControllerKind::lqr};
  std::uint64_t seed = 1;
  std::array<double, 3> initial_deg{0.0, 0.0, 0.0};
  std::array<double, 3> initial_rate_dps{0.0, 0.0, 0.0};
  std::vector<SetpointChange> setpoints;
  std::vector<ScenarioDisturbance> disturbances;
  std::vector<Excitation> excitations;  ///< at most one per axis
  SensorSpec sensor;
  PlantSpec plant;
};

/// "roll" / "pitch" / "yaw" -> 0 / 1 / 2.
std::optional<int> parse_axis(std::string_view s);
/// "lqdg" / "lqir" / "lqr" / "none" -> the controller.
std::optional<ControllerKind> controller_of(std::string_view s);
/// "step" / "impulse" / "sine" / "random" -> the kind.
std::optional<DisturbanceKind> disturbance_kind(std::string_view s);

/// A scenario file larger than this is refused before it is read.
inline constexpr std::size_t kMaxScenarioBytes = 1024 * 1024;
/// Disturbances of one kind a flight can have (the simulator's fixed lists, disturbance.hpp).
inline constexpr std::size_t kMaxDisturbancesPerKind = 8;
/// Setpoint changes a scenario can have (each step looks at every one).
inline constexpr std::size_t kMaxSetpoints = 1000;
/// Control steps one controller's flight may have: its rows are kept in memory for the
/// metrics (about 330 bytes a step), so this bounds a run's memory (2000 s at 500 Hz).
inline constexpr std::uint64_t kMaxFlightSteps = 1'000'000;

/// Loads a scenario file (through the strict TOML reader: errors are
/// "file:line:col: key: reason").
host::Result<Scenario> load_scenario_file(const std::string& path);
host::Result<Scenario> load_scenario_string(std::string_view text, std::string_view name);

/// Command-line forms (degrees and seconds; N m):
///   "roll:10"                       initial attitude
///   "pitch:5@3"                     setpoint 5 deg from t = 3 s
///   "pitch:step:0.05@2[:DURATION]"  disturbance of a kind (step|impulse|sine|random) and value
///                                   from t = 2 s; DURATION is the impulse's width, otherwise
///                                   how long it lasts
/// A refusal quotes at most the first 80 characters of the argument.
host::Result<void> parse_initial(std::string_view s, Scenario& sc);
/// Every --initial argument: the attitude starts at zero on every axis, each argument sets one
/// axis, and an axis given twice is refused (the second would silently replace the first).
host::Result<void> parse_initials(const std::vector<std::string>& args, Scenario& sc);
host::Result<SetpointChange> parse_setpoint(std::string_view s);
host::Result<ScenarioDisturbance> parse_disturbance(std::string_view s);

/// The first value of `sc` out of range, or never flown as given: its dotted key
/// ("disturbance[1].t_s") and why. Besides the ranges: every setpoint and disturbance must
/// start before the end of the flight (an impulse must also end by then), a setpoint axis and
/// time may be given once, a controller once, at most kMaxSetpoints setpoints and
/// kMaxDisturbancesPerKind disturbances of each kind.
struct ScenarioCheck {
  std::string key, reason;
  [[nodiscard]] bool ok() const { return key.empty(); }
};
ScenarioCheck check_scenario(const Scenario& sc);
/// check_scenario as a Result: "key: reason".
host::Result<void> validate_scenario(const Scenario& sc);

/// What the rig configuration decides about flying `sc`, checked before a flight: the
/// duration is at least one loop period and at most kMaxFlightSteps of them, and no setpoint
/// is beyond control.angle_limit_deg (the loop would clamp it, and the metrics, computed
/// against the setpoint, would measure against a value that was never flown).
ScenarioCheck check_flight(const Scenario& sc, const RigConfig& cfg);

/// The control steps flown after the release: duration_s in whole loop periods, rounded up
/// so that the whole duration is flown (exactly duration_s / period_s when it divides).
std::uint64_t flight_steps(const Scenario& sc, double period_s);

/// The setpoint of `axis` at time t (deg): the latest setpoint change plus the excitation.
double setpoint_at(const Scenario& sc, int axis, double t_s);

}  // namespace lqdg::sil
