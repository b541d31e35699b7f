// The accelerometer-only sensor's artefact model of the daemon's joint Kalman filter
// (exc::core::artefact_reading) against the plant's truth: MuJoCo's accelerometer at each sensor
// site of an accelerometer-only family member while boom and stick step at 0.6 duty (the arm
// rings on its oil columns, so the artefact is large and far from the valves' smooth motion).
// Given the site's lever on its link and the links' true rates and accelerations, the model
// predicts the tilt the specific force reads; with the default lever (half the link on its line)
// it is worse, which is what identifying the lever would buy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "exc/core/joint_kalman.hpp"
#include "exc/sim/plant.hpp"
#include "exc/sim/plant_family.hpp"

namespace exc::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(AccelerometerArtefact, TheModelPredictsThePlantsSpecificForceTiltFromTheTrueMotion) {
  const PlantConfig c = make_family_plant(4);
  ASSERT_EQ(c.inclinometer.model, InclinometerModel::kAccelerometer);  // the member the bench test uses
  Plant p(c);
  const double l1 = c.geometry.boom_length_m, l2 = c.geometry.stick_length_m;
  std::array<Eigen::Vector2d, 3> lever, half;
  const std::array<double, 3> link{l1, l2, c.geometry.bucket_tip_radius_m};
  for (std::size_t i = 0; i < 3; ++i) {
    lever[i] = Eigen::Vector2d(c.sensors[i].position_m.x, c.sensors[i].position_m.z);
    half[i] = Eigen::Vector2d(0.5 * link[i], 0.0);
  }
  const double dt = static_cast<double>(p.step_ns()) * 1e-9;
  std::array<double, 3> w_prev = p.omega();
  std::array<double, 3> art2{}, err2{}, half2{};
  int n = 0;
  for (int k = 0; k < static_cast<int>(4.0 / dt); ++k) {
    const double t = k * dt;
    const int phase = static_cast<int>(t / 0.5) % 4;
    const std::array<double, 3> u{phase == 0   ? 0.6
                                  : phase == 2 ? -0.6
                                               : 0.0,
                                  phase == 1   ? 0.6
                                  : phase == 3 ? -0.6
                                               : 0.0,
                                  0.0};
    p.set_duty(u);
    p.step();
    const std::array<double, 3> th = p.theta(), w = p.omega();
    std::array<double, 3> a{};
    for (std::size_t j = 0; j < 3; ++j) {
      a[j] = (w[j] - w_prev[j]) / dt;
      w_prev[j] = w[j];
    }
    if (k < 10) continue;
    // The links' absolute directions, rates and accelerations (Eq. 1 without the mountings; the
    // plant's machine stands level).
    const std::array<double, 3> dir{th[0], th[0] + th[1] - kPi, th[0] + th[1] - th[2] - kPi};
    const std::array<double, 3> rate{w[0], w[0] + w[1], w[0] + w[1] - w[2]};
    const std::array<double, 3> acc{a[0], a[0] + a[1], a[0] + a[1] - a[2]};
    for (std::size_t i = 0; i < 3; ++i) {
      const auto f = p.specific_force(static_cast<int>(i)), g = p.static_specific_force(static_cast<int>(i));
      const double truth = std::remainder(std::atan2(f[0], f[2]) - std::atan2(g[0], g[2]), 2.0 * kPi);
      const double predicted = core::artefact_reading(static_cast<int>(i), dir, rate, acc, l1, l2, lever[i]);
      const double with_half = core::artefact_reading(static_cast<int>(i), dir, rate, acc, l1, l2, half[i]);
      art2[i] += truth * truth;
      err2[i] += (truth - predicted) * (truth - predicted);
      half2[i] += (truth - with_half) * (truth - with_half);
    }
    ++n;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const double art = std::sqrt(art2[i] / n), err = std::sqrt(err2[i] / n),
                 err_half = std::sqrt(half2[i] / n);
    std::printf(
        "sensor %zu: artefact RMS %.4f rad; prediction error RMS %.5f rad (true lever), %.5f (half the "
        "link)\n",
        i, art, err, err_half);
    EXPECT_GT(art, 0.05) << "sensor " << i;  // the motion is one whose artefact matters
    EXPECT_LT(err, 0.02 * art) << "sensor " << i;
    EXPECT_GT(err_half, err) << "sensor " << i;
  }
}

}  // namespace
}  // namespace exc::sim
