// The control loop's state machine, failsafes, arming refusals, determinism, saturation
// handling and in-flight controller switches, against the linear rig (support/linear_rig.hpp).
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/control/loop.hpp"
#include "support/linear_rig.hpp"

namespace lqdg {
namespace {

using test::LinearRig;
constexpr double kDeg = kPi / 180.0;

const LoopSetup<double>& default_setup() {
  static const LoopSetup<double> s = make_loop_setup<double>(default_rig_config());
  return s;
}

/// An armed rig, level, after `settle_s` of holding.
LinearRig<double> armed_rig(double settle_s = 0.2) {
  LinearRig<double> rig(default_setup());
  EXPECT_TRUE(rig.arm());
  for (int k = 0; k < static_cast<int>(settle_s / 0.002); ++k) rig.step();
  return rig;
}

bool all_stopped(const LoopOutputs<double>& out) {
  for (auto c : out.esc_command)
    if (c != 0) return false;
  return true;
}

TEST(LoopStates, DisarmedUntilArmedThenRampsToTheMeanSpeed) {
  ASSERT_TRUE(default_setup().gains_ok) << default_setup().reason.c_str();
  LinearRig<double> rig(default_setup());
  for (int k = 0; k < 10; ++k) {
    rig.step();
    EXPECT_EQ(rig.loop.state(), LoopState::disarmed);
    EXPECT_TRUE(all_stopped(rig.out));
    EXPECT_EQ(rig.out.telemetry.health, 0) << "healthy inputs";
  }
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.loop.state(), LoopState::arming);
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::transition, LoopState::disarmed, LoopState::arming,
                       Reason::arm_command}));
  const auto& mix = default_setup().mixer;
  EXPECT_NEAR(rig.out.telemetry.omega[0], mix.omega_min, 1e-9);  // the ramp starts at idle
  double previous = 0;
  int steps = 1;
  while (rig.loop.state() == LoopState::arming && steps < 10000) {
    const double w = rig.out.telemetry.omega[0];
    EXPECT_GE(w, previous);  // monotonic ramp, all rotors together
    EXPECT_EQ(rig.out.telemetry.omega[1], w);
    EXPECT_EQ(rig.out.telemetry.torque_demand[0], 0.0);
    previous = w;
    rig.step();
    ++steps;
  }
  EXPECT_EQ(rig.loop.state(), LoopState::armed);
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::arming_complete);
  EXPECT_NEAR(steps * 0.002, 2.0, 0.005);  // failsafe.arming_ramp_s
  EXPECT_GT(rig.out.telemetry.omega[0], previous);
  EXPECT_NEAR(rig.out.telemetry.omega[0], std::sqrt(mix.omega_mean_sq), 1e-9);  // ends at Ω_mean
  // Level and at rest: the rotors hold the mean speed.
  for (int k = 0; k < 100; ++k) rig.step();
  EXPECT_NEAR(rig.out.telemetry.omega[2], std::sqrt(mix.omega_mean_sq), 0.5);
  EXPECT_EQ(rig.out.telemetry.event.kind, LoopEvent::Kind::none);

  rig.in.command.request = Request::disarm;
  rig.step();
  EXPECT_EQ(rig.loop.state(), LoopState::disarmed);
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::disarm_command);
  EXPECT_TRUE(all_stopped(rig.out));
}

