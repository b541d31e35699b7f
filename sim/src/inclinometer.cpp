#include "exc/sim/inclinometer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "exc/can/j1939.hpp"

namespace exc::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// remainder(a, 2 pi) is a itself for |a| <= pi (the quotient rounds to 0; at exactly pi the tie
// goes to the even quotient 0), so the libm call, ~40 % of the fused filter's time, is only made
// for angles outside that range: the same bits, at a compare's cost for the usual small angles.
double wrap(double a) noexcept {
  if (std::abs(a) <= std::numbers::pi) return a;
  return std::remainder(a, kTwoPi);
}

/// First-order low-pass gain for one step of dt at corner f_hz (exact discretisation).
double lpf_gain(double f_hz, double dt_s) noexcept {
  return 1.0 - std::exp(-kTwoPi * f_hz * dt_s);
}

}  // namespace

Inclinometer::Inclinometer(const SensorConfig& sensor, const InclinometerConfig& common,
                           std::uint64_t seed) noexcept
    : sensor_(sensor), common_(common), rng_(seed) {
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / common_.rate_hz));
  next_sample_ns_ = static_cast<std::int64_t>(std::llround(sensor_.phase_s * 1e9));
  if (common_.model == InclinometerModel::kFused) {
    // Each unit has its own turn-on bias and starts its bias instability in its stationary
    // distribution. (No draws for the accelerometer model: its noise sequence stays as it was.)
    for (int k = 0; k < 3; ++k) {
      bias0_[k] = common_.gyro_bias_rad_s * rng_.gaussian();
      gm_[k] = common_.gyro_bias_instability_rad_s * rng_.gaussian();
    }
  }
  exc::can::AngularRate zero;
  zero.pitch_status = zero.roll_status = zero.yaw_status = exc::can::SensorStatus::kOk;
  last_rate_data_ = exc::can::encode_ari(zero, sensor_.address, 3).data;
}

void Inclinometer::reset(const std::array<double, 3>& specific_force) noexcept {
  f_ = specific_force;
  const std::array<double, 2> angle{std::atan2(specific_force[0], specific_force[2]),
                                    std::atan2(specific_force[1], specific_force[2])};
  true_angle_prev_ = angle;
  est_ = angle;
  out_angle_ = angle;
  out_rate_ = {0.0, 0.0, 0.0};
  // The sensor has stood still since power-up and knows its bias at that moment; what remains is
  // the in-run instability from here on.
  for (int k = 0; k < 3; ++k) bias_hat_[k] = bias0_[k] + gm_[k];
}

double Inclinometer::filtered_angle_rad() const noexcept {
  const double in_plane =
      common_.model == InclinometerModel::kFused ? out_angle_[0] : std::atan2(f_[0], f_[2]);
  return in_plane + sensor_.bias_rad;
}

void Inclinometer::refresh_constants(double dt_s) noexcept {
  // Exactly the expressions the filters used to evaluate every step; they depend on the step
  // length only, and the plant's step is fixed, so they are evaluated once.
  k_.dt_s = dt_s;
  k_.rho = std::exp(-dt_s / common_.gyro_bias_tau_s);
  k_.gm_drive = common_.gyro_bias_instability_rad_s * std::sqrt(1.0 - k_.rho * k_.rho);
  k_.rate_sigma = common_.gyro_arw_rad_rts / std::sqrt(dt_s);
  k_.acc_sigma = common_.accel_noise_mps2_rthz * std::sqrt(0.5 / dt_s);
  k_.lpf_a = lpf_gain(common_.lpf_hz, dt_s);
  k_.lpf_b = lpf_gain(common_.output_lpf_hz, dt_s);
  k_.kp = kTwoPi * common_.crossover_hz;
  k_.ki = k_.kp / common_.bias_estimator_tau_s;
}

void Inclinometer::step_accelerometer(double dt_s, const std::array<double, 3>& specific_force,
                                      const std::array<double, 3>& static_force) noexcept {
  // No gyro. dynamic_compensation > 0 stands in for a fusion that removes that fraction of the
  // arm's acceleration from the angle (residual = 1 - dynamic_compensation of a/g): the
  // first dynamic-sensor model, kept to reproduce its figures.
  const double keep = 1.0 - common_.dynamic_compensation;
  // First-order low-pass on the specific force, as the sensor's DSP does at ~1 kHz.
  if (dt_s != k_.dt_s) refresh_constants(dt_s);
  const double a = k_.lpf_a;
  for (int k = 0; k < 3; ++k) {
    const double f = static_force[k] + keep * (specific_force[k] - static_force[k]);
    f_[k] += a * (f - f_[k]);
  }
}

