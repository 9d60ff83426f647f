// Monte Carlo sweeps of the SIL (sweep.hpp).
#include "sil/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <thread>

#include "lqdg/control/loop_instances.hpp"
#include "lqdg/design/instances.hpp"
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/toml_reader.hpp"
#include "sil/outputs.hpp"
#include "sil/random.hpp"
#include "sil/simulation.hpp"

namespace lqdg::sil {

namespace {

using Json = nlohmann::ordered_json;
constexpr const char* kAxes[3] = {"roll", "pitch", "yaw"};
constexpr double kNotSettled = 100.0;  // badness of a step that did not settle
constexpr double kFailed = 1000.0;     // badness of a flight that did not fly

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

Json opt_json(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }
std::optional<double> opt_of(const Json& j) {
  if (j.is_null()) return std::nullopt;
  return j.get<double>();
}

Json metrics_to_json(const AxisMetrics& m) {
  Json j;
  j["settling_time_s"] = opt_json(m.settling_time_s);
  j["overshoot_pct"] = opt_json(m.overshoot_pct);
  j["steady_state_error_rad"] = opt_json(m.steady_state_error_rad);
  j["peak_deviation_rad"] = opt_json(m.peak_deviation_rad);
  j["iae_rad_s"] = m.iae_rad_s;
  j["control_effort"] = m.control_effort;
  j["saturation_fraction"] = m.saturation_fraction;
  j["settled"] = m.settled;
  return j;
}

AxisMetrics metrics_of(const Json& j) {
  AxisMetrics m;
  m.settling_time_s = opt_of(j.at("settling_time_s"));
  m.overshoot_pct = opt_of(j.at("overshoot_pct"));
  m.steady_state_error_rad = opt_of(j.at("steady_state_error_rad"));
  m.peak_deviation_rad = opt_of(j.at("peak_deviation_rad"));
  m.iae_rad_s = j.at("iae_rad_s").get<double>();
  m.control_effort = j.at("control_effort").get<double>();
  m.saturation_fraction = j.at("saturation_fraction").get<double>();
  m.settled = j.at("settled").get<bool>();
  return m;
}

Json draw_to_json(const Draw& d) {
  Json j;
  j["index"] = d.index;
  j["seed"] = d.seed;
  j["inertia_scale"] = d.inertia_scale;
  j["rotor_tau_s"] = d.rotor_tau_s;
  j["thrust_coeff_scale"] = d.thrust_scale;
  j["drag_coeff_scale"] = d.drag_scale;
  j["esc_full_scale_scale"] = d.esc_scale;
  j["latency_s"] = d.latency_s;
  j["noise_scale"] = d.noise_scale;
  j["cg_offset_m"] = d.cg_offset_m;
  j["rotor_reaction"] = d.rotor_reaction;
  j["disturbance_scale"] = d.disturbance_scale;
  j["disturbance_shift_s"] = d.disturbance_shift_s;
  return j;
}

Draw draw_of(const Json& j) {
  Draw d;
  d.index = j.at("index").get<std::uint64_t>();
  d.seed = j.at("seed").get<std::uint64_t>();
  d.inertia_scale = j.at("inertia_scale").get<std::array<double, 3>>();
  d.rotor_tau_s = j.at("rotor_tau_s").get<double>();
  d.thrust_scale = j.at("thrust_coeff_scale").get<double>();
  d.drag_scale = j.at("drag_coeff_scale").get<double>();
  d.esc_scale = j.at("esc_full_scale_scale").get<double>();
  d.latency_s = j.at("latency_s").get<double>();
  d.noise_scale = j.at("noise_scale").get<double>();
  d.cg_offset_m = j.at("cg_offset_m").get<double>();
  d.rotor_reaction = j.at("rotor_reaction").get<bool>();
  d.disturbance_scale = j.at("disturbance_scale").get<std::vector<double>>();
  d.disturbance_shift_s = j.at("disturbance_shift_s").get<std::vector<double>>();
  return d;
}

Json dist_to_json(const SweepDistributions& d) {
  Json j;
  j["inertia_rel"] = d.inertia_rel;
  j["rotor_tau_s"] = {d.rotor_tau_s.lo, d.rotor_tau_s.hi};
  j["thrust_rel"] = d.thrust_rel;
  j["drag_rel"] = d.drag_rel;
  j["esc_full_scale_rel"] = d.esc_full_scale_rel;
  j["latency_s"] = {d.latency_s.lo, d.latency_s.hi};
  j["noise_scale"] = {d.noise_scale.lo, d.noise_scale.hi};
  j["cg_offset_m"] = {d.cg_offset_m.lo, d.cg_offset_m.hi};
  j["rotor_reaction_p"] = d.rotor_reaction_p;
  j["disturbance_rel"] = d.disturbance_rel;
  j["disturbance_shift_s"] = d.disturbance_shift_s;
  return j;
}

Uniform uniform_of(const Json& j) { return Uniform{j.at(0).get<double>(), j.at(1).get<double>()}; }

SweepDistributions dist_of(const Json& j) {
  SweepDistributions d;
  d.inertia_rel = j.at("inertia_rel").get<double>();
  d.rotor_tau_s = uniform_of(j.at("rotor_tau_s"));
  d.thrust_rel = j.at("thrust_rel").get<double>();
  d.drag_rel = j.at("drag_rel").get<double>();
  d.esc_full_scale_rel = j.at("esc_full_scale_rel").get<double>();
  d.latency_s = uniform_of(j.at("latency_s"));
  d.noise_scale = uniform_of(j.at("noise_scale"));
  d.cg_offset_m = uniform_of(j.at("cg_offset_m"));
  d.rotor_reaction_p = j.at("rotor_reaction_p").get<double>();
  d.disturbance_rel = j.at("disturbance_rel").get<double>();
  d.disturbance_shift_s = j.at("disturbance_shift_s").get<double>();
  return d;
}

Json spec_to_json(const SweepSpec& s) {
  Json j;
  j["settle_s"] = s.settle_s;
  j["overshoot_pct"] = s.overshoot_pct;
  j["sse_rad"] = s.sse_rad;
  j["peak_rad"] = s.peak_rad;
  return j;
}

SweepSpec spec_of(const Json& j) {
  SweepSpec s;
  s.settle_s = j.at("settle_s").get<double>();
  s.overshoot_pct = j.at("overshoot_pct").get<double>();
  s.sse_rad = j.at("sse_rad").get<double>();
  s.peak_rad = j.at("peak_rad").get<double>();
  return s;
}

std::vector<std::string> controller_names(const std::vector<ControllerKind>& v) {
  std::vector<std::string> out;
  for (const ControllerKind k : v) out.emplace_back(to_string(k));
  return out;
}

/// The first draw index of shard i of N over D draws.
std::uint64_t shard_begin(std::uint64_t draws, std::uint64_t i, std::uint64_t n) {
  // floor(draws * i / n) without overflow: draws = q n + r, so it is q i + floor(r i / n)
  // (r, i < n; lqdg-sweep refuses more than 100,000 shards).
  return draws / n * i + (draws % n) * i / n;
}

}  // namespace

Draw make_draw(const SweepDistributions& d, const Scenario& sc, std::uint64_t seed,
               std::uint64_t index) {
  Draw out;
  out.index = index;
  out.seed = splitmix64(seed + index);
  NormalSource rng(out.seed);
  const auto rel = [&](double x) { return 1.0 + x * (2.0 * rng.uniform() - 1.0); };
  for (double& s : out.inertia_scale) s = rel(d.inertia_rel);
  out.rotor_tau_s = d.rotor_tau_s.at(rng.uniform());
  out.thrust_scale = rel(d.thrust_rel);
  out.drag_scale = rel(d.drag_rel);
  out.esc_scale = rel(d.esc_full_scale_rel);
  out.latency_s = d.latency_s.at(rng.uniform());
  out.noise_scale = d.noise_scale.at(rng.uniform());
  out.cg_offset_m = d.cg_offset_m.at(rng.uniform());
  out.rotor_reaction = rng.uniform() < d.rotor_reaction_p;
  for (std::size_t i = 0; i < sc.disturbances.size(); ++i) {
    out.disturbance_scale.push_back(rel(d.disturbance_rel));
    out.disturbance_shift_s.push_back(d.disturbance_shift_s * (2.0 * rng.uniform() - 1.0));
  }
  return out;
}

Scenario apply_draw(const Scenario& base, const Draw& d) {
  Scenario sc = base;
  sc.seed = d.seed;
  sc.plant.inertia_scale = d.inertia_scale;
  sc.plant.rotor_tau_s = d.rotor_tau_s;
  sc.plant.thrust_coeff_scale = d.thrust_scale;
  sc.plant.drag_coeff_scale = d.drag_scale;
  sc.plant.esc_full_scale_scale = d.esc_scale;
  sc.plant.cg_offset_m = d.cg_offset_m;
  sc.plant.rotor_reaction = d.rotor_reaction;
  sc.sensor.latency_s = d.latency_s;
  sc.sensor.angle_noise_deg *= d.noise_scale;
  sc.sensor.rate_noise_dps *= d.noise_scale;
  for (std::size_t i = 0; i < sc.disturbances.size() && i < d.disturbance_scale.size(); ++i) {
    sc.disturbances[i].value *= d.disturbance_scale[i];
    sc.disturbances[i].t_s = std::max(0.0, sc.disturbances[i].t_s + d.disturbance_shift_s[i]);
  }
  return sc;
}

void judge(SweepFlight& f, const SweepSpec& spec) {
  f.pass = false;
  f.reason.clear();
  if (!f.flew) {
    f.badness = kFailed;
    f.reason = f.failure.empty() ? "did not fly" : f.failure;
    return;
  }
  double bad = 0.0;
  std::string why;
  const auto item = [&](double ratio, const std::string& what) {
    if (ratio > bad) {
      bad = ratio;
      why = what;
    }
  };
  for (int a = 0; a < 3; ++a) {
    const AxisMetrics& m = f.axes[static_cast<std::size_t>(a)];
    const std::string axis = kAxes[a];
    if (m.overshoot_pct) {  // there was a step
      if (!m.settling_time_s) {
        item(kNotSettled, axis + " did not settle");
      } else {
        item(*m.settling_time_s / spec.settle_s, axis + " settling time");
      }
      item(*m.overshoot_pct / spec.overshoot_pct, axis + " overshoot");
    }
    if (integrates(f.controller) && m.steady_state_error_rad)
      item(std::abs(*m.steady_state_error_rad) / spec.sse_rad, axis + " steady-state error");
    if (spec.peak_rad > 0.0 && m.peak_deviation_rad)
      item(*m.peak_deviation_rad / spec.peak_rad, axis + " peak deviation");
  }
  f.badness = bad;
  f.pass = bad <= 1.0;
  if (!f.pass) f.reason = why;
}

LoopSetup<double> design_for_tau(const RigConfig& cfg) {
  LoopSetup<double> s = make_loop_setup<double>(cfg);
  if (s.gains_ok) return s;
  // The smallest admissible R_d per axis on the model the loop flies (design_rig's bisection).
  const RigDesign<double> d = design_rig<double>(cfg, true);
  RigConfig raised = cfg;
  bool any = false;
  for (int ai = 0; ai < kAxisCount; ++ai) {
    const auto a = static_cast<std::size_t>(ai);
    const double rd = cfg.design.game[a].rd;
    const double rd_min = cfg.design.model == DesignModel::delay_aware
                              ? d.delay[a].rd_min
                              : d.rd_scale_min[a] * rd;
    if (std::isfinite(rd_min) && rd < kRdMarginOverMin * rd_min) {
      raised.design.game[a].rd = kRdMarginOverMin * rd_min;
      any = true;
    }
  }
  return any ? make_loop_setup<double>(raised) : s;
}

SweepResult run_sweep(const RigConfig& cfg, const LoopSetup<double>& setup, const Scenario& sc,
                      const SweepDistributions& dist, const SweepSpec& spec,
                      const SweepOptions& options,
                      const std::function<void(std::uint64_t, std::uint64_t)>& progress,
                      const SweepDesigner& design) {
  SweepResult r;
  r.options = options;
  r.dist = dist;
  r.spec = spec;
  r.scenario_name = sc.name;
  const std::uint64_t n = std::max<std::uint64_t>(1, options.shards);
  const std::uint64_t b = shard_begin(options.draws, options.shard, n);
  const std::uint64_t e = shard_begin(options.draws, options.shard + 1, n);
  for (std::uint64_t i = b; i < e; ++i) r.draws.push_back(make_draw(dist, sc, options.seed, i));
  const std::size_t nc = options.controllers.size();
  const std::size_t jobs = r.draws.size() * nc;
  // The gains each draw flies: the configuration's, or designed for its rotor time constant
  // (a pure function of the draw: the same whatever the threads).
  std::vector<LoopSetup<double>> own;
  if (options.design_follows_tau) {  // without a designer no draw has gains: none flies
    own.reserve(r.draws.size());
    for (const Draw& d : r.draws) {
      RigConfig c = cfg;
      c.design.rotor_tau_s = d.rotor_tau_s;
      own.push_back(design ? design(c) : LoopSetup<double>{});
    }
  }
  r.flights.resize(jobs);
  std::atomic<std::size_t> next{0}, done{0};
  const auto worker = [&]() {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs) return;
      const Draw& d = r.draws[j / nc];
      SweepFlight& f = r.flights[j];
      f.index = d.index;
      f.controller = options.controllers[j % nc];
      const Scenario drawn = apply_draw(sc, d);
      const LoopSetup<double>& gains = own.empty() ? setup : own[j / nc];
      if (!gains.gains_ok) {  // no gains for this τ: not flown
        char tau[32];
        std::snprintf(tau, sizeof tau, "%.1f", d.rotor_tau_s * 1e3);
        f.flew = false;
        f.failure = std::string("no valid gains designed for the drawn rotor time constant (") +
                    tau + " ms): " + gains.reason.c_str();
      } else {
        const RunResult run = run_scenario(cfg, gains, drawn, f.controller);
        f.flew = run.ok;
        f.failure = run.failure;
        for (int a = 0; a < 3; ++a) f.axes[static_cast<std::size_t>(a)] = axis_metrics(drawn, run, a);
      }
      judge(f, spec);
      done.fetch_add(1);
    }
  };
  unsigned threads = options.threads != 0 ? options.threads : std::thread::hardware_concurrency();
  threads = std::max(1U, std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(1, jobs))));
  // One worker per thread asked for; with more than one, this thread only reports progress
  // (it used to take one of the workers' places: --threads 2 flew on one thread).
  std::vector<std::thread> pool;
  if (threads > 1) {
    for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  }
  r.workers = threads;
  if (threads == 1) {
    worker();
  } else {
    for (unsigned tick = 0; done.load() < jobs; ++tick) {  // progress every 0.2 s
      if (progress && tick % 10 == 0) progress(done.load(), jobs);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  for (std::thread& t : pool) t.join();
  if (progress) progress(jobs, jobs);
  return r;
}

Interval wilson95(std::uint64_t k, std::uint64_t n) {
  if (n == 0) return {0.0, 1.0};
  const double z = 1.959963984540054, nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double den = 1.0 + z * z / nn;
  const double centre = (p + z * z / (2.0 * nn)) / den;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z * z / (4.0 * nn * nn)) / den;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double quantile(const std::vector<double>& v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Json sweep_json(const SweepResult& r) {
  Json j;
  j["generator"] = "lqdg-sweep";
  j["scenario"] = r.scenario_name;
  Json o;
  o["draws"] = r.options.draws;
  o["seed"] = r.options.seed;
  o["controllers"] = controller_names(r.options.controllers);
  o["shard"] = r.options.shard;
  o["shards"] = r.options.shards;
  o["worst"] = r.options.worst;
  o["design_follows_tau"] = r.options.design_follows_tau;
  j["options"] = o;
  j["spec"] = spec_to_json(r.spec);
  j["distributions"] = dist_to_json(r.dist);
  std::map<std::uint64_t, const Draw*> by_index;
  for (const Draw& d : r.draws) by_index[d.index] = &d;
  Json summary;
  static constexpr const char* kMetricNames[] = {"settling_time_s", "overshoot_pct",
                                                 "abs_steady_state_error_rad", "peak_deviation_rad",
                                                 "iae_rad_s"};
  for (const ControllerKind k : r.options.controllers) {
    std::vector<const SweepFlight*> fl;
    for (const SweepFlight& f : r.flights)
      if (f.controller == k) fl.push_back(&f);
    std::uint64_t passed = 0, flew = 0;
    std::map<std::string, std::uint64_t> missed;
    for (const SweepFlight* f : fl) {
      passed += f->pass ? 1U : 0U;
      flew += f->flew ? 1U : 0U;
      if (!f->pass) ++missed[f->flew ? f->reason : std::string("did not fly")];
    }
    Json s;
    s["flights"] = fl.size();
    s["passed"] = passed;
    s["success_rate"] = fl.empty() ? 0.0 : static_cast<double>(passed) / static_cast<double>(fl.size());
    const Interval ci = wilson95(passed, fl.size());
    s["ci95"] = {ci.lo, ci.hi};
    s["flew"] = flew;
    Json mj = Json::object();
    for (const auto& [why, count] : missed) mj[why] = count;
    s["missed"] = mj;
    Json q = Json::object();
    for (int a = 0; a < 3; ++a) {
      Json qa = Json::object();
      for (int mi = 0; mi < 5; ++mi) {
        std::vector<double> v;
        for (const SweepFlight* f : fl) {
          if (!f->flew) continue;
          const AxisMetrics& m = f->axes[static_cast<std::size_t>(a)];
          std::optional<double> x;
          switch (mi) {
            case 0: x = m.settling_time_s; break;
            case 1: x = m.overshoot_pct; break;
            case 2: if (m.steady_state_error_rad) x = std::abs(*m.steady_state_error_rad); break;
            case 3: x = m.peak_deviation_rad; break;
            default: x = m.iae_rad_s; break;
          }
          if (x) v.push_back(*x);
        }
        if (v.empty()) continue;
        std::sort(v.begin(), v.end());
        Json qq;
        qq["n"] = v.size();
        qq["p05"] = quantile(v, 0.05);
        qq["p25"] = quantile(v, 0.25);
        qq["p50"] = quantile(v, 0.50);
        qq["p75"] = quantile(v, 0.75);
        qq["p95"] = quantile(v, 0.95);
        qq["max"] = v.back();
        qa[kMetricNames[mi]] = qq;
      }
      q[kAxes[a]] = qa;
    }
    s["quantiles"] = q;
    std::vector<const SweepFlight*> worst = fl;
    std::stable_sort(worst.begin(), worst.end(), [](const SweepFlight* a, const SweepFlight* b) {
      if (a->badness != b->badness) return a->badness > b->badness;
      return a->index < b->index;
    });
    if (worst.size() > static_cast<std::size_t>(std::max(0, r.options.worst)))
      worst.resize(static_cast<std::size_t>(std::max(0, r.options.worst)));
    Json w = Json::array();
    for (const SweepFlight* f : worst) {
      Json x;
      x["index"] = f->index;
      x["badness"] = f->badness;
      x["pass"] = f->pass;
      x["reason"] = f->reason;
      const auto it = by_index.find(f->index);
      if (it != by_index.end()) x["draw"] = draw_to_json(*it->second);
      x["replay"] = "lqdg-sil --sweep-seed " + std::to_string(r.options.seed) + " --draw " +
                    std::to_string(f->index) + " --controller " + to_string(f->controller) +
                    (r.options.design_follows_tau ? " --design-follows-tau" : "");
      w.push_back(x);
    }
    s["worst"] = w;
    summary[to_string(k)] = s;
  }
  j["summary"] = summary;
  Json draws = Json::array();
  for (const Draw& d : r.draws) draws.push_back(draw_to_json(d));
  j["draws"] = draws;
  Json flights = Json::array();
  for (const SweepFlight& f : r.flights) {
    Json x;
    x["index"] = f.index;
    x["controller"] = to_string(f.controller);
    x["flew"] = f.flew;
    x["failure"] = f.failure;
    x["pass"] = f.pass;
    x["reason"] = f.reason;
    x["badness"] = f.badness;
    Json ax;
    for (int a = 0; a < 3; ++a) ax[kAxes[a]] = metrics_to_json(f.axes[static_cast<std::size_t>(a)]);
    x["axes"] = ax;
    flights.push_back(x);
  }
  j["flights"] = flights;
  return j;
}

host::Result<SweepResult> sweep_from_json(const Json& j) {
  try {
    SweepResult r;
    if (j.at("generator").get<std::string>() != "lqdg-sweep")
      return host::error("not an lqdg-sweep report (\"generator\" is not \"lqdg-sweep\")");
    r.scenario_name = j.at("scenario").get<std::string>();
    const Json& o = j.at("options");
    r.options.draws = o.at("draws").get<std::uint64_t>();
    r.options.seed = o.at("seed").get<std::uint64_t>();
    r.options.controllers.clear();
    for (const Json& c : o.at("controllers")) {
      const auto k = controller_of(c.get<std::string>());
      if (!k) return host::error("options.controllers: unknown controller " + c.dump());
      r.options.controllers.push_back(*k);
    }
    r.options.shard = o.at("shard").get<std::uint64_t>();
    r.options.shards = o.at("shards").get<std::uint64_t>();
    r.options.worst = o.at("worst").get<int>();
    r.options.design_follows_tau = o.value("design_follows_tau", false);  // older reports: off
    r.spec = spec_of(j.at("spec"));
    r.dist = dist_of(j.at("distributions"));
    for (const Json& d : j.at("draws")) r.draws.push_back(draw_of(d));
    for (const Json& x : j.at("flights")) {
      SweepFlight f;
      f.index = x.at("index").get<std::uint64_t>();
      const auto k = controller_of(x.at("controller").get<std::string>());
      if (!k) return host::error("flights: unknown controller");
      f.controller = *k;
      f.flew = x.at("flew").get<bool>();
      f.failure = x.at("failure").get<std::string>();
      f.pass = x.at("pass").get<bool>();
      f.reason = x.at("reason").get<std::string>();
      f.badness = x.at("badness").get<double>();
      for (int a = 0; a < 3; ++a) f.axes[static_cast<std::size_t>(a)] = metrics_of(x.at("axes").at(kAxes[a]));
      r.flights.push_back(f);
    }
    if (r.flights.size() != r.draws.size() * r.options.controllers.size())
      return host::error("the report has " + std::to_string(r.flights.size()) + " flights for " +
                         std::to_string(r.draws.size()) + " draws and " +
                         std::to_string(r.options.controllers.size()) + " controllers");
    return r;
  } catch (const nlohmann::json::exception& e) {
    return host::error(std::string("not a valid lqdg-sweep report: ") + e.what());
  }
}

host::Result<SweepResult> merge_shards(const std::vector<SweepResult>& shards) {
  if (shards.empty()) return host::error("no shard to merge");
  const SweepResult& first = shards.front();
  const Json ref_dist = dist_to_json(first.dist), ref_spec = spec_to_json(first.spec);
  std::vector<const SweepResult*> order;
  for (const SweepResult& s : shards) {
    if (s.options.draws != first.options.draws || s.options.seed != first.options.seed ||
        s.options.controllers != first.options.controllers || s.options.shards != first.options.shards ||
        s.options.worst != first.options.worst ||
        s.options.design_follows_tau != first.options.design_follows_tau ||
        s.scenario_name != first.scenario_name ||
        dist_to_json(s.dist) != ref_dist || spec_to_json(s.spec) != ref_spec)
      return host::error("the shards are not of one sweep (draws, seed, controllers, shards, "
                         "scenario, spec and distributions must be equal)");
    order.push_back(&s);
  }
  std::sort(order.begin(), order.end(),
            [](const SweepResult* a, const SweepResult* b) { return a->options.shard < b->options.shard; });
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (order[i]->options.shard != i)
      return host::error("shard " + std::to_string(i) + " of " + std::to_string(first.options.shards) +
                         " is missing or given twice");
  }
  if (order.size() != first.options.shards)
    return host::error("got " + std::to_string(order.size()) + " shards of " +
                       std::to_string(first.options.shards));
  SweepResult out;
  out.options = first.options;
  out.options.shard = 0;
  out.options.shards = 1;
  out.dist = first.dist;
  out.spec = first.spec;
  out.scenario_name = first.scenario_name;
  std::uint64_t expect = 0;
  for (const SweepResult* s : order) {
    for (const Draw& d : s->draws) {
      if (d.index != expect) return host::error("draw " + std::to_string(expect) + " is missing");
      ++expect;
      out.draws.push_back(d);
    }
    out.flights.insert(out.flights.end(), s->flights.begin(), s->flights.end());
  }
  if (expect != out.options.draws)
    return host::error("the shards hold " + std::to_string(expect) + " of " +
                       std::to_string(out.options.draws) + " draws");
  return out;
}

host::Result<void> load_sweep_file(const std::string& path, SweepDistributions& d, SweepSpec& spec) {
  const host::Result<std::string> text = host::read_text_file(path, "sweep file", 1024 * 1024);
  if (!text) return text.error();
  host::Result<host::TomlDocument> doc = host::TomlDocument::parse(*text, path);
  if (!doc) return doc.error();
  host::TomlTable root = doc->root();
  const auto range = [&](host::TomlTable& t, const char* key, Uniform& u, const char* unit) {
    std::array<double, 2> v{u.lo, u.hi};
    if (!t.numbers(key, v, host::Need::optional, "[low, high]", unit)) return false;
    u = Uniform{v[0], v[1]};
    return true;
  };
  host::TomlTable dt = root.table("distributions", host::Need::optional);
  host::TomlTable st = root.table("spec", host::Need::optional);
  const bool ok =
      root.only({"distributions", "spec"}) &&
      dt.only({"inertia_rel", "rotor_tau_s", "thrust_rel", "drag_rel", "esc_full_scale_rel",
               "latency_s", "noise_scale", "cg_offset_m", "rotor_reaction_p", "disturbance_rel",
               "disturbance_shift_s"}) &&
      dt.number("inertia_rel", d.inertia_rel, host::Need::optional, "a fraction, 0..0.9") &&
      range(dt, "rotor_tau_s", d.rotor_tau_s, "s") &&
      dt.number("thrust_rel", d.thrust_rel, host::Need::optional, "a fraction") &&
      dt.number("drag_rel", d.drag_rel, host::Need::optional, "a fraction") &&
      dt.number("esc_full_scale_rel", d.esc_full_scale_rel, host::Need::optional, "a fraction") &&
      range(dt, "latency_s", d.latency_s, "s") && range(dt, "noise_scale", d.noise_scale, "a factor") &&
      range(dt, "cg_offset_m", d.cg_offset_m, "m") &&
      dt.number("rotor_reaction_p", d.rotor_reaction_p, host::Need::optional, "a probability") &&
      dt.number("disturbance_rel", d.disturbance_rel, host::Need::optional, "a fraction") &&
      dt.number("disturbance_shift_s", d.disturbance_shift_s, host::Need::optional, "s") &&
      st.only({"settle_s", "overshoot_pct", "sse_rad", "peak_rad"}) &&
      st.number("settle_s", spec.settle_s, host::Need::optional, "s") &&
      st.number("overshoot_pct", spec.overshoot_pct, host::Need::optional, "%") &&
      st.number("sse_rad", spec.sse_rad, host::Need::optional, "rad") &&
      st.number("peak_rad", spec.peak_rad, host::Need::optional, "rad; 0: not judged");
  if (!ok) return doc->error();
  const auto frac = [](double x) { return std::isfinite(x) && x >= 0.0 && x <= 0.9; };
  const auto bad = [&](const std::string& key, const std::string& why) {
    return host::error(path + ": " + key + ": " + why);
  };
  if (!frac(d.inertia_rel)) return bad("distributions.inertia_rel", "must be in [0, 0.9]");
  if (!frac(d.thrust_rel)) return bad("distributions.thrust_rel", "must be in [0, 0.9]");
  if (!frac(d.drag_rel)) return bad("distributions.drag_rel", "must be in [0, 0.9]");
  if (!frac(d.esc_full_scale_rel)) return bad("distributions.esc_full_scale_rel", "must be in [0, 0.9]");
  if (!frac(d.disturbance_rel)) return bad("distributions.disturbance_rel", "must be in [0, 0.9]");
  const auto rng_ok = [](const Uniform& u, double lo, double hi) {
    return std::isfinite(u.lo) && std::isfinite(u.hi) && u.lo <= u.hi && u.lo >= lo && u.hi <= hi;
  };
  if (!rng_ok(d.rotor_tau_s, 0.0, 1.0)) return bad("distributions.rotor_tau_s", "must be low <= high in [0, 1] s");
  if (!rng_ok(d.latency_s, 0.0, 0.05)) return bad("distributions.latency_s", "must be low <= high in [0, 0.05] s");
  if (!rng_ok(d.noise_scale, 0.0, 100.0)) return bad("distributions.noise_scale", "must be low <= high in [0, 100]");
  if (!rng_ok(d.cg_offset_m, -0.1, 0.1)) return bad("distributions.cg_offset_m", "must be low <= high in [-0.1, 0.1] m");
  if (!(d.rotor_reaction_p >= 0.0 && d.rotor_reaction_p <= 1.0))
    return bad("distributions.rotor_reaction_p", "must be in [0, 1]");
  if (!(d.disturbance_shift_s >= 0.0 && d.disturbance_shift_s <= 100.0))
    return bad("distributions.disturbance_shift_s", "must be in [0, 100] s");
  if (!(spec.settle_s > 0.0 && spec.settle_s <= 1e4)) return bad("spec.settle_s", "must be in (0, 1e4] s");
  if (!(spec.overshoot_pct > 0.0 && spec.overshoot_pct <= 1e4)) return bad("spec.overshoot_pct", "must be in (0, 1e4]");
  if (!(spec.sse_rad > 0.0 && spec.sse_rad <= 10.0)) return bad("spec.sse_rad", "must be in (0, 10] rad");
  if (!(spec.peak_rad >= 0.0 && spec.peak_rad <= 10.0)) return bad("spec.peak_rad", "must be in [0, 10] rad");
  return host::ok();
}

}  // namespace lqdg::sil