TEST(LoopStates, ArmIsRefusedWithTheReason) {
  // Already armed.
  auto rig = armed_rig();
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::refusal, LoopState::armed, LoopState::armed,
                       Reason::already_armed}));
  EXPECT_EQ(rig.loop.state(), LoopState::armed);

  // AHRS never seen.
  LinearRig<double> r2(default_setup());
  r2.before_step = [](LinearRig<double>& r) { r.in.ahrs.valid = false; };
  r2.in.command.request = Request::arm;
  r2.step();
  EXPECT_EQ(r2.out.telemetry.event.kind, LoopEvent::Kind::refusal);
  EXPECT_EQ(r2.out.telemetry.event.reason, Reason::ahrs_stale);
  EXPECT_EQ(r2.loop.state(), LoopState::disarmed);
  EXPECT_TRUE(all_stopped(r2.out));

  // An ESC that never reported.
  LinearRig<double> r3(default_setup());
  r3.in.esc[2].seen = false;
  r3.in.command.request = Request::arm;
  r3.step();
  EXPECT_EQ(r3.out.telemetry.event.reason, Reason::esc_missing);
  EXPECT_EQ(r3.out.telemetry.esc_missing_mask, 1U << 2);
  EXPECT_EQ(r3.loop.state(), LoopState::disarmed);
}

TEST(LoopStates, LostSaddlePointAtALongerPeriodRefusesToArm) {
  // The paper's Table 1 roll weights keep a saddle point at 2 ms and lose it at 5 ms, on the
  // paper's double-integrator model (config/paper-table1.toml sets it: its R_d is not
  // admissible on the delay-aware default at any period).
  RigConfig paper = default_rig_config();
  paper.design.model = DesignModel::double_integrator;
  paper.design.game[0] = GameAxisWeights{{7.91, 631.86, 214.28, 0.0}, 1.0, 1.2577};
  paper.loop.period_s = 0.002;
  EXPECT_TRUE(make_loop_setup<double>(paper).gains_ok) << make_loop_setup<double>(paper).reason.c_str();
  paper.loop.period_s = 0.005;
  const auto s = make_loop_setup<double>(paper);
  ASSERT_FALSE(s.gains_ok);
  EXPECT_NE(std::strstr(s.reason.c_str(), "roll LQIR-DG"), nullptr) << s.reason.c_str();
  EXPECT_NE(std::strstr(s.reason.c_str(), "no_saddle_point"), nullptr) << s.reason.c_str();
  for (const auto& g : s.gains) EXPECT_EQ(g, AxisGains<double>{});  // no gain leaks out

  LinearRig<double> rig(s, paper);
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::gains_invalid);
  EXPECT_NE(rig.out.telemetry.health & health::gains_invalid, 0);
  EXPECT_EQ(rig.loop.state(), LoopState::disarmed);
  EXPECT_TRUE(all_stopped(rig.out));
}

TEST(LoopStates, InvalidConfigAndPaperAugmentationRefuseToArm) {
  RigConfig bad = default_rig_config();
  bad.mixer.omega_max_rpm = 2000;  // below the mean
  const auto s = make_loop_setup<double>(bad);
  EXPECT_FALSE(s.gains_ok);
  EXPECT_NE(std::strstr(s.reason.c_str(), "mixer.omega_max_rpm"), nullptr) << s.reason.c_str();

  RigConfig four = default_rig_config();
  four.design.augmentation = Augmentation::paper_4state;
  for (auto& g : four.design.game) g.q = {7.91, 0.01, 631.85, 214.28};
  const auto f = make_loop_setup<double>(four);
  EXPECT_FALSE(f.gains_ok);
  EXPECT_NE(std::strstr(f.reason.c_str(), "not_stabilizable"), nullptr) << f.reason.c_str();
}

/// Runs an armed rig until FAILSAFE; returns the step index at which it happened (-1: never).
int steps_to_failsafe(LinearRig<double>& rig, int max_steps) {
  for (int k = 0; k < max_steps; ++k) {
    rig.step();
    if (rig.loop.state() == LoopState::failsafe) return k;
  }
  return -1;
}

