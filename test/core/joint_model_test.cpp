// The equivalent joint model of Section II-B / III-B: Eq. (9) forward, Eq. (10) inverse.
#include "exc/core/joint_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace exc::core {
namespace {

JointModel curved_model() {
  JointModel m = nominal_joint_model(0.5, 0.8, 0.2, 0.6);
  // omega_m depending on theta like Fig. 3(b), and a curved v_n like Fig. 3(c).
  m.positive.omega_m.degree = 2;
  m.positive.omega_m.c = {0.4, 0.2, -0.1};
  m.negative.omega_m.degree = 1;
  m.negative.omega_m.c = {-0.7, 0.1};
  m.positive.v_n.degree = 2;  // v_n(p) = a (p - 0.2) + b (p - 0.2)^2 with v_n(0.6) = 1
  const double a = 1.5, b = (1.0 - a * 0.4) / 0.16;
  m.positive.v_n.c = {-0.2 * a + 0.04 * b, a - 0.4 * b, b};
  m.theta_min_rad = -1.0;
  m.theta_max_rad = 2.0;
  return m;
}

TEST(Polynomial, EvaluatesAndDifferentiates) {
  Polynomial p;
  p.degree = 3;
  p.c = {1.0, -2.0, 0.5, 0.25};
  EXPECT_DOUBLE_EQ(p(2.0), 1.0 - 4.0 + 2.0 + 2.0);
  EXPECT_DOUBLE_EQ(p.derivative(2.0), -2.0 + 2.0 + 3.0);
}

TEST(Eq9, DeadZoneGivesNoMotionAndReferenceDutyGivesOmegaM) {
  const JointModel m = curved_model();
  EXPECT_EQ(m.velocity(0.5, 0.15), 0.0);
  EXPECT_EQ(m.velocity(0.5, -0.19), 0.0);
  EXPECT_NEAR(m.velocity(0.5, 0.6), m.positive.omega_m(0.5), 1e-12);
  EXPECT_NEAR(m.velocity(0.5, -0.6), m.negative.omega_m(0.5), 1e-12);
  EXPECT_LT(m.velocity(0.5, -0.6), 0.0);
}

TEST(Eq10, FeedforwardInvertsTheModel) {
  const JointModel m = curved_model();
  for (double theta = -0.8; theta <= 1.8; theta += 0.3) {
    for (double duty : {-0.95, -0.7, -0.4, -0.25, 0.25, 0.4, 0.6, 0.8, 0.99}) {
      const double omega = m.velocity(theta, duty);
      EXPECT_NEAR(m.feedforward_duty(theta, omega), duty, 1e-9) << "theta " << theta << " duty " << duty;
    }
  }
}

TEST(Eq10, SaturatesAndHandlesZeroDemand) {
  const JointModel m = curved_model();
  EXPECT_EQ(m.feedforward_duty(0.3, 0.0), 0.0);
  EXPECT_EQ(m.feedforward_duty(0.3, 50.0), 1.0);
  EXPECT_EQ(m.feedforward_duty(0.3, -50.0), -1.0);
  // The smallest demand opens the valve to the edge of its dead zone, not to zero.
  EXPECT_NEAR(m.feedforward_duty(0.3, 1e-9), 0.2, 1e-6);
  EXPECT_EQ(m.feedforward_duty(std::nan(""), 0.1), 0.0);
}

TEST(Linearisation, TeleopAxisIsProportionalToCylinderSpeed) {
  const JointModel m = curved_model();
  for (double v : {0.1, 0.5, 1.0}) {
    const double d = m.duty_for_normalised_speed(v);
    EXPECT_NEAR(m.velocity(0.0, d) / m.positive.omega_m(0.0), v, 1e-9);
  }
}

}  // namespace
}  // namespace exc::core
