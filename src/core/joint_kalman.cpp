#include "exc/core/joint_kalman.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "exc/core/machine_config.hpp"

namespace exc::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kTheta = 0;
constexpr int kOmega = 3;
constexpr int kGain = 6;
constexpr int kCab = 9;
constexpr int kLpf = 10;  // the four sensors' own low-pass outputs

bool finite_pos(double x) noexcept {
  return std::isfinite(x) && x > 0.0;
}

// Which joints the absolute angle of sensor i's link turns with (Eq. 1 solved for phi).
Eigen::Vector3d link_coefficients(int sensor) noexcept {
  switch (sensor) {
    case kBoomSensor:
      return {1.0, 0.0, 0.0};
    case kStickSensor:
      return {1.0, 1.0, 0.0};
    case kBucketSensor:
      return {1.0, 1.0, -1.0};
    default:
      return {0.0, 0.0, 0.0};
  }
}

double link_offset(const ArmParameters& a, int sensor) noexcept {
  switch (sensor) {
    case kBoomSensor:
      return a.alpha1_rad;
    case kStickSensor:
      return -kPi - a.alpha2_rad;
    case kBucketSensor:
      return -kPi + a.alpha3_rad;
    default:
      return 0.0;
  }
}

}  // namespace

const char* validate(const JointKalmanConfig& c) noexcept {
  for (const ValveDynamics& v : c.valve) {
    if (!(std::isfinite(v.dead_time_s) && v.dead_time_s >= 0.0 && v.dead_time_s <= 0.3)) {
      return "joint kalman: valve dead_time_s must be in [0, 0.3] s";
    }
    if (!finite_pos(v.lag_s)) return "joint kalman: valve lag_s must be > 0";
  }
  if (!(std::isfinite(c.sensor_lowpass_hz) && c.sensor_lowpass_hz >= 0.0)) {
    return "joint kalman: sensor_lowpass_hz must be >= 0";
  }
  if (!(std::isfinite(c.sensor_delay_s) && c.sensor_delay_s >= 0.0))
    return "joint kalman: sensor_delay_s >= 0";
  if (!finite_pos(c.angle_noise_rad) || !finite_pos(c.rate_noise_rad_s)) {
    return "joint kalman: measurement noises must be > 0";
  }
  if (!finite_pos(c.accel_noise) || !finite_pos(c.model_time_constant_s) || !finite_pos(c.gain_noise) ||
      !finite_pos(c.cab_noise)) {
    return "joint kalman: process noises and model_time_constant_s must be > 0";
  }
  if (!(finite_pos(c.gain_min) && std::isfinite(c.gain_max) && c.gain_min <= 1.0 && c.gain_max >= 1.0)) {
    return "joint kalman: gain bounds need 0 < gain_min <= 1 <= gain_max";
  }
  if (!finite_pos(c.max_sample_age_s)) return "joint kalman: max_sample_age_s must be > 0";
  return nullptr;
}

JointKalmanConfig joint_kalman_config(const MachineConfig& m,
                                      const std::array<ValveDynamics, 3>& valve) noexcept {
  JointKalmanConfig c;
  c.arm = m.arm;
  c.models = m.joint_model;
  c.valve = valve;
  // Tuned on the shipped plants' inclinometers (exc-bench estimator, docs/CONTROL.md): fused
  // MEMS sensors whose angle output goes through a 20 Hz low-pass (docs/SENSORS.md), not the
  // 10 Hz of a plain accelerometer sensor; omega following the joint model within 50 ms instead
  // of 10 ms, with half the acceleration noise, so a joint model that is off (the nominal bucket
  // ignores its four-bar: its speed varies with the angle) bends the estimate less: RMS while
  // moving 0.027 / 0.021 / 0.112 -> 0.020 / 0.018 / 0.066 rad/s on ze205e (boom / stick / bucket).
  c.sensor_lowpass_hz = 20.0;
  c.model_time_constant_s = 0.05;
  c.accel_noise = 0.5;
  return c;
}

