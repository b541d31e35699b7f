// The model-based velocity estimate (exc/core/joint_kalman.hpp) against a synthetic arm: each joint
// a dead time + first-order spool lag + dead zone valve driving Eq. (9) with a mismatched gain
// (+-20 %) and an angle-dependent speed the filter does not know; inclinometers with a 10 Hz
// first-order low-pass, 0.01 deg noise, 0.01 deg quantisation, 100 Hz output at four phases up to
// 9 ms apart and 5 ms transport delay. Compared with the least-squares slope estimator
// (core::Estimator) on the same samples; RMS error while moving and lag are printed.
#include "exc/core/joint_kalman.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

JointModels filter_models() {
  return {nominal_joint_model(0.4, 0.7, 0.2, 0.6), nominal_joint_model(0.85, 0.6, 0.2, 0.6),
          nominal_joint_model(0.8, 1.0, 0.2, 0.6)};
}

struct PlantJoint {
  double gain = 1.0;  // true speed / modelled speed
  double dead_time_s = 0.03;
  double lag_s = 0.08;
};

struct Metrics {
  std::array<double, 3> rms{};
  std::array<double, 3> lag_s{};
};

// The filter assumes dead time 30 ms and lag 80 ms on every valve (ValveDynamics defaults).
struct Scenario {
  std::array<PlantJoint, 3> plant{{{1.2, 0.03, 0.08}, {0.8, 0.03, 0.08}, {1.2, 0.03, 0.08}}};
  bool rate_samples = false;
  double duration_s = 40.0;
  unsigned seed = 7;
};

struct Result {
  Metrics kalman;
  Metrics slope;
};

// RMS of est(t) - truth(t - d) over the moving samples, minimised over d in [0, 100] ms.
Metrics score(const std::vector<std::array<double, 3>>& est,
              const std::vector<std::array<double, 3>>& truth_1khz, const std::vector<int>& cycle_ms) {
  Metrics m;
  for (std::size_t j = 0; j < 3; ++j) {
    double best = 1e9;
    int best_d = 0;
    double rms0 = 0.0;
    for (int d = 0; d <= 100; ++d) {
      double s = 0.0;
      int n = 0;
      for (std::size_t i = 0; i < est.size(); ++i) {
        const int t = cycle_ms[i];
        if (t < 1000 || t - d < 0) continue;
        if (std::abs(truth_1khz[static_cast<std::size_t>(t)][j]) < 0.05) continue;  // moving only
        const double e = est[i][j] - truth_1khz[static_cast<std::size_t>(t - d)][j];
        s += e * e;
        ++n;
      }
      const double r = n > 0 ? std::sqrt(s / n) : 0.0;
      if (d == 0) rms0 = r;
      if (r < best) {
        best = r;
        best_d = d;
      }
    }
    m.rms[j] = rms0;
    m.lag_s[j] = best_d * 1e-3;
  }
  return m;
}

