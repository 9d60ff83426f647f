// sil/sweep.cpp: lqdg-sweep's library. The same seed gives the same report whatever the thread
// count; shards merged give exactly the single run; the statistics on known answers; the spec.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "lqdg/control/loop_instances.hpp"
#include "lqdg/design/instances.hpp"
#include "lqdg/host/config_toml.hpp"
#include "sil/scenario.hpp"
#include "sil/sweep.hpp"

namespace lqdg::sil {
namespace {

const RigConfig& config() {
  static const RigConfig c = [] {
    auto r = host::load_config_file(std::string(LQDG_SOURCE_DIR) + "/config/rig.toml");
    EXPECT_TRUE(r) << r.message();
    return *r;
  }();
  return c;
}

const LoopSetup<double>& setup() {
  static const LoopSetup<double> s = make_loop_setup<double>(config());
  return s;
}

/// The default scenario, shortened so that a few sweeps stay cheap in CI.
Scenario short_scenario() {
  auto sc = load_scenario_file(std::string(LQDG_SOURCE_DIR) + "/sil/scenarios/default.toml");
  EXPECT_TRUE(sc) << sc.message();
  Scenario s = *sc;
  s.duration_s = 2.5;
  s.disturbances[0].t_s = 1.5;
  return s;
}

std::string report(unsigned threads, std::uint64_t shard = 0, std::uint64_t shards = 1,
                   SweepResult* out = nullptr) {
  SweepOptions o;
  o.draws = 6;
  o.seed = 7;
  o.threads = threads;
  o.shard = shard;
  o.shards = shards;
  o.controllers = {ControllerKind::lqdg, ControllerKind::lqr};
  const SweepResult r = run_sweep(config(), setup(), short_scenario(), SweepDistributions{},
                                  SweepSpec{}, o, nullptr);
  if (out != nullptr) *out = r;
  return sweep_json(r).dump(1);
}

TEST(Sweep, SameSeedSameBytesWhateverTheThreadCount) {
  SweepResult r1, r3, r64;
  const std::string one = report(1, 0, 1, &r1), three = report(3, 0, 1, &r3);
  EXPECT_EQ(one, three);
  EXPECT_NE(one.find("\"flights\""), std::string::npos);
  // As many workers fly as asked for (--threads 2 once flew on one: the calling thread only
  // reported progress), but not more than there are flights (6 draws x 2 controllers).
  EXPECT_EQ(r1.workers, 1U);
  EXPECT_EQ(r3.workers, 3U);
  EXPECT_EQ(report(64, 0, 1, &r64), one);
  EXPECT_EQ(r64.workers, 12U);
}

TEST(Sweep, ShardsMergedEqualTheSingleRun) {
  SweepResult a, b, c;
  const std::string single = report(2);
  (void)report(1, 0, 3, &a);
  (void)report(2, 1, 3, &b);
  (void)report(1, 2, 3, &c);
  // Through JSON, as lqdg-sweep merge reads the shards' files.
  std::vector<SweepResult> shards;
  for (const SweepResult* s : {&c, &a, &b}) {  // any order
    auto back = sweep_from_json(nlohmann::ordered_json::parse(sweep_json(*s).dump(1)));
    ASSERT_TRUE(back) << back.message();
    shards.push_back(*back);
  }
  const auto merged = merge_shards(shards);
  ASSERT_TRUE(merged) << merged.message();
  EXPECT_EQ(sweep_json(*merged).dump(1), single);
  // A missing shard, or one from another sweep, is refused.
  EXPECT_FALSE(merge_shards({shards[0], shards[1]}));
  SweepResult other = shards[0];
  other.options.seed = 8;
  EXPECT_FALSE(merge_shards({other, shards[1], shards[2]}));
}

TEST(Sweep, DesignFollowsEachDrawsRotorTimeConstant) {
  SweepOptions o;
  o.draws = 4;
  o.seed = 7;
  o.controllers = {ControllerKind::lqdg};
  o.design_follows_tau = true;
  // The designer sees the configuration with the draw's τ, once per draw.
  std::vector<double> taus;
  std::mutex m;
  const SweepDesigner record = [&](const RigConfig& c) {
    const std::lock_guard<std::mutex> lock(m);
    taus.push_back(c.design.rotor_tau_s);
    return make_loop_setup<double>(c);
  };
  o.threads = 1;
  const SweepResult one = run_sweep(config(), setup(), short_scenario(), SweepDistributions{},
                                    SweepSpec{}, o, nullptr, record);
  ASSERT_EQ(taus.size(), 4U);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(taus[i], one.draws[i].rotor_tau_s);
  o.threads = 3;
  const SweepResult three = run_sweep(config(), setup(), short_scenario(), SweepDistributions{},
                                      SweepSpec{}, o, nullptr, record);
  EXPECT_EQ(sweep_json(one).dump(1), sweep_json(three).dump(1));
  // Other gains than the configuration's: the flights differ from the fixed design's.
  SweepOptions fixed = o;
  fixed.design_follows_tau = false;
  const SweepResult f = run_sweep(config(), setup(), short_scenario(), SweepDistributions{},
                                  SweepSpec{}, fixed, nullptr, record);
  ASSERT_EQ(f.flights.size(), one.flights.size());
  bool differ = false;
  for (std::size_t i = 0; i < f.flights.size(); ++i) {
    differ = differ || f.flights[i].axes[0].iae_rad_s != one.flights[i].axes[0].iae_rad_s;
  }
  EXPECT_TRUE(differ);
  // The option is in the report, the replay command carries it, and it survives the round trip.
  const auto j = sweep_json(one);
  EXPECT_TRUE(j.at("options").at("design_follows_tau").get<bool>());
  EXPECT_NE(j.dump().find("--design-follows-tau"), std::string::npos);
  const auto back = sweep_from_json(nlohmann::ordered_json::parse(j.dump(1)));
  ASSERT_TRUE(back) << back.message();
  EXPECT_TRUE(back->options.design_follows_tau);
  // No gains for a draw: its flights fail with the reason, never with other gains.
  const SweepResult none = run_sweep(config(), setup(), short_scenario(), SweepDistributions{},
                                     SweepSpec{}, o, nullptr,
                                     [](const RigConfig&) { return LoopSetup<double>{}; });
  for (const SweepFlight& x : none.flights) {
    EXPECT_FALSE(x.flew);
    EXPECT_FALSE(x.pass);
    EXPECT_NE(x.failure.find("no valid gains"), std::string::npos) << x.failure;
  }
}

TEST(Sweep, DesignForSlowRotorsRaisesRdOnlyWhereTheGameNeedsIt) {
  // 20 ms (the configuration's): the configured gains, untouched.
  const LoopSetup<double> as_is = design_for_tau(config());
  ASSERT_TRUE(as_is.gains_ok);
  EXPECT_EQ(as_is.gains, setup().gains);
  // 80 ms: R_d = 16 has no saddle point there; R_d raised to 1.25 x the smallest admissible.
  RigConfig slow = config();
  slow.design.rotor_tau_s = 0.080;
  ASSERT_FALSE(make_loop_setup<double>(slow).gains_ok);
  const LoopSetup<double> raised = design_for_tau(slow);
  ASSERT_TRUE(raised.gains_ok) << raised.reason.c_str();
  const RigDesign<double> d = design_rig<double>(slow, true);
  RigConfig expect = slow;
  for (std::size_t a = 0; a < 3; ++a) {
    ASSERT_TRUE(std::isfinite(d.delay[a].rd_min));
    EXPECT_GT(d.delay[a].rd_min, slow.design.game[a].rd);
    expect.design.game[a].rd = std::max(slow.design.game[a].rd, kRdMarginOverMin * d.delay[a].rd_min);
  }
  EXPECT_EQ(raised.gains, make_loop_setup<double>(expect).gains);
}

TEST(Sweep, DrawsAreWithinTheirDistributionsAndReplayable) {
  const SweepDistributions d;
  const Scenario sc = short_scenario();
  for (std::uint64_t i = 0; i < 200; ++i) {
    const Draw x = make_draw(d, sc, 3, i);
    for (const double s : x.inertia_scale) EXPECT_TRUE(s >= 0.7 && s <= 1.3);
    EXPECT_TRUE(x.rotor_tau_s >= 0.01 && x.rotor_tau_s <= 0.08);
    EXPECT_TRUE(x.latency_s >= 0.0 && x.latency_s <= 0.01);
    EXPECT_TRUE(x.cg_offset_m >= 0.0 && x.cg_offset_m <= 0.005);
    EXPECT_TRUE(x.noise_scale >= 0.5 && x.noise_scale <= 3.0);
    const Scenario drawn = apply_draw(sc, x);
    EXPECT_TRUE(validate_scenario(drawn)) << validate_scenario(drawn).message();
    EXPECT_EQ(drawn.seed, x.seed);
  }
  // A draw depends on (seed, index) only.
  EXPECT_EQ(make_draw(d, sc, 3, 17).rotor_tau_s, make_draw(d, sc, 3, 17).rotor_tau_s);
  EXPECT_NE(make_draw(d, sc, 3, 17).rotor_tau_s, make_draw(d, sc, 4, 17).rotor_tau_s);
}

TEST(SweepStatistics, WilsonIntervalAndQuantiles) {
  // Wilson 95 % for 8 of 10: [0.4902, 0.9433] (e.g. statsmodels proportion_confint, "wilson").
  const Interval w = wilson95(8, 10);
  EXPECT_NEAR(w.lo, 0.49016, 1e-4);
  EXPECT_NEAR(w.hi, 0.94331, 1e-4);
  const Interval all = wilson95(1000, 1000);
  EXPECT_NEAR(all.hi, 1.0, 1e-12);
  EXPECT_NEAR(all.lo, 0.99617, 1e-4);
  // numpy.quantile([1, 2, 3, 4, 10], q) (linear): 0.25 -> 2, 0.5 -> 3, 0.95 -> 8.8.
  const std::vector<double> v{1, 2, 3, 4, 10};
  EXPECT_DOUBLE_EQ(quantile(v, 0.25), 2.0);
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 3.0);
  EXPECT_NEAR(quantile(v, 0.95), 8.8, 1e-12);
}

TEST(SweepSpec, JudgedItemByItem) {
  SweepFlight f;
  f.controller = ControllerKind::lqdg;
  f.flew = true;
  f.axes[0].settling_time_s = 1.0;
  f.axes[0].overshoot_pct = 5.0;
  f.axes[0].steady_state_error_rad = 2e-4;
  judge(f, SweepSpec{});
  EXPECT_TRUE(f.pass);
  EXPECT_NEAR(f.badness, 0.5, 1e-12);  // overshoot 5 of 10 %
  f.axes[1].steady_state_error_rad = -3e-3;  // 3 mrad off on pitch
  judge(f, SweepSpec{});
  EXPECT_FALSE(f.pass);
  EXPECT_EQ(f.reason, "pitch steady-state error");
  f.controller = ControllerKind::lqr;  // no integrator: its offset is not judged
  judge(f, SweepSpec{});
  EXPECT_TRUE(f.pass);
  f.axes[2].overshoot_pct = 1.0;  // a step that did not settle
  judge(f, SweepSpec{});
  EXPECT_FALSE(f.pass);
  EXPECT_EQ(f.reason, "yaw did not settle");
  f.flew = false;
  f.failure = "the rig diverged";
  judge(f, SweepSpec{});
  EXPECT_FALSE(f.pass);
  EXPECT_EQ(f.reason, "the rig diverged");
}

}  // namespace
}  // namespace lqdg::sil
