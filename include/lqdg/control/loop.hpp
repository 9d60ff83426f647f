// The static-allocation control loop: one step() per fixed period, from the latest AHRS
// sample, the ESC status and the operator command to four ESC commands and a telemetry record.
//
// Math and state only (PX4's pattern): the loop never reads a clock, a bus or a file. A
// runner (firmware, SIL, tests) fills LoopInputs from its ports and sends LoopOutputs on, so
// the same loop runs against SocketCAN, an in-memory bus and the simulated rig. All state is
// in members sized at compile time; step() allocates nothing, throws nothing, has no loop
// whose trip count depends on data, and is deterministic (same inputs, same outputs, bit for
// bit). docs/loop.md explains the choices.
//
// States (LoopState) and transitions, each one reported as a telemetry event with its reason:
//   DISARMED --arm (accepted)--> ARMING --ramp done--> ARMED
//   ARMING/ARMED --disarm--> DISARMED
//   ARMING/ARMED --AHRS stale or invalid, ESC missing or in error, loop late,
//                 operator lost--> FAILSAFE
//   FAILSAFE --reset, rig at rest--> DISARMED   (the only way out: a person must look first;
//                                                a disarm leaves FAILSAFE latched)
// DISARMED and FAILSAFE command every ESC to 0 (rotors stopped: on the gimbal the frame just
// hangs, so stopping is the safe action). ARMING ramps all rotors together from idle to
// Ω_mean with zero torque. Arming is refused, with the reason, while the gains are invalid,
// any input is unhealthy, the operator has not been heard from within
// failsafe.operator_timeout_s before the arm, or a body rate is at or above
// failsafe.rest_rate_dps (the rig is not at rest).
//
// The operator watchdog (as QUARC's HIL watchdog, PX4's data-link loss): a step whose
// OperatorCommand has `heartbeat` set proves the operator is there; while ARMING or ARMED, a
// step more than failsafe.operator_timeout_s after the last such step goes FAILSAFE
// (operator_lost), so the rotors stop at most one period after the timeout.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "lqdg/base/message.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/control/controller.hpp"
#include "lqdg/control/inputs.hpp"
#include "lqdg/control/mixer.hpp"

