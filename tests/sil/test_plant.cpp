// The rig's nonlinear plant (sil/plant.hpp) against its invariants (energy, inertial angular
// momentum), RK4's order, the per-axis design model at hover, closed-form responses (torque
// step, rotor lag, friction), gimbal lock, the rotation and quaternion of the Euler angles,
// and the mixer's torque convention.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "lqdg/config/defaults.hpp"
#include "lqdg/control/mixer.hpp"
#include "lqdg/design/axis_design.hpp"
#include "lqdg/dronecan/ahrs.hpp"
#include "sil/plant.hpp"

namespace lqdg::sil {
namespace {

constexpr double kPi = 3.14159265358979323846;

double norm3(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
double dist3(const Vec3& a, const Vec3& b) {
  return norm3({a[0] - b[0], a[1] - b[1], a[2] - b[2]});
}

/// A free body: no rotor torques (b = d = 0), ideal rotors held at `omega` (gyroscopic
/// coupling only), a tumbling initial rate that keeps pitch well away from ±90°.
Plant free_body(const Vec4& omega, int substeps) {
  PlantParams p = PlantParams::from_config(default_rig_config());
  p.rig.thrust_coeff = 0.0;
  p.rig.drag_coeff = 0.0;
  p.rotor_tau_s = 0.0;
  p.substeps = substeps;
  PlantState s;
  s.euler = {0.1, -0.2, 0.3};
  s.rate = {1.5, -1.0, 4.0};
  s.omega = omega;
  return Plant(p, s);
}

struct Drift {
  double energy = 0.0;    ///< max |E − E0| / E0
  double momentum = 0.0;  ///< max |L − L0| / |L0| (inertial, rotors included)
  double body_only = 0.0; ///< the same for R·Iω alone (without the rotors' momentum)
  double max_pitch = 0.0;
};

Drift run_free(Plant& plant, const Vec4& omega, double dt, double t_end) {
  const double e0 = plant.kinetic_energy();
  const Vec3 l0 = plant.angular_momentum_inertial();
  const auto body_only = [&] {
    const Vec3& w = plant.state().rate;
    const RigParams& r = plant.params().rig;
    return mat_vec(plant.rotation(), {r.ixx * w[0], r.iyy * w[1], r.izz * w[2]});
  };
  const Vec3 b0 = body_only();
  Drift d;
  const auto n = static_cast<long>(std::llround(t_end / dt));
  for (long k = 0; k < n; ++k) {
    plant.step(dt, omega, {0.0, 0.0, 0.0});
    d.energy = std::max(d.energy, std::abs(plant.kinetic_energy() - e0) / e0);
    d.momentum = std::max(d.momentum, dist3(plant.angular_momentum_inertial(), l0) / norm3(l0));
    d.body_only = std::max(d.body_only, dist3(body_only(), b0) / norm3(b0));
    d.max_pitch = std::max(d.max_pitch, std::abs(plant.state().euler[1]));
  }
  return d;
}

TEST(PlantModel, TorquesFromSpeedsEqualTheMixers) {
  const RigConfig cfg = default_rig_config();
  const auto mp = MixerParams<double>::from_config(cfg);
  const Plant plant(PlantParams::from_config(cfg));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> speed(0.0, plant.params().omega_max);
  for (int k = 0; k < 1000; ++k) {
    const Vec4 w{speed(rng), speed(rng), speed(rng), speed(rng)};
    const Vec3 got = plant.rotor_torques(w);
    const std::array<double, 3> want = torques_from_speeds(mp, w);
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_NEAR(got[a], want[a], 1e-12 * (1.0 + std::abs(want[a]))) << "axis " << a;
    }
    EXPECT_DOUBLE_EQ(Plant::gyro_speed(w), -w[0] + w[1] - w[2] + w[3]);
  }
  // Spin convention: alone, rotors 1 and 3 give +d Ω² of yaw, 2 and 4 −d Ω²; the rotors that
  // spin positively about +z (2, 4) are the ones with positive gyroscopic speed.
  for (std::size_t i = 0; i < 4; ++i) {
    Vec4 w{};
    w[i] = 300.0;
    const double yaw = plant.rotor_torques(w)[2];
    const double expect = (i % 2 == 0 ? 1.0 : -1.0) * cfg.rig.drag_coeff * 300.0 * 300.0;
    EXPECT_DOUBLE_EQ(yaw, expect) << "rotor " << i + 1;
    EXPECT_DOUBLE_EQ(Plant::gyro_speed(w), kRotorSpin[i] * 300.0);
    EXPECT_EQ(kRotorSpin[i] > 0.0, i % 2 == 1);
  }
}

TEST(PlantModel, FromConfigCopiesTheRig) {
  RigConfig cfg = default_rig_config();
  cfg.rig.ixx = 0.05;
  cfg.rig.i_rotor = 1e-4;
  cfg.esc.full_scale_rpm = 7000.0;
  const PlantParams p = PlantParams::from_config(cfg);
  EXPECT_EQ(p.rig, cfg.rig);
  EXPECT_DOUBLE_EQ(p.omega_max, 7000.0 * 2.0 * kPi / 60.0);
  EXPECT_DOUBLE_EQ(PlantParams::from_config(default_rig_config()).omega_max,
                   6000.0 * 2.0 * kPi / 60.0);
  EXPECT_DOUBLE_EQ(p.rotor_tau_s, 0.02);
  EXPECT_EQ(p.substeps, 4);
}

// The rate equations written out once more from docs/references.md §4 and compared
// at random states, so a swapped inertia or a sign in the gyroscopic terms is caught directly.
TEST(PlantModel, RatesFollowTheCorrectedEulerEquations) {
  const PlantParams p = PlantParams::from_config(default_rig_config());
  const Plant plant(p);
  const RigParams& r = p.rig;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0), w(0.0, 600.0), tq(-0.2, 0.2);
  for (int k = 0; k < 200; ++k) {
    const Vec3 e{u(rng), 0.4 * u(rng), u(rng)}, rate{u(rng), u(rng), u(rng)};
    const Vec4 om{w(rng), w(rng), w(rng), w(rng)};
    const Vec3 d{tq(rng), tq(rng), tq(rng)};
    const BodyDerivative got = plant.body_derivative(e, rate, om, {}, d);
    const double pr = rate[0], qr = rate[1], rr = rate[2];
    const double o1 = om[0], o2 = om[1], o3 = om[2], o4 = om[3];
    const double omr = -o1 + o2 - o3 + o4;
    const double bl = r.thrust_coeff * r.arm_length;
    const double ur = bl * (o2 * o2 - o4 * o4), up = bl * (o1 * o1 - o3 * o3);
    const double uy = r.drag_coeff * (o1 * o1 - o2 * o2 + o3 * o3 - o4 * o4);
    const double pd = ((r.iyy - r.izz) * qr * rr - r.i_rotor * qr * omr + ur + d[0]) / r.ixx;
    const double qd = ((r.izz - r.ixx) * pr * rr + r.i_rotor * pr * omr + up + d[1]) / r.iyy;
    const double rd = ((r.ixx - r.iyy) * pr * qr + uy + d[2]) / r.izz;
    EXPECT_NEAR(got.rate_dot[0], pd, 1e-9 * (1 + std::abs(pd)));
    EXPECT_NEAR(got.rate_dot[1], qd, 1e-9 * (1 + std::abs(qd)));
    EXPECT_NEAR(got.rate_dot[2], rd, 1e-9 * (1 + std::abs(rd)));
    const double sf = std::sin(e[0]), cf = std::cos(e[0]), t = std::tan(e[1]), ct = std::cos(e[1]);
    EXPECT_NEAR(got.euler_dot[0], pr + (qr * sf + rr * cf) * t, 1e-12);
    EXPECT_NEAR(got.euler_dot[1], qr * cf - rr * sf, 1e-12);
    EXPECT_NEAR(got.euler_dot[2], (qr * sf + rr * cf) / ct, 1e-12);
  }
}

TEST(PlantDynamics, FreeBodyConservesEnergyAndMomentumRotorsStopped) {
  const Vec4 stopped{};
  Plant plant = free_body(stopped, 4);
  const Drift d = run_free(plant, stopped, 0.002, 10.0);  // 0.5 ms RK4 steps
  RecordProperty("energy_drift", std::to_string(d.energy));
  RecordProperty("momentum_drift", std::to_string(d.momentum));
  EXPECT_LT(d.max_pitch, 1.2);  // the Euler kinematics stay regular on this trajectory
  EXPECT_LT(d.energy, 1e-6);
  EXPECT_LT(d.momentum, 1e-6);
  std::printf("rotors stopped: energy drift %.3g, momentum drift %.3g, max |pitch| %.2f rad\n",
              d.energy, d.momentum, d.max_pitch);
}

TEST(PlantDynamics, FreeBodyConservesEnergyAndMomentumWithGyroscopicCoupling) {
  // Different constant speeds: Ω_r = −100 + 600 − 150 + 650 = 1000 rad/s, so the rotors carry
  // I_rotor Ω_r = 0.044 N m s, a quarter of the body's I_zz r.
  const Vec4 spinning{100.0, 600.0, 150.0, 650.0};
  Plant plant = free_body(spinning, 4);
  const Drift d = run_free(plant, spinning, 0.002, 10.0);
  EXPECT_LT(d.max_pitch, 1.2);
  EXPECT_LT(d.energy, 1e-6);
  EXPECT_LT(d.momentum, 1e-6);
  // The gyroscopic term matters: the body's momentum alone is not conserved (if the plant
  // dropped the term, this one would be, and the total above would not).
  EXPECT_GT(d.body_only, 1e-2);
  std::printf("gyroscopic: energy drift %.3g, momentum drift %.3g, body-only change %.3g\n",
              d.energy, d.momentum, d.body_only);
}

TEST(PlantDynamics, Rk4IsFourthOrder) {
  // Error of the final state after 2 s against a run with 1/16 of the step.
  const Vec4 spinning{100.0, 600.0, 150.0, 650.0};
  const auto final_state = [&](double h) {
    Plant plant = free_body(spinning, 1);
    const auto n = std::llround(2.0 / h);
    for (long long k = 0; k < n; ++k) plant.step(h, spinning, {0.0, 0.0, 0.0});
    return plant.state();
  };
  const PlantState ref = final_state(0.008 / 16.0);
  const auto error = [&](double h) {
    const PlantState s = final_state(h);
    return std::max(dist3(s.euler, ref.euler), dist3(s.rate, ref.rate));
  };
  const double e1 = error(0.008), e2 = error(0.004), e3 = error(0.002);
  const double r1 = e1 / e2, r2 = e2 / e3;
  std::printf("RK4 errors %.3g %.3g %.3g, ratios %.2f %.2f\n", e1, e2, e3, r1, r2);
  EXPECT_GT(e3, 1e-12);  // well above rounding, so the ratios mean something
  EXPECT_NEAR(r1, 16.0, 3.0);
  EXPECT_NEAR(r2, 16.0, 3.0);
}

TEST(PlantDynamics, SubstepsEqualRepeatedSingleSteps) {
  const Vec4 w{300.0, 320.0, 310.0, 330.0};
  Plant a = free_body(w, 4), b = free_body(w, 1);
  for (int k = 0; k < 100; ++k) {
    a.step(0.002, w, {0.01, -0.02, 0.005});
    for (int j = 0; j < 4; ++j) b.step(0.0005, w, {0.01, -0.02, 0.005});
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.state().euler[i], b.state().euler[i], 1e-13);
    EXPECT_NEAR(a.state().rate[i], b.state().rate[i], 1e-13);
  }
}