Result run(const Scenario& sc) {
  const JointModels models = filter_models();
  const ArmParameters arm;
  const JointLimits limits;
  std::mt19937 rng(sc.seed);
  std::normal_distribution<double> noise(0.0, 0.01 * kDeg);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  // The rate frames' noise has its own stream, so that a scenario with them moves the arm exactly
  // as the one without (one shared stream shifted the duty programme and compared two motions).
  std::mt19937 rate_rng(sc.seed + 1);
  std::normal_distribution<double> rate_noise(0.0, 0.005);  // [rad/s]

  JointKalmanConfig kc;
  kc.arm = arm;
  kc.models = models;  // nominal speeds, nominal valve: the plant differs from both
  JointKalman kf(kc);
  EXPECT_TRUE(kf.config_ok());
  EstimatorConfig ec;
  ec.arm = arm;
  Estimator ls(ec);

  // Plant state, integrated at 1 kHz.
  JointVector theta(0.2, 1.5, 0.9);
  std::array<double, 3> spool{};
  const double cab = 0.03;
  std::array<double, 4> lpf{};
  {
    const SensorAngles phi0 = sensors_from_joint_angles(arm, theta, cab);
    for (int i = 0; i < 4; ++i) lpf[static_cast<std::size_t>(i)] = phi0[i];
  }
  const std::array<int, 4> phase_ms{0, 3, 6, 9};
  constexpr int kDelayMs = 5;
  const auto kLatencyByteNs = static_cast<std::int64_t>(1e9 / (2.0 * kPi * 10.0));  // 15.9 ms
  struct InFlight {
    int arrive_ms;
    Sensor s;
    SensorSample sample;
    double rate;
  };
  std::deque<InFlight> wire;
  std::deque<std::array<double, 3>> duty_history;  // per ms, for the dead time
  std::array<double, 3> duty{};
  std::vector<std::array<double, 3>> truth;  // omega per ms
  std::vector<std::array<double, 3>> est_kf, est_ls;
  std::vector<int> cycle_ms;
  // Per-joint duty programme: segments of rest, steps and sinusoids, turning away from limits.
  std::array<int, 3> seg_end{}, seg_kind{};
  std::array<double, 3> seg_amp{};
  const int total_ms = static_cast<int>(sc.duration_s * 1000);
  Eigen::Vector3d prev_link_angle = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_lpf = Eigen::Vector3d::Zero();  // the rate frames' output filter
  for (int t = 0; t < total_ms; ++t) {
    // Control cycle every 10 ms at +1 ms: deliver, estimate, command.
    if (t % 10 == 1) {
      while (!wire.empty() && wire.front().arrive_ms <= t) {
        const InFlight& f = wire.front();
        if (f.rate != 0.0) {
          kf.add_rate_sample(f.s, f.rate, f.sample.time_ns);
        } else {
          kf.add_sample(f.s, f.sample);
          ls.add_sample(f.s, f.sample);
        }
        wire.pop_front();
      }
      const std::int64_t now = static_cast<std::int64_t>(t) * 1'000'000;
      std::array<bool, 3> moving{};
      for (std::size_t j = 0; j < 3; ++j) moving[j] = std::abs(duty[j]) > 0.2;
      const EstimatedState& e = ls.update(now, moving);
      const JointKalmanState& k = kf.update(now);
      if (t > 0) {
        est_kf.push_back({k.omega[0], k.omega[1], k.omega[2]});
        est_ls.push_back({e.omega[0], e.omega[1], e.omega[2]});
        cycle_ms.push_back(t);
      }
      for (std::size_t j = 0; j < 3; ++j) {
        const auto ji = static_cast<Eigen::Index>(j);
        if (t >= seg_end[j]) {
          seg_end[j] = t + 600 + static_cast<int>(1400 * uni(rng));
          const double r = uni(rng);
          seg_kind[j] = r < 0.25 ? 0 : (r < 0.75 ? 1 : 2);
          const double mid = 0.5 * (limits.lower[ji] + limits.upper[ji]);
          const double dir = theta[ji] > mid ? -1.0 : 1.0;
          seg_amp[j] = dir * (0.3 + 0.7 * uni(rng));
        }
        double d = 0.0;
        if (seg_kind[j] == 1) d = seg_amp[j];
        if (seg_kind[j] == 2) d = std::abs(seg_amp[j]) * std::sin(2.0 * kPi * 0.4 * t * 1e-3);
        // Never drive into the range's ends (the plant has no end stops).
        if ((theta[ji] > limits.upper[ji] - 0.15 && d > 0) || (theta[ji] < limits.lower[ji] + 0.15 && d < 0))
          d = 0;
        duty[j] = d;
      }
      kf.command(duty, now);
    }
    duty_history.push_back(duty);
    if (duty_history.size() > 200) duty_history.pop_front();
    // Plant step (1 ms).
    std::array<double, 3> w{};
    for (std::size_t j = 0; j < 3; ++j) {
      const auto ji = static_cast<Eigen::Index>(j);
      const PlantJoint& pj = sc.plant[j];
      const auto delay = static_cast<std::size_t>(std::lround(pj.dead_time_s * 1000));
      const double u = duty_history.size() > delay ? duty_history[duty_history.size() - 1 - delay][j] : 0.0;
      spool[j] += (1.0 - std::exp(-1e-3 / pj.lag_s)) * (u - spool[j]);
      // The true speed: the modelled one times a gain error and a posture-dependent error.
      w[j] = pj.gain * (1.0 + 0.1 * std::sin(2.0 * theta[ji])) * models[j].velocity(theta[ji], spool[j]);
      theta[ji] += w[j] * 1e-3;
    }
    truth.push_back(w);
    // Sensors at 1 kHz internally: low-pass, then 100 Hz output, each on its own phase.
    const SensorAngles phi = sensors_from_joint_angles(arm, theta, cab);
    const Eigen::Vector3d link(theta[0], theta[0] + theta[1], theta[0] + theta[1] - theta[2]);
    const Eigen::Vector3d link_rate = (link - prev_link_angle) * 1e3;
    prev_link_angle = link;
    // The sensor sends its rate through the same low-pass as its angle (one latency byte for both).
    if (t > 0) rate_lpf += (1.0 - std::exp(-1e-3 * 2.0 * kPi * 10.0)) * (link_rate - rate_lpf);
    const double b = 1.0 - std::exp(-1e-3 * 2.0 * kPi * 10.0);
    for (int i = 0; i < 4; ++i) {
      const auto k = static_cast<std::size_t>(i);
      // Unwrapped low-pass (the seam is irrelevant away from +-pi here).
      lpf[k] += b * std::remainder(phi[i] - lpf[k], 2.0 * kPi);
      if (t % 10 != phase_ms[k]) continue;
      const double q = 0.01 * kDeg;
      const double out = std::round((lpf[k] + noise(rng)) / q) * q;
      SensorSample s;
      s.phi_rad = std::remainder(out, 2.0 * kPi);
      // Dated as the daemon's sensor front end dates it: the arrival minus the latency the sensor
      // reports in byte 7, its low-pass's group delay (the transport delay stays unaccounted).
      s.receive_time_ns = static_cast<std::int64_t>(t + 1 + kDelayMs) * 1'000'000;
      s.time_ns = s.receive_time_ns - kLatencyByteNs;
      wire.push_back({t + 1 + kDelayMs, static_cast<Sensor>(i), s, 0.0});
      if (sc.rate_samples && i < 3 && t > 0) {
        InFlight r{t + 1 + kDelayMs, static_cast<Sensor>(i), s, rate_lpf[i] + rate_noise(rate_rng)};
        if (r.rate == 0.0) r.rate = 1e-12;
        wire.push_back(r);
      }
    }
  }
  if (const char* path = std::getenv("KF_TRACE")) {
    FILE* fp = std::fopen(path, "w");
    for (std::size_t i = 0; i < est_kf.size(); ++i) {
      const auto& tr = truth[static_cast<std::size_t>(cycle_ms[i])];
      std::fprintf(fp, "%d %f %f %f %f %f %f %f %f %f\n", cycle_ms[i], tr[0], tr[1], tr[2], est_kf[i][0],
                   est_kf[i][1], est_kf[i][2], est_ls[i][0], est_ls[i][1], est_ls[i][2]);
    }
    std::fclose(fp);
  }
  Result res;
  res.kalman = score(est_kf, truth, cycle_ms);
  res.slope = score(est_ls, truth, cycle_ms);
  return res;
}

void print(const char* label, const Result& r) {
  std::printf("[%s] omega RMS while moving [rad/s] / lag [ms]\n", label);
  const char* names[3] = {"boom", "stick", "bucket"};
  for (std::size_t j = 0; j < 3; ++j) {
    std::printf("  %-6s kalman %.4f / %3.0f   slope(LS, 6 samples) %.4f / %3.0f\n", names[j], r.kalman.rms[j],
                r.kalman.lag_s[j] * 1e3, r.slope.rms[j], r.slope.lag_s[j] * 1e3);
  }
}

