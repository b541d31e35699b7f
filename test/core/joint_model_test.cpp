// The equivalent joint model of Section II-B / III-B: Eq. (9) forward, Eq. (10) inverse.
#include "exc/core/joint_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "exc/core/machine_config.hpp"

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

// ---- the tabulated inverse (JointModel::prepare_inverse): cost only ---------------------------

// The model as it was before the table existed: the untabulated search (the reference).
JointModel untabulated(JointModel m) {
  m.positive.inverse = {};
  m.negative.inverse = {};
  return m;
}

// Largest |difference| between the prepared and the untabulated model's inverses over a dense grid
// of demands (every grid value of the table, its neighbours, and 1000 points up to beyond reach).
double worst_inverse_difference(const JointModel& prepared, double theta_lo, double theta_hi) {
  const JointModel ref = untabulated(prepared);
  double worst = 0.0;
  const auto check = [&](double v) {
    worst =
        std::max(worst, std::abs(prepared.duty_for_normalised_speed(v) - ref.duty_for_normalised_speed(v)));
    worst =
        std::max(worst, std::abs(prepared.duty_for_normalised_speed(-v) - ref.duty_for_normalised_speed(-v)));
  };
  for (const JointDirectionModel* d : {&prepared.positive, &prepared.negative}) {
    for (double t : d->inverse.v) {
      for (double v : {t, std::nextafter(t, 0.0), std::nextafter(t, 10.0), t * (1 + 1e-9)}) check(v);
    }
  }
  const double v_max = 1.2 * std::max(prepared.positive.v_n(1.0), prepared.negative.v_n(1.0));
  for (int i = 0; i <= 1000; ++i) check(v_max * i / 1000.0);
  for (int i = 0; i <= 8; ++i) {
    const double th = theta_lo + (theta_hi - theta_lo) * i / 8.0;
    for (int k = -60; k <= 60; ++k) {
      const double w = 0.02 * k;
      worst = std::max(worst, std::abs(prepared.feedforward_duty(th, w) - ref.feedforward_duty(th, w)));
    }
  }
  return worst;
}

// v_n(p) = sum a_i (p - dz)^i, a_i >= 0, scaled to v_n(p_ref) = 1: rising past the dead zone.
JointDirectionModel rising_direction(double dz, double p_ref, const std::array<double, 4>& a) {
  JointDirectionModel d;
  d.deadzone = dz;
  d.v_n.degree = 4;
  d.v_n.c = {};
  double at_ref = 0.0;
  for (int i = 1; i <= 4; ++i) at_ref += a[static_cast<std::size_t>(i - 1)] * std::pow(p_ref - dz, i);
  // Expand sum a_i (p - dz)^i into ascending powers of p.
  for (int i = 1; i <= 4; ++i) {
    double binom = 1.0;
    for (int j = 0; j <= i; ++j) {
      if (j > 0) binom = binom * (i - j + 1) / j;
      d.v_n.c[static_cast<std::size_t>(j)] +=
          a[static_cast<std::size_t>(i - 1)] / at_ref * binom * std::pow(-dz, i - j);
    }
  }
  d.omega_m.degree = 0;
  d.omega_m.c[0] = 0.5;
  return d;
}

TEST(TabulatedInverse, AgreesWithTheSearchOnTheShippedAndFittedModels) {
  // Nominal, the curved test model, and random rising fits of degree 4 (dead zones 0.1-0.35).
  std::vector<JointModel> models{nominal_joint_model(0.5, 0.8, 0.2, 0.6), curved_model()};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 40; ++n) {
    JointModel m = nominal_joint_model(0.5, 0.8, 0.2, 0.6);
    m.positive = rising_direction(0.1 + 0.25 * u(rng), 0.6, {u(rng), u(rng), u(rng), 0.3 * u(rng)});
    m.negative = rising_direction(0.1 + 0.25 * u(rng), 0.6, {u(rng), u(rng), 0.5 * u(rng), u(rng)});
    m.negative.omega_m.c[0] = -0.7;
    models.push_back(m);
  }
  for (const char* file : {"/config/machines/ze205e.yaml", "/config/machines/xe75d.yaml",
                           "/test/daemon/data/ze205e.commissioned.yaml"}) {
    for (const JointModel& m : load_machine_config(std::string(EXC_SOURCE_DIR) + file).joint_model) {
      models.push_back(m);
    }
  }
  double worst = 0.0;
  int tabulated = 0;
  for (JointModel m : models) {
    m.prepare_inverse();
    tabulated += m.positive.inverse.rising ? 1 : 0;
    worst = std::max(worst, worst_inverse_difference(m, m.theta_min_rad, m.theta_max_rad));
  }
  std::printf("tabulated inverse: %d of %zu directions rising, worst difference %.3g\n", tabulated,
              models.size(), worst);
  EXPECT_LE(worst, 1e-12);
  EXPECT_GE(tabulated, 40);  // the table is in use (the check is not of the fallback only)
}

TEST(TabulatedInverse, AWigglyOrEditedModelKeepsTheSearchExactly) {
  // A v_n that falls inside a cell: not rising, so the table is not used (bitwise the search).
  JointModel w = nominal_joint_model(0.5, 0.8, 0.2, 0.6);
  w.positive.v_n.degree = 3;
  w.positive.v_n.c = {-0.6, 4.0, -9.0, 8.0};  // rises, dips around 0.3-0.45, rises again
  w.prepare_inverse();
  EXPECT_FALSE(w.positive.inverse.rising);
  const JointModel ref = untabulated(w);
  for (int i = 0; i <= 1000; ++i) {
    const double v = 1.5 * i / 1000.0;
    EXPECT_EQ(w.duty_for_normalised_speed(v), ref.duty_for_normalised_speed(v)) << v;
  }
  // Prepared, then edited: the table no longer matches v_n and is not used.
  JointModel e = nominal_joint_model(0.5, 0.8, 0.2, 0.6);
  ASSERT_TRUE(e.positive.inverse.rising);
  e.positive.v_n.c[1] *= 1.3;
  e.negative.deadzone = 0.25;
  const JointModel eref = untabulated(e);
  for (int i = 0; i <= 1000; ++i) {
    const double v = 1.5 * i / 1000.0;
    EXPECT_EQ(e.duty_for_normalised_speed(v), eref.duty_for_normalised_speed(v)) << v;
    EXPECT_EQ(e.duty_for_normalised_speed(-v), eref.duty_for_normalised_speed(-v)) << v;
  }
}

}  // namespace
}  // namespace exc::core