void Inclinometer::step_fused(double dt_s, const std::array<double, 3>& specific_force,
                              const std::array<double, 3>& static_force) noexcept {
  // 1. What the gyro is exposed to: the site's rotation rate (tilt axes from the change of its
  //    orientation to gravity over this step; yaw: none on a machine that does not swing).
  const std::array<double, 2> angle{std::atan2(static_force[0], static_force[2]),
                                    std::atan2(static_force[1], static_force[2])};
  const std::array<double, 3> true_rate{wrap(angle[0] - true_angle_prev_[0]) / dt_s,
                                        wrap(angle[1] - true_angle_prev_[1]) / dt_s, 0.0};
  true_angle_prev_ = angle;

  // 2. Gyro: rate + turn-on bias + bias instability (first-order Gauss-Markov, stationary RMS
  //    gyro_bias_instability, correlation time gyro_bias_tau) + white rate noise whose integral is
  //    the angle random walk (sigma per sample = ARW / sqrt(dt)).
  if (dt_s != k_.dt_s) refresh_constants(dt_s);
  const double rho = k_.rho;
  const double gm_drive = k_.gm_drive;
  const double rate_sigma = k_.rate_sigma;
  std::array<double, 3> gyro{};
  for (int k = 0; k < 3; ++k) {
    gm_[k] = rho * gm_[k] + gm_drive * rng_.gaussian();
    gyro[k] = true_rate[k] + bias0_[k] + gm_[k] + rate_sigma * rng_.gaussian();
  }

  // 3. Accelerometer: specific force + white noise (one-sided density n over the Nyquist band:
  //    sigma = n sqrt(fs / 2)), through the DSP's anti-alias low-pass.
  const double acc_sigma = k_.acc_sigma;
  const double a = k_.lpf_a;
  for (int k = 0; k < 3; ++k) f_[k] += a * (specific_force[k] + acc_sigma * rng_.gaussian() - f_[k]);
  const std::array<double, 2> acc_angle{std::atan2(f_[0], f_[2]), std::atan2(f_[1], f_[2])};

  // 4. Complementary filter per tilt axis, with a slow bias estimator (a PI observer):
  //      est' = (gyro - bias_hat) + kp (acc_angle - est),   bias_hat' = -ki (acc_angle - est),
  //    kp = 2 pi crossover: the accelerometer's angle passes below the crossover, the integrated
  //    gyro above it (acc -> est is kp / (s + kp) to first order; gyro -> est is 1 / (s + kp)).
  //    ki = kp / bias_estimator_tau: the second pole sits at ~1 / bias_estimator_tau, far below
  //    the crossover, so the bias estimate does not chase the arm's accelerations.
  //    Acceleration rejection: while the accelerometer's magnitude says it feels more than
  //    gravity (|f| != g), its angle is not tilt and its weight drops (to 0 at accel_reject_g).
  //    Accelerations that keep |f| ~ g (centripetal at constant speed, slow ones) still leak in.
  //    And the correction is clamped (innovation_limit): an accelerometer angle far from the
  //    gyro's is an acceleration, and may move the estimate only slowly.
  const double kp = k_.kp;
  const double ki = k_.ki;
  constexpr double kG = 9.80665;
  const double excess = std::abs(std::sqrt(f_[0] * f_[0] + f_[1] * f_[1] + f_[2] * f_[2]) - kG) / kG;
  const double weight =
      common_.accel_reject_g > 0.0 ? std::max(0.0, 1.0 - excess / common_.accel_reject_g) : 1.0;
  //    The bias estimate learns only while the gyro says the sensor is (nearly) still: during a
  //    move the accelerometer's angle is biased by the motion and would be learnt as gyro bias.
  for (int k = 0; k < 2; ++k) {
    const double e = weight * std::clamp(wrap(acc_angle[k] - est_[k]), -common_.innovation_limit_rad,
                                         common_.innovation_limit_rad);
    if (std::abs(out_rate_[k]) < common_.bias_update_max_rate_rad_s) bias_hat_[k] -= ki * e * dt_s;
    est_[k] = wrap(est_[k] + (gyro[k] - bias_hat_[k] + kp * e) * dt_s);
  }

  // 5. The sensor's own output filter on angles and rates (yaw rate: turn-on bias removed only).
  const double b = k_.lpf_b;
  // Wrapped like est_: a real sensor reports its angle in [-180, 180] deg, and an unwrapped
  // output past +252 deg (a bucket sensor whose range spans the seam) would be sent as an SSI2
  // error code (found by exc-bench soak: the bucket faulted ~8 times a second).
  for (int k = 0; k < 2; ++k) out_angle_[k] = wrap(out_angle_[k] + b * wrap(est_[k] - out_angle_[k]));
  for (int k = 0; k < 3; ++k) out_rate_[k] += b * (gyro[k] - bias_hat_[k] - out_rate_[k]);
}