// The estimator's robustness test: the joint model +-20 % off in gain (and +-10 % with posture), valve timing
// as configured.
TEST(JointKalman, MeetsTheIssueGoalsOnAGainMismatchedPlantAndBeatsTheSlopeEstimator) {
  const Result r = run(Scenario{});
  print("gain mismatch", r);
  const std::array<double, 3> goal{0.03, 0.03, 0.05};
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_LE(r.kalman.rms[j], goal[j]) << "joint " << j;
    EXPECT_LE(r.kalman.lag_s[j], 0.025) << "joint " << j;
    EXPECT_LT(r.kalman.rms[j], 0.5 * r.slope.rms[j]) << "joint " << j;
  }
}

// Harder: the valves' dead time and lag are off too (25-35 ms, 70-100 ms against 30 / 80). The
// bucket, the fastest joint, then misses its 0.05 rad/s goal (about 0.08: the transients are timed
// by the model); boom and stick keep theirs.
TEST(JointKalman, ValveTimingMismatchCostsTheBucketMost) {
  Scenario sc;
  sc.plant = {{{1.2, 0.035, 0.10}, {0.8, 0.03, 0.09}, {1.2, 0.025, 0.07}}};
  const Result r = run(sc);
  print("gain and valve timing mismatch", r);
  EXPECT_LE(r.kalman.rms[0], 0.03);
  EXPECT_LE(r.kalman.rms[1], 0.03);
  EXPECT_LE(r.kalman.rms[2], 0.1);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_LE(r.kalman.lag_s[j], 0.025) << "joint " << j;
    EXPECT_LT(r.kalman.rms[j], 0.5 * r.slope.rms[j]) << "joint " << j;
  }
}

TEST(JointKalman, RateSamplesReduceTheError) {
  Scenario with = Scenario{};
  with.rate_samples = true;
  const Result a = run(Scenario{});
  const Result b = run(with);
  print("gain mismatch, angles + rates", b);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_LT(b.kalman.rms[j], a.kalman.rms[j]) << "joint " << j;
}

TEST(JointKalman, InvalidUntilEverySensorWasSeen) {
  JointKalmanConfig c;
  c.models = filter_models();
  JointKalman kf(c);
  SensorSample s;
  s.time_ns = 1'000'000;
  for (Sensor i : {kBoomSensor, kStickSensor, kBucketSensor}) kf.add_sample(i, s);
  EXPECT_FALSE(kf.update(2'000'000).valid);
  kf.add_sample(kCabSensor, s);
  EXPECT_TRUE(kf.update(3'000'000).valid);
}

TEST(JointKalman, StandingStillReadsTheAnglesAndZeroVelocity) {
  JointKalmanConfig c;
  c.models = filter_models();
  JointKalman kf(c);
  const JointVector theta(0.3, 1.7, 1.2);
  const SensorAngles phi = sensors_from_joint_angles(c.arm, theta, 0.02);
  for (int n = 0; n < 200; ++n) {
    for (int i = 0; i < 4; ++i) {
      SensorSample s;
      s.phi_rad = phi[i];
      s.time_ns = static_cast<std::int64_t>(n) * 10'000'000 + i * 2'000'000;
      kf.add_sample(static_cast<Sensor>(i), s);
    }
    kf.update(static_cast<std::int64_t>(n) * 10'000'000 + 9'000'000);
  }
  EXPECT_NEAR((kf.state().theta - theta).norm(), 0.0, 1e-6);
  EXPECT_NEAR(kf.state().omega.norm(), 0.0, 1e-6);
  EXPECT_NEAR(kf.state().cab_rad, 0.02, 1e-6);
}