namespace lqdg {

enum class LoopState : std::uint8_t { disarmed = 0, arming = 1, armed = 2, failsafe = 3 };
inline constexpr std::array<const char*, 4> kLoopStateNames{"DISARMED", "ARMING", "ARMED",
                                                            "FAILSAFE"};
[[nodiscard]] constexpr const char* to_string(LoopState s) {
  const auto i = static_cast<std::size_t>(s);
  return i < kLoopStateNames.size() ? kLoopStateNames[i] : "UNKNOWN";
}

/// Why a transition happened or an arm request was refused.
enum class Reason : std::uint8_t {
  none = 0,
  arm_command,       ///< operator asked to arm, and every check passed
  arming_complete,   ///< the ramp reached Ω_mean
  disarm_command,    ///< operator asked to disarm
  ahrs_stale,        ///< no AHRS sample, or the newest is older than failsafe.ahrs_timeout_s
  ahrs_invalid,      ///< the AHRS sample is flagged invalid or holds NaN/inf
  esc_missing,       ///< an ESC sent no status within failsafe.esc_timeout_s
  esc_error,         ///< an ESC reports an error
  loop_late,         ///< two steps further apart than failsafe.loop_late_s, or time went back
  gains_invalid,     ///< refused: the design gave no valid gain (LoopSetup::reason says why)
  already_armed,     ///< refused: arm while ARMING or ARMED
  failsafe_latched,  ///< refused: arm in FAILSAFE; reset (at rest) first
  operator_lost,     ///< no operator heartbeat for failsafe.operator_timeout_s (FAILSAFE), or
                     ///< none before an arm (refused)
  not_at_rest,       ///< refused: arm or reset while a body rate is >= failsafe.rest_rate_dps
  reset_command,     ///< operator reset a latched FAILSAFE with the rig at rest
  not_latched,       ///< refused: reset outside FAILSAFE (nothing to reset)
};
inline constexpr int kReasonCount = 16;
inline constexpr std::array<const char*, kReasonCount> kReasonNames{
    "none",          "arm_command",      "arming_complete", "disarm_command",
    "ahrs_stale",    "ahrs_invalid",     "esc_missing",     "esc_error",
    "loop_late",     "gains_invalid",    "already_armed",   "failsafe_latched",
    "operator_lost", "not_at_rest",      "reset_command",   "not_latched"};
[[nodiscard]] constexpr const char* to_string(Reason r) {
  const auto i = static_cast<std::size_t>(r);
  return i < kReasonNames.size() ? kReasonNames[i] : "unknown";
}

/// Health bits of the inputs, evaluated every step in every state.
namespace health {
inline constexpr std::uint16_t ahrs_stale = 1U << 0;
inline constexpr std::uint16_t ahrs_invalid = 1U << 1;
inline constexpr std::uint16_t esc_missing = 1U << 2;
inline constexpr std::uint16_t esc_error = 1U << 3;
inline constexpr std::uint16_t loop_late = 1U << 4;
inline constexpr std::uint16_t gains_invalid = 1U << 5;
}  // namespace health

/// A state transition or a refusal, at most one per step.
struct LoopEvent {
  enum class Kind : std::uint8_t { none = 0, transition = 1, refusal = 2 };
  Kind kind = Kind::none;
  LoopState from = LoopState::disarmed;
  LoopState to = LoopState::disarmed;
  Reason reason = Reason::none;
  constexpr bool operator==(const LoopEvent&) const = default;
};

/// Everything one step did, fixed size, for the telemetry queue.
template <typename S>
struct Telemetry {
  std::uint64_t t_us = 0;
  std::uint32_t step = 0;
  LoopState state = LoopState::disarmed;
  ControllerKind controller = ControllerKind::lqdg;
  std::uint16_t health = 0;            ///< health:: bits
  std::uint8_t esc_missing_mask = 0;   ///< bit i: ESC i missing
  std::uint8_t esc_error_mask = 0;     ///< bit i: ESC i in error
  SaturationFlags saturation{};
  LoopEvent event{};
  std::array<S, kAxisCount> angle{}, rate{};           ///< measured (rad, rad/s)
  std::array<S, kAxisCount> setpoint{}, reference{}, rate_reference{};
  std::array<S, kAxisCount> integrator{};              ///< z (rad s)
  std::array<S, kAxisCount> torque_demand{};           ///< controllers (N m)
  std::array<S, kAxisCount> torque{};                  ///< allocated by the mixer (N m)
  std::array<S, kAxisCount> torque_unallocated{};
  std::array<S, kRotorCount> omega{};                  ///< commanded rotor speeds (rad/s)
  std::array<std::uint16_t, kRotorCount> esc_command{};
  std::array<S, kRotorCount> esc_rpm{};
  S ahrs_age_s = S(0);
  S step_interval_s = S(0);  ///< time since the previous step (0 on the first)
  std::uint32_t late_steps = 0;
};

template <typename S>
struct LoopOutputs {
  std::array<std::uint16_t, kRotorCount> esc_command{};
  Telemetry<S> telemetry{};
};

/// Everything a loop needs, computed once at start-up (loop_setup.hpp makes it from a config).
template <typename S>
struct LoopSetup {
  S dt = S(0);                 ///< the control period (s), as configured (loop.period_s)
  std::uint64_t period_us = 0;  ///< the same period in whole µs, the runners' step (rounded)
  std::array<AxisGains<S>, kAxisCount> gains{};
  std::array<AxisLimits<S>, kAxisCount> limits{};
  MixerParams<S> mixer{};
  S bumpless_tau_s = S(0.5);
  ControllerKind initial_controller = ControllerKind::lqdg;
  std::uint64_t ahrs_timeout_us = 0;
  std::uint64_t esc_timeout_us = 0;
  std::uint64_t loop_late_us = 0;
  std::uint64_t operator_timeout_us = 0;  ///< failsafe.operator_timeout_s (0: never heard)
  S rest_rate = S(0);  ///< failsafe.rest_rate_dps in rad/s: at rest when every |rate| is below
  std::uint32_t arming_steps = 0;
  bool gains_ok = false;
  Message reason;  ///< why gains_ok is false
};

template <typename S>
class ControlLoop {
 public:
  explicit ControlLoop(const LoopSetup<S>& setup) : setup_(setup) {
    for (int a = 0; a < kAxisCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      axes_[i] = AxisController<S>(setup.gains[i], setup.limits[i], setup.dt, setup.bumpless_tau_s,
                                   setup.initial_controller);
    }
    controller_ = setup.initial_controller;
  }

  [[nodiscard]] LoopState state() const { return state_; }
  [[nodiscard]] const LoopSetup<S>& setup() const { return setup_; }
  [[nodiscard]] const AxisController<S>& axis(int a) const {
    return axes_[static_cast<std::size_t>(a)];
  }

