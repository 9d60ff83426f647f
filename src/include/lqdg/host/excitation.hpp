// Identification excitation (docs/identification.md): a bounded chirp or PRBS added to one
// axis' attitude setpoint, shared by the SIL's [[excitation]] scenario tables (sil/scenario.hpp)
// and `lqdg-cmd hold --excite` on the rig, so both fly the same signal for the same text.
//   chirp: amplitude_deg sin(φ(t)), a logarithmic sweep from f0_hz to f1_hz over duration_s,
//          faded in and out over taper_s (raised cosine) so the setpoint has no step;
//   prbs:  ±amplitude_deg, a pseudo-random binary sequence whose sign can change every bit_s
//          (the bits come from splitmix64 of the seed, the axis and the bit index).
// The loop's setpoint slew (control.rate_limit_dps) must be able to follow it: check_flight
// refuses a chirp with 2π f1 A above the slew limit and a PRBS whose 2A step takes longer than
// one bit to slew, and an excitation that would reach control.angle_limit_deg.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

enum class ExcitationKind : std::uint8_t { chirp, prbs };
inline constexpr std::array<const char*, 2> kExcitationKindNames{"chirp", "prbs"};

struct Excitation {
  int axis = 0;                ///< 0 roll, 1 pitch, 2 yaw
  ExcitationKind kind = ExcitationKind::chirp;
  double amplitude_deg = 2.0;  ///< (0, kMaxExcitationDeg]
  double t_s = 0.0;            ///< start
  double duration_s = 20.0;    ///< > 0
  double f0_hz = 0.1;          ///< chirp: start frequency, > 0
  double f1_hz = 1.0;          ///< chirp: end frequency, > f0_hz, <= 50
  double taper_s = 0.5;        ///< chirp: fade in/out, [0, duration_s / 2]
  double bit_s = 0.25;         ///< prbs: bit time, (0, duration_s]
};
/// The largest excitation amplitude: the rig stays near level, where the gains were designed.
inline constexpr double kMaxExcitationDeg = 10.0;

/// The excitation's value at time t (deg; 0 outside [t_s, t_s + duration_s)).
double excitation_at(const Excitation& e, std::uint64_t seed, double t_s);

/// "roll:chirp:2:0.1-1.5@1:30" (AXIS:chirp:AMPLITUDE_DEG:F0-F1@START[:DURATION]) or
/// "pitch:prbs:2:0.25@1:30" (AXIS:prbs:AMPLITUDE_DEG:BIT_S@START[:DURATION]); DURATION defaults
/// to the Excitation default. `flag` names the option in the refusal ("--excitation").
Result<Excitation> parse_excitation(std::string_view s, std::string_view flag = "--excitation");

/// A refusal: the key (relative: "amplitude_deg") and why; ok() when there is none.
struct ExcitationCheck {
  std::string key, reason;
  [[nodiscard]] bool ok() const { return key.empty(); }
};
/// The excitation's own ranges, and that it ends by `end_s` (the end of the flight; infinity
/// for none).
ExcitationCheck check_excitation(const Excitation& e, double end_s);
/// What the rig configuration decides: setpoint (`base_deg`, the largest the excitation rides
/// on) + amplitude within control.angle_limit_deg, the slew within control.rate_limit_dps, f1 at
/// most a tenth of the loop rate, a PRBS bit at least two loop periods.
ExcitationCheck check_excitation_flight(const Excitation& e, double base_deg,
                                        const RigConfig& cfg);

}  // namespace lqdg::host