JointKalman::JointKalman(const JointKalmanConfig& c) noexcept : c_(c), ok_(validate(c) == nullptr) {
  reset();
}

void JointKalman::reset() noexcept {
  x_.setZero();
  p_.setZero();
  spool_ = {0.0, 0.0, 0.0};
  t_ns_ = 0;
  initialised_ = false;
  queued_ = 0;
  cmd_head_ = 0;
  cmd_count_ = 0;
  seen_ = {false, false, false, false};
  newest_sample_ns_ = {0, 0, 0, 0};
  out_ = JointKalmanState{};
}

void JointKalman::add_sample(Sensor s, const SensorSample& sample) noexcept {
  if (sample.error || !std::isfinite(sample.phi_rad) || s >= kSensorCount) return;
  newest_sample_ns_[s] = std::max(newest_sample_ns_[s], sample.time_ns);
  if (!initialised_) {
    first_phi_[s] = sample.phi_rad;
    first_time_[s] = sample.time_ns;
    seen_[s] = true;
    return;
  }
  if (queued_ >= kQueueCapacity) return;  // more than a cycle's worth: the newest wait is dropped
  queue_[static_cast<std::size_t>(queued_++)] = Pending{sample.time_ns, sample.phi_rad, s, false};
}

void JointKalman::add_rate_sample(Sensor s, double rate_rad_s, std::int64_t time_ns) noexcept {
  if (!initialised_ || !std::isfinite(rate_rad_s) || s >= kCabSensor || queued_ >= kQueueCapacity) return;
  queue_[static_cast<std::size_t>(queued_++)] = Pending{time_ns, rate_rad_s, s, true};
}

void JointKalman::command(const std::array<double, 3>& duty, std::int64_t time_ns) noexcept {
  Command& c = commands_[static_cast<std::size_t>(cmd_head_)];
  c.time_ns = time_ns;
  for (std::size_t j = 0; j < 3; ++j)
    c.duty[j] = std::isfinite(duty[j]) ? std::clamp(duty[j], -1.0, 1.0) : 0.0;
  cmd_head_ = (cmd_head_ + 1) % kCommandCapacity;
  cmd_count_ = std::min(cmd_count_ + 1, kCommandCapacity);
}

std::array<double, 3> JointKalman::duty_at(std::int64_t t_ns) const noexcept {
  for (int i = 1; i <= cmd_count_; ++i) {
    const Command& c =
        commands_[static_cast<std::size_t>((cmd_head_ - i + kCommandCapacity) % kCommandCapacity)];
    if (c.time_ns <= t_ns) return c.duty;
  }
  return {0.0, 0.0, 0.0};
}

void JointKalman::initialise() noexcept {
  SensorAngles phi;
  std::int64_t newest = first_time_[0];
  for (int i = 0; i < kSensorCount; ++i) {
    phi[i] = first_phi_[static_cast<std::size_t>(i)];
    newest = std::max(newest, first_time_[static_cast<std::size_t>(i)]);
  }
  x_.setZero();
  x_.segment<3>(kTheta) = joint_angles_from_sensors(c_.arm, phi);  // Eq. (1)
  x_.segment<3>(kGain).setOnes();
  x_[kCab] = phi[3];
  p_.setZero();
  for (int j = 0; j < 3; ++j) {
    p_(kTheta + j, kTheta + j) = 1e-4;
    p_(kOmega + j, kOmega + j) = 0.25;
    p_(kGain + j, kGain + j) = 0.04;
  }
  p_(kCab, kCab) = 1e-4;
  for (int i = 0; i < kSensorCount; ++i) {
    x_[kLpf + i] = phi[i];
    p_(kLpf + i, kLpf + i) = 1e-6;
  }
  t_ns_ = newest;
  initialised_ = true;
}