  /// One period. Fills `out` completely.
  void step(const LoopInputs<S>& in, LoopOutputs<S>& out) {
    Telemetry<S>& t = out.telemetry;
    t = Telemetry<S>{};
    t.t_us = in.now_us;
    t.step = step_count_++;
    const std::uint16_t h = assess(in, t);
    t.health = h;

    // Operator requests and failsafe conditions: at most one event per step.
    const Reason fault = first_fault(h);
    // The arm interlock wants the operator heard from *before* the arm (the arm's own
    // heartbeat does not count: something must keep the watchdog fed once armed); the
    // watchdog counts this step's heartbeat too.
    const bool operator_was_there = operator_heard(in.now_us);
    if (in.command.heartbeat) {
      last_heartbeat_us_ = in.now_us;
      have_heartbeat_ = true;
    }
    const bool motors_on = state_ == LoopState::arming || state_ == LoopState::armed;
    const Request request = in.command.request;
    if (request == Request::disarm && motors_on) {
      transition(LoopState::disarmed, Reason::disarm_command, t);
    } else if (motors_on && fault != Reason::none) {
      transition(LoopState::failsafe, fault, t);
    } else if (motors_on && !operator_heard(in.now_us)) {
      transition(LoopState::failsafe, Reason::operator_lost, t);
    } else if (request == Request::reset) {
      const Reason ahrs = first_fault(h & (health::ahrs_invalid | health::ahrs_stale));
      if (state_ != LoopState::failsafe) {
        refuse(Reason::not_latched, t);
      } else if (ahrs != Reason::none) {
        refuse(ahrs, t);  // without an attitude, "at rest" cannot be known
      } else if (!at_rest(in.ahrs)) {
        refuse(Reason::not_at_rest, t);
      } else {
        transition(LoopState::disarmed, Reason::reset_command, t);
      }
    } else if (request == Request::arm) {
      if (state_ == LoopState::failsafe) {
        refuse(Reason::failsafe_latched, t);
      } else if (state_ != LoopState::disarmed) {
        refuse(Reason::already_armed, t);
      } else if ((h & health::gains_invalid) != 0) {
        refuse(Reason::gains_invalid, t);
      } else if (fault != Reason::none) {
        refuse(fault, t);
      } else if (!operator_was_there) {
        refuse(Reason::operator_lost, t);
      } else if (!at_rest(in.ahrs)) {
        refuse(Reason::not_at_rest, t);
      } else {
        transition(LoopState::arming, Reason::arm_command, t);
        ramp_step_ = 0;
      }
    }
    if (static_cast<int>(in.command.controller) < kControllerKindCount) {
      controller_ = in.command.controller;
    }

    MixerOutput<S> mix{};
    switch (state_) {
      case LoopState::disarmed:
      case LoopState::failsafe:
        break;  // rotors stopped: omega and commands stay 0
      case LoopState::arming: {
        const S frac = setup_.arming_steps == 0
                           ? S(1)
                           : static_cast<S>(ramp_step_) / static_cast<S>(setup_.arming_steps);
        const S w0 = setup_.mixer.omega_min;
        const S w1 = std::sqrt(setup_.mixer.omega_mean_sq);
        mix = uniform_speed(setup_.mixer, w0 + (w1 - w0) * std::min(frac, S(1)));
        if (ramp_step_ >= setup_.arming_steps && t.event.kind == LoopEvent::Kind::none) {
          transition(LoopState::armed, Reason::arming_complete, t);
          for (int a = 0; a < kAxisCount; ++a) {
            axes_[static_cast<std::size_t>(a)].reset(in.ahrs.angle[static_cast<std::size_t>(a)],
                                                     controller_);
          }
        }
        ++ramp_step_;
        break;
      }
      case LoopState::armed:
        mix = fly(in, t);
        break;
    }
    const bool rotors_on = state_ == LoopState::arming || state_ == LoopState::armed;
    for (int i = 0; i < kRotorCount; ++i) {
      const auto r = static_cast<std::size_t>(i);
      t.omega[r] = rotors_on ? mix.omega[r] : S(0);
      out.esc_command[r] = rotors_on ? esc_command(setup_.mixer, mix.omega[r]) : std::uint16_t{0};
      t.esc_command[r] = out.esc_command[r];
      t.esc_rpm[r] = in.esc[r].rpm;
    }
    t.state = state_;
    t.controller = controller_;
    t.saturation = mix.saturation;
    t.late_steps = late_steps_;
    for (int a = 0; a < kAxisCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      t.angle[i] = in.ahrs.angle[i];
      t.rate[i] = in.ahrs.rate[i];
      t.setpoint[i] = in.command.setpoint[i];
      t.torque[i] = mix.torque[i];
      t.torque_unallocated[i] = mix.unallocated[i];
    }
  }