TEST(Failsafe, AhrsSilenceWithinOnePeriodOfTheTimeout) {
  auto rig = armed_rig();
  const std::uint64_t last = rig.t_us;  // the last sample the AHRS sends
  rig.before_step = [last](LinearRig<double>& r) { r.in.ahrs.t_us = last; };
  const int k = steps_to_failsafe(rig, 1000);
  ASSERT_GE(k, 0);
  // Stale means older than ahrs_timeout_s (20 ms = 10 periods): the first step with an age
  // above it is step 11 after the last sample (age 22 ms), not a step later.
  const double age = rig.out.telemetry.ahrs_age_s;
  EXPECT_GT(age, 0.020);
  EXPECT_LE(age, 0.020 + 0.002 + 1e-9);
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::transition, LoopState::armed, LoopState::failsafe,
                       Reason::ahrs_stale}));
  EXPECT_TRUE(all_stopped(rig.out));  // the documented failsafe action: rotors stopped
}

TEST(Failsafe, NanInTheSampleOnTheSameStep) {
  auto rig = armed_rig();
  int calls = 0;
  rig.before_step = [&calls](LinearRig<double>& r) {
    if (++calls == 5) r.in.ahrs.rate[1] = std::numeric_limits<double>::quiet_NaN();
  };
  const int k = steps_to_failsafe(rig, 100);
  EXPECT_EQ(k, 4);  // the 5th step, the one that saw the NaN
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::ahrs_invalid);
  EXPECT_TRUE(all_stopped(rig.out));
  for (double w : rig.out.telemetry.omega) EXPECT_EQ(w, 0.0);
}

TEST(Failsafe, EscErrorFlagOnTheSameStep) {
  auto rig = armed_rig();
  int calls = 0;
  rig.before_step = [&calls](LinearRig<double>& r) {
    if (++calls == 3) r.in.esc[1].error = true;
  };
  EXPECT_EQ(steps_to_failsafe(rig, 100), 2);
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::esc_error);
  EXPECT_EQ(rig.out.telemetry.esc_error_mask, 1U << 1);
  EXPECT_TRUE(all_stopped(rig.out));
}

TEST(Failsafe, EscSilenceAfterItsTimeout) {
  auto rig = armed_rig();
  const std::uint64_t last = rig.t_us;
  rig.before_step = [last](LinearRig<double>& r) { r.in.esc[3].last_us = last; };
  const int k = steps_to_failsafe(rig, 1000);
  // Missing means silent for longer than esc_timeout_s = 100 ms: at k = 50 the status is
  // exactly 100 ms old, at k = 51 (102 ms) the loop fails safe.
  EXPECT_EQ(k, 51);
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::esc_missing);
}

TEST(Failsafe, LateLoopAndTimeGoingBack) {
  auto rig = armed_rig();
  rig.t_us += 12'000;  // a 14 ms gap > loop_late_s = 10 ms
  rig.step();
  EXPECT_EQ(rig.loop.state(), LoopState::failsafe);
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::loop_late);
  EXPECT_EQ(rig.out.telemetry.late_steps, 1U);
  EXPECT_NEAR(rig.out.telemetry.step_interval_s, 0.014, 1e-12);

  auto back = armed_rig();
  back.t_us -= 10'000;
  back.before_step = [](LinearRig<double>& r) { r.in.ahrs.t_us = r.in.now_us; };
  back.step();
  EXPECT_EQ(back.loop.state(), LoopState::failsafe);
  EXPECT_EQ(back.out.telemetry.event.reason, Reason::loop_late);

  // A gap just inside the limit is fine.
  auto ok = armed_rig();
  ok.t_us += 7'000;  // 9 ms
  ok.step();
  EXPECT_EQ(ok.loop.state(), LoopState::armed);
}

