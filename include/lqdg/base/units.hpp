// The project's one set of constants and unit conversions: π, degrees ↔ radians, rpm ↔ rad/s.
//
// Configuration files and people speak degrees and rpm; the core computes in radians and rad/s.
// Every conversion in the project goes through these, so a value converted in the firmware, the
// SIL and a tool is the same double, bit for bit.
#pragma once

namespace lqdg {

inline constexpr double kPi = 3.14159265358979323846;  ///< == std::numbers::pi
inline constexpr double kRadPerDeg = kPi / 180.0;      ///< x_deg * kRadPerDeg is in rad
inline constexpr double kDegPerRad = 180.0 / kPi;      ///< x_rad * kDegPerRad is in deg
/// 2π / 60: x_rpm * kRadPerSPerRpm is in rad/s.
inline constexpr double kRadPerSPerRpm = 0.10471975511965977;
static_assert(kRadPerSPerRpm - 2.0 * kPi / 60.0 < 1e-17 && 2.0 * kPi / 60.0 - kRadPerSPerRpm < 1e-17);

/// Rotor speed in rpm from rad/s (ω · 60 / 2π).
[[nodiscard]] constexpr double rpm_from_rad_s(double omega) { return omega * 60.0 / (2.0 * kPi); }

}  // namespace lqdg