TEST(PlantDynamics, LinearizationAtHoverIsTheDesignModel) {
  const RigConfig cfg = default_rig_config();
  const PlantParams p = PlantParams::from_config(cfg);
  const Plant plant(p);
  const double wm = p.omega_mean();
  const Vec4 hover_cmd{wm, wm, wm, wm};
  PlantState hover;
  hover.omega = hover_cmd;
  // x = [φ, θ, ψ, p, q, r], inputs = torque on each axis; f = d/dt of x.
  const auto f = [&](const std::array<double, 6>& x, const Vec3& tau) {
    PlantState s = hover;
    s.euler = {x[0], x[1], x[2]};
    s.rate = {x[3], x[4], x[5]};
    const PlantState d = plant.derivative(s, hover_cmd, tau);
    return std::array<double, 6>{d.euler[0], d.euler[1], d.euler[2],
                                 d.rate[0],  d.rate[1],  d.rate[2]};
  };
  const double h = 1e-5;
  double a[6][6] = {}, b[6][3] = {};
  for (std::size_t j = 0; j < 6; ++j) {
    std::array<double, 6> xp{}, xm{};
    xp[j] = h;
    xm[j] = -h;
    const auto fp = f(xp, {}), fm = f(xm, {});
    for (std::size_t i = 0; i < 6; ++i) a[i][j] = (fp[i] - fm[i]) / (2 * h);
  }
  for (std::size_t j = 0; j < 3; ++j) {
    Vec3 tp{}, tm{};
    tp[j] = 1e-3;
    tm[j] = -1e-3;
    const auto fp = f({}, tp), fm = f({}, tm);
    for (std::size_t i = 0; i < 6; ++i) b[i][j] = (fp[i] - fm[i]) / 2e-3;
  }
  // Per axis: the design model's x = [rate, angle], A = [[0, 0], [1, 0]], B = [1/I, 0]'.
  for (std::size_t ax = 0; ax < 3; ++ax) {
    const double inertia = cfg.rig.inertia(static_cast<Axis>(ax));
    const auto model = axis_lqr_model<double>(inertia, cfg.design.lqr[ax]);
    const std::size_t rate = 3 + ax, angle = ax;
    EXPECT_NEAR(a[rate][rate], model.A(0, 0), 1e-9);
    EXPECT_NEAR(a[rate][angle], model.A(0, 1), 1e-9);
    EXPECT_NEAR(a[angle][rate], model.A(1, 0), 1e-9);
    EXPECT_NEAR(a[angle][angle], model.A(1, 1), 1e-9);
    EXPECT_NEAR(b[rate][ax], model.B(0, 0), 1e-9 * model.B(0, 0));
    EXPECT_NEAR(b[angle][ax], model.B(1, 0), 1e-9);
  }
  // No cross-coupling between axes at hover.
  for (std::size_t i = 0; i < 6; ++i) {
    for (std::size_t j = 0; j < 6; ++j) {
      if (i % 3 != j % 3) {
        EXPECT_NEAR(a[i][j], 0.0, 1e-9) << i << "," << j;
      }
    }
    for (std::size_t j = 0; j < 3; ++j) {
      if (i % 3 != j) {
        EXPECT_NEAR(b[i][j], 0.0, 1e-9) << i << "," << j;
      }
    }
  }
  // The same through the mixer's inverse: torque demand → rotor speeds → rate derivative.
  const auto mp = MixerParams<double>::from_config(cfg);
  const auto rate_dot = [&](const Vec3& u) {
    const auto sq = mix_unlimited(mp, u, mp.omega_mean_sq);
    PlantState s = hover;
    for (std::size_t i = 0; i < 4; ++i) s.omega[i] = std::sqrt(sq[i]);
    return plant.derivative(s, s.omega, {}).rate;
  };
  for (std::size_t j = 0; j < 3; ++j) {
    Vec3 up{}, um{};
    up[j] = 1e-3;
    um[j] = -1e-3;
    const Vec3 rp = rate_dot(up), rm = rate_dot(um);
    for (std::size_t i = 0; i < 3; ++i) {
      const double want = i == j ? 1.0 / cfg.rig.inertia(static_cast<Axis>(i)) : 0.0;
      EXPECT_NEAR((rp[i] - rm[i]) / 2e-3, want, 1e-6 * (1.0 + want)) << i << "," << j;
    }
  }
}

