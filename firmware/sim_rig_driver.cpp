// lqdg-fw --sim-rig (sim_rig_driver.hpp).
#include "firmware/sim_rig_driver.hpp"

#include <algorithm>

#include "sil/scenario.hpp"
#include "sil/simulation.hpp"

namespace lqdg::firmware {

namespace {

/// The rig of `cfg` with the SIL's default plant and sensor (a default Scenario: AHRS noise,
/// latency and rate, rotor lag), at `initial_deg`.
sil::SimRigParams params_of(const RigConfig& cfg, const SimRigOptions& o) {
  sil::Scenario sc{};
  sc.initial_deg = o.initial_deg;
  return sil::rig_params(cfg, sc);
}

}  // namespace

SimRigDriver::SimRigDriver(const RigConfig& cfg, const SimRigOptions& o, std::uint64_t period_us)
    : params_(params_of(cfg, o)),
      o_(o),
      period_us_(period_us == 0 ? 1 : period_us),
      substeps_(sil::Scenario{}.plant.substeps) {}

void SimRigDriver::start(std::uint64_t t0_us) {
  t0_us_ = t0_us;
  rig_ = std::make_unique<sil::SimRig>(params_, t0_us);
  rig_->set_time(t0_us);  // the bus clock starts at 0 otherwise
}

void SimRigDriver::before_step(std::uint64_t now_us) {
  sil::SimRig& rig = *rig_;
  // The plant up to now, in pieces of at most one period (the AHRS measures and sends inside).
  while (rig.now() < now_us) {
    const std::uint64_t to = std::min(now_us, rig.now() + period_us_);
    const auto n = static_cast<int>(
        std::max<std::uint64_t>(1, (static_cast<std::uint64_t>(substeps_) * (to - rig.now()) +
                                    period_us_ - 1) / period_us_));
    (void)rig.advance(to, omega_cmd_, disturbance_, n);
  }
  rig.set_time(now_us);
  if (rig.held() && rig.rotors_at(o_.release_fraction)) {
    rig.release();
    event_ = "sim rig: rotors at hover speed, rig released";
  }
  if (!rig.held() && o_.ahrs_stop_s >= 0.0 && rig.flight_time_s(now_us) >= o_.ahrs_stop_s &&
      !ahrs_silent_) {
    rig.set_ahrs_silent(true);
    ahrs_silent_ = true;
    event_ = "sim rig: the AHRS falls silent (--sim-ahrs-stop)";
  }
  rig.deliver_ahrs();
  rig.publish_escs();
}

void SimRigDriver::after_step() { omega_cmd_ = rig_->receive_escs(); }

const char* SimRigDriver::take_event() {
  const char* e = event_;
  event_ = nullptr;
  return e;
}

SimRigStatus SimRigDriver::status() const {
  SimRigStatus s;
  if (!rig_) return s;
  s.released = !rig_->held();
  s.release_s = s.released ? static_cast<double>(rig_->release_us() - t0_us_) * 1e-6 : -1.0;
  s.ahrs_silent = ahrs_silent_;
  s.angle = rig_->state().euler;
  s.bus_frames = rig_->bus().stack_frames() + rig_->bus().device_frames();
  s.bus_dropped = rig_->bus().dropped();
  s.esc_commands = rig_->escs().commands();
  return s;
}

}  // namespace lqdg::firmware