TEST(JointKalman, BadConfigurationIsRefused) {
  JointKalmanConfig c;
  c.valve[1].lag_s = 0.0;
  EXPECT_NE(validate(c), nullptr);
  JointKalman kf(c);
  EXPECT_FALSE(kf.config_ok());
  EXPECT_FALSE(kf.update(1).valid);
  // The accelerometer artefact's settings: a lever not known (NaN, the default) is fine, one that
  // is infinite or far off any link is not, nor a filter time of zero.
  JointKalmanConfig a;
  EXPECT_EQ(validate(a), nullptr);
  a.lever_m[1] = Eigen::Vector2d(1.0, 0.2);
  EXPECT_EQ(validate(a), nullptr);
  a.lever_m[1] = Eigen::Vector2d(std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_NE(validate(a), nullptr);
  a.lever_m[1] = Eigen::Vector2d(25.0, 0.0);
  EXPECT_NE(validate(a), nullptr);
  JointKalmanConfig b;
  b.artefact_accel_filter_s = 0.0;
  EXPECT_NE(validate(b), nullptr);
}

// ---- convergence, tracking, noise, stale sensor ----------------------------------------------
// A deterministic arm: each joint Eq. (9) through the filter's own valve model (so any error is
// the filter's, not a model mismatch) times a true gain; angles sampled every 10 ms on four phases,
// exactly dated (sensor_delay_s 0), with optional noise; optional rate samples.
struct Synthetic {
  JointKalmanConfig config;
  std::array<double, 3> gain{1.0, 1.0, 1.0};
  double angle_noise_rad = 0.0;
  double rate_noise_rad_s = 0.0;
  bool rates = false;
  int silent_sensor = -1;  // this sensor sends nothing from silent_from_ms to silent_to_ms
  int silent_from_ms = 0, silent_to_ms = 0;
  int filter_starts_ms = 0;  // samples reach the filter from here (commands from 0)
  unsigned seed = 3;

  JointVector theta{0.2, 1.6, 1.0};
  std::array<double, 3> spool{};
  std::deque<std::array<double, 3>> history;  // duty per ms (the dead time)
  std::mt19937 rng{seed};
  std::normal_distribution<double> unit{0.0, 1.0};

  Synthetic() {
    config.models = filter_models();
    config.sensor_delay_s = 0.0;
  }
  /// Steps the arm 1 ms under `duty`; returns the true omega.
  Eigen::Vector3d step(const std::array<double, 3>& duty) {
    history.push_back(duty);
    if (history.size() > 200) history.pop_front();
    Eigen::Vector3d w;
    for (std::size_t j = 0; j < 3; ++j) {
      const ValveDynamics& v = config.valve[j];
      const auto delay = static_cast<std::size_t>(std::lround(v.dead_time_s * 1000));
      const double u = history.size() > delay ? history[history.size() - 1 - delay][j] : 0.0;
      spool[j] += (1.0 - std::exp(-1e-3 / v.lag_s)) * (u - spool[j]);
      const auto ji = static_cast<Eigen::Index>(j);
      w[ji] = gain[j] * config.models[j].velocity(theta[ji], spool[j]);
      theta[ji] += w[ji] * 1e-3;
    }
    return w;
  }
};

struct Trace {
  std::vector<Eigen::Vector3d> est, truth, omega_std, slope;
  std::vector<bool> valid;
};

/// Runs `ms` milliseconds of duty(t_ms); the control cycle (update, command) every 10 ms.
template <class Duty>
Trace simulate(Synthetic& sy, int ms, Duty duty) {
  JointKalman kf(sy.config);
  EXPECT_TRUE(kf.config_ok());
  EstimatorConfig ec;
  ec.arm = sy.config.arm;
  Estimator ls(ec);  // the slope estimator on the same samples, for comparison
  Trace tr;
  std::array<double, 3> u{};
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  const std::array<int, 4> phase{0, 3, 6, 9};
  for (int t = 0; t < ms; ++t) {
    const std::int64_t now = static_cast<std::int64_t>(t) * 1'000'000;
    if (t % 10 == 0) {
      const JointKalmanState& k = kf.update(now);
      tr.est.push_back(k.omega);
      tr.truth.push_back(w);
      tr.omega_std.push_back(k.omega_std);
      tr.valid.push_back(k.valid);
      tr.slope.push_back(ls.update(now, {false, false, false}).omega);
      u = duty(t);
      kf.command(u, now);
    }
    w = sy.step(u);
    const SensorAngles phi = sensors_from_joint_angles(sy.config.arm, sy.theta, 0.01);
    const Eigen::Vector3d link(w[0], w[0] + w[1], w[0] + w[1] - w[2]);
    for (int i = 0; i < 4; ++i) {
      if (t % 10 != phase[static_cast<std::size_t>(i)] || t < sy.filter_starts_ms) continue;
      if (i == sy.silent_sensor && t >= sy.silent_from_ms && t < sy.silent_to_ms) continue;
      SensorSample s;
      s.phi_rad = std::remainder(phi[i] + sy.angle_noise_rad * sy.unit(sy.rng), 2.0 * kPi);
      s.time_ns = now;
      s.receive_time_ns = now;
      kf.add_sample(static_cast<Sensor>(i), s);
      ls.add_sample(static_cast<Sensor>(i), s);
      if (sy.rates && i < 3)
        kf.add_rate_sample(static_cast<Sensor>(i), link[i] + sy.rate_noise_rad_s * sy.unit(sy.rng), now);
    }
  }
  return tr;
}

double max_error(const Trace& tr, std::size_t from, std::size_t to, int joint) {
  double m = 0.0;
  for (std::size_t k = from; k < std::min(to, tr.est.size()); ++k)
    m = std::max(m, std::abs(tr.est[k][joint] - tr.truth[k][joint]));
  return m;
}

// The filter starts while the arm already moves at full speed (its omega 0, its spool shut, its
// gain 1 against a true 1.3): the angles alone bring omega to the truth within 30 cycles.
TEST(JointKalmanBehaviour, ConvergesFromAWrongInitialStateWithinThirtyCycles) {
  Synthetic sy;
  sy.gain = {1.3, 0.75, 1.3};
  sy.filter_starts_ms = 1000;
  const Trace tr = simulate(sy, 3000, [](int) { return std::array<double, 3>{0.5, -0.5, 0.5}; });
  const std::size_t start = 101;  // the first cycle with every sensor seen
  ASSERT_TRUE(tr.valid[start]);
  double initial = 0.0;
  for (int j = 0; j < 3; ++j) initial = std::max(initial, std::abs(tr.est[start][j] - tr.truth[start][j]));
  EXPECT_GT(initial, 0.1);  // the wrong start is really wrong
  for (int j = 0; j < 3; ++j) {
    EXPECT_LT(max_error(tr, start + 30, tr.est.size(), j), 0.03) << "joint " << j;
  }
}

// An omega step the model does not predict (a load change: the true gain jumps 1.0 -> 1.4 while
// the duty stays): tracked within 0.03 rad/s after 30 cycles, angles only; faster with rates.
TEST(JointKalmanBehaviour, TracksAnUnmodelledOmegaStep) {
  std::array<double, 2> settle_cycles{};
  for (int with_rates = 0; with_rates < 2; ++with_rates) {
    Synthetic sy;
    sy.rates = with_rates == 1;
    sy.rate_noise_rad_s = 0.005;
    // Run 2 s at gain 1, then step the gain (the truth) at 2 s.
    std::array<double, 3> duty{0.5, 0.5, -0.5};
    Trace tr;
    {
      // One run, the gain switched from inside the duty programme (it is read at every ms).
      Synthetic* p = &sy;
      tr = simulate(sy, 4000, [p, duty](int t) {
        if (t >= 2000) p->gain = {1.4, 1.4, 1.4};
        return duty;
      });
    }
    const std::size_t step = 200;
    double jump = 0.0;
    for (int j = 0; j < 3; ++j)
      jump = std::max(jump, std::abs(tr.truth[step + 20][j] - tr.truth[step - 1][j]));
    EXPECT_GT(jump, 0.1);
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT(max_error(tr, 150, step, j), 0.01) << "before the step, joint " << j;
      EXPECT_LT(max_error(tr, step + 30, tr.est.size(), j), 0.03)
          << "after, joint " << j << " rates " << with_rates;
    }
    // Cycles until every joint is within 0.03 for good.
    std::size_t k = tr.est.size();
    while (k > step && max_error(tr, k - 1, k, 0) < 0.03 && max_error(tr, k - 1, k, 1) < 0.03 &&
           max_error(tr, k - 1, k, 2) < 0.03)
      --k;
    settle_cycles[static_cast<std::size_t>(with_rates)] = static_cast<double>(k - step);
  }
  std::printf("omega step tracked within 0.03 rad/s after %.0f cycles (angles), %.0f (angles + rates)\n",
              settle_cycles[0], settle_cycles[1]);
  EXPECT_LE(settle_cycles[1], settle_cycles[0]);
}

