// A dynamic MEMS inclinometer on the CAN bus, as the daemon sees it: it measures specific force
// at its site (so arm accelerations disturb it, about a/g rad), low-passes it (first order,
// lpf_hz), turns it into two angles, adds bias, white noise and quantisation, samples at its own
// 100 Hz phase and sends an SSI2 frame (PGN 61481) that arrives can_delay later.
//
// Axis mapping (plant file `axis`, `sign`): reading(axis) = sign * phi_i, where phi_i is the
// arm-plane angle of Eq. (1); the other axis carries the out-of-plane tilt (~0 on level ground).
//
// Real-time: update() neither allocates nor throws.
#pragma once

#include <array>
#include <cstdint>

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

  /// Feeds one plant step ending at now_ns with the specific force at the site (site frame,
  /// plant.hpp). When a sample falls due, fills `frame` (timestamp = arrival time) and returns
  /// true.
  /// static_force: gravity alone in the site frame (Plant::static_specific_force); the
  /// sensor's gyro fusion removes dynamic_compensation of the difference.
  bool update(std::int64_t now_ns, double dt_s, const std::array<double, 3>& specific_force,
              const std::array<double, 3>& static_force, exc::can::CanFrame& frame) noexcept;

  /// Starts the filter at `specific_force` (no start-up transient).
  void reset(const std::array<double, 3>& specific_force) noexcept;

  void set_fault(SensorFault f) noexcept { fault_ = f; }
  [[nodiscard]] SensorFault fault() const noexcept { return fault_; }
  /// Adds a step of `jump_rad` to the in-plane angle from now on (cumulative; 0 clears nothing).
  void add_jump(double jump_rad) noexcept { jump_rad_ += jump_rad; }
  void clear_jump() noexcept { jump_rad_ = 0.0; }

  /// The noise-free, unquantised in-plane angle phi_i of the filtered signal [rad] (for tests).
  [[nodiscard]] double filtered_angle_rad() const noexcept;

 private:
  SensorConfig sensor_;
  InclinometerConfig common_;
  Rng rng_;
  std::array<double, 3> f_{0.0, 0.0, 9.81};
  std::int64_t next_sample_ns_ = 0;
  std::int64_t period_ns_ = 10'000'000;
  SensorFault fault_ = SensorFault::kNone;
  double jump_rad_ = 0.0;
  double last_pitch_ = 0.0;
  double last_roll_ = 0.0;
};

}  // namespace exc::sim
