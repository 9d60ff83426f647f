// Rig configuration, the schema: plain data shared by every program (firmware, SIL, tools).
//
// The values come from a TOML file (config/rig.toml by default; read by src/config_toml.cpp,
// which is host-only) or, on targets without a file system, from a constexpr instance
// (defaults.hpp). validate.hpp checks the *values* (positivity, finiteness, ranges) and lives
// in the core so that a constexpr configuration on a microcontroller gets the same checks as a
// parsed file.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace lqdg {

enum class Axis : std::uint8_t { roll = 0, pitch = 1, yaw = 2 };
inline constexpr int kRotorCount = 4;  ///< rotors, ESCs and RawCommand slots
inline constexpr int kAxisCount = 3;
inline constexpr std::array<const char*, kAxisCount> kAxisNames{"roll", "pitch", "yaw"};

/// Physical parameters of the 3-DoF rig (LQIR-DG paper, Table 2; see docs/design-math.md).
struct RigParams {
  double ixx = 0.02839;             ///< kg m^2, roll inertia
  double iyy = 0.03066;             ///< kg m^2, pitch inertia
  double izz = 0.0439;              ///< kg m^2, yaw inertia
  double i_rotor = 4.4398e-5;       ///< kg m^2, rotor (+ propeller) inertia
  double thrust_coeff = 3.13e-5;    ///< b, N s^2 / rad^2
  double drag_coeff = 3.2e-6;       ///< d, N m s^2 / rad^2
  double omega_mean_rpm = 3000.0;   ///< mean rotor speed at the operating point, rpm
  double arm_length = 0.2;          ///< d_cg, m (rotor axis to the centre of the gimbal)

  [[nodiscard]] constexpr double inertia(Axis a) const {
    return a == Axis::roll ? ixx : (a == Axis::pitch ? iyy : izz);
  }
  constexpr bool operator==(const RigParams&) const = default;
};

/// How the per-axis state is augmented with integral action.
enum class Augmentation : std::uint8_t {
  angle_integral,  ///< [rate, angle, ∫(angle_ref − angle)] — the default, stabilizable
  paper_4state,    ///< [rate, angle, ∫rate, ∫angle] as printed in the paper — NOT stabilizable
};

inline constexpr int kMaxAxisStates = 4;

/// Which plant the gains are designed on (design/delay_model.hpp, docs/design-math.md §9).
enum class DesignModel : std::uint8_t {
  double_integrator,  ///< [rate, angle, (∫err)]: torque acts at once, no delay
  delay_aware,        ///< + the rotor lag and the loop delay: [.., torque, command history]
};
inline constexpr std::array<const char*, 2> kDesignModelNames{"double_integrator",
                                                               "delay_aware"};

/// Weights of one axis' LQIR-DG game: J = Σ x'Qx + u'Ru − d'R_d d, Q = diag(q).
struct GameAxisWeights {
  std::array<double, kMaxAxisStates> q{};  ///< diagonal of Q; the first state_count() used
  double r = 1.0;                          ///< control weight R
  double rd = 1.2577;                      ///< disturbance weight R_d
  constexpr bool operator==(const GameAxisWeights&) const = default;
};

/// Weights of one axis' LQR baseline (the LQR paper): state [rate, angle], no integrator.
struct LqrAxisWeights {
  std::array<double, 2> q{};  ///< diagonal of Q on [rate, angle]
  double r = 1.0;
  constexpr bool operator==(const LqrAxisWeights&) const = default;
};

struct LoopConfig {
  double period_s = 0.002;  ///< fixed control period (500 Hz)
  constexpr bool operator==(const LoopConfig&) const = default;
};

struct DesignConfig {
  Augmentation augmentation = Augmentation::angle_integral;
  DesignModel model = DesignModel::delay_aware;
  double rotor_tau_s = 0.02;       ///< rotor lag the delay-aware model assumes (s)
  double sensor_latency_s = 0.001; ///< AHRS latency it adds to one control period (s)
  std::array<GameAxisWeights, kAxisCount> game{};
  std::array<LqrAxisWeights, kAxisCount> lqr{};

  [[nodiscard]] constexpr int game_state_count() const {
    return augmentation == Augmentation::paper_4state ? 4 : 3;
  }
  constexpr bool operator==(const DesignConfig&) const = default;
};

/// The attitude controller that runs on every axis (selectable at run time, bumpless switch).
enum class ControllerKind : std::uint8_t {
  lqdg = 0,  ///< LQIR-DG: the discrete game gain on [rate, angle, ∫(angle_ref − angle)]
  lqir = 1,  ///< the same state and weights with the plain LQR gain (what the game adds)
  lqr = 2,   ///< the LQR paper's baseline on [rate, angle], no integral action
  none = 3,  ///< no control torque (open loop; the rotors hold the mean speed)
};
inline constexpr int kControllerKindCount = 4;
inline constexpr std::array<const char*, kControllerKindCount> kControllerNames{"lqdg", "lqir",
                                                                                "lqr", "none"};
[[nodiscard]] constexpr const char* to_string(ControllerKind k) {
  const auto i = static_cast<std::size_t>(k);
  return i < kControllerNames.size() ? kControllerNames[i] : "unknown";
}
/// The controller whose name is the `len` characters at `name` (kControllerNames); false if
/// there is none.
[[nodiscard]] constexpr bool controller_from_name(const char* name, std::size_t len,
                                                  ControllerKind& out) {
  for (std::size_t i = 0; i < kControllerNames.size(); ++i) {
    const char* k = kControllerNames[i];
    std::size_t j = 0;
    while (j < len && k[j] != '\0' && k[j] == name[j]) ++j;
    if (j == len && k[j] == '\0') {
      out = static_cast<ControllerKind>(i);
      return true;
    }
  }
  return false;
}