void JointKalman::propagate(Vec& x, std::array<double, 3>& spool, std::int64_t from_ns, std::int64_t to_ns,
                            Mat* p) const noexcept {
  double dt = static_cast<double>(to_ns - from_ns) * 1e-9;
  if (!(dt > 0.0)) return;
  dt = std::min(dt, 0.2);  // after a long gap the covariance, not the model, carries the truth
  constexpr int kSub = 4;
  const double h = dt / kSub;
  const double a = 1.0 - std::exp(-dt / c_.model_time_constant_s);
  Eigen::Vector3d m;
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const ValveDynamics& v = c_.valve[k];
    const double b = 1.0 - std::exp(-h / v.lag_s);
    double mean = 0.0;
    for (int i = 0; i < kSub; ++i) {
      const auto t_i = from_ns + static_cast<std::int64_t>((i + 0.5) * h * 1e9);
      const double u = duty_at(t_i - static_cast<std::int64_t>(v.dead_time_s * 1e9))[k];
      spool[k] += b * (u - spool[k]);  // the spool's first-order lag behind the delayed command
      const double th = x[kTheta + j] + x[kOmega + j] * (i + 1) * h;
      mean += c_.models[k].velocity(th, spool[k]) / kSub;  // Eq. (9) at the spool's opening
    }
    m[j] = mean;
  }
  Mat f = Mat::Identity();
  const bool cov = p != nullptr;
  if (c_.sensor_lowpass_hz > 0.0) {
    // Each sensor's first-order low-pass follows its link's angle, taken at mid-step.
    const double tau = 1.0 / (2.0 * kPi * c_.sensor_lowpass_hz);
    const double b = 1.0 - std::exp(-dt / tau);
    for (int i = 0; i < kSensorCount; ++i) {
      const Eigen::Vector3d g = link_coefficients(i);
      const double psi_mid =
          g.dot(x.segment<3>(kTheta) + 0.5 * dt * x.segment<3>(kOmega)) + x[kCab] + link_offset(c_.arm, i);
      const double y = x[kLpf + i];
      x[kLpf + i] = y + b * std::remainder(psi_mid - y, 2.0 * kPi);  // the +-pi seam
      f(kLpf + i, kLpf + i) = 1.0 - b;
      f.block<1, 3>(kLpf + i, kTheta) = b * g.transpose();
      f.block<1, 3>(kLpf + i, kOmega) = 0.5 * dt * b * g.transpose();
      f(kLpf + i, kCab) = b;
    }
  }
  for (int j = 0; j < 3; ++j) {
    const double w = x[kOmega + j];
    const double kg = x[kGain + j];
    const double w_next = w + a * (kg * m[j] - w);
    x[kTheta + j] += 0.5 * dt * (w + w_next);  // trapezoid over the step
    x[kOmega + j] = w_next;
    f(kTheta + j, kOmega + j) = dt * (1.0 - 0.5 * a);
    f(kTheta + j, kGain + j) = 0.5 * dt * a * m[j];
    f(kOmega + j, kOmega + j) = 1.0 - a;
    f(kOmega + j, kGain + j) = a * m[j];
  }
  if (!cov) return;
  Mat& pm = *p;
  Mat q = Mat::Zero();
  const double qa = c_.accel_noise * c_.accel_noise;
  for (int j = 0; j < 3; ++j) {
    // White acceleration noise on omega (the model's error), integrated into theta.
    q(kTheta + j, kTheta + j) = qa * dt * dt * dt / 3.0;
    q(kTheta + j, kOmega + j) = q(kOmega + j, kTheta + j) = qa * dt * dt / 2.0;
    q(kOmega + j, kOmega + j) = qa * dt;
    q(kGain + j, kGain + j) = c_.gain_noise * c_.gain_noise * dt;
  }
  q(kCab, kCab) = c_.cab_noise * c_.cab_noise * dt;
  // F P F^T with F = I + E, E's ~40 non-zeros listed once: B = P F^T column by column
  // (B.col(i) = sum_k f(i,k) P.col(k), P symmetric), then F P F^T = (F B) = B^T F^T, again by
  // columns of B^T. Eigen's matrices are column-major, so every step is a contiguous 14-wide axpy
  // (vectorised), where the former row-wise form strode through memory and tested all 196 entries
  // of F twice: the covariance step was a third of the loop's cycle (callgrind, exc-bench
  // bucket_lock), now a fraction of it.
  struct Entry {
    int i, k;
    double v;
  };
  std::array<Entry, kStates * kStates> nz;
  int n_nz = 0;
  for (int k = 0; k < kStates; ++k) {
    for (int i = 0; i < kStates; ++i) {
      if (i != k && f(i, k) != 0.0) nz[static_cast<std::size_t>(n_nz++)] = Entry{i, k, f(i, k)};
    }
  }
  const auto times_ft = [&](const Mat& in, Mat& out) {  // out = in F^T
    for (int i = 0; i < kStates; ++i) out.col(i) = f(i, i) * in.col(i);
    for (int e = 0; e < n_nz; ++e) {
      const Entry& en = nz[static_cast<std::size_t>(e)];
      out.col(en.i) += en.v * in.col(en.k);
    }
  };
  Mat b;
  times_ft(pm, b);
  const Mat bt = b.transpose();
  times_ft(bt, pm);
  pm += q;
  // k is unobservable while a joint stands still: keep its uncertainty within the gain range.
  const double kmax = (c_.gain_max - c_.gain_min) * (c_.gain_max - c_.gain_min);
  for (int j = 0; j < 3; ++j) {
    const double pk = pm(kGain + j, kGain + j);
    if (pk > kmax) {
      const double r = std::sqrt(kmax / pk);
      pm.row(kGain + j) *= r;
      pm.col(kGain + j) *= r;
    }
  }
}