// At standstill the angles' noise (0.01 deg, the class's) must not become velocity. With the
// daemon's tuning (joint_kalman_config) and angles only, the filter's omega scatters less than half
// of what differencing two consecutive samples would give (0.01 deg * sqrt(2) / 10 ms = 0.025 rad/s
// per sensor), but it is not quieter than the slope estimator's 6-sample fit: its acceleration
// noise is set for tracking moves. With rate samples (0.002 rad/s noise, the plant's gyro class) it
// is less than half the slope estimator's.
TEST(JointKalmanBehaviour, RejectsAngleNoiseAtStandstill) {
  for (int with_rates = 0; with_rates < 2; ++with_rates) {
    Synthetic sy;
    MachineConfig m;
    m.joint_model = filter_models();
    sy.config = joint_kalman_config(m);
    sy.config.sensor_delay_s = 0.0;
    sy.angle_noise_rad = 0.01 * kDeg;
    sy.rates = with_rates == 1;
    sy.rate_noise_rad_s = 0.002;
    const Trace tr = simulate(sy, 5000, [](int) { return std::array<double, 3>{0.0, 0.0, 0.0}; });
    for (int j = 0; j < 3; ++j) {
      double s = 0.0, sl = 0.0;
      int n = 0;
      for (std::size_t k = 100; k < tr.est.size(); ++k) {
        s += tr.est[k][j] * tr.est[k][j];
        sl += tr.slope[k][j] * tr.slope[k][j];
        ++n;
      }
      const double rms = std::sqrt(s / n), rms_slope = std::sqrt(sl / n);
      std::printf("standstill omega RMS joint %d%s: kalman %.5f, slope %.5f rad/s\n", j,
                  with_rates ? " (rates)" : "", rms, rms_slope);
      const double differencing = 0.01 * kDeg * std::sqrt(2.0) / 0.01;
      EXPECT_LT(rms, 0.5 * differencing) << "joint " << j;
      if (with_rates) {
        EXPECT_LT(rms, 0.5 * rms_slope) << "joint " << j;
      }
    }
  }
}

// The bucket's sensor goes silent for 0.5 s while every joint moves: the estimate stays finite
// and bounded (the model carries it), its uncertainty grows (the flag a consumer can read beside
// the estimator's kStale), and it is back on the truth within 30 cycles of the sensor's return.
TEST(JointKalmanBehaviour, StaysBoundedAndFlaggedUnderAStaleSensor) {
  Synthetic sy;
  sy.gain = {1.2, 0.8, 1.2};
  sy.silent_sensor = kBucketSensor;
  sy.silent_from_ms = 2000;
  sy.silent_to_ms = 2500;
  const Trace tr = simulate(sy, 4000, [](int t) {
    const double s = std::sin(2.0 * kPi * 0.5 * t * 1e-3);
    return std::array<double, 3>{0.5 * s, -0.5 * s, 0.6 * s};
  });
  const double std_before = tr.omega_std[199][2];
  double std_max = 0.0;
  for (std::size_t k = 200; k < 250; ++k) {
    for (int j = 0; j < 3; ++j) {
      ASSERT_TRUE(std::isfinite(tr.est[k][j]));
      EXPECT_LT(std::abs(tr.est[k][j]), 2.0);  // nothing the machine can do
    }
    std_max = std::max(std_max, tr.omega_std[k][2]);
  }
  std::printf("bucket omega std before %.4f, max while stale %.4f rad/s\n", std_before, std_max);
  EXPECT_GT(std_max, 3.0 * std_before);
  EXPECT_LT(max_error(tr, 280, tr.est.size(), 2), 0.05);
  // And the estimator, on the same silence, calls the sensor stale.
  EstimatorConfig ec;
  Estimator e(ec);
  for (int t = 0; t < 100; t += 10) {
    for (int i = 0; i < 4; ++i) {
      SensorSample s;
      s.time_ns = s.receive_time_ns = static_cast<std::int64_t>(t) * 1'000'000;
      if (i != kBucketSensor || t < 50) e.add_sample(static_cast<Sensor>(i), s);
    }
  }
  EXPECT_EQ(e.update(95'000'000, {false, false, false}).health[kBucketSensor], SensorHealth::kStale);
}

// ---- the accelerometer's artefact model -------------------------------------------------------
// The site of sensor k: the pins of the links below it, then its lever on its own link.
Eigen::Vector2d site_position(int sensor, const std::array<double, 3>& dir, double l1, double l2,
                              const Eigen::Vector2d& lever) {
  const std::array<double, 2> len{l1, l2};
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int m = 0; m < sensor; ++m) {
    const auto k = static_cast<std::size_t>(m);
    p += len[k] * Eigen::Vector2d(std::cos(dir[k]), std::sin(dir[k]));
  }
  const double c = std::cos(dir[static_cast<std::size_t>(sensor)]),
               s = std::sin(dir[static_cast<std::size_t>(sensor)]);
  return p + Eigen::Vector2d(c * lever.x() - s * lever.y(), s * lever.x() + c * lever.y());
}

