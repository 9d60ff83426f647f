// Monte Carlo sweeps of the SIL (lqdg-sweep; docs/robustness.md): N flights per controller of
// one scenario, each on a rig whose parameters are drawn from distributions around the
// configuration the gains were designed for, judged against a spec, summarised with success
// rates (95 % Wilson intervals), quantiles and the worst flights.
//
// Determinism: draw i's parameters and noise come from its own seed, splitmix64(seed + i), and
// flight results are stored by index, so the report is byte-identical for any thread count and
// for any split into shards (--shard i/N; merge_shards). Nothing that depends on the machine
// (wall time, threads) goes into the report; it goes into the run's side file.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/control/loop.hpp"
#include "lqdg/host/result.hpp"
#include "sil/metrics.hpp"
#include "sil/scenario.hpp"

namespace lqdg::sil {

struct Uniform {
  double lo = 0.0, hi = 0.0;
  [[nodiscard]] double at(double u) const { return lo + (hi - lo) * u; }
};

/// What is drawn per flight (uniform distributions; relative ones around the configuration).
struct SweepDistributions {
  double inertia_rel = 0.30;             ///< each axis × U(1 − x, 1 + x)
  Uniform rotor_tau_s{0.010, 0.080};     ///< the rotors' real time constant
  double thrust_rel = 0.15;              ///< thrust coefficient × U(1 ± x)
  double drag_rel = 0.15;                ///< drag coefficient × U(1 ± x)
  double esc_full_scale_rel = 0.10;      ///< the ESCs' real full scale × U(1 ± x)
  Uniform latency_s{0.0, 0.010};         ///< AHRS latency
  Uniform noise_scale{0.5, 3.0};         ///< × the scenario's angle and rate noise
  Uniform cg_offset_m{0.0, 0.005};       ///< centre of gravity below the gimbal centre
  double rotor_reaction_p = 0.5;         ///< probability that the reaction torque is on
  double disturbance_rel = 0.5;          ///< each disturbance's value × U(1 ± x)
  double disturbance_shift_s = 0.5;      ///< each disturbance's start + U(−x, +x), kept ≥ 0
};

/// The spec a flight is judged against.
struct SweepSpec {
  double settle_s = 3.0;        ///< every step settles (2 % band) within this
  double overshoot_pct = 10.0;  ///< and overshoots less
  double sse_rad = 1e-3;        ///< |steady-state error| below this (integrating controllers)
  double peak_rad = 0.0;        ///< |peak deviation| below this; 0: not judged
};

/// The controllers a sweep flies unless told otherwise.
inline constexpr std::array<ControllerKind, 3> kSweepControllers{
    ControllerKind::lqdg, ControllerKind::lqir, ControllerKind::lqr};

struct SweepOptions {
  std::uint64_t draws = 1000;
  std::uint64_t seed = 1;
  // From a static array rather than an initializer list: GCC 12 at -O2 reports the list's
  // backing array as maybe-uninitialized where the options are default-constructed.
  std::vector<ControllerKind> controllers =
      std::vector<ControllerKind>(kSweepControllers.begin(), kSweepControllers.end());
  unsigned threads = 0;  ///< 0: every core
  std::uint64_t shard = 0, shards = 1;
  int worst = 5;         ///< worst flights listed per controller
  /// Gains designed for each draw's rotor time constant (design.rotor_tau_s = the draw's τ,
  /// run_sweep's `design`), as a rig whose rotors were identified would fly; false: every
  /// draw flies the gains designed for the configuration.
  bool design_follows_tau = false;
};

/// Designs the loop's gains for a configuration (lqdg-sweep gives design_for_tau's rule).
using SweepDesigner = std::function<LoopSetup<double>(const RigConfig&)>;

/// R_d margin over the smallest admissible one, where design_for_tau has to raise R_d.
inline constexpr double kRdMarginOverMin = 1.25;

/// The gains a rig whose rotors were identified at `cfg.design.rotor_tau_s` flies
/// (lqdg-sweep --design-follows-tau, lqdg-sil --design-follows-tau): make_loop_setup of `cfg`;
/// where an axis' game has no saddle point at that τ with the configured R_d (slower rotors
/// need more), that axis' R_d is raised to kRdMarginOverMin × its smallest admissible value
/// and the gains designed again: the game keeps a certificate, for the larger γ = √R_d.
[[nodiscard]] LoopSetup<double> design_for_tau(const RigConfig& cfg);

/// One drawn rig (the values applied to the scenario).
struct Draw {
  std::uint64_t index = 0;
  std::uint64_t seed = 0;
  std::array<double, 3> inertia_scale{1, 1, 1};
  double rotor_tau_s = 0.0, thrust_scale = 1.0, drag_scale = 1.0, esc_scale = 1.0;
  double latency_s = 0.0, noise_scale = 1.0, cg_offset_m = 0.0;
  bool rotor_reaction = false;
  std::vector<double> disturbance_scale, disturbance_shift_s;
};

/// Draw `index` of a sweep with base `seed` (splitmix64(seed + index) seeds it).
[[nodiscard]] Draw make_draw(const SweepDistributions& d, const Scenario& sc, std::uint64_t seed,
                             std::uint64_t index);
/// The scenario as drawn: `base` with the draw's rig, sensor and disturbances, and its seed.
[[nodiscard]] Scenario apply_draw(const Scenario& base, const Draw& d);

/// One flight of a sweep.
struct SweepFlight {
  std::uint64_t index = 0;
  ControllerKind controller = ControllerKind::lqdg;
  bool flew = false;        ///< armed, never left ARMED, did not diverge
  std::string failure;      ///< why not
  bool pass = false;        ///< flew and met the spec
  std::string reason;       ///< the first spec item it missed
  double badness = 0.0;     ///< max over the spec items of value / limit (≥ 1: missed); inf: failed
  std::array<AxisMetrics, 3> axes{};
};

/// The whole result of a sweep or of a shard.
struct SweepResult {
  SweepOptions options;
  SweepDistributions dist;
  SweepSpec spec;
  std::string scenario_name;
  std::vector<Draw> draws;            ///< the draws this result holds, by index
  std::vector<SweepFlight> flights;   ///< draws × controllers, ordered by (index, controller)
  /// The worker threads that flew them (run_sweep; not in sweep.json, whose bytes do not
  /// depend on it): options.threads (0: every core) but at most one per flight.
  unsigned workers = 0;
};

/// Judges one flight's metrics against the spec.
void judge(SweepFlight& f, const SweepSpec& spec);

/// Runs the draws of options.shard (contiguous block shard·D/N .. (shard+1)·D/N) on
/// options.threads threads, calling `progress(done, total)` from the calling thread now and
/// then. `setup` must have valid gains. With options.design_follows_tau each draw flies the
/// gains `design` makes for cfg with design.rotor_tau_s = the draw's τ (a draw with no valid
/// gains there is not flown: its flights fail with the design's reason).
[[nodiscard]] SweepResult run_sweep(const RigConfig& cfg, const LoopSetup<double>& setup,
                                    const Scenario& sc, const SweepDistributions& dist,
                                    const SweepSpec& spec, const SweepOptions& options,
                                    const std::function<void(std::uint64_t, std::uint64_t)>& progress,
                                    const SweepDesigner& design = {});

/// The report (deterministic): options, spec, distributions, per controller the success rate
/// with its 95 % Wilson interval, quantiles per metric and axis, the worst flights with their
/// draw and seed, and every flight.
[[nodiscard]] nlohmann::ordered_json sweep_json(const SweepResult& r);
/// Reads a report (or a shard's) back.
[[nodiscard]] host::Result<SweepResult> sweep_from_json(const nlohmann::ordered_json& j);
/// Merges shard results of one sweep: same options but the shard, every draw exactly once.
[[nodiscard]] host::Result<SweepResult> merge_shards(const std::vector<SweepResult>& shards);

/// Wilson score interval of k successes in n at 95 % (z = 1.959964).
struct Interval {
  double lo = 0.0, hi = 0.0;
};
[[nodiscard]] Interval wilson95(std::uint64_t k, std::uint64_t n);
/// The q-quantile (0..1) of `v` by linear interpolation (type 7, numpy's default); v sorted.
[[nodiscard]] double quantile(const std::vector<double>& sorted, double q);

/// Distributions and spec from a sweep TOML file ([distributions], [spec]; docs/robustness.md).
[[nodiscard]] host::Result<void> load_sweep_file(const std::string& path, SweepDistributions& d,
                                                 SweepSpec& spec);

}  // namespace lqdg::sil