void JointKalman::correct(const Pending& s) noexcept {
  const double age_meas = static_cast<double>(t_ns_ - s.time_ns) * 1e-9;
  if (!(age_meas >= 0.0 && age_meas <= c_.max_sample_age_s)) return;  // too old
  const Eigen::Vector3d g = link_coefficients(s.sensor);
  Eigen::Matrix<double, 1, kStates> hrow = Eigen::Matrix<double, 1, kStates>::Zero();
  double predicted = 0.0;
  double r = 0.0;
  const double qa = c_.accel_noise * c_.accel_noise;
  const double age_pos = std::max(0.0, age_meas);
  if (!s.rate && c_.sensor_lowpass_hz > 0.0) {
    // The sample is the sensor's low-pass output at its stamp (minus the unstamped delay):
    // y(t_m) = y(now) - age y'(now), y' = (psi - y) / tau.
    const double tau = 1.0 / (2.0 * kPi * c_.sensor_lowpass_hz);
    const double age = age_meas + c_.sensor_delay_s;
    const double y = x_[kLpf + s.sensor];
    const double psi = g.dot(x_.segment<3>(kTheta)) + x_[kCab] + link_offset(c_.arm, s.sensor);
    const double ydot = std::remainder(psi - y, 2.0 * kPi) / tau;
    predicted = y - age * ydot;
    hrow[kLpf + s.sensor] = 1.0 + age / tau;
    hrow.segment<3>(kTheta) = -(age / tau) * g.transpose();
    hrow[kCab] = -age / tau;
    const double ae = age_pos + c_.sensor_delay_s;
    r = c_.angle_noise_rad * c_.angle_noise_rad + g.squaredNorm() * qa * ae * ae * ae / 3.0;
  } else if (!s.rate) {
    // No sensor filter: the angle at the stamp, back-extrapolated from now.
    const double age = age_meas + c_.sensor_delay_s;
    hrow.segment<3>(kTheta) = g.transpose();
    hrow.segment<3>(kOmega) = -age * g.transpose();
    hrow[kCab] = 1.0;
    predicted = hrow.dot(x_) + link_offset(c_.arm, s.sensor);
    const double ae = age_pos + c_.sensor_delay_s;
    r = c_.angle_noise_rad * c_.angle_noise_rad + g.squaredNorm() * qa * ae * ae * ae / 3.0;
  } else {
    hrow.segment<3>(kOmega) = g.transpose();
    predicted = hrow.dot(x_);
    r = c_.rate_noise_rad_s * c_.rate_noise_rad_s + g.squaredNorm() * qa * age_pos;
  }
  double residual = s.value - predicted;
  if (!s.rate) residual = std::remainder(residual, 2.0 * kPi);  // the sensors' +-pi seam
  const Vec ph = p_ * hrow.transpose();
  const double sv = hrow.dot(ph) + r;
  if (!(sv > 0.0) || !std::isfinite(residual)) return;
  const Vec k = ph / sv;
  x_ += k * residual;
  p_ -= k * ph.transpose();
  p_ = 0.5 * (p_ + p_.transpose());
  for (int j = 0; j < 3; ++j) x_[kGain + j] = std::clamp(x_[kGain + j], c_.gain_min, c_.gain_max);
}