// Known levers and a known motion of every link (directions as sines of time): the predicted
// reading is the tilt of the specific force the site feels, f = a + g z with a the site position's
// second difference, a = atan2(a_x, g + a_z); and an accelerometer so placed really reads its link
// plus that (the angle of its x axis from the horizontal that f defines).
TEST(JointKalmanArtefact, PredictsTheTiltOfTheSpecificForceAtAKnownLever) {
  const double l1 = 5.7, l2 = 2.9;
  const std::array<Eigen::Vector2d, 3> lever{Eigen::Vector2d(3.0, 0.45), Eigen::Vector2d(1.0, 0.25),
                                             Eigen::Vector2d(0.4, 0.35)};
  const auto dir_at = [](double t) {
    return std::array<double, 3>{0.4 + 0.3 * std::sin(1.7 * t), -0.8 + 0.6 * std::sin(2.3 * t + 0.5),
                                 -2.0 + 1.1 * std::sin(3.1 * t + 1.0)};
  };
  const double h = 1e-4;
  double largest = 0.0;
  for (double t = 0.0; t < 3.0; t += 0.05) {
    const std::array<double, 3> d0 = dir_at(t - h), d1 = dir_at(t), d2 = dir_at(t + h);
    std::array<double, 3> rate{}, accel{};
    for (std::size_t m = 0; m < 3; ++m) {
      rate[m] = (d2[m] - d0[m]) / (2.0 * h);
      accel[m] = (d2[m] - 2.0 * d1[m] + d0[m]) / (h * h);
    }
    for (int k = 0; k < 3; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      const Eigen::Vector2d a =
          (site_position(k, d2, l1, l2, lever[kk]) - 2.0 * site_position(k, d1, l1, l2, lever[kk]) +
           site_position(k, d0, l1, l2, lever[kk])) /
          (h * h);
      const Eigen::Vector2d f = a + Eigen::Vector2d(0.0, 9.81);  // specific force (x, z)
      // The sensor's x axis along its link; its reading: the angle of that axis from the
      // horizontal f defines (f's normal), positive towards f.
      const Eigen::Vector2d ex(std::cos(d1[kk]), std::sin(d1[kk]));
      const Eigen::Vector2d up = f.normalized(), horizontal(up.y(), -up.x());
      const double reading = std::atan2(ex.dot(up), ex.dot(horizontal));
      const double predicted = d1[kk] + artefact_reading(k, d1, rate, accel, l1, l2, lever[kk]);
      EXPECT_NEAR(std::remainder(reading - predicted, 2.0 * kPi), 0.0, 2e-4) << "sensor " << k << " t " << t;
      EXPECT_NEAR(artefact_reading(k, d1, rate, accel, l1, l2, lever[kk]), std::atan2(a.x(), 9.81 + a.y()),
                  2e-4);
      largest = std::max(largest, std::abs(artefact_reading(k, d1, rate, accel, l1, l2, lever[kk])));
    }
  }
  std::printf("largest predicted artefact over the motion: %.3f rad\n", largest);
  EXPECT_GT(largest, 0.3);  // the motion is one whose artefact matters
  // Standing still: no artefact at any lever.
  EXPECT_EQ(artefact_reading(2, dir_at(0.0), {0, 0, 0}, {0, 0, 0}, l1, l2, lever[2]), 0.0);
  // A boom turning up at constant rate: the boom sensor's site is pulled towards the pin
  // (centripetal omega^2 r), which at a horizontal boom tilts f backwards: the reading is low by
  // about omega^2 r / g.
  const double w = 0.5, beta = artefact_reading(0, {0.0, 0.0, 0.0}, {w, 0, 0}, {0, 0, 0}, l1, l2, {3.0, 0.0});
  EXPECT_NEAR(beta, std::atan2(-w * w * 3.0, 9.81), 1e-12);
  // Boom and stick link both accelerating at 1 rad/s^2, the boom horizontal, the stick hanging
  // down: the stick sensor feels the boom's pin pushed up (5.7 m/s^2) and its own site pushed
  // forward (1 m/s^2, its lever 1 m): the chain through the links below it.
  const double beta_up =
      artefact_reading(1, {0.0, -kPi / 2, 0.0}, {0, 0, 0}, {1.0, 1.0, 0}, l1, l2, {1.0, 0.0});
  EXPECT_NEAR(beta_up, std::atan2(1.0, 9.81 + 5.7), 1e-12);
}

// ---- accelerometer-only sensors ---------------------------------------------------------------
// Runs the synthetic arm with every sensor accelerometer-only (exact angles: the synthetic sensor
// has no artefact) under duty(t_ms) for `ms`; returns the largest |theta error| over the last
// `judge_ms`.
template <class Duty>
double accelerometer_theta_error(Synthetic& sy, int ms, int judge_ms, Duty duty) {
  sy.config.accelerometer = {true, true, true, true};
  JointKalman kf(sy.config);
  EXPECT_TRUE(kf.config_ok());
  std::array<double, 3> u{};
  double worst = 0.0;
  const std::array<int, 4> phase{0, 3, 6, 9};
  for (int t = 0; t < ms; ++t) {
    const std::int64_t now = static_cast<std::int64_t>(t) * 1'000'000;
    if (t % 10 == 0) {
      const JointKalmanState& k = kf.update(now);
      if (t >= ms - judge_ms) {
        EXPECT_TRUE(k.valid);
        for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(k.theta[j] - sy.theta[j]));
      }
      u = duty(t);
      kf.command(u, now);
    }
    sy.step(u);
    const SensorAngles phi = sensors_from_joint_angles(sy.config.arm, sy.theta, 0.01);
    for (int i = 0; i < 4; ++i) {
      if (t % 10 != phase[static_cast<std::size_t>(i)]) continue;
      SensorSample s;
      s.phi_rad = std::remainder(phi[i], 2.0 * kPi);
      s.time_ns = now;
      s.receive_time_ns = now;
      kf.add_sample(static_cast<Sensor>(i), s);
    }
  }
  return worst;
}