bool Inclinometer::rate_frame(exc::can::CanFrame& frame) const noexcept {
  if (!rate_frame_ready_) return false;
  frame = rate_frame_;
  return true;
}

bool Inclinometer::update(std::int64_t now_ns, double dt_s, const std::array<double, 3>& specific_force,
                          const std::array<double, 3>& static_force, exc::can::CanFrame& frame) noexcept {
  rate_frame_ready_ = false;
  const bool fused = common_.model == InclinometerModel::kFused;
  if (fused) {
    step_fused(dt_s, specific_force, static_force);
  } else {
    step_accelerometer(dt_s, specific_force, static_force);
  }
  if (now_ns < next_sample_ns_) return false;
  const std::int64_t sample_ns = next_sample_ns_;
  next_sample_ns_ += period_ns_;
  if (fault_ == SensorFault::kStopped) return false;

  auto quantise = [&](double v) {
    return common_.quant_rad > 0.0 ? common_.quant_rad * std::round(v / common_.quant_rad) : v;
  };
  double pitch = 0.0, roll = 0.0;
  if (fault_ == SensorFault::kFrozen) {
    pitch = last_pitch_;
    roll = last_roll_;
  } else {
    // Angles of the sensor's axes to the horizontal.
    double p = 0.0, o = 0.0;
    if (fused) {
      // noise_rad: the output noise the modelled sources (ARW, accelerometer noise) do not
      // cover — engine and track vibration, electronics; the datasheet figure of the class is
      // 0.004-0.01 deg RMS, and without it a still arm reads the same LSB frame after frame.
      p = out_angle_[0] + sensor_.bias_rad + jump_rad_ + common_.noise_rad * rng_.gaussian();
      o = out_angle_[1] + sensor_.other_axis_rad + common_.noise_rad * rng_.gaussian();
    } else {
      const double in_plane = std::atan2(f_[0], f_[2]) + sensor_.bias_rad + jump_rad_;
      const double out_of_plane = std::atan2(f_[1], f_[2]) + sensor_.other_axis_rad;
      p = in_plane + common_.noise_rad * rng_.gaussian();
      o = out_of_plane + common_.noise_rad * rng_.gaussian();
    }
    // A real sensor's output is its angle in [-180, 180] deg: the bias, a jump and the noise are
    // added inside the sensor, before its output wraps (a link near the seam must not read 180.5
    // deg, nor a jump take it to -225 deg).
    p = wrap(sensor_.sign * p);
    o = wrap(o);
    if (sensor_.axis == SensorAxis::kPitch) {
      pitch = quantise(p);
      roll = quantise(o);
    } else {
      roll = quantise(p);
      pitch = quantise(o);
    }
    last_pitch_ = pitch;
    last_roll_ = roll;
  }
  exc::can::SlopeReading r;
  r.pitch_rad = pitch;
  r.roll_rad = roll;
  const auto status =
      fault_ == SensorFault::kError ? exc::can::SensorStatus::kError : exc::can::SensorStatus::kOk;
  r.pitch_status = status;
  r.roll_status = status;
  // The group delay of the last filter is what a real sensor reports as its latency (the fused
  // angle itself follows the gyro without lag above the crossover).
  r.latency_s = 1.0 / (kTwoPi * (fused ? common_.output_lpf_hz : common_.lpf_hz));
  r.source = sensor_.address;
  frame = exc::can::encode_ssi2(r, sensor_.address, 3);
  frame.timestamp_ns = sample_ns + static_cast<std::int64_t>(std::llround(common_.can_delay_s * 1e9));

  if (fused && common_.rate_frame) {
    // A frozen sensor repeats its rates too (out_rate_ stays what it was when it froze: the
    // firmware is stuck, not the gyro); an erroring one flags them.
    exc::can::AngularRate ar;
    const double in_plane = sensor_.sign * out_rate_[0];
    const double other = out_rate_[1];
    ar.pitch_rate_rad_s = sensor_.axis == SensorAxis::kPitch ? in_plane : other;
    ar.roll_rate_rad_s = sensor_.axis == SensorAxis::kPitch ? other : in_plane;
    ar.yaw_rate_rad_s = out_rate_[2];
    ar.pitch_status = status;
    ar.roll_status = status;
    ar.yaw_status = status;
    ar.latency_s = r.latency_s;
    rate_frame_ = exc::can::encode_ari(ar, sensor_.address, 3);
    if (fault_ == SensorFault::kFrozen) {
      rate_frame_.data = last_rate_data_;
    } else {
      last_rate_data_ = rate_frame_.data;
    }
    rate_frame_.timestamp_ns = frame.timestamp_ns;
    rate_frame_ready_ = true;
  }
  return true;
}

}  // namespace exc::sim
