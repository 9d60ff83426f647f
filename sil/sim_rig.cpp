// The simulated rig (sim_rig.hpp).
#include "sil/sim_rig.hpp"

#include <algorithm>
#include <cmath>

#include "lqdg/base/units.hpp"

namespace lqdg::sil {

SimRigParams SimRigParams::from_config(const RigConfig& cfg) {
  SimRigParams p;
  p.plant = PlantParams::from_config(cfg);
  p.ahrs_node_id = static_cast<std::uint8_t>(cfg.can.ahrs_node_id);
  p.escs.full_scale_rad_s = cfg.esc.full_scale_rpm * kRadPerSPerRpm;
  for (std::size_t i = 0; i < 4; ++i) {
    if (cfg.can.esc_node_ids[i] != 0) p.escs.node_id[i] = static_cast<std::uint8_t>(cfg.can.esc_node_ids[i]);
  }
  return p;
}

PlantState state_from_deg(const std::array<double, 3>& euler_deg,
                          const std::array<double, 3>& rate_dps) {
  PlantState s{};
  for (std::size_t a = 0; a < 3; ++a) {
    s.euler[a] = euler_deg[a] * kRadPerDeg;
    s.rate[a] = rate_dps[a] * kRadPerDeg;
  }
  return s;
}

namespace {

/// The initial state as the operator holds it: at rest (the rates come at the release).
PlantState at_rest(PlantState s) {
  s.rate = Vec3{};
  return s;
}

std::uint64_t us_of(double seconds) {
  return static_cast<std::uint64_t>(std::llround(seconds * 1e6));
}

}  // namespace

SimRig::SimRig(const SimRigParams& p, std::uint64_t start_us)
    : start_us_(start_us),
      initial_(p.initial),
      plant_(p.plant, at_rest(p.initial)),
      ahrs_(p.ahrs),
      ahrs_node_id_(p.ahrs_node_id),
      // the model's own fallback for a rate <= 0 (AhrsModel)
      ahrs_period_us_(static_cast<std::uint64_t>(
          std::llround(1e6 / (p.ahrs.rate_hz > 0.0 ? p.ahrs.rate_hz : 500.0)))),
      ahrs_latency_us_(us_of(std::max(0.0, p.ahrs.latency_s))),
      next_sample_us_(start_us),
      escs_(p.escs),
      origin_us_(start_us) {}

void SimRig::deliver_ahrs() {
  const std::uint64_t us = now();
  dronecan::AhrsSolution m{};
  while (ahrs_.pop(since_start_s(us), m)) {
    if (ahrs_silent_) continue;
    std::array<dronecan::CanFrame, 13> frames{};
    const std::size_t n = solution_frames(m, ahrs_node_id_, ahrs_tid_, frames);
    for (std::size_t k = 0; k < n; ++k) (void)bus_.device_send(frames[k], us);
  }
}

void SimRig::hold() {
  PlantState s = plant_.state();
  s.euler = initial_.euler;
  s.rate = Vec3{};
  plant_.set_state(s);
}

void SimRig::step_plant(double dt_s, const Vec4& omega_cmd, const Vec3& torque_nm) {
  plant_.step(dt_s, omega_cmd, torque_nm);
  if (held()) hold();
}

Vec3 SimRig::advance(std::uint64_t to_us, const Vec4& omega_cmd, Disturbance& disturbance,
                     int substeps) {
  const std::uint64_t from = now();
  const std::uint64_t span_us = to_us - from;
  const double span = static_cast<double>(span_us) * 1e-6;
  Vec3 d_mean{};
  std::uint64_t cur = from;
  while (cur < to_us) {
    if (next_sample_us_ <= cur) {
      (void)ahrs_.sample(since_start_s(cur), plant_.state());
      next_sample_us_ += ahrs_period_us_;
    }
    std::uint64_t next = std::min(to_us, next_sample_us_);
    // the newest sample's delivery inside the piece: stop there to put its frames on the bus
    // on time (a sample delivered later than the next measurement, latency > 1/rate, goes out
    // at the first deliver_ahrs() after its delivery time instead)
    const std::uint64_t last_sample = next_sample_us_ - ahrs_period_us_;
    const std::uint64_t delivery = last_sample + ahrs_latency_us_;
    if (ahrs_latency_us_ > 0 && delivery > cur && delivery < next) next = delivery;
    const double a = flight_time_s(cur), b = flight_time_s(next);
    const Vec3 d = held() ? Vec3{} : disturbance.mean(a, b);
    // this piece's share of the period's RK4 steps, rounded half up in integers
    const std::uint64_t share =
        (2U * static_cast<std::uint64_t>(substeps) * (next - cur) + span_us) / (2U * span_us);
    plant_.set_substeps(static_cast<int>(share));
    step_plant(b - a, omega_cmd, d);
    for (std::size_t i = 0; i < 3; ++i) d_mean[i] += d[i] * (b - a) / span;
    cur = next;
    if (cur == delivery) {
      set_time(cur);
      deliver_ahrs();
    }
  }
  set_time(to_us);
  return d_mean;
}

bool SimRig::rotors_at(double fraction) const {
  const double omega_mean = plant_.params().omega_mean();
  bool at = true;
  for (const double w : plant_.state().omega) at = at && w >= fraction * omega_mean;
  return at;
}

void SimRig::release() {
  // The operator lets go with the scenario's initial body rates (initial.rate_dps): the hold
  // kept them at zero, the release gives them back, so what is flown (and recorded from this
  // step on) starts from the initial state as configured.
  PlantState s = plant_.state();
  s.rate = initial_.rate;
  plant_.set_state(s);
  released_ = true;
  release_us_ = now();
  origin_us_ = release_us_;
}

}  // namespace lqdg::sil
