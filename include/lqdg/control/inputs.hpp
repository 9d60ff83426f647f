// What the control loop reads each step (LoopInputs): the newest attitude sample, what it knows
// of each ESC, and the operator's command. The AHRS parser and the ESC tracker
// (dronecan/ahrs.hpp, dronecan/esc.hpp) produce the first two, the firmware's command reader
// the third; keeping the types here lets them do so without depending on the loop itself.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "lqdg/config/rig_config.hpp"

namespace lqdg {

/// The newest attitude sample the AHRS parser accepted (ZYX Euler angles, body rates).
template <typename S>
struct AttitudeSample {
  bool valid = false;      ///< false: no sample yet, or the parser marked it unusable
  std::uint64_t t_us = 0;  ///< when it was measured, on the loop's clock (µs)
  std::array<S, kAxisCount> angle{};  ///< roll, pitch, yaw (rad)
  std::array<S, kAxisCount> rate{};   ///< p, q, r (rad/s)
};

/// What the loop knows about one ESC.
template <typename S>
struct EscStatus {
  bool seen = false;              ///< a status message arrived at least once
  std::uint64_t last_us = 0;      ///< when the newest one arrived (µs)
  bool error = false;             ///< the ESC reports a fault (error count rising, ...)
  S rpm = S(0);                   ///< its measured speed, for telemetry
};

/// What the operator asks of the state machine. `reset` is the only way out of a latched
/// FAILSAFE (and only with the rig at rest); a disarm there leaves it latched.
enum class Request : std::uint8_t { none = 0, arm = 1, disarm = 2, reset = 3 };
inline constexpr int kRequestCount = 4;
inline constexpr std::array<const char*, kRequestCount> kRequestNames{"none", "arm", "disarm",
                                                                      "reset"};
[[nodiscard]] constexpr const char* to_string(Request r) {
  const auto i = static_cast<std::size_t>(r);
  return i < kRequestNames.size() ? kRequestNames[i] : "unknown";
}

/// The operator's command; `request` acts on the step it is given to (pass it once).
template <typename S>
struct OperatorCommand {
  Request request = Request::none;
  ControllerKind controller = ControllerKind::lqdg;
  std::array<S, kAxisCount> setpoint{};  ///< roll, pitch, yaw (rad)
  /// The operator was heard from at this step (an authenticated command of any kind arrived):
  /// feeds the operator watchdog (failsafe.operator_timeout_s). Set it only on the steps where
  /// that is true; a runner with no remote operator (the SIL) sends what `lqdg-cmd hold` would.
  bool heartbeat = false;
};

template <typename S>
struct LoopInputs {
  std::uint64_t now_us = 0;  ///< the loop clock at this step
  AttitudeSample<S> ahrs{};
  std::array<EscStatus<S>, kRotorCount> esc{};
  OperatorCommand<S> command{};
};

}  // namespace lqdg
