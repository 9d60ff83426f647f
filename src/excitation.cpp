// Identification excitation signals and their checks (lqdg/host/excitation.hpp).
#include "lqdg/host/excitation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "lqdg/base/units.hpp"
#include "lqdg/host/text_format.hpp"

namespace lqdg::host {

namespace {

bool parse_number(std::string_view s, double& out) {
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, out);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(out);
}

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

constexpr std::array<const char*, 3> kAxes{"roll", "pitch", "yaw"};

}  // namespace

Result<Excitation> parse_excitation(std::string_view s, std::string_view flag) {
  // AXIS:KIND:AMPLITUDE:BAND@START[:DURATION], BAND = F0-F1 (chirp) or BIT_S (prbs)
  const auto fail = [&]() -> Result<Excitation> {
    return error(std::string(flag) + " " + quoted_prefix(s) +
                 ": expected AXIS:chirp:AMPLITUDE_DEG:F0-F1@START[:DURATION] or "
                 "AXIS:prbs:AMPLITUDE_DEG:BIT_S@START[:DURATION], e.g. "
                 "roll:chirp:2:0.1-1.5@1:30");
  };
  const std::size_t c1 = s.find(':');
  const std::size_t c2 = c1 == std::string_view::npos ? c1 : s.find(':', c1 + 1);
  const std::size_t c3 = c2 == std::string_view::npos ? c2 : s.find(':', c2 + 1);
  const std::size_t at = c3 == std::string_view::npos ? c3 : s.find('@', c3 + 1);
  if (at == std::string_view::npos) return fail();
  const std::size_t c4 = s.find(':', at + 1);
  int axis = -1;
  for (std::size_t i = 0; i < kAxes.size(); ++i) {
    if (s.substr(0, c1) == kAxes[i]) axis = static_cast<int>(i);
  }
  const std::string_view kind = s.substr(c1 + 1, c2 - c1 - 1);
  Excitation e;
  if (axis < 0 || !parse_number(s.substr(c2 + 1, c3 - c2 - 1), e.amplitude_deg)) return fail();
  e.axis = axis;
  const std::string_view band = s.substr(c3 + 1, at - c3 - 1);
  if (kind == "chirp") {
    e.kind = ExcitationKind::chirp;
    const std::size_t dash = band.find('-');
    if (dash == std::string_view::npos || !parse_number(band.substr(0, dash), e.f0_hz) ||
        !parse_number(band.substr(dash + 1), e.f1_hz)) {
      return fail();
    }
  } else if (kind == "prbs") {
    e.kind = ExcitationKind::prbs;
    if (!parse_number(band, e.bit_s)) return fail();
  } else {
    return fail();
  }
  const std::string_view t = c4 == std::string_view::npos ? s.substr(at + 1)
                                                          : s.substr(at + 1, c4 - at - 1);
  if (!parse_number(t, e.t_s)) return fail();
  if (c4 != std::string_view::npos && !parse_number(s.substr(c4 + 1), e.duration_s)) return fail();
  return e;
}

double excitation_at(const Excitation& e, std::uint64_t seed, double t_s) {
  const double tau = t_s - e.t_s;
  if (!(tau >= 0.0) || !(tau < e.duration_s)) return 0.0;
  if (e.kind == ExcitationKind::prbs) {
    const auto bit = static_cast<std::uint64_t>(std::floor(tau / e.bit_s));
    const std::uint64_t h =
        splitmix64(splitmix64(seed ^ (0x5EED0000ULL + static_cast<std::uint64_t>(e.axis))) ^ bit);
    return (h >> 63U) != 0U ? e.amplitude_deg : -e.amplitude_deg;
  }
  // logarithmic sweep: f(τ) = f0 k^(τ/T), k = f1/f0; φ = 2π f0 T (k^(τ/T) - 1) / ln k
  const double T = e.duration_s;
  const double lnk = std::log(e.f1_hz / e.f0_hz);
  const double phase = 2.0 * kPi * e.f0_hz * T * (std::exp(lnk * tau / T) - 1.0) / lnk;
  double w = 1.0;
  if (e.taper_s > 0.0) {
    const double edge = std::min(tau, T - tau);
    if (edge < e.taper_s) w = 0.5 - 0.5 * std::cos(kPi * edge / e.taper_s);
  }
  return w * e.amplitude_deg * std::sin(phase);
}