void JointKalman::publish(std::int64_t now_ns, const Vec& x) noexcept {
  out_.time_ns = now_ns;
  out_.valid = initialised_;
  out_.theta = x.segment<3>(kTheta);
  out_.omega = x.segment<3>(kOmega);
  out_.gain = x.segment<3>(kGain);
  out_.cab_rad = x[kCab];
  for (int j = 0; j < 3; ++j) {
    out_.theta_std[j] = std::sqrt(std::max(0.0, p_(kTheta + j, kTheta + j)));
    out_.omega_std[j] = std::sqrt(std::max(0.0, p_(kOmega + j, kOmega + j)));
  }
}

const JointKalmanState& JointKalman::update(std::int64_t now_ns) noexcept {
  if (!ok_) {
    out_ = JointKalmanState{};
    return out_;
  }
  if (!initialised_) {
    if (seen_[0] && seen_[1] && seen_[2] && seen_[3]) initialise();
    if (!initialised_) {
      out_.time_ns = now_ns;
      return out_;
    }
  }
  // Samples in time order (insertion sort: a handful); each one newer than the filter's time is
  // applied at its own stamp, an older one (a late arrival) back-extrapolated from it.
  for (int i = 1; i < queued_; ++i) {
    const Pending v = queue_[static_cast<std::size_t>(i)];
    auto k = static_cast<std::size_t>(i);  // the slot v goes to
    for (; k > 0 && queue_[k - 1].time_ns > v.time_ns; --k) queue_[k] = queue_[k - 1];
    queue_[k] = v;
  }
  for (int i = 0; i < queued_; ++i) {
    const Pending& s = queue_[static_cast<std::size_t>(i)];
    if (s.time_ns > now_ns) continue;  // stamped in the future: not believable
    if (s.time_ns > t_ns_) {
      propagate(x_, spool_, t_ns_, s.time_ns, &p_);
      t_ns_ = s.time_ns;
    }
    correct(s);
  }
  queued_ = 0;
  // Without samples the filter's own time still follows the loop, a bounded age behind it.
  const auto max_age_ns = static_cast<std::int64_t>(c_.max_sample_age_s * 1e9);
  if (now_ns - t_ns_ > max_age_ns) {
    propagate(x_, spool_, t_ns_, now_ns - max_age_ns, &p_);
    t_ns_ = now_ns - max_age_ns;
  }
  // The output is the state carried forward to now (a copy: the filter stays at its newest sample).
  Vec x = x_;
  std::array<double, 3> spool = spool_;
  propagate(x, spool, t_ns_, now_ns, nullptr);
  publish(now_ns, x);
  return out_;
}

}  // namespace exc::core