/// Setpoint shaping, integrator bound and switching of the per-axis controllers.
struct ControlConfig {
  ControllerKind controller = ControllerKind::lqdg;  ///< the one selected at start-up
  /// |angle setpoint| is clamped to this (deg); 180 on yaw means any heading.
  std::array<double, kAxisCount> angle_limit_deg{30.0, 30.0, 180.0};
  /// The reference moves towards the setpoint at most this fast (deg/s), with the slew rate
  /// fed forward as the rate reference.
  std::array<double, kAxisCount> rate_limit_dps{20.0, 20.0, 20.0};
  /// The integrator's share of the torque, |k_i z|, is clamped to this (N m); 0 disables it.
  std::array<double, kAxisCount> integral_limit_nm{0.5, 0.5, 0.5};
  /// Time constant (s) with which the torque offset of a bumpless switch decays to zero.
  double bumpless_tau_s = 0.5;
  constexpr bool operator==(const ControlConfig&) const = default;
};

/// Rotor speed limits and the desaturation room of the mixer.
struct MixerConfig {
  double omega_min_rpm = 1000.0;  ///< idle: armed rotors never turn slower
  double omega_max_rpm = 5000.0;  ///< never commanded faster
  /// How far the mixer may move the collective Ω_mean² (as a fraction of it) to make room for
  /// roll and pitch torque. Collective thrust is not controlled on the gimbal, only loaded.
  double collective_shift_max = 0.25;
  constexpr bool operator==(const MixerConfig&) const = default;
};

/// ESC calibration: rotor speed reached at the full-scale raw command (8191).
struct EscConfig {
  double full_scale_rpm = 6000.0;
  constexpr bool operator==(const EscConfig&) const = default;
};

/// When the loop stops trusting its inputs or its operator (FAILSAFE), the arming ramp, and
/// what "at rest" means for arming and for leaving FAILSAFE.
struct FailsafeConfig {
  double ahrs_timeout_s = 0.02;  ///< newest AHRS sample older than this: stale
  double esc_timeout_s = 0.1;    ///< no status from an ESC for this long: missing
  double loop_late_s = 0.01;     ///< time between two steps longer than this: loop late
  double arming_ramp_s = 2.0;    ///< ARMING ramps the rotors from idle to Ω_mean this long
  /// While ARMING or ARMED, no operator heartbeat for this long: FAILSAFE (operator_lost).
  double operator_timeout_s = 0.5;
  /// Every |body rate| below this (deg/s): the rig is at rest (required to arm and to reset).
  double rest_rate_dps = 5.0;
  constexpr bool operator==(const FailsafeConfig&) const = default;
};

/// The operator command path's numbers (the firmware's command reader, src/command_lcm.cpp;
/// the key and counter files are the firmware's flags, not configuration).
struct CommandConfig {
  /// A command whose sender time differs from the board's clock by more than this (s) is
  /// refused as stale: both clocks must be synchronized (NTP) to within it.
  double time_window_s = 2.0;
  /// Commands checked per second; beyond it the others are refused unverified (rate_limited)
  /// until the budget refills. Disarms are always checked.
  double max_rate_hz = 200.0;
  constexpr bool operator==(const CommandConfig&) const = default;
};

/// Which clock the AHRS samples are timed on (dronecan::TimeBase).
enum class AhrsTimeBase : std::uint8_t { reception = 0, message = 1 };
inline constexpr std::array<const char*, 2> kAhrsTimeBaseNames{"reception", "message"};

/// The rig's DroneCAN bus (docs/dronecan.md): node IDs and the AHRS input checks. Mapped onto
/// the controller node's settings by dronecan/settings.hpp.
struct CanConfig {
  int node_id = 10;       ///< the controller's own node ID, 1..127
  int ahrs_node_id = 20;  ///< the only node whose ahrs.Solution is trusted, 1..127
  /// The node expected to report each esc_index (0..3); 0 = any node. A 4-in-1 ESC reports
  /// all four indices from one node ID.
  std::array<int, kRotorCount> esc_node_ids{0, 0, 0, 0};
  double ahrs_max_rate_dps = 2000.0;  ///< |body rate| above this: sample refused
  double ahrs_max_norm_error = 0.01;  ///< | |q| - 1 | above this: sample refused
  double ahrs_max_age_s = 0.01;       ///< a sample older than this when parsed: refused
  AhrsTimeBase ahrs_time_base = AhrsTimeBase::reception;
  constexpr bool operator==(const CanConfig&) const = default;
};

/// Note: RigConfig{} is *not* a usable configuration (its game weights are all zero, which
/// validate() refuses); start from default_rig_config() or from a parsed file.
struct RigConfig {
  RigParams rig{};
  LoopConfig loop{};
  DesignConfig design{};
  ControlConfig control{};
  MixerConfig mixer{};
  EscConfig esc{};
  FailsafeConfig failsafe{};
  CanConfig can{};
  CommandConfig commands{};
  constexpr bool operator==(const RigConfig&) const = default;
};

}  // namespace lqdg