TEST(PlantDynamics, TorqueStepFromRestIsAParabola) {
  const PlantParams p = PlantParams::from_config(default_rig_config());
  const double wm = p.omega_mean();
  const Vec4 balanced{wm, wm, wm, wm};
  for (std::size_t ax = 0; ax < 3; ++ax) {
    PlantState s;
    s.omega = balanced;  // at steady state: Ω_r = 0, no rotor torque
    Plant plant(p, s);
    Vec3 tau{};
    tau[ax] = 0.05;
    const double inertia = p.inertia()[ax];
    double worst = 0.0;
    for (int k = 1; k <= 500; ++k) {  // 1 s at 2 ms
      plant.step(0.002, balanced, tau);
      const double t = 0.002 * k;
      const double angle = tau[ax] * t * t / (2.0 * inertia);
      worst = std::max(worst, std::abs(plant.state().euler[ax] - angle) / angle);
      EXPECT_NEAR(plant.state().rate[ax], tau[ax] * t / inertia, 1e-12);
      // The other axes stay at rest: exactly 0 on x86-64; on aarch64 GCC contracts a*b - c*d
      // into a fused multiply-add, which leaves rounding residue (1e-27 .. 1e-21 seen), so
      // "at rest" is within 1e-12 rad and rad/s, the tolerance of the driven axis's rate.
      for (std::size_t o = 0; o < 3; ++o) {
        if (o == ax) continue;
        EXPECT_NEAR(plant.state().euler[o], 0.0, 1e-12);
        EXPECT_NEAR(plant.state().rate[o], 0.0, 1e-12);
      }
    }
    EXPECT_LT(worst, 1e-10) << "axis " << ax;
  }
}

