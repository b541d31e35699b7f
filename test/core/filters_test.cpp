#include "exc/core/filters.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace exc::core {
namespace {

constexpr std::int64_t kPeriod = 10'000'000;

TEST(SlopeWindow, RecoversARampExactly) {
  SlopeWindow w(6);
  for (int k = 0; k < 20; ++k) w.push(0.3 + 0.7 * k * 0.01, k * kPeriod + 12345);
  double v = 0, s = 0;
  ASSERT_TRUE(w.fit(v, s));
  EXPECT_NEAR(s, 0.7, 1e-9);
  EXPECT_NEAR(v, 0.3 + 0.7 * 0.19, 1e-9);
}

TEST(SlopeWindow, NeedsTwoSamplesAndIgnoresOldOnes) {
  SlopeWindow w(6, 3 * kPeriod);
  double v = -1, s = -1;
  w.push(1.0, 0);
  EXPECT_FALSE(w.fit(v, s));
  EXPECT_EQ(v, -1);
  w.push(2.0, 100 * kPeriod);  // the first sample is far too old to pair with
  EXPECT_FALSE(w.fit(v, s));
  w.push(2.5, 101 * kPeriod);
  ASSERT_TRUE(w.fit(v, s));
  EXPECT_NEAR(s, 50.0, 1e-9);
}

TEST(SlopeWindow, ReducesNoiseAsDocumented) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-3);
  SlopeWindow w2(2), w8(8);
  double var2 = 0, var8 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double x = noise(rng);
    w2.push(x, k * kPeriod);
    w8.push(x, k * kPeriod);
    double v, s;
    if (k > 10) {
      ASSERT_TRUE(w2.fit(v, s));
      var2 += s * s;
      ASSERT_TRUE(w8.fit(v, s));
      var8 += s * s;
    }
  }
  // sqrt(N (N^2 - 1) / 12) / sqrt(2 * ... two-point) : ratio for N = 8 is sqrt(8*63/12 / 0.5) = 9.17.
  const double ratio = std::sqrt(var2 / var8);
  EXPECT_NEAR(ratio, std::sqrt(8.0 * 63.0 / 12.0 / 0.5), 0.5);
}

TEST(LowPass, ConvergesWithTheConfiguredTimeConstant) {
  LowPass lp(1.0 / (2.0 * M_PI));  // tau = 1 s
  lp.reset(0.0);
  double y = 0;
  for (int k = 0; k < 1000; ++k) y = lp.update(1.0, 0.001);
  EXPECT_NEAR(y, 1.0 - std::exp(-1.0), 1e-9);
}

}  // namespace
}  // namespace exc::core
