// Inclinometer frames -> estimator samples: J1939 source address -> sensor, SSI2 or SSI decode,
// axis and sign of the machine file (phi_i = sign * reading(axis), docs/FRAMES.md), latency byte.
// Angular-rate frames (ARI, PGN 61482) of a sensor whose machine file says `rate_frame: true`: the
// same axis and sign give the in-plane rate psi_i' [rad/s], dated like the angle (arrival minus
// the latency byte), judged by the estimator and fed to the Kalman filter (docs/SENSORS.md).
// Real-time safe: handle() neither allocates, locks nor throws.
#pragma once

#include <array>
#include <cstdint>

#include "exc/can/can_frame.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/joint_kalman.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::daemon {

struct SensorFrontendCounts {
  std::array<std::uint64_t, core::kSensorCount> frames{};     ///< accepted frames per sensor
  std::array<std::uint64_t, core::kSensorCount> malformed{};  ///< wrong length / out of range
  std::array<std::uint64_t, core::kSensorCount> not_valid{};  ///< error / not-available values
  // Angular-rate frames (ARI) from a configured sensor's address:
  std::array<std::uint64_t, core::kSensorCount> rate_frames{};     ///< accepted and fed to the estimate
  std::array<std::uint64_t, core::kSensorCount> rate_malformed{};  ///< wrong length / not decodable
  /// error / not-available in the in-plane axis, or its figure of merit says error: dropped
  std::array<std::uint64_t, core::kSensorCount> rate_not_valid{};
  /// beyond the plausible rate (the estimator marks the sensor kJump): dropped
  std::array<std::uint64_t, core::kSensorCount> rate_implausible{};
  /// from a sensor whose machine file says rate_frame: false: counted and ignored, never fed
  std::array<std::uint64_t, core::kSensorCount> rate_unexpected{};
};

class SensorFrontend {
 public:
  explicit SensorFrontend(const core::SensorsConfig& config) noexcept : config_(config) {}

  /// The 29-bit identifier a sensor's frames carry (for bus filters).
  [[nodiscard]] std::uint32_t frame_id(core::Sensor s) const noexcept;

  /// The 29-bit identifier of a sensor's angular-rate frames (ARI, PGN 61482).
  [[nodiscard]] std::uint32_t rate_frame_id(core::Sensor s) const noexcept;

  /// True when f came from one of our inclinometers, angle or rate frame (and was passed on, or
  /// counted as malformed / not valid / unexpected). With `kalman`, the sample goes to the
  /// model-based velocity estimate as well (rates only from sensors configured to send them).
  bool handle(const can::CanFrame& f, core::Estimator& estimator,
              core::JointKalman* kalman = nullptr) noexcept;

  [[nodiscard]] const SensorFrontendCounts& counts() const noexcept { return counts_; }
  /// The newest rate sample fed for sensor s (all zero before one): value and dates, for tests
  /// and diagnostics.
  [[nodiscard]] const core::RateSample& last_rate_sample(core::Sensor s) const noexcept {
    return last_rate_[s];
  }

 private:
  bool handle_rate(const can::CanFrame& f, std::size_t sensor, core::Estimator& estimator,
                   core::JointKalman* kalman) noexcept;

  core::SensorsConfig config_;
  SensorFrontendCounts counts_;
  std::array<core::RateSample, core::kSensorCount> last_rate_{};
};

}  // namespace exc::daemon