TEST(PlantDynamics, RotorLagIsFirstOrderAndClamped) {
  PlantParams p = PlantParams::from_config(default_rig_config());
  const double tau = p.rotor_tau_s, wmax = p.omega_max;
  PlantState s;
  s.omega = {100.0, 100.0, 300.0, 0.0};
  Plant plant(p, s);
  // Rotor 1: 100 → 400; rotor 2: 100 → above the limit (clamped to ω_max); rotor 3: 300 → a
  // negative command (clamped to 0); rotor 4: NaN (counts as 0), stays at 0.
  const Vec4 cmd{400.0, 1e5, -50.0, std::numeric_limits<double>::quiet_NaN()};
  for (int k = 1; k <= 100; ++k) {  // 0.2 s = 10 τ
    plant.step(0.002, cmd, {});
    const double e = std::exp(-0.002 * k / tau);
    const Vec4& w = plant.state().omega;
    EXPECT_NEAR(w[0], 400.0 - 300.0 * e, 1e-9);
    EXPECT_NEAR(w[1], wmax - (wmax - 100.0) * e, 1e-9);
    EXPECT_NEAR(w[2], 300.0 * e, 1e-9);
    EXPECT_EQ(w[3], 0.0);
    EXPECT_LE(w[1], wmax);
    EXPECT_GE(w[2], 0.0);
  }
  // The ODE's right-hand side says the same.
  const PlantState d = plant.derivative(s, cmd, {});
  EXPECT_DOUBLE_EQ(d.omega[0], 300.0 / tau);
  EXPECT_DOUBLE_EQ(d.omega[1], (wmax - 100.0) / tau);
  EXPECT_DOUBLE_EQ(d.omega[2], -300.0 / tau);
  // Ideal rotors follow the (clamped) command at once.
  p.rotor_tau_s = 0.0;
  Plant ideal(p, s);
  ideal.step(0.002, cmd, {});
  EXPECT_EQ(ideal.state().omega[0], 400.0);
  EXPECT_EQ(ideal.state().omega[1], wmax);
  EXPECT_EQ(ideal.state().omega[2], 0.0);
}

