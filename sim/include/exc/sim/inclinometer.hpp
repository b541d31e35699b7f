// A dynamic MEMS inclinometer on the CAN bus, as the daemon sees it (model and parameters:
// docs/SENSORS.md). Two models (plant file `inclinometer.model`):
//
//   fused (default)  what a dynamic inclinometer is: a 3-axis MEMS accelerometer and a 3-axis
//                    gyro, sampled every plant step (1 kHz), fused inside the sensor by a
//                    complementary filter with crossover `crossover_hz` (the accelerometer's tilt
//                    below it, the integrated gyro rate above it) and a slow gyro-bias estimator;
//                    accelerometer white noise, gyro angle random walk, turn-on bias and in-run
//                    bias instability (Gauss-Markov); then the sensor's own first-order output
//                    filter (`output_lpf_hz`). The dynamic error is what the arm's real motion
//                    leaves after that filter: a/g of the accelerations below the crossover.
//   accelerometer    no gyro: specific force -> first-order low-pass (`lpf_hz`) -> angle, with
//                    `dynamic_compensation` of the acceleration error removed by a stand-in (0 =
//                    a plain static inclinometer, the hard case; 0.9 = the first dynamic-sensor model).
//
// Both add bias, `noise_deg` white output noise (for the fused model: what its modelled sources
// leave out, vibration and electronics) and quantisation, sample at their own 100 Hz phase, send an
// SSI2 frame (PGN 61481) that arrives can_delay later; the fused model can also send its
// angular rate (ARI, PGN 61482) right behind it (`rate_frame: true`).
//
// The gyro's true input is the site's angular rate in the arm plane: the change per step of the
// site's orientation to gravity (Plant::static_specific_force), i.e. exactly what a rate gyro on
// a link of a level machine measures (no swing, so the yaw axis sees only noise and bias).
//
// Axis mapping (plant file `axis`, `sign`): reading(axis) = sign * phi_i, where phi_i is the
// arm-plane angle of Eq. (1); the other axis carries the out-of-plane tilt (~0 on level ground).
// Rates follow the same mapping: rate(axis) = sign * d phi_i / dt [rad/s].
//
// Real-time: update() and rate_frame() neither allocate nor throw.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "exc/can/can_frame.hpp"
#include "exc/sim/plant_config.hpp"
#include "exc/sim/rng.hpp"

namespace exc::sim {

/// Injected sensor faults (tests of the daemon's supervisor).
enum class SensorFault : std::uint8_t {
  kNone = 0,
  kStopped,  ///< sends nothing (cable cut, sensor dead)
  kFrozen,   ///< keeps sending the last frame's values with a fresh schedule (stuck firmware)
  kError,    ///< sends the SSI2 error indicator in both angles
};

class Inclinometer {
 public:
  Inclinometer(const SensorConfig& sensor, const InclinometerConfig& common, std::uint64_t seed) noexcept;

  /// Feeds one plant step of dt_s ending at now_ns with the specific force at the site (site
  /// frame, plant.hpp) and gravity alone in the site frame (Plant::static_specific_force: the
  /// site's true orientation, from which the gyro's true rate follows). When a sample falls due,
  /// fills `frame` with SSI2 (timestamp = arrival time) and returns true.
  bool update(std::int64_t now_ns, double dt_s, const std::array<double, 3>& specific_force,
              const std::array<double, 3>& static_force, exc::can::CanFrame& frame) noexcept;

  /// After update() returned true: the ARI frame of the same sample (same arrival time), when the
  /// plant file asks for it (`rate_frame: true`, fused model). Returns false otherwise.
  bool rate_frame(exc::can::CanFrame& frame) const noexcept;

  /// Starts the sensor at rest at `specific_force` (no start-up transient; the gyro's turn-on
  /// bias already estimated, as after a sensor's power-up standstill).
  void reset(const std::array<double, 3>& specific_force) noexcept;

  void set_fault(SensorFault f) noexcept { fault_ = f; }
  [[nodiscard]] SensorFault fault() const noexcept { return fault_; }
  /// Adds a step of `jump_rad` to the in-plane angle from now on (cumulative; 0 clears nothing).
  void add_jump(double jump_rad) noexcept { jump_rad_ += jump_rad; }
  void clear_jump() noexcept { jump_rad_ = 0.0; }

  /// The noise-free, unquantised in-plane angle phi_i the sensor would send now (after its
  /// filters, before output noise and quantisation) [rad] (for tests).
  [[nodiscard]] double filtered_angle_rad() const noexcept;
  /// The in-plane angular rate the sensor would send now (after bias removal and its output
  /// filter, before quantisation) [rad/s] (for tests).
  [[nodiscard]] double filtered_rate_rad_s() const noexcept { return out_rate_[0]; }
  /// The gyro bias the sensor has not removed, in-plane axis [rad/s] (for tests).
  [[nodiscard]] double residual_gyro_bias_rad_s() const noexcept { return bias0_[0] + gm_[0] - bias_hat_[0]; }

 private:
  void step_fused(double dt_s, const std::array<double, 3>& specific_force,
                  const std::array<double, 3>& static_force) noexcept;
  void step_accelerometer(double dt_s, const std::array<double, 3>& specific_force,
                          const std::array<double, 3>& static_force) noexcept;
  void refresh_constants(double dt_s) noexcept;

  /// The filters' coefficients for one step length (dt_s: the step they were computed for; NaN
  /// until the first step, so the first call computes them).
  struct StepConstants {
    double dt_s = std::numeric_limits<double>::quiet_NaN();
    double rho = 0.0, gm_drive = 0.0, rate_sigma = 0.0, acc_sigma = 0.0;
    double lpf_a = 0.0, lpf_b = 0.0, kp = 0.0, ki = 0.0;
  };
  StepConstants k_{};

  SensorConfig sensor_;
  InclinometerConfig common_;
  Rng rng_;
  std::array<double, 3> f_{0.0, 0.0, 9.81};  ///< low-passed accelerometer (site frame)
  std::int64_t next_sample_ns_ = 0;
  std::int64_t period_ns_ = 10'000'000;
  SensorFault fault_ = SensorFault::kNone;
  double jump_rad_ = 0.0;
  double last_pitch_ = 0.0;
  double last_roll_ = 0.0;

  // Fused model. Axes: 0 = in-plane tilt, 1 = out-of-plane tilt, 2 = yaw (rate only).
  std::array<double, 2> true_angle_prev_{};  ///< site orientation at the previous step [rad]
  std::array<double, 2> est_{};              ///< complementary-filter angles [rad]
  std::array<double, 2> out_angle_{};        ///< after the output filter [rad]
  std::array<double, 3> out_rate_{};         ///< bias-corrected rate after the output filter [rad/s]
  std::array<double, 3> bias0_{};            ///< turn-on gyro bias (seeded) [rad/s]
  std::array<double, 3> gm_{};               ///< in-run bias instability state [rad/s]
  std::array<double, 3> bias_hat_{};         ///< the sensor's bias estimate [rad/s]
  // Last sample's rate frame content (rate_frame()).
  exc::can::CanFrame rate_frame_{};
  std::array<std::uint8_t, 8> last_rate_data_{};  ///< what a frozen sensor keeps sending
  bool rate_frame_ready_ = false;
};

}  // namespace exc::sim
