#include "exc/sim/inclinometer.hpp"

#include <cmath>
#include <numbers>

#include "exc/can/j1939.hpp"

namespace exc::sim {

Inclinometer::Inclinometer(const SensorConfig& sensor, const InclinometerConfig& common,
                           std::uint64_t seed) noexcept
    : sensor_(sensor), common_(common), rng_(seed) {
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / common_.rate_hz));
  next_sample_ns_ = static_cast<std::int64_t>(std::llround(sensor_.phase_s * 1e9));
}

void Inclinometer::reset(const std::array<double, 3>& specific_force) noexcept {
  f_ = specific_force;
}

double Inclinometer::filtered_angle_rad() const noexcept {
  return std::atan2(f_[0], f_[2]) + sensor_.bias_rad;
}

bool Inclinometer::update(std::int64_t now_ns, double dt_s, const std::array<double, 3>& specific_force,
                          const std::array<double, 3>& static_force, exc::can::CanFrame& frame) noexcept {
  // A dynamic inclinometer fuses its gyro with the accelerometer: it removes most, not all, of
  // the arm's acceleration from the angle (residual = 1 - dynamic_compensation of a/g).
  const double keep = 1.0 - common_.dynamic_compensation;
  // First-order low-pass on the specific force, as the sensor's DSP does at ~1 kHz.
  const double a = 1.0 - std::exp(-2.0 * std::numbers::pi * common_.lpf_hz * dt_s);
  for (int k = 0; k < 3; ++k) {
    const double f = static_force[k] + keep * (specific_force[k] - static_force[k]);
    f_[k] += a * (f - f_[k]);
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
    // Angles of the sensor's axes to the horizontal from the specific force in the site frame.
    const double in_plane = std::atan2(f_[0], f_[2]) + sensor_.bias_rad + jump_rad_;
    const double out_of_plane = std::atan2(f_[1], f_[2]) + sensor_.other_axis_rad;
    const double p = in_plane + common_.noise_rad * rng_.gaussian();
    const double o = out_of_plane + common_.noise_rad * rng_.gaussian();
    if (sensor_.axis == SensorAxis::kPitch) {
      pitch = quantise(sensor_.sign * p);
      roll = quantise(o);
    } else {
      roll = quantise(sensor_.sign * p);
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
  // The filter's group delay is what a real sensor reports as its latency.
  r.latency_s = 1.0 / (2.0 * std::numbers::pi * common_.lpf_hz);
  r.source = sensor_.address;
  frame = exc::can::encode_ssi2(r, sensor_.address, 3);
  frame.timestamp_ns = sample_ns + static_cast<std::int64_t>(std::llround(common_.can_delay_s * 1e9));
  return true;
}

}  // namespace exc::sim