TEST(PlantDynamics, RotorReactionConservesBodyPlusRotorMomentum) {
  // b = d = 0: no aerodynamic torque, only the motors accelerating the rotors. With the
  // reaction on, total angular momentum is conserved while the rotors spin up; without it,
  // it is not (the paper's model: the rotors' momentum appears from nowhere).
  const Vec4 cmd{50.0, 600.0, 20.0, 550.0};
  const auto drift = [&](bool reaction) {
    Plant plant = free_body({}, 4);
    PlantParams p = plant.params();
    p.rotor_reaction = reaction;
    p.rotor_tau_s = 0.05;
    Plant spinning(p, plant.state());
    return run_free(spinning, cmd, 0.002, 1.0).momentum;
  };
  const double with = drift(true), without = drift(false);
  EXPECT_LT(with, 1e-8);
  EXPECT_GT(without, 1e-2);
}

TEST(PlantDynamics, FrictionDecaysTheRate) {
  PlantParams p = PlantParams::from_config(default_rig_config());
  p.viscous_nms_per_rad = {0.01, 0.0, 0.0};
  p.coulomb_nm = {0.0, 0.0, 0.002};
  p.coulomb_eps_rad_s = 1e-3;
  PlantState s;
  s.rate = {2.0, 0.0, 0.0};  // roll only: no coupling, p(t) = p0 e^(−c t / Ixx)
  Plant roll(p, s);
  for (int k = 1; k <= 500; ++k) {
    roll.step(0.002, {}, {});
    EXPECT_NEAR(roll.state().rate[0], 2.0 * std::exp(-0.01 * 0.002 * k / p.rig.ixx), 1e-10);
  }
  s.rate = {0.0, 0.0, 1.0};  // yaw only: r(t) = r0 − c_c t / Izz while r >> ε
  Plant yaw(p, s);
  const double stop_time = 1.0 * p.rig.izz / 0.002;  // 21.95 s
  for (int k = 1; k * 0.002 < stop_time - 0.5; ++k) {
    yaw.step(0.002, {}, {});
    ASSERT_NEAR(yaw.state().rate[2], 1.0 - 0.002 * 0.002 * k / p.rig.izz, 1e-7) << k;
  }
  for (int k = 0; k < 1000; ++k) yaw.step(0.002, {}, {});  // past the stop: rests near 0
  EXPECT_LT(std::abs(yaw.state().rate[2]), p.coulomb_eps_rad_s);
}