TEST(Failsafe, LatchedUntilAnExplicitResetAtRest) {
  auto rig = armed_rig();
  int calls = 0;
  rig.before_step = [&calls](LinearRig<double>& r) {
    if (++calls == 2) r.in.esc[0].error = true;
  };
  ASSERT_GE(steps_to_failsafe(rig, 10), 0);
  rig.before_step = nullptr;  // inputs healthy again
  rig.in.esc[0].error = false;
  for (int k = 0; k < 500; ++k) {
    rig.step();
    ASSERT_EQ(rig.loop.state(), LoopState::failsafe);
    ASSERT_TRUE(all_stopped(rig.out));
  }
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::failsafe_latched);
  EXPECT_EQ(rig.loop.state(), LoopState::failsafe);
  // Disarm + arm does not clear it: a disarm leaves FAILSAFE latched (the rotors are already
  // stopped; nothing to report), and the arm after it is refused again.
  rig.in.command.request = Request::disarm;
  rig.step();
  EXPECT_EQ(rig.loop.state(), LoopState::failsafe);
  EXPECT_EQ(rig.out.telemetry.event.kind, LoopEvent::Kind::none);
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::refusal, LoopState::failsafe, LoopState::failsafe,
                       Reason::failsafe_latched}));
  // A stream of arms changes nothing either.
  for (int k = 0; k < 100; ++k) {
    rig.in.command.request = Request::arm;
    rig.step();
    ASSERT_EQ(rig.loop.state(), LoopState::failsafe);
    ASSERT_TRUE(all_stopped(rig.out));
  }
  // Reset while the frame still swings: refused.
  rig.rate[1] = 10 * kDeg;  // 10 deg/s > failsafe.rest_rate_dps
  rig.in.command.request = Request::reset;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::refusal, LoopState::failsafe, LoopState::failsafe,
                       Reason::not_at_rest}));
  // At rest: the reset leaves FAILSAFE, and the rig can fly again.
  rig.rate = {};
  rig.in.command.request = Request::reset;
  rig.step();
  EXPECT_EQ(rig.loop.state(), LoopState::disarmed);
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::transition, LoopState::failsafe, LoopState::disarmed,
                       Reason::reset_command}));
  EXPECT_TRUE(all_stopped(rig.out));
  EXPECT_TRUE(rig.arm());
}

TEST(Failsafe, ResetIsRefusedOutsideFailsafeAndWithoutAnAttitude) {
  LinearRig<double> rig(default_setup());
  rig.in.command.request = Request::reset;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::refusal, LoopState::disarmed, LoopState::disarmed,
                       Reason::not_latched}));
  auto armed = armed_rig();
  armed.in.command.request = Request::reset;
  armed.step();
  EXPECT_EQ(armed.out.telemetry.event.reason, Reason::not_latched);
  EXPECT_EQ(armed.loop.state(), LoopState::armed);

  // In FAILSAFE because the AHRS went silent: no attitude, so "at rest" cannot be known.
  auto silent = armed_rig();
  const std::uint64_t last = silent.t_us;
  silent.before_step = [last](LinearRig<double>& r) { r.in.ahrs.t_us = last; };
  ASSERT_GE(steps_to_failsafe(silent, 100), 0);
  silent.in.command.request = Request::reset;
  silent.step();
  EXPECT_EQ(silent.out.telemetry.event.reason, Reason::ahrs_stale);
  EXPECT_EQ(silent.loop.state(), LoopState::failsafe);
}

TEST(OperatorWatchdog, HeartbeatStopsWhileArmedFailsafeWithinTimeoutPlusOnePeriod) {
  auto rig = armed_rig();
  const std::uint64_t last_heartbeat = rig.t_us;  // the next step is the last one heard
  rig.step();
  rig.in.command.heartbeat = false;
  const int k = steps_to_failsafe(rig, 1000);
  ASSERT_GE(k, 0);
  const std::uint64_t gap = rig.out.telemetry.t_us - last_heartbeat;
  EXPECT_GT(gap, 500'000U);            // failsafe.operator_timeout_s = 0.5 s, not earlier
  EXPECT_LE(gap, 500'000U + 2'000U);   // and within one period of it
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::transition, LoopState::armed, LoopState::failsafe,
                       Reason::operator_lost}));
  EXPECT_TRUE(all_stopped(rig.out));
  for (double w : rig.out.telemetry.omega) EXPECT_EQ(w, 0.0);
  // The operator coming back does not clear it.
  rig.in.command.heartbeat = true;
  for (int j = 0; j < 10; ++j) rig.step();
  EXPECT_EQ(rig.loop.state(), LoopState::failsafe);
}

