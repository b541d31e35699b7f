// State estimation of one control cycle: inclinometer readings -> joint angles (Eq. 1),
// filtered joint velocities, stick-end and bucket-tip pose (Eq. 2) and per-sensor health.
//
// The estimator owns fixed-size state only: update() neither allocates, locks nor throws and is
// called once per 10 ms cycle from the control loop. Times are CLOCK_MONOTONIC (or simulated)
// nanoseconds; angles radians; velocities rad/s; positions metres in S0 (exc/core/arm_model.hpp).
#pragma once

#include <array>
#include <cstdint>

#include "exc/core/arm_model.hpp"
#include "exc/core/config_structs.hpp"
#include "exc/core/filters.hpp"

namespace exc::core {

/// Index of the four inclinometers, in the order of Eq. (1).
enum Sensor : std::uint8_t { kBoomSensor = 0, kStickSensor = 1, kBucketSensor = 2, kCabSensor = 3 };
inline constexpr int kSensorCount = 4;

/// Health of one inclinometer, as judged by the estimator.
enum class SensorHealth : std::uint8_t {
  kOk = 0,
  kNeverSeen,  ///< no valid frame since start-up
  kStale,      ///< no valid frame for stale_periods sensor periods
  kFrozen,     ///< the same raw value for frozen_time_s while the arm is commanded to move
  kJump,       ///< an implausible step between two frames
  kError,      ///< the sensor itself reports an error / not-available value
  /// The machine file says the sensor sends angular-rate frames (ARI, PGN 61482) and none came for
  /// stale_periods sensor periods (or none since its first angle): the supervisor treats it like a
  /// stale sensor (docs/SENSORS.md "The daemon reads ARI" says why it does not degrade instead).
  kRateStale,
};

[[nodiscard]] const char* to_string(SensorHealth h) noexcept;

/// One accepted inclinometer sample, mapped to the arm plane and sign of Eq. (1).
struct SensorSample {
  double phi_rad = 0.0;
  std::int64_t time_ns = 0;          ///< when the sensor measured it (receive time - its latency)
  bool error = false;                ///< the sensor reported error / not available
  std::int64_t receive_time_ns = 0;  ///< local receive time of the frame (staleness is judged on
                                     ///< it); 0 = the same as time_ns
};

/// One accepted angular-rate sample (ARI), the in-plane axis mapped to Eq. (1)'s sign: the rate of
/// the sensor's link angle psi_i [rad/s].
struct RateSample {
  double rate_rad_s = 0.0;
  std::int64_t time_ns = 0;          ///< when the sensor measured it (receive time - its latency)
  std::int64_t receive_time_ns = 0;  ///< local receive time (staleness is judged on it); 0 = time_ns
};

/// EstimatedState's sample age of a sensor never heard since start-up (no age exists) [ns].
inline constexpr std::int64_t kNeverHeardNs = -1;

/// What one control cycle knows about the arm.
struct EstimatedState {
  std::int64_t time_ns = 0;
  SensorAngles phi = SensorAngles::Zero();  ///< latest phi_1..4 [rad]
  JointVector theta = JointVector::Zero();  ///< Eq. (1) [rad]
  JointVector omega = JointVector::Zero();  ///< filtered joint velocities [rad/s]
  ArmPose pose;                             ///< Eq. (2) and bucket
  std::array<SensorHealth, kSensorCount> health{SensorHealth::kNeverSeen, SensorHealth::kNeverSeen,
                                                SensorHealth::kNeverSeen, SensorHealth::kNeverSeen};
  /// now - receive time of the last valid frame [ns]; kNeverHeardNs for a sensor never heard.
  std::array<std::int64_t, kSensorCount> sample_age_ns{kNeverHeardNs, kNeverHeardNs, kNeverHeardNs,
                                                       kNeverHeardNs};
  /// Sensors with rate frames (EstimatorConfig::rate_frames): now - receive time of the last rate
  /// frame, or of the first angle while no rate frame came (the grace kRateStale is judged on)
  /// [ns]; kNeverHeardNs otherwise.
  std::array<std::int64_t, kSensorCount> rate_age_ns{kNeverHeardNs, kNeverHeardNs, kNeverHeardNs,
                                                     kNeverHeardNs};
  /// An accelerometer-only sensor (EstimatorConfig::accelerometer) while any joint was commanded to
  /// move within misreading_time_s: its reading may be its site's acceleration, so an implausible step
  /// or rate of it (and the joint angles and rates made from it) is judged by persistence.
  std::array<bool, kSensorCount> dynamic{};
  /// Such a sensor's reading is implausible now and tolerated as a misreading (an episode, bounded
  /// by misreading_time_s and by where the reading lands: Estimator). Health stays kOk meanwhile.
  std::array<bool, kSensorCount> misreading{};
  /// Every sensor kOk: theta, omega and pose may be used for control. While a sensor has never
  /// been heard, the angles that depend on it, and the pose, are NaN (unknown), not a guess.
  bool valid = false;
};

/// What the estimator needs to know; mirrors the machine file's arm and safety sections.
struct EstimatorConfig {
  ArmParameters arm;
  double sensor_period_s = 0.01;  ///< nominal inclinometer period [s]
  double stale_periods =
      SafetyConfig{}.sensor_stale_periods;  ///< stale after this many periods without a frame
  double max_jump_rad =
      SafetyConfig{}.max_jump_rad;  ///< larger steps between consecutive frames are implausible
  /// A joint rate no machine reaches [rad/s]. The sensor on link k (boom 0, stick 1, bucket 2)
  /// turns with the sum of joints 0..k, so its fitted rate is implausible above (k + 1) times
  /// this; the cab sensor's above this.
  double max_rate_rad_s = SafetyConfig{}.max_sensor_rate_rad_s;
  double frozen_time_s =
      SafetyConfig{}.frozen_time_s;  ///< unchanged raw value this long while commanded to move
  int velocity_window = 6;           ///< samples in the slope fit (lag ~ (N-1)/2 periods)
  /// Sensors the machine file says also send angular-rate frames (sensors.*.rate_frame): their
  /// rate stream is judged for staleness and plausibility like their angles.
  std::array<bool, 4> rate_frames{};
  /// Sensors the machine file says are accelerometer-only (sensors.*.model: accelerometer).
  std::array<bool, 4> accelerometer{};
  /// SafetyConfig::misreading_time_s [s].
  double misreading_time_s = SafetyConfig{}.misreading_time_s;
  /// The fastest the boom, stick and bucket link can turn [rad/s]: where an accelerometer sensor's
  /// reading may land after a misreading (estimator_config: the soft speed limits inboard, +25 %);
  /// the cab sensor's bound is the boom link's (the upper structure rocks with the arm).
  std::array<double, 3> link_speed_rad_s{1.0, 2.25, 4.75};
};

/// phi -> theta (Eq. 1), omega, pose (Eq. 2) and sensor health, once per control cycle.
///
/// Velocities come from a least-squares slope over each sensor's own recent samples, at its own
/// time stamps (the four sensors run on their own phases), combined by the derivative of Eq. (1):
/// omega_1 = phi1' - phi4', omega_2 = phi2' - phi1', omega_3 = phi2' - phi3'.
///
/// Jump and rate rules. A fused sensor: a step beyond max_jump_rad between two frames, or a fitted
/// rate beyond its bound, is kJump at the next update. An accelerometer-only sensor reads its
/// site's acceleration a as tilt (about a/g rad through its filter; tens of degrees, and steps
/// beyond 90 deg per frame, at a hard start or stop), so while it is `dynamic` (any joint
/// commanded to move now or within misreading_time_s: one cylinder shakes the whole arm and the
/// upper structure) such an excess opens a misreading
/// episode instead. The episode is a fault (kJump) when the excess lasts longer than
/// misreading_time_s without a break, or when, once the reading has been plausible for a quarter
/// of misreading_time_s (or the link is no longer dynamic), it lands further from where it was
/// before the episode than max_jump_rad plus link_speed_rad_s times the episode's duration: a
/// misreading comes back, a step stays. Outside the dynamic window the fused rule applies. The
/// frozen rule is the same for both.
class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& config) noexcept;

  void reset() noexcept;
  /// Replaces the arm parameters (e.g. after a calibration) without touching sensor history.
  void set_arm(const ArmParameters& arm) noexcept { config_.arm = arm; }
  [[nodiscard]] const EstimatorConfig& config() const noexcept { return config_; }

  /// One decoded inclinometer frame of sensor `s` (an angle already mapped to Eq. (1)'s sign).
  void add_sample(Sensor s, const SensorSample& sample) noexcept;
  /// One decoded angular-rate frame of sensor `s`. Returns false (and marks the sensor kJump at the
  /// next update) when the rate is implausible: beyond (k + 1) max_rate_rad_s for the link k sensor,
  /// max_rate_rad_s for the cab, or not finite; such a sample must not reach a filter. A sensor
  /// whose rate frames are not configured is ignored (false) and its health is not touched.
  bool add_rate_sample(Sensor s, const RateSample& sample) noexcept;

  /// Judges health and computes the state at now_ns. joint_moving[j]: joint j is being
  /// commanded to move (used to tell a frozen sensor from a still arm).
  const EstimatedState& update(std::int64_t now_ns, const std::array<bool, 3>& joint_moving) noexcept;

  [[nodiscard]] const EstimatedState& state() const noexcept { return state_; }

 private:
  struct Channel {
    SlopeWindow window;
    double last_phi = 0.0;
    std::int64_t last_time_ns = 0;     // measurement time of the newest sample
    std::int64_t last_receive_ns = 0;  // its receive time
    std::int64_t changed_time_ns = 0;  // when the raw value last changed
    bool seen = false;
    bool error = false;                 // the newest frame reported an error
    bool jumped = false;                // a jump arrived since the last update
    bool rate_seen = false;             // an accepted angular-rate frame since reset
    std::int64_t rate_receive_ns = 0;   // receive time of the newest one
    std::int64_t first_receive_ns = 0;  // receive time of the first angle (the rate stream's grace)
    // Accelerometer-only sensors: the misreading episode (see the class comment).
    bool moved = false;                   // its link has been commanded to move since reset
    std::int64_t moved_ns = 0;            // the last update at which it was
    bool episode = false;                 // a misreading episode is open
    std::int64_t excess_since_ns = 0;     // start of the current unbroken excess (0 = none)
    std::int64_t plausible_since_ns = 0;  // the reading plausible again since (episode open)
    double good_phi = 0.0;                // the reading at the last plausible update outside episodes
    std::int64_t good_ns = 0;             // and when
    bool have_good = false;
  };

  /// Channel i is an accelerometer sensor whose link was commanded to move within the window.
  [[nodiscard]] bool dynamic(const Channel& c, int i, std::int64_t now_ns,
                             std::int64_t misreading_ns) const noexcept;
  /// The jump / rate verdict of one update (the class comment's rules); `excess` is the fused rule's
  /// verdict, phi the reading now.
  bool jump_fault(Channel& c, int i, std::int64_t now_ns, bool arm_moving, bool excess, double phi,
                  std::int64_t misreading_ns) noexcept;
  [[nodiscard]] bool landed_too_far(const Channel& c, int i, std::int64_t now_ns, double phi) const noexcept;

  EstimatorConfig config_;
  std::array<Channel, kSensorCount> ch_;
  EstimatedState state_;
};

}  // namespace exc::core