TEST(PlantDynamics, NeverNaNAtGimbalLock) {
  const PlantParams p = PlantParams::from_config(default_rig_config());
  for (const double pitch : {kPi / 2, kPi / 2 - 1e-9, -kPi / 2}) {
    PlantState s;
    s.euler = {0.2, pitch, -0.4};
    s.rate = {0.3, 0.5, 0.7};
    Plant plant(p, s);
    for (int k = 0; k < 500; ++k) plant.step(0.002, {}, {0.0, 0.05, 0.0});  // pushes through
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_TRUE(std::isfinite(plant.state().euler[i])) << pitch;
      EXPECT_TRUE(std::isfinite(plant.state().rate[i])) << pitch;
    }
    EXPECT_TRUE(std::isfinite(plant.kinetic_energy()));
  }
}

TEST(PlantModel, AngleAdditionAtTheStagesMatchesTheSinesOfTheSum) {
  // Plant::step takes sin/cos of roll and pitch at RK4's stages 2-4 by angle addition from the
  // substep's start (Plant::Attitude::shifted). Against sin/cos of the exact sum in long double
  // (80-bit on x86, 128-bit on aarch64): within 2.5 ulp of 1 over the whole circle and every
  // step up to kMaxStep; beyond it, Attitude::at (sin_cos) at the rounded sum, exactly.
  using A = Plant::Attitude;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ang(-kPi, kPi), step(-A::kMaxStep, A::kMaxStep);
  const auto err = [](double got, long double want) {
    return static_cast<double>(std::abs(static_cast<long double>(got) - want));
  };
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Vec3 e{ang(rng), ang(rng), ang(rng)};
    const Vec3 rate{step(rng), step(rng), 0.0};
    const double scale = (k % 4 == 0) ? 1e-3 : 1.0;  // small steps too
    const A a = A::at(e).shifted(e, rate, scale);
    const auto wide = [](double x) { return static_cast<long double>(x); };
    const long double f = wide(e[0]) + wide(scale * rate[0]);
    const long double t = wide(e[1]) + wide(scale * rate[1]);
    worst = std::max({worst, err(a.sf, std::sin(f)), err(a.cf, std::cos(f)),
                      err(a.st, std::sin(t)), err(a.ct, std::cos(t))});
  }
  std::printf("angle addition: worst error %.3g (ulp of 1: %.3g)\n", worst,
              std::numeric_limits<double>::epsilon());
  EXPECT_LE(worst, 2.5 * std::numeric_limits<double>::epsilon());
  EXPECT_GT(worst, 0.0);  // it is not sin/cos at the sum

  // Larger steps: at() at the rounded sum (the same bits), also for a NaN step.
  const Vec3 e{0.3, -0.7, 1.1};
  for (const double d : {0.0100001, -0.5, 3.0}) {
    const A a = A::at(e).shifted(e, {d, 0.001, 0.0}, 1.0);
    const A want = A::at({e[0] + d, e[1] + 0.001, e[2]});
    EXPECT_EQ(a.sf, want.sf) << d;
    EXPECT_EQ(a.cf, want.cf) << d;
    EXPECT_EQ(a.st, want.st) << d;
    EXPECT_EQ(a.ct, want.ct) << d;
  }
  const A n = A::at(e).shifted(e, {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, 1.0);
  EXPECT_TRUE(std::isnan(n.sf) && std::isnan(n.cf));
  const A z = A::at(e).shifted(e, {0.0, 0.0, 0.0}, 0.5);
  EXPECT_EQ(z.sf, A::at(e).sf);
  EXPECT_EQ(z.ct, A::at(e).ct);
}

