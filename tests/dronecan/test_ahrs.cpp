// The AHRS parser (include/lqdg/dronecan/ahrs.hpp): ZYX Euler angles from the quaternion,
// gimbal lock, every rejection reason, the time bases, and a reference Solution through the
// receiver; in float and in double.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <type_traits>

#include "lqdg/dronecan/ahrs.hpp"
#include "lqdg/dronecan/receiver.hpp"
#include "support/dronecan_frames.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)
constexpr double kPi = std::numbers::pi;

// The parser runs in float and in double.
template <typename S>
class DroneCanScalar : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(DroneCanScalar, Scalars);

struct Quat {
  double x, y, z, w;
};
Quat quat_from_euler(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  return {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
          cr * cp * cy + sr * sp * sy};
}
using Mat = std::array<std::array<double, 3>, 3>;
Mat mat_from_euler(double r, double p, double y) {  // Rz(y) Ry(p) Rx(r)
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p),
               cy = std::cos(y), sy = std::sin(y);
  return Mat{{{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
              {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
              {-sp, cp * sr, cp * cr}}};
}
Mat mat_from_quat(Quat q) {
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  const double x = q.x / n, y = q.y / n, z = q.z / n, w = q.w / n;
  return Mat{{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
              {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
              {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}
double mat_diff(const Mat& a, const Mat& b) {
  double d = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) d = std::max(d, std::abs(a[i][j] - b[i][j]));
  }
  return d;
}

dc::AhrsSolution solution(Quat q, std::uint64_t usec,
                          std::array<float, 3> rate = {0.1F, -0.2F, 0.3F}) {
  dc::AhrsSolution m{};
  m.timestamp_usec = usec;
  m.orientation_xyzw = {static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z),
                        static_cast<float>(q.w)};
  m.angular_velocity = rate;
  return m;
}

TYPED_TEST(DroneCanScalar, EulerZyxFromQuaternion) {
  using S = TypeParam;
  const double tol = std::is_same_v<S, float> ? 3e-5 : 2e-6;  // float q in both cases
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> ang(-kPi, kPi), pit(-1.4, 1.4);
  for (int i = 0; i < 2000; ++i) {
    const double r = ang(rng), p = pit(rng), y = ang(rng);
    Quat q = quat_from_euler(r, p, y);
    if (i % 2 == 1) q = {-q.x, -q.y, -q.z, -q.w};  // the same rotation
    const auto e =
        dc::euler_zyx_from_quaternion<S>(static_cast<S>(q.x), static_cast<S>(q.y),
                                         static_cast<S>(q.z), static_cast<S>(q.w), S(1e-3));
    auto close_angle = [&](S got, double want) {
      return std::abs(std::remainder(static_cast<double>(got) - want, 2 * kPi)) < tol;
    };
    EXPECT_TRUE(close_angle(e[0], r)) << e[0] << " vs " << r;
    EXPECT_NEAR(static_cast<double>(e[1]), p, tol);
    EXPECT_TRUE(close_angle(e[2], y)) << e[2] << " vs " << y;
  }
}

TYPED_TEST(DroneCanScalar, GimbalLockGivesTheSameRotationAndNoNaN) {
  using S = TypeParam;
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-12;
  for (const double pitch :
       {kPi / 2, -kPi / 2, kPi / 2 - 1e-5, -kPi / 2 + 1e-5, kPi / 2 - 5e-3}) {
    for (const double r : {0.0, 0.4, -2.0}) {
      for (const double y : {0.0, 1.0, -3.0}) {
        const Quat q = quat_from_euler(r, pitch, y);
        bool locked = false;
        const auto e = dc::euler_zyx_from_quaternion<S>(static_cast<S>(q.x), static_cast<S>(q.y),
                                                        static_cast<S>(q.z), static_cast<S>(q.w),
                                                        S(1e-3), &locked);
        for (const S a : e) EXPECT_TRUE(std::isfinite(a));
        EXPECT_EQ(locked, std::abs(std::cos(pitch)) < 1e-3) << pitch;
        if (locked) {
          EXPECT_EQ(e[0], S(0));
        }
        const Mat got = mat_from_euler(static_cast<double>(e[0]), static_cast<double>(e[1]),
                                       static_cast<double>(e[2]));
        // forcing the lock branch at cos(pitch) = c moves the rotation by O(c)
        EXPECT_LT(mat_diff(got, mat_from_quat(q)),
                  locked ? 2 * std::abs(std::cos(pitch)) + 10 * tol : 50 * tol)
            << pitch << " " << r << " " << y;
      }
    }
  }
}

TYPED_TEST(DroneCanScalar, AcceptsGoodSamplesAndCountsEveryRejection) {
  using S = TypeParam;
  dc::AhrsSettings cfg{};
  cfg.node_id = 42;
  dc::AhrsParser<S> p(cfg);
  EXPECT_FALSE(p.sample().valid);
  const Quat q = quat_from_euler(0.1, -0.2, 0.3);
  std::uint64_t now = 1'000'000, usec = 5'000'000;
  auto good = [&](std::uint64_t age = 500) {
    usec += 2000;
    now += 2000;
    return p.accept(solution(q, usec), 42, now - age, now);
  };
  ASSERT_EQ(good(), dc::AhrsReject::none);
  EXPECT_TRUE(p.sample().valid);
  EXPECT_EQ(p.sample().t_us, now - 500);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[0]), 0.1, 1e-5);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[1]), -0.2, 1e-5);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[2]), 0.3, 1e-5);
  EXPECT_EQ(p.sample().rate[1], static_cast<S>(-0.2F));
  const lqdg::AttitudeSample<S> kept = p.sample();

  auto refused = [&](dc::AhrsReject want, dc::AhrsSolution m, std::uint8_t node = 42,
                     std::uint64_t age = 500) {
    now += 2000;
    EXPECT_EQ(p.accept(m, node, now - age, now), want) << dc::to_string(want);
    EXPECT_EQ(p.sample().t_us, kept.t_us);  // never reaches the controller
    EXPECT_EQ(p.sample().angle, kept.angle);
  };
  refused(dc::AhrsReject::wrong_node, solution(q, usec + 1), 43);
  EXPECT_EQ(p.counters().last_wrong_node, 43U);
  auto m = solution(q, usec + 1);
  m.orientation_xyzw[1] = NAN;
  refused(dc::AhrsReject::not_finite, m);
  m = solution(q, usec + 1, {0.0F, INFINITY, 0.0F});
  refused(dc::AhrsReject::not_finite, m);
  m = solution({q.x * 1.02, q.y * 1.02, q.z * 1.02, q.w * 1.02}, usec + 1);
  refused(dc::AhrsReject::bad_quaternion, m);
  refused(dc::AhrsReject::bad_quaternion, solution({0, 0, 0, 0}, usec + 1));
  refused(dc::AhrsReject::rate_out_of_range, solution(q, usec + 1, {0.0F, 0.0F, -40.0F}));
  refused(dc::AhrsReject::timestamp_not_advancing, solution(q, usec));
  refused(dc::AhrsReject::timestamp_not_advancing, solution(q, usec - 1000));
  refused(dc::AhrsReject::timestamp_not_advancing, solution(q, 0));
  refused(dc::AhrsReject::too_old, solution(q, usec + 1), 42, 10'001);
  for (std::size_t r = 1; r < dc::kAhrsRejectCount; ++r) {
    if (r == static_cast<std::size_t>(dc::AhrsReject::decode_error)) continue;
    EXPECT_GT(p.counters().rejected[r], 0U) << dc::kAhrsRejectNames[r];
  }
  // slightly off-norm (float16 rounding and more) is fine
  usec += 2000;
  now += 2000;
  EXPECT_EQ(
      p.accept(solution({q.x * 1.005, q.y * 1.005, q.z * 1.005, q.w * 1.005}, usec), 42, now, now),
      dc::AhrsReject::none);
  EXPECT_NEAR(static_cast<double>(p.sample().angle[2]), 0.3, 1e-5);
  EXPECT_EQ(p.counters().accepted, 2U);

  // an AHRS that restarted (timestamp back to small values) is accepted again only after
  // history_reset_us of silence
  now += 500'000;
  EXPECT_EQ(p.accept(solution(q, 1000), 42, now, now), dc::AhrsReject::timestamp_not_advancing);
  now += 1'000'001;
  EXPECT_EQ(p.accept(solution(q, 2000), 42, now, now), dc::AhrsReject::none);

  // unconfigured: nobody is trusted
  dc::AhrsParser<S> none{};
  EXPECT_EQ(none.accept(solution(q, 10), 0, 5, 5), dc::AhrsReject::wrong_node);
  EXPECT_EQ(none.accept(solution(q, 10), 7, 5, 5), dc::AhrsReject::wrong_node);

  // message time base: the AHRS's own timestamp is the sample time
  dc::AhrsSettings c2 = cfg;
  c2.time_base = dc::TimeBase::message;
  dc::AhrsParser<S> p2(c2);
  EXPECT_EQ(p2.accept(solution(q, 90'000), 42, 99'990, 100'000), dc::AhrsReject::none);
  EXPECT_EQ(p2.sample().t_us, 90'000U);
  EXPECT_EQ(p2.accept(solution(q, 100'001), 42, 100'000, 100'000),
            dc::AhrsReject::too_old);  // future
  EXPECT_EQ(p2.accept(solution(q, 95'000), 42, 110'000, 110'000), dc::AhrsReject::too_old);
}

TYPED_TEST(DroneCanScalar, NotesSolutionThroughTheReceiver) {
  using S = TypeParam;
  dc::Receiver<4, 96, 4> rx(1);
  ASSERT_TRUE(rx.subscribe(dc::AhrsSolution::kType, 10));
  dc::AhrsSettings cfg{};
  cfg.node_id = 10;
  dc::AhrsParser<S> p(cfg);
  const auto d = feed(rx, NotesFrames::solution(), 7000);
  ASSERT_EQ(d.size(), 1U);
  EXPECT_EQ(p.accept(as_transfer(d[0]), 7004), dc::AhrsReject::none);
  const auto& s = p.sample();
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.t_us, 7000U);
  EXPECT_EQ(s.angle[0], S(0));
  EXPECT_EQ(s.angle[1], S(0));
  EXPECT_NEAR(static_cast<double>(s.angle[2]), kPi / 2, 1e-6);
  EXPECT_EQ(s.rate[0], static_cast<S>(dc::float_from_f16(dc::f16_saturated(0.1F))));
  EXPECT_EQ(s.rate[2], static_cast<S>(dc::float_from_f16(dc::f16_saturated(0.3F))));
  // a corrupted payload is a decode error, not a crash
  Delivered bad = d[0];
  bad.payload.resize(10);
  EXPECT_EQ(p.accept(as_transfer(bad), 7005), dc::AhrsReject::decode_error);
}

}  // namespace