 private:
  /// Health of the inputs at this step (and the loop's own timing).
  std::uint16_t assess(const LoopInputs<S>& in, Telemetry<S>& t) {
    std::uint16_t h = setup_.gains_ok ? 0 : health::gains_invalid;
    const AttitudeSample<S>& s = in.ahrs;
    if (!s.valid) {
      h |= health::ahrs_stale;
    } else {
      bool finite = true;
      for (int a = 0; a < kAxisCount; ++a) {
        const auto i = static_cast<std::size_t>(a);
        finite = finite && std::isfinite(s.angle[i]) && std::isfinite(s.rate[i]);
      }
      if (!finite) h |= health::ahrs_invalid;
      // A sample from the future is as untrustworthy as an old one.
      if (s.t_us > in.now_us || in.now_us - s.t_us > setup_.ahrs_timeout_us) h |= health::ahrs_stale;
      t.ahrs_age_s = s.t_us > in.now_us ? -static_cast<S>(s.t_us - in.now_us) * S(1e-6)
                                        : static_cast<S>(in.now_us - s.t_us) * S(1e-6);
    }
    for (int r = 0; r < kRotorCount; ++r) {
      const EscStatus<S>& e = in.esc[static_cast<std::size_t>(r)];
      const bool missing = !e.seen || e.last_us > in.now_us ||
                           in.now_us - e.last_us > setup_.esc_timeout_us;
      if (missing) t.esc_missing_mask = static_cast<std::uint8_t>(t.esc_missing_mask | (1U << r));
      if (e.seen && e.error) t.esc_error_mask = static_cast<std::uint8_t>(t.esc_error_mask | (1U << r));
    }
    if (t.esc_missing_mask != 0) h |= health::esc_missing;
    if (t.esc_error_mask != 0) h |= health::esc_error;
    if (have_previous_) {
      const bool back = in.now_us < previous_us_;
      const std::uint64_t gap = back ? 0 : in.now_us - previous_us_;
      t.step_interval_s = back ? -static_cast<S>(previous_us_ - in.now_us) * S(1e-6)
                               : static_cast<S>(gap) * S(1e-6);
      if (back || gap > setup_.loop_late_us) {
        h |= health::loop_late;
        ++late_steps_;
      }
    }
    have_previous_ = true;
    previous_us_ = in.now_us;
    return h;
  }

  /// Whether an operator heartbeat arrived within failsafe.operator_timeout_s of `now_us`.
  [[nodiscard]] bool operator_heard(std::uint64_t now_us) const {
    return have_heartbeat_ && now_us >= last_heartbeat_us_ &&
           now_us - last_heartbeat_us_ <= setup_.operator_timeout_us;
  }

  /// Every body rate of a usable sample below failsafe.rest_rate_dps (NaN is not at rest).
  [[nodiscard]] bool at_rest(const AttitudeSample<S>& s) const {
    if (!s.valid) return false;
    for (int a = 0; a < kAxisCount; ++a) {
      if (!(std::abs(s.rate[static_cast<std::size_t>(a)]) < setup_.rest_rate)) return false;
    }
    return true;
  }

  /// The failsafe reason for health `h`, most fundamental first.
  [[nodiscard]] static Reason first_fault(std::uint16_t h) {
    if (h & health::ahrs_invalid) return Reason::ahrs_invalid;
    if (h & health::ahrs_stale) return Reason::ahrs_stale;
    if (h & health::esc_error) return Reason::esc_error;
    if (h & health::esc_missing) return Reason::esc_missing;
    if (h & health::loop_late) return Reason::loop_late;
    return Reason::none;
  }

  void transition(LoopState to, Reason why, Telemetry<S>& t) {
    t.event = LoopEvent{LoopEvent::Kind::transition, state_, to, why};
    state_ = to;
  }
  void refuse(Reason why, Telemetry<S>& t) {
    t.event = LoopEvent{LoopEvent::Kind::refusal, state_, state_, why};
  }

  /// ARMED: controllers, mixer, anti-windup.
  MixerOutput<S> fly(const LoopInputs<S>& in, Telemetry<S>& t) {
    std::array<S, kAxisCount> u{};
    for (int a = 0; a < kAxisCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      u[i] = axes_[i].update(controller_, in.command.setpoint[i], in.ahrs.angle[i], in.ahrs.rate[i]);
      t.reference[i] = axes_[i].reference();
      t.rate_reference[i] = axes_[i].rate_reference();
      t.torque_demand[i] = u[i];
    }
    const MixerOutput<S> mix = allocate(setup_.mixer, u);
    for (int a = 0; a < kAxisCount; ++a) {
      const auto i = static_cast<std::size_t>(a);
      axes_[i].integrate(mix.saturation.positive(a), mix.saturation.negative(a), mix.torque[i]);
      t.integrator[i] = axes_[i].integrator();
    }
    return mix;
  }

  LoopSetup<S> setup_;
  std::array<AxisController<S>, kAxisCount> axes_{};
  LoopState state_ = LoopState::disarmed;
  ControllerKind controller_ = ControllerKind::lqdg;
  std::uint32_t step_count_ = 0;
  std::uint32_t ramp_step_ = 0;
  std::uint32_t late_steps_ = 0;
  std::uint64_t previous_us_ = 0;
  bool have_previous_ = false;
  std::uint64_t last_heartbeat_us_ = 0;
  bool have_heartbeat_ = false;
};

}  // namespace lqdg