TEST(OperatorWatchdog, AlsoWhileArmingAndAHeartbeatInTimeKeepsItArmed) {
  LinearRig<double> rig(default_setup());
  rig.step();
  rig.in.command.request = Request::arm;
  rig.step();
  ASSERT_EQ(rig.loop.state(), LoopState::arming);
  // Heartbeats 0.4 s apart (inside the 0.5 s timeout): still ramping.
  for (int k = 1; k <= 600; ++k) {
    rig.in.command.heartbeat = k % 200 == 0;
    rig.step();
    ASSERT_NE(rig.loop.state(), LoopState::failsafe) << "step " << k;
  }
  rig.in.command.heartbeat = false;
  EXPECT_GE(steps_to_failsafe(rig, 400), 0);
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::operator_lost);
  EXPECT_EQ(rig.out.telemetry.event.from, LoopState::arming);
}

TEST(OperatorWatchdog, ArmNeedsTheOperatorHeardBeforeTheArm) {
  // Never heard: refused.
  LinearRig<double> rig(default_setup());
  rig.in.command.heartbeat = false;
  rig.step();
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::operator_lost);
  EXPECT_EQ(rig.loop.state(), LoopState::disarmed);
  // The arm's own heartbeat does not count (nothing would keep the watchdog fed).
  rig.in.command.request = Request::arm;
  rig.in.command.heartbeat = true;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::operator_lost);
  // Heard one step before: accepted.
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::arm_command);
  EXPECT_EQ(rig.loop.state(), LoopState::arming);

  // Heard, but longer ago than the timeout: refused.
  LinearRig<double> old(default_setup());
  old.step();
  old.in.command.heartbeat = false;
  for (int k = 0; k < 251; ++k) old.step();  // 502 ms later
  old.in.command.request = Request::arm;
  old.step();
  EXPECT_EQ(old.out.telemetry.event.reason, Reason::operator_lost);
}

TEST(ArmInterlock, RefusedUnlessTheRigIsAtRest) {
  LinearRig<double> rig(default_setup());
  rig.step();
  rig.rate[2] = -6 * kDeg;  // yawing at 6 deg/s > failsafe.rest_rate_dps = 5
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event,
            (LoopEvent{LoopEvent::Kind::refusal, LoopState::disarmed, LoopState::disarmed,
                       Reason::not_at_rest}));
  rig.rate[2] = -4 * kDeg;  // below: accepted
  rig.in.command.request = Request::arm;
  rig.step();
  EXPECT_EQ(rig.out.telemetry.event.reason, Reason::arm_command);
}

template <typename T, std::size_t N>
bool same_bits(const std::array<T, N>& a, const std::array<T, N>& b) {
  return std::memcmp(a.data(), b.data(), sizeof(T) * N) == 0;
}

bool same_bits(const Telemetry<double>& a, const Telemetry<double>& b) {
  return a.t_us == b.t_us && a.step == b.step && a.state == b.state &&
         a.controller == b.controller && a.health == b.health && a.saturation == b.saturation &&
         a.event == b.event && same_bits(a.angle, b.angle) && same_bits(a.rate, b.rate) &&
         same_bits(a.reference, b.reference) && same_bits(a.rate_reference, b.rate_reference) &&
         same_bits(a.integrator, b.integrator) && same_bits(a.torque_demand, b.torque_demand) &&
         same_bits(a.torque, b.torque) && same_bits(a.torque_unallocated, b.torque_unallocated) &&
         same_bits(a.omega, b.omega) && same_bits(a.esc_command, b.esc_command) &&
         std::memcmp(&a.ahrs_age_s, &b.ahrs_age_s, sizeof(double)) == 0;
}