ExcitationCheck check_excitation(const Excitation& e, double end) {
  const auto bad = [](const char* key, std::string why) { return ExcitationCheck{key, std::move(why)}; };
  if (e.axis < 0 || e.axis > 2) return bad("axis", "must be roll, pitch or yaw");
  if (!std::isfinite(e.amplitude_deg) || !(e.amplitude_deg > 0.0) ||
      e.amplitude_deg > kMaxExcitationDeg) {
    return bad("amplitude_deg", "must be in (0, 10] deg: the rig must stay near level, where the "
                                "gains were designed");
  }
  if (!std::isfinite(e.t_s) || e.t_s < 0.0) return bad("t_s", "must be finite and >= 0");
  if (!std::isfinite(e.duration_s) || !(e.duration_s > 0.0)) {
    return bad("duration_s", "must be finite and > 0");
  }
  if (e.t_s + e.duration_s > end * (1.0 + 1e-12)) {
    return bad("duration_s", format("the excitation ends at %g s, after the end of the flight "
                                    "(%g s); end it by then",
                                    e.t_s + e.duration_s, end));
  }
  if (e.kind == ExcitationKind::chirp) {
    if (!std::isfinite(e.f0_hz) || !(e.f0_hz > 0.0)) return bad("f0_hz", "must be > 0");
    if (!std::isfinite(e.f1_hz) || !(e.f1_hz > e.f0_hz) || e.f1_hz > 50.0) {
      return bad("f1_hz", "must be above f0_hz and at most 50 Hz");
    }
    if (!std::isfinite(e.taper_s) || e.taper_s < 0.0 || e.taper_s > 0.5 * e.duration_s) {
      return bad("taper_s", "must be in [0, duration_s / 2]");
    }
  } else if (!std::isfinite(e.bit_s) || !(e.bit_s > 0.0) || e.bit_s > e.duration_s) {
    return bad("bit_s", "must be in (0, duration_s]");
  }
  return {};
}

ExcitationCheck check_excitation_flight(const Excitation& e, double base, const RigConfig& cfg) {
  const auto a = static_cast<std::size_t>(std::clamp(e.axis, 0, 2));
  const double dt = cfg.loop.period_s;
  const double limit = cfg.control.angle_limit_deg[a];
  if (base + e.amplitude_deg > limit * (1.0 + 1e-12)) {
    return {"amplitude_deg", format("%g deg on a setpoint of up to %g deg reaches beyond "
                                    "control.angle_limit_deg[%zu] = %g deg; the loop would clamp it",
                                    e.amplitude_deg, base, a, limit)};
  }
  const double slew = cfg.control.rate_limit_dps[a];
  if (e.kind == ExcitationKind::chirp) {
    const double fastest = 2.0 * kPi * e.f1_hz * e.amplitude_deg;
    if (fastest > slew * (1.0 + 1e-12)) {
      return {"f1_hz", format("at %g Hz a %g deg chirp slews at %g deg/s, faster than "
                              "control.rate_limit_dps[%zu] = %g deg/s, so the loop would flatten "
                              "it; lower f1_hz to at most %g Hz or the amplitude",
                              e.f1_hz, e.amplitude_deg, fastest, a, slew,
                              slew / (2.0 * kPi * e.amplitude_deg))};
    }
    if (e.f1_hz > 0.1 / dt) {
      return {"f1_hz", format("%g Hz is above a tenth of the loop rate (%g Hz)", e.f1_hz, 0.1 / dt)};
    }
  } else {
    const double ramp = 2.0 * e.amplitude_deg / slew;
    if (e.bit_s < ramp * (1.0 - 1e-12) || e.bit_s < 2.0 * dt) {
      return {"bit_s", format("%g s is shorter than the %g s the loop takes to slew a %g deg "
                              "step at control.rate_limit_dps[%zu] = %g deg/s (or than two loop "
                              "periods); each bit would end before its level is reached",
                              e.bit_s, ramp, 2.0 * e.amplitude_deg, a, slew)};
    }
  }
  return {};
}

}  // namespace lqdg::host