// The joints run 2.5 times faster than their model (beyond the filter's gain bound: a joint model
// that misses), then stand still. While they move the accelerometer readings are partly discounted
// as misreading, so the estimate falls behind; once the arm stands still (and whenever an excess
// has outlasted misreading_time_s) the readings are the angles again and the estimate is back on
// them. A filter that kept discounting them stayed ~0.3 rad off for good.
TEST(JointKalmanAccelerometer, AnEstimateLeftBehindByAWrongModelReturnsToTheReadings) {
  Synthetic sy;
  sy.gain = {2.5, 2.5, 2.5};
  const double err = accelerometer_theta_error(sy, 6000, 1000, [](int t) {
    return t < 2000 ? std::array<double, 3>{0.6, -0.6, 0.6} : std::array<double, 3>{0.0, 0.0, 0.0};
  });
  std::printf("accelerometer-only, model 2.5x too slow: theta error at rest %.5f rad\n", err);
  EXPECT_LT(err, 0.002);
}

// A joint that moves while no valve was driven (the model predicts standstill: the machine was
// moved by hand, or set down on its pose as exc-bench does): a still arm's accelerometer reads
// its tilt, so the estimate follows within a few cycles.
TEST(JointKalmanAccelerometer, AStillArmIsReadAsItsTiltAtOnce) {
  Synthetic sy;
  sy.config.valve = {ValveDynamics{0.03, 0.08}, ValveDynamics{0.03, 0.08}, ValveDynamics{0.03, 0.08}};
  Synthetic* p = &sy;
  const double err = accelerometer_theta_error(sy, 3000, 500, [p](int t) {
    if (t == 2000) p->theta += JointVector(0.4, -0.3, 0.5);
    return std::array<double, 3>{0.0, 0.0, 0.0};
  });
  std::printf("accelerometer-only, link moved unmodelled at rest: theta error after 0.5 s %.5f rad\n", err);
  EXPECT_LT(err, 0.002);
  // Moved far (2.5 rad on the stick): taken at full weight, such a step once lent omega hundreds of
  // rad/s (theta's covariance with it), which at 2 pi per sample period the wrapped residuals no
  // longer see; omega stays within the joints' rate bound and the estimate lands on the angles.
  Synthetic far;
  Synthetic* q = &far;
  const double err_far = accelerometer_theta_error(far, 3000, 500, [q](int t) {
    if (t == 2000) q->theta += JointVector(0.0, 2.5, 0.0);
    return std::array<double, 3>{0.0, 0.0, 0.0};
  });
  std::printf(
      "accelerometer-only, stick moved 2.5 rad unmodelled at rest: theta error after 0.5 s %.5f rad\n",
      err_far);
  EXPECT_LT(err_far, 0.002);
}

// While the arm moves, a reading far from the model is still discounted: an artefact-sized
// excursion (0.3 rad on the stick sensor for 150 ms mid-move) pulls the estimate far less than it
// would a fused sensor's.
TEST(JointKalmanAccelerometer, AShortMisreadingWhileMovingIsStillDiscounted) {
  const auto run = [](bool accelerometer) {
    Synthetic sy;
    sy.config.accelerometer = {accelerometer, accelerometer, accelerometer, accelerometer};
    JointKalman kf(sy.config);
    const std::array<double, 3> u{0.5, 0.5, 0.5};
    double worst = 0.0;
    const std::array<int, 4> phase{0, 3, 6, 9};
    for (int t = 0; t < 3000; ++t) {
      const std::int64_t now = static_cast<std::int64_t>(t) * 1'000'000;
      if (t % 10 == 0) {
        const JointKalmanState& k = kf.update(now);
        if (t > 1500) worst = std::max(worst, std::abs(k.theta[1] - sy.theta[1]));
        kf.command(u, now);
      }
      sy.step(u);
      const SensorAngles phi = sensors_from_joint_angles(sy.config.arm, sy.theta, 0.01);
      for (int i = 0; i < 4; ++i) {
        if (t % 10 != phase[static_cast<std::size_t>(i)]) continue;
        SensorSample s;
        const double artefact = (i == kStickSensor && t >= 1500 && t < 1650) ? 0.3 : 0.0;
        s.phi_rad = std::remainder(phi[i] + artefact, 2.0 * kPi);
        s.time_ns = now;
        s.receive_time_ns = now;
        kf.add_sample(static_cast<Sensor>(i), s);
      }
    }
    return worst;
  };
  const double accel = run(true), fused = run(false);
  std::printf(
      "0.3 rad stick misreading for 150 ms while moving: stick error %.4f rad (taken as a fused "
      "sensor's reading: %.4f)\n",
      accel, fused);
  EXPECT_LT(accel, 0.6 * fused);
}