TEST(Loop, DeterministicBitForBit) {
  // Two loops fed the same noisy inputs (setpoints, controller switches, a failsafe, its
  // reset and a re-arm, heartbeats every 0.1 s) produce identical outputs.
  ControlLoop<double> a(default_setup()), b(default_setup());
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.01);
  LoopInputs<double> in;
  for (auto& e : in.esc) e.seen = true;
  LoopOutputs<double> oa, ob;
  int different = 0;
  for (int k = 0; k < 20000; ++k) {
    in.now_us = 1000 + 2000ULL * static_cast<std::uint64_t>(k);
    in.ahrs.valid = true;
    in.ahrs.t_us = in.now_us;
    for (int i = 0; i < 3; ++i) {
      in.ahrs.angle[static_cast<std::size_t>(i)] = noise(rng);
      in.ahrs.rate[static_cast<std::size_t>(i)] = noise(rng);
      in.command.setpoint[static_cast<std::size_t>(i)] = (k / 3000) % 2 ? 0.1 : -0.05;
    }
    for (auto& e : in.esc) e.last_us = in.now_us;
    in.esc[0].error = k == 12000;
    in.command.request = (k == 5 || k == 12500) ? Request::arm : (k == 12400 ? Request::reset : Request::none);
    in.command.heartbeat = k % 50 == 0;
    in.command.controller = static_cast<ControllerKind>((k / 1700) % 3);
    a.step(in, oa);
    b.step(in, ob);
    if (!same_bits(oa.telemetry, ob.telemetry) || !same_bits(oa.esc_command, ob.esc_command)) ++different;
  }
  EXPECT_EQ(different, 0);
  EXPECT_EQ(a.state(), LoopState::armed);  // the sequence really flew
}

TEST(Loop, BumplessSwitchInFlight) {
  auto rig = armed_rig();
  rig.disturbance = {0.05, -0.03, 0.02};
  rig.in.command.setpoint = {5 * kDeg, -3 * kDeg, 10 * kDeg};
  for (int k = 0; k < 600; ++k) rig.step();
  for (ControllerKind to : {ControllerKind::lqr, ControllerKind::lqir, ControllerKind::lqdg}) {
    auto twin = rig;  // keeps the old controller
    twin.step();
    rig.in.command.controller = to;
    rig.step();
    EXPECT_EQ(rig.out.telemetry.controller, to);
    for (int a = 0; a < 3; ++a) {
      const auto i = static_cast<std::size_t>(a);
      EXPECT_NEAR(rig.out.telemetry.torque_demand[i], twin.out.telemetry.torque_demand[i],
                  1e-12)
          << "axis " << a << " switching to " << to_string(to);
    }
    for (int k = 0; k < 600; ++k) rig.step();
  }
}

TEST(Saturation, ImpossibleYawKeepsRollAndDoesNotWindUp) {
  auto rig = armed_rig();
  const auto& mix = default_setup().mixer;
  rig.disturbance[2] = 3.0;  // N m: about twice what the rotors can give in yaw
  rig.in.command.setpoint[0] = 10 * kDeg;
  std::vector<double> roll;
  const double kz_yaw = default_setup().gains[2].lqdg[2];
  double yaw_z_torque_prev = 0;
  int saturated_steps = 0;
  for (int k = 0; k < 1500; ++k) {
    rig.step();
    const auto& t = rig.out.telemetry;
    for (double w : t.omega) {
      ASSERT_GE(w, mix.omega_min - 1e-9);
      ASSERT_LE(w, mix.omega_max + 1e-9);
    }
    roll.push_back(rig.angle[0]);
    // Yaw wants negative torque against the disturbance and cannot get enough of it.
    if (t.saturation.negative(2)) {
      ++saturated_steps;
      // The integrator's torque share does not move further negative while saturated.
      ASSERT_GE(-kz_yaw * t.integrator[2], yaw_z_torque_prev - 1e-12) << "step " << k;
    }
    yaw_z_torque_prev = -kz_yaw * t.integrator[2];
    ASSERT_LE(std::abs(kz_yaw * t.integrator[2]), 0.5 + 1e-12);
    ASSERT_FALSE(t.saturation.any(0));  // roll never gives way to yaw
  }
  EXPECT_GT(saturated_steps, 1000);
  const auto m = test::step_metrics(roll, 0.002, 10 * kDeg);
  EXPECT_LT(m.settling_time_s, 3.0);
  EXPECT_LT(m.overshoot_pct, 10.0);
}