TEST(PlantModel, RotationAndQuaternionAgree) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ang(-3.1, 3.1), pit(-1.5, 1.5);
  for (int k = 0; k < 500; ++k) {
    const Vec3 e{ang(rng), pit(rng), ang(rng)};
    const Mat3 r = rotation_matrix(e);
    // Rz(ψ) Ry(θ) Rx(φ) from the elementary rotations.
    const double cf = std::cos(e[0]), sf = std::sin(e[0]), ct = std::cos(e[1]),
                 st = std::sin(e[1]), cp = std::cos(e[2]), sp = std::sin(e[2]);
    const Mat3 rx{{{1, 0, 0}, {0, cf, -sf}, {0, sf, cf}}};
    const Mat3 ry{{{ct, 0, st}, {0, 1, 0}, {-st, 0, ct}}};
    const Mat3 rz{{{cp, -sp, 0}, {sp, cp, 0}, {0, 0, 1}}};
    const auto mul = [](const Mat3& a, const Mat3& b) {
      Mat3 c{};
      for (std::size_t i = 0; i < 3; ++i)
        for (std::size_t j = 0; j < 3; ++j)
          for (std::size_t l = 0; l < 3; ++l) c[i][j] += a[i][l] * b[l][j];
      return c;
    };
    const Mat3 want = mul(rz, mul(ry, rx));
    const Vec4 q = quaternion_xyzw(e);
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    EXPECT_NEAR(x * x + y * y + z * z + w * w, 1.0, 1e-14);
    const Mat3 from_q{{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                       {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                       {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < 3; ++j) {
        EXPECT_NEAR(r[i][j], want[i][j], 1e-14);
        EXPECT_NEAR(from_q[i][j], want[i][j], 1e-14);
      }
    }
    // The DroneCAN parser reads the angles back.
    const auto back = dronecan::euler_zyx_from_quaternion(x, y, z, w, 1e-3);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(back[i], e[i], 1e-12);
  }
}

}  // namespace
}  // namespace lqdg::sil
