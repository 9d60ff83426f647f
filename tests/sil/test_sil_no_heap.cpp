// The simulated rig's per-step path allocates nothing: the plant's step, the AHRS model's
// sample and pop, and the disturbances' at() and mean() (sil/plant.hpp, sil/ahrs_model.hpp,
// sil/disturbance.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "lqdg/config/defaults.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "sil/ahrs_model.hpp"
#include "sil/disturbance.hpp"
#include "sil/plant.hpp"

// Every operator new call on a thread is counted (alloc_counter.hpp).
#include "support/alloc_counter.hpp"

namespace lqdg::sil {
namespace {

TEST(PlantNoHeap, StepSampleAndDisturbanceDoNotAllocate) {
  const long before_vector = lqdg_test::thread_allocations();
  { const std::vector<int> v(3); }
  EXPECT_GT(lqdg_test::thread_allocations(), before_vector);  // the counter works

  DisturbanceSpec spec;
  spec.add(StepDisturbance{Axis::pitch, 0.1, 0.01});
  spec.add(ImpulseDisturbance{Axis::roll, 0.01, 0.02, 0.001});
  spec.add(SineDisturbance{Axis::yaw, 0.02, 2.0});
  spec.add(RandomDisturbance{Axis::roll, 0.02, 5.0, 2, 3});
  // Static: Disturbance and AhrsModel are a few kB each (the random generators, the queue).
  static Disturbance dist(spec);
  static AhrsModel ahrs(AhrsModelParams{500.0, 0.001, {0.01, 0.01, 0.01}, {0.01, 0.01, 0.01}});
  PlantParams p = PlantParams::from_config(default_rig_config());
  p.viscous_nms_per_rad = {0.001, 0.001, 0.001};
  p.coulomb_nm = {0.001, 0.001, 0.001};
  p.rotor_reaction = true;
  Plant plant(p);
  const double wm = p.omega_mean();
  dronecan::AhrsSolution m;
  const long before = lqdg_test::thread_allocations();
  int delivered = 0;
  double sum_at = 0.0;
  for (int k = 0; k < 500; ++k) {
    const double t = 0.002 * k;
    const auto tau = dist.mean(t, t + 0.002);
    sum_at += dist.at(t)[0];
    plant.step(0.002, {wm, wm + 10, wm, wm - 10}, tau);
    ahrs.sample(t + 0.002, plant.state());
    while (ahrs.pop(t + 0.002, m)) ++delivered;
  }
  EXPECT_EQ(lqdg_test::thread_allocations() - before, 0);
  EXPECT_EQ(delivered, 499);
  EXPECT_TRUE(std::isfinite(sum_at));
  for (const double x : plant.state().rate) EXPECT_TRUE(std::isfinite(x));
}

}  // namespace
}  // namespace lqdg::sil