// The synthetic arm with accelerometer-only sensors that read what such a sensor reads: their link's
// angle plus the tilt of the specific force at their site (artefact_reading from the arm's TRUE
// rates and accelerations, each sensor at a known lever). The joints swing (0.25 Hz duty), so the
// artefact is large. With the filter's valve model right (the synthetic arm runs on it), predicting
// the artefact's mean from that model's motion leaves the estimate on the true angles; only
// widening the reading's variance lets it follow the misreading far more.
TEST(JointKalmanAccelerometer, PredictingTheArtefactFromAKnownLeverRemovesIt) {
  const auto run = [](bool predict) {
    Synthetic sy;
    sy.config.accelerometer = {true, true, true, true};
    sy.config.predict_artefact = predict;
    // The synthetic sensor averages the acceleration over its anti-alias filter (16 ms, 10 Hz); the
    // filter's omega follows the model at once, as the synthetic arm's does.
    sy.config.artefact_accel_filter_s = 0.016;
    sy.config.model_time_constant_s = {0.001, 0.001, 0.001};
    sy.config.lever_m = {Eigen::Vector2d(3.0, 0.45), Eigen::Vector2d(1.0, 0.25), Eigen::Vector2d(0.4, 0.35)};
    JointKalman kf(sy.config);
    EXPECT_TRUE(kf.config_ok());
    const ArmParameters& arm = sy.config.arm;
    std::array<double, 3> u{};
    Eigen::Vector3d w_prev = Eigen::Vector3d::Zero(), alpha = Eigen::Vector3d::Zero();
    double worst = 0.0, largest_artefact = 0.0;
    const std::array<int, 4> phase{0, 3, 6, 9};
    for (int t = 0; t < 6000; ++t) {
      const std::int64_t now = static_cast<std::int64_t>(t) * 1'000'000;
      if (t % 10 == 0) {
        const JointKalmanState& k = kf.update(now);
        if (t >= 2000)
          for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(k.theta[j] - sy.theta[j]));
        const double sn = std::sin(2.0 * kPi * 0.25 * t * 1e-3);
        u = {0.45 * sn, -0.45 * sn, 0.45 * sn};
        kf.command(u, now);
      }
      const Eigen::Vector3d w = sy.step(u);
      alpha += (1.0 - std::exp(-1e-3 / 0.016)) * ((w - w_prev) / 1e-3 - alpha);
      w_prev = w;
      const SensorAngles phi = sensors_from_joint_angles(arm, sy.theta, 0.01);
      // The links' absolute directions, rates and accelerations (Eq. 1 without the mountings).
      const std::array<double, 3> dir{sy.theta[0] + 0.01, sy.theta[0] + sy.theta[1] - kPi + 0.01,
                                      sy.theta[0] + sy.theta[1] - sy.theta[2] - kPi + 0.01};
      const std::array<double, 3> rate{w[0], w[0] + w[1], w[0] + w[1] - w[2]};
      const std::array<double, 3> accel{alpha[0], alpha[0] + alpha[1], alpha[0] + alpha[1] - alpha[2]};
      for (int i = 0; i < 4; ++i) {
        if (t % 10 != phase[static_cast<std::size_t>(i)]) continue;
        const double artefact = i < 3 ? artefact_reading(i, dir, rate, accel, arm.l1_m, arm.l2_m,
                                                         sy.config.lever_m[static_cast<std::size_t>(i)])
                                      : 0.0;
        largest_artefact = std::max(largest_artefact, std::abs(artefact));
        SensorSample s;
        s.phi_rad = std::remainder(phi[i] + artefact, 2.0 * kPi);
        s.time_ns = now;
        s.receive_time_ns = now;
        kf.add_sample(static_cast<Sensor>(i), s);
      }
    }
    return std::array<double, 2>{worst, largest_artefact};
  };
  const std::array<double, 2> on = run(true), off = run(false);
  std::printf(
      "swinging arm, accelerometer artefact up to %.3f rad: theta error %.4f rad predicted, %.4f rad "
      "variance only\n",
      on[1], on[0], off[0]);
  EXPECT_GT(on[1], 0.05);  // the artefact matters
  EXPECT_LT(on[0], 0.5 * off[0]);
  EXPECT_LT(on[0], 0.01);
}

// The links ring on their oil columns in the band where an accelerometer-only sensor misreads them
// (a 1 Hz, 0.1 rad swing on every link sensor's reading while the arm moves on a right valve model).
// With the crossover cap (accelerometer_crossover_hz 0.05) the readings correct the moving arm's
// estimate only below it, so the estimate stays on the model's motion; weighed by the predicted
// artefact alone, the estimate follows much of the ringing (what a position loop closed on it then
// chases). Once the arm stands still the readings are taken at their own variance again.
TEST(JointKalmanAccelerometer, TheCrossoverCapKeepsTheMovingEstimateOffTheRinging) {
  const auto run = [](double crossover_hz) {
    Synthetic sy;
    sy.config.accelerometer = {true, true, true, true};
    sy.config.accelerometer_crossover_hz = crossover_hz;
    JointKalman kf(sy.config);
    EXPECT_TRUE(kf.config_ok());
    std::array<double, 3> u{};
    double moving = 0.0, still = 0.0;
    const std::array<int, 4> phase{0, 3, 6, 9};
    for (int t = 0; t < 9000; ++t) {
      const std::int64_t now = static_cast<std::int64_t>(t) * 1'000'000;
      const bool drive = t < 6000;
      if (t % 10 == 0) {
        const JointKalmanState& k = kf.update(now);
        for (int j = 0; j < 3; ++j) {
          const double e = std::abs(k.theta[j] - sy.theta[j]);
          if (t >= 2000 && drive) moving = std::max(moving, e);
          if (t >= 8500) still = std::max(still, e);
        }
        u = drive ? std::array<double, 3>{0.4, -0.4, 0.4} : std::array<double, 3>{0.0, 0.0, 0.0};
        kf.command(u, now);
      }
      sy.step(u);
      const SensorAngles phi = sensors_from_joint_angles(sy.config.arm, sy.theta, 0.01);
      const double ring = drive && t >= 500 ? 0.1 * std::sin(2.0 * kPi * 1.0 * t * 1e-3) : 0.0;
      for (int i = 0; i < 4; ++i) {
        if (t % 10 != phase[static_cast<std::size_t>(i)]) continue;
        SensorSample s;
        s.phi_rad = std::remainder(phi[i] + (i < 3 ? ring : 0.0), 2.0 * kPi);
        s.time_ns = now;
        s.receive_time_ns = now;
        kf.add_sample(static_cast<Sensor>(i), s);
      }
    }
    return std::array<double, 2>{moving, still};
  };
  const std::array<double, 2> capped = run(0.05), uncapped = run(0.0);
  std::printf(
      "1 Hz 0.1 rad ringing while moving: theta error %.4f rad capped at 0.05 Hz, %.4f rad uncapped; "
      "still afterwards %.5f / %.5f rad\n",
      capped[0], uncapped[0], capped[1], uncapped[1]);
  EXPECT_LT(capped[0], 0.5 * uncapped[0]);
  EXPECT_LT(capped[0], 0.03);  // 0.022 measured; uncapped 0.073
  EXPECT_LT(capped[1], 0.002);
}

}  // namespace
}  // namespace exc::core
