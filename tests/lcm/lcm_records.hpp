// Test records for the LCM telemetry tests: loop records and truth records whose every field
// depends on the record's index and differs from every other field, and comparisons of the
// decoded lqdg_lcm messages against them, field by field (the first difference, named).
// Shared by tests/host/test_telemetry_lcm.cpp and tests/lcm/lcm_peer.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>

#include "lqdg/control/loop.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"
#include "lqdg/host/telemetry_lcm.hpp"

namespace lqdg_test {

/// A distinct double for field number `f` of record `i` (never equal for two (i, f) pairs).
inline double value(std::uint32_t i, int f) {
  return static_cast<double>(i) * 1.25 + static_cast<double>(f) * 1e-3 + 1e-7;
}

/// Records 10k + 3 carry a transition, 10k + 7 a refusal (with the longest reason name).
inline lqdg::Telemetry<double> make_telemetry(std::uint32_t i) {
  lqdg::Telemetry<double> t{};
  t.t_us = 1'000'000ULL + 2'000ULL * i;
  t.step = i;
  t.state = static_cast<lqdg::LoopState>(i % 4);
  t.controller = static_cast<lqdg::ControllerKind>((i / 4) % 4);
  t.health = static_cast<std::uint16_t>(i & 0x3FU);
  t.esc_missing_mask = static_cast<std::uint8_t>(i % 16);
  t.esc_error_mask = static_cast<std::uint8_t>((i / 16) % 16);
  t.saturation.bits = static_cast<std::uint8_t>((i * 5) & 0x3FU);
  if (i % 10 == 3) {
    t.event = {lqdg::LoopEvent::Kind::transition, lqdg::LoopState::armed,
               lqdg::LoopState::failsafe, lqdg::Reason::ahrs_stale};
  } else if (i % 10 == 7) {
    t.event = {lqdg::LoopEvent::Kind::refusal, lqdg::LoopState::failsafe,
               lqdg::LoopState::failsafe, lqdg::Reason::failsafe_latched};
  }
  int f = 0;
  for (auto* arr : {&t.angle, &t.rate, &t.setpoint, &t.reference, &t.rate_reference,
                    &t.integrator, &t.torque_demand, &t.torque, &t.torque_unallocated}) {
    for (double& x : *arr) x = value(i, f++);
  }
  for (double& x : t.omega) x = value(i, f++);
  for (double& x : t.esc_rpm) x = value(i, f++);
  for (std::size_t r = 0; r < t.esc_command.size(); ++r) {
    t.esc_command[r] = static_cast<std::uint16_t>((i * 7U + r * 1000U) % 8192U);
  }
  t.ahrs_age_s = value(i, f++);
  t.step_interval_s = value(i, f++);
  t.late_steps = i * 3U;
  return t;
}

/// The truth of record i's step: the same loop clock and step as make_telemetry(i).
inline lqdg::host::SimTruth make_truth(std::uint32_t i) {
  lqdg::host::SimTruth s{};
  s.t_us = 1'000'000ULL + 2'000ULL * i;
  s.step = i;
  int f = 100;
  for (double& x : s.angle) x = value(i, f++);
  for (double& x : s.rate) x = value(i, f++);
  for (double& x : s.rotor_speed) x = value(i, f++);
  for (double& x : s.disturbance) x = value(i, f++);
  return s;
}

namespace detail {
template <typename X>
auto printable(const X& x) {
  if constexpr (std::is_arithmetic_v<X>) {
    return +x;  // int8_t as a number, not a character
  } else {
    return x;
  }
}
template <typename A, typename B>
void field(std::ostringstream& out, const char* name, const A& got, const B& want) {
  if (out.tellp() == 0 && !(got == want)) {
    out.precision(17);
    out << name << ": got " << printable(got) << ", want " << printable(want);
  }
}
template <typename A, typename B, std::size_t N>
void array(std::ostringstream& out, const char* name, const A (&got)[N],
           const std::array<B, N>& want) {
  for (std::size_t k = 0; k < N; ++k) {
    const std::string n = std::string(name) + "[" + std::to_string(k) + "]";
    field(out, n.c_str(), got[k], static_cast<A>(want[k]));
  }
}
}  // namespace detail

/// The flight stamp a message must carry (LcmTelemetry::begin_flight(); armed_us -1 before the
/// flight's first transition to ARMED). Not checked where the receiver cannot know it (another
/// process's publisher): there the messages are compared with each other instead.
struct Flight {
  std::int64_t flight_id = 0;
  std::int64_t armed_us = -1;
};

/// "" if `m` carries `t` (and `dropped` as dropped_records), else the first field that differs.
/// With `flight`, flight_id and armed_us are compared too.
inline std::string diff(const lqdg_lcm::telemetry_t& m, const lqdg::Telemetry<double>& t,
                        std::int64_t dropped = 0, const Flight* flight = nullptr) {
  std::ostringstream o;
  using detail::array;
  using detail::field;
  field(o, "t_us", m.t_us, static_cast<std::int64_t>(t.t_us));
  field(o, "step", m.step, static_cast<std::int64_t>(t.step));
  if (flight != nullptr) {
    field(o, "flight_id", m.flight_id, flight->flight_id);
    field(o, "armed_us", m.armed_us, flight->armed_us);
  }
  field(o, "state", m.state, static_cast<std::int8_t>(t.state));
  field(o, "controller", m.controller, static_cast<std::int8_t>(t.controller));
  field(o, "health", m.health, static_cast<std::int32_t>(t.health));
  field(o, "esc_missing_mask", m.esc_missing_mask, static_cast<std::int16_t>(t.esc_missing_mask));
  field(o, "esc_error_mask", m.esc_error_mask, static_cast<std::int16_t>(t.esc_error_mask));
  field(o, "saturation", m.saturation, static_cast<std::int16_t>(t.saturation.bits));
  array(o, "angle", m.angle, t.angle);
  array(o, "rate", m.rate, t.rate);
  array(o, "setpoint", m.setpoint, t.setpoint);
  array(o, "reference", m.reference, t.reference);
  array(o, "rate_reference", m.rate_reference, t.rate_reference);
  array(o, "integrator", m.integrator, t.integrator);
  array(o, "torque_demand", m.torque_demand, t.torque_demand);
  array(o, "torque", m.torque, t.torque);
  array(o, "torque_unallocated", m.torque_unallocated, t.torque_unallocated);
  array(o, "omega", m.omega, t.omega);
  array(o, "esc_command", m.esc_command, t.esc_command);
  array(o, "esc_rpm", m.esc_rpm, t.esc_rpm);
  field(o, "ahrs_age_s", m.ahrs_age_s, t.ahrs_age_s);
  field(o, "step_interval_s", m.step_interval_s, t.step_interval_s);
  field(o, "late_steps", m.late_steps, static_cast<std::int64_t>(t.late_steps));
  field(o, "dropped_records", m.dropped_records, dropped);
  return o.str();
}

inline std::string diff(const lqdg_lcm::event_t& m, const lqdg::Telemetry<double>& t,
                        const Flight* flight = nullptr) {
  std::ostringstream o;
  using detail::field;
  const char* kind = t.event.kind == lqdg::LoopEvent::Kind::transition ? "transition"
                     : t.event.kind == lqdg::LoopEvent::Kind::refusal  ? "refusal"
                                                                       : "none";
  field(o, "t_us", m.t_us, static_cast<std::int64_t>(t.t_us));
  field(o, "step", m.step, static_cast<std::int64_t>(t.step));
  if (flight != nullptr) field(o, "flight_id", m.flight_id, flight->flight_id);
  field(o, "kind", m.kind, static_cast<std::int8_t>(t.event.kind));
  field(o, "from_state", m.from_state, static_cast<std::int8_t>(t.event.from));
  field(o, "to_state", m.to_state, static_cast<std::int8_t>(t.event.to));
  field(o, "reason", m.reason, static_cast<std::int8_t>(t.event.reason));
  field(o, "kind_name", m.kind_name, std::string(kind));
  field(o, "from_name", m.from_name, std::string(lqdg::to_string(t.event.from)));
  field(o, "to_name", m.to_name, std::string(lqdg::to_string(t.event.to)));
  field(o, "reason_name", m.reason_name, std::string(lqdg::to_string(t.event.reason)));
  return o.str();
}

inline std::string diff(const lqdg_lcm::sil_truth_t& m, const lqdg::host::SimTruth& s,
                        const Flight* flight = nullptr) {
  std::ostringstream o;
  using detail::array;
  detail::field(o, "t_us", m.t_us, static_cast<std::int64_t>(s.t_us));
  detail::field(o, "step", m.step, static_cast<std::int64_t>(s.step));
  if (flight != nullptr) {
    detail::field(o, "flight_id", m.flight_id, flight->flight_id);
    detail::field(o, "armed_us", m.armed_us, flight->armed_us);
  }
  array(o, "angle", m.angle, s.angle);
  array(o, "rate", m.rate, s.rate);
  array(o, "rotor_speed", m.rotor_speed, s.rotor_speed);
  array(o, "disturbance", m.disturbance, s.disturbance);
  return o.str();
}

}  // namespace lqdg_test