TEST(Saturation, ImpossibleRollDisturbanceDoesNotWindUpTheIntegrator) {
  auto rig = armed_rig();
  const double kz = default_setup().gains[0].lqdg[2];
  rig.disturbance[0] = 2.0;  // beyond the ~1.41 N m roll authority: the rig is pushed over
  int saturated = 0;
  double z_torque_max = 0;
  for (int k = 0; k < 250; ++k) {
    rig.step();
    saturated += rig.out.telemetry.saturation.negative(0) ? 1 : 0;
    // Once the demand exceeds the authority it stays saturated while the push lasts.
    if (saturated > 0) {
      ASSERT_TRUE(rig.out.telemetry.saturation.negative(0)) << "step " << k;
    }
    z_torque_max = std::max(z_torque_max, std::abs(kz * rig.out.telemetry.integrator[0]));
  }
  EXPECT_GT(saturated, 200);
  EXPECT_GT(rig.angle[0], 0.3);  // rad: it really could not hold
  // Frozen as soon as the mixer saturated: a small share of torque, far from the 0.5 N m bound
  // an unchecked integrator runs into under the same error (shown next).
  EXPECT_LT(z_torque_max, 0.1);
  {
    const auto& s = default_setup();
    AxisController<double> unchecked(s.gains[0], s.limits[0], s.dt, s.bumpless_tau_s,
                                     ControllerKind::lqdg);
    unchecked.reset(0.0, ControllerKind::lqdg);
    for (int k = 0; k < 250; ++k) {
      unchecked.update(ControllerKind::lqdg, 0.0, rig.angle[0] * k / 250.0, 0.0);
      unchecked.integrate(false, false);  // no saturation flags
    }
    EXPECT_NEAR(std::abs(kz * unchecked.integrator()), 0.5, 1e-9);
  }

  // Recovery: no worse than a loop that starts from the same state with an empty integrator.
  auto fresh = armed_rig();
  fresh.angle = rig.angle;
  fresh.rate = rig.rate;
  rig.disturbance[0] = 0.0;
  double min_angle = 0, fresh_min = 0;
  for (int k = 0; k < 2500; ++k) {
    rig.step();
    fresh.step();
    min_angle = std::min(min_angle, rig.angle[0]);
    fresh_min = std::min(fresh_min, fresh.angle[0]);
  }
  EXPECT_NEAR(rig.angle[0], 0.0, 0.002);
  EXPECT_GT(min_angle, fresh_min - 0.02) << "fresh loop: " << fresh_min;
}

TEST(Loop, FloatLoopFliesTheStep) {
  const auto s = make_loop_setup<float>(default_rig_config());
  ASSERT_TRUE(s.gains_ok) << s.reason.c_str();
  LinearRig<float> rig(s);
  ASSERT_TRUE(rig.arm());
  rig.in.command.setpoint[1] = static_cast<float>(10 * kDeg);
  std::vector<double> pitch;
  for (int k = 0; k < 2000; ++k) {
    rig.step();
    pitch.push_back(rig.angle[1]);
  }
  const auto m = test::step_metrics(pitch, 0.002, 10 * kDeg);
  EXPECT_LT(m.settling_time_s, 3.0);
  EXPECT_LT(m.overshoot_pct, 10.0);
}

}  // namespace
}  // namespace lqdg
