#include "exc/sim/linkage.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"

namespace exc::sim {
namespace {

TEST(Linkage, StrokeLimitsHitTheCylinderEnds) {
  const PlantConfig c = load_plant(test::plant_file("ze205e"));
  JointRanges r;
  std::string why;
  ASSERT_TRUE(compute_stroke_limits(c, r, why)) << why;
  for (int j = 0; j < kJoints; ++j) {
    double a = 0.0, b = 0.0;
    ASSERT_TRUE(cylinder_length(c.geometry, j, r.q_lower[j], a));
    ASSERT_TRUE(cylinder_length(c.geometry, j, r.q_upper[j], b));
    EXPECT_NEAR(std::min(a, b), c.cylinders[j].length_min_m, 1e-6) << j;
    EXPECT_NEAR(std::max(a, b), c.cylinders[j].length_max_m, 1e-6) << j;
    EXPECT_LT(r.q_lower[j], r.q_upper[j]);
  }
  // Boom and bucket cylinders extend to raise theta, the stick cylinder pulls the stick in.
  EXPECT_EQ(r.extend_sign_theta[kBoom], 1);
  EXPECT_EQ(r.extend_sign_theta[kStick], -1);
  EXPECT_EQ(r.extend_sign_theta[kBucket], 1);
  // The working envelope of a 20 t class arm (published figures).
  EXPECT_NEAR(q_to_theta(kBoom, r.q_lower[kBoom]) / test::kDeg, -43.0, 3.0);
  EXPECT_NEAR(q_to_theta(kBoom, r.q_upper[kBoom]) / test::kDeg, 62.0, 3.0);
}

TEST(Linkage, MomentArmIsTheDerivativeOfLength) {
  const PlantConfig c = load_plant(test::plant_file("ze205e"));
  for (int j = 0; j < kJoints; ++j) {
    const double q = theta_to_q(j, c.initial_theta_rad[j]);
    double arm = 0.0, l1 = 0.0, l2 = 0.0;
    ASSERT_TRUE(cylinder_moment_arm(c.geometry, j, q, arm));
    ASSERT_TRUE(cylinder_length(c.geometry, j, q + 1e-3, l2));
    ASSERT_TRUE(cylinder_length(c.geometry, j, q - 1e-3, l1));
    EXPECT_NEAR(arm, (l2 - l1) / 2e-3, 1e-4);
    EXPECT_GT(std::abs(arm), 0.05);  // no dead centre at the start pose
  }
}

TEST(Linkage, FourBarPinsKeepTheirDistances) {
  const PlantConfig c = load_plant(test::plant_file("ze205e"));
  const GeometryConfig& g = c.geometry;
  for (double th3 : {-0.5, 0.3, 1.2, 2.0}) {
    const ArmPins p = arm_pins(g, {0.3, -1.5, theta_to_q(kBucket, th3)});
    ASSERT_TRUE(p.four_bar_closed);
    EXPECT_NEAR(std::hypot(p.j.x - p.k.x, p.j.z - p.k.z), g.rocker_length_m, 1e-9);
    EXPECT_NEAR(std::hypot(p.j.x - p.l.x, p.j.z - p.l.z), g.coupler_length_m, 1e-9);
    EXPECT_NEAR(std::hypot(p.l.x - p.g.x, p.l.z - p.g.z), g.bucket_link_radius_m, 1e-9);
    EXPECT_NEAR(std::hypot(p.tip.x - p.g.x, p.tip.z - p.g.z), g.bucket_tip_radius_m, 1e-9);
  }
}

TEST(Linkage, ThetaConversionRoundTrips) {
  for (int j = 0; j < kJoints; ++j) EXPECT_DOUBLE_EQ(q_to_theta(j, theta_to_q(j, 0.7)), 0.7);
  EXPECT_DOUBLE_EQ(theta_to_q(kStick, 3.14159265358979323846), 0.0);  // straight arm
}

}  // namespace
}  // namespace exc::sim
