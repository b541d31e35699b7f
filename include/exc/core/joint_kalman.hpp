// Model-based joint velocity estimate: a Kalman filter whose process model is the equivalent joint
// model of Eq. (9), omega = omega_m(theta) v_n(p), driven by the commanded duty through the
// valve's dead time and first-order lag, and corrected by the inclinometer angles (Eq. 1's
// sensors, at their own time stamps) and, where a sensor sends them, by angular-rate samples.
// It sits beside core::Estimator (which keeps judging sensor health); the loop picks.
//
// State (10), ordered per joint: (theta_j [rad], omega_j [rad/s], k_j [1]) for j = boom, stick,
// bucket, then c, the cab inclinometer's angle phi_4 [rad]. k_j is the velocity gain of joint j's
// model (a machine 20 % faster than its calibration is learnt). One filter for the three joints
// because the link sensors see sums of joints (Eq. (1) solved for phi: psi_1 = theta_1 + c +
// alpha_1, psi_2 = theta_1 + theta_2 - pi + c - alpha_2, psi_3 = theta_1 + theta_2 - theta_3 - pi + c
// + alpha_3, psi_4 = c): the bucket joint is the difference of the stick's and the bucket link's
// readings, so its estimate uses both, with their joint covariance.
//
// Prediction over a step dt (sub-steps of at most 5 ms):
//   spool s_j:  ds/dt = (u_j(t - dead_time_j) - s) / lag_j        (deterministic, from commands)
//   m_j      = omega_m_j(theta_j) v_n_j(s_j)                       Eq. (9)
//   omega'   = omega + a (k m - omega),  a = 1 - exp(-h / model_time_constant_s_j)
//   theta'   = theta + h (omega + omega') / 2
//   k', c'   = k, c (random walks)
// The Jacobian F is block diagonal (a 3x3 block per joint, 1 for c), so F P F^T is nine 3x3
// products, not a dense 10x10 one.
// Correction: update(now) takes the pending samples in time order; the filter steps to each
// sample's own time and corrects it there (sensors up to a period apart in phase cost nothing). A sample's
// stamp is when it was measured as the daemon dates it (arrival minus the latency the sensor reports, its
// output filter's group delay), so the reading is psi(stamp - sensor_delay_s), the transport delay the stamp
// leaves out: it is applied at that instant. A sample older than the filter's time (a late arrival) is
// back-extrapolated along omega, its variance inflated by the process noise over its age. Residuals are
// wrapped to (-pi, pi] (the sensors' seam). The output is the mean carried forward to `now` (a copy).
//
// Units: rad, rad/s, s; times CLOCK_MONOTONIC (or simulated) ns. Fixed-size state and queues:
// add_sample / add_rate_sample / command / update neither allocate, lock nor throw; 100 Hz loop
// safe. Not thread-safe: one instance belongs to the control thread.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

#include "exc/core/arm_model.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/joint_model.hpp"

namespace exc::core {

struct MachineConfig;

/// The valve chain of one joint: command -> spool opening (the lead adds the machine-file keys).
struct ValveDynamics {
  double dead_time_s = 0.03;  ///< pure delay from the command frame to the spool moving [s]
  double lag_s = 0.08;        ///< first-order time constant of the spool [s]
};

struct JointKalmanConfig {
  ArmParameters arm;
  JointModels models{};
  std::array<ValveDynamics, 3> valve{};
  /// Delay between a sample's stamp and the instant its reading shows, not accounted for in the
  /// stamp: the transport from the sensor to the daemon (the stamp is the arrival minus the
  /// latency the sensor reports, which covers its own filters only) [s].
  double sensor_delay_s = 0.005;
  double angle_noise_rad = 2.5e-4;  ///< angle sample std dev (noise and quantisation) [rad]
  double rate_noise_rad_s = 0.01;   ///< rate sample std dev [rad/s]
  double accel_noise = 1.0;         ///< omega's process noise density [rad/s^2 / sqrt(Hz)]
  /// How fast omega follows the model (the flow's lag), boom, stick, bucket [s].
  std::array<double, 3> model_time_constant_s{0.01, 0.01, 0.01};
  double gain_noise = 0.6;  ///< k's random walk [1 / sqrt(s)]
  double gain_min = 0.5;    ///< bounds of k [1]
  double gain_max = 1.6;
  double cab_noise = 0.01;        ///< c's random walk [rad / sqrt(s)]
  double max_sample_age_s = 0.1;  ///< older samples are dropped [s]
  /// Accelerometer-only sensors (sensors.*.model: accelerometer), boom, stick, bucket, cab. Their
  /// angle reads the site's acceleration a as tilt (about a/g rad), so their variance grows by the
  /// artefact the model's own joint accelerations and rates predict at the site (a lever of the
  /// link lengths, Correction below) and by misreading_weight times the residual's excess over its
  /// expected spread: a reading far from the valve model is mostly acceleration, and its pull on the
  /// estimate stays bounded (ph / (misreading_weight residual)) until the model's own uncertainty
  /// has grown to match it.
  /// That weighting holds only while a misreading is possible and lasts as one does: while the
  /// arm is dynamic (a joint driven beyond its dead zone within misreading_time_s) and for at most
  /// misreading_time_s of excess without a break (the supervisor's own bound,
  /// safety.misreading_time_s). A still arm's accelerometer reads its tilt, and a residual that
  /// outlasts any misreading says the model is wrong, not the sensor: the reading is then taken
  /// at its own variance. Without that end the filter, once off (a joint model that misses, a link
  /// moved by something the valves did not do), would keep discounting the very readings that
  /// show it: the estimate stays metres off while every sensor reads true.
  std::array<bool, 4> accelerometer{};
  double misreading_weight = 4.0;  ///< [1]
  double artefact_decay_s = 0.1;   ///< the predicted artefact's hold-off (the sensor's filter, ringing) [s]
  /// While dynamic, the reading's variance grows by (artefact_scale x the lever estimate)^2. 3
  /// (room for the arm's ringing on its oil columns, which the levers leave out) made the lines of
  /// the tuning members family:3 and family:25 finish (0.14-0.29 m against 0.27-0.59 m), but the
  /// sweeps' angles then rode on the nominal model and family:1009's fitted v_n came out falling:
  /// its commissioning was refused. 1 keeps every member commissionable (docs/SENSORS.md).
  double artefact_scale = 1.0;     ///< [1]
  double misreading_time_s = 1.0;  ///< the longest misreading (safety.misreading_time_s) [s]
  /// While the arm is dynamic (above), an accelerometer-only reading corrects the estimate no faster
  /// than a first-order filter of this corner: the measurement-space gain per sample is capped at
  /// 1 - exp(-2 pi f dt) (dt the time since that sensor's previous sample), so the valve model's
  /// motion carries the estimate and the readings pull it back only below f. Why: a link turning
  /// about a pin a height dz below the sensor reads about theta - (dz/g) theta'', blind near
  /// sqrt(g/dz)/2pi (0.2-0.5 Hz on these arms) and inverted above it, and the links ring on their
  /// oil columns there; a correction faster than that follows the artefact, and a loop closed on it
  /// limit-cycles. A still arm (not dynamic) is corrected at the reading's own variance. 0 = no cap
  /// (joint_kalman_config sets it only once the joint model is identified: on a nominal model the
  /// readings must lead) [Hz].
  double accelerometer_crossover_hz = 0.0;
  /// Where each accelerometer-only link sensor sits on its link, boom, stick, bucket: (along the
  /// link from its proximal pin towards the next pin or the tip, normal to it towards +z when the
  /// link points along +x) [m]. The filter predicts the reading's artefact from it (below). A
  /// component that is not finite means "not known": then the lever is half the link along its
  /// line (half the boom, half the stick, half pin-to-tip), the middle of where a sensor is bolted.
  std::array<Eigen::Vector2d, 3> lever_m{
      {Eigen::Vector2d::Constant(NAN), Eigen::Vector2d::Constant(NAN), Eigen::Vector2d::Constant(NAN)}};
  /// Predict the mean of an accelerometer-only reading, not only widen its variance: the sensor
  /// measures specific force f = a_site + g z (S0 tilted by the cab angle), so its angle reads the
  /// link's direction plus beta = atan2(a_x, g + a_z), the tilt of f from the vertical, where
  /// a_site is the site's acceleration chained through the links below it (artefact_reading
  /// below). The motion it is computed from is the valve model's own, open loop (m_j through the
  /// flow's lag, without the learnt gain k): from the corrected omega (or k), a residual that moved
  /// it moved the prediction, which moved the residual (on family:4 the estimate ran off by
  /// thousands of degrees in the first calibration pose). Off by default: on the plant the valve model's
  /// motion is not the arm's (its ringing on the oil columns, the pump's sharing, a limit cycle it does not
  /// predict), and with it on family:4's lines and letters came out no better (docs/SENSORS.md);
  /// with the motion right (the synthetic arm of the unit tests) it removes the artefact.
  bool predict_artefact = false;
  /// The joint accelerations the prediction uses are the change of the valve model's omega
  /// averaged over this [s] (0.1 gave family:4's estimate the smallest tip error of 0.02-0.2).
  double artefact_accel_filter_s = 0.1;
  /// The fastest a joint can turn (safety.max_sensor_rate_rad_s, the supervisor's rate bound): omega
  /// is kept within it. A reading that moves the estimate far at once (a link set down elsewhere
  /// while no valve drove it, taken at full weight) would otherwise lend omega hundreds of rad/s
  /// through theta's covariance with it, and at 2 pi per sample period the wrapped residuals can
  /// no longer see the error [rad/s].
  double max_omega_rad_s = 3.0;
};

/// The tilt an accelerometer-only sensor reads beyond its link's direction, beta [rad] (positive
/// towards +z, like every absolute angle of S0): beta = atan2(a_x, g + a_z) with a the world
/// acceleration of the sensor's site. Links 0..sensor: dir (their absolute directions, cab angle
/// included) [rad], rate and accel (of those directions) [rad/s, rad/s^2]; the site is at
/// sum_{m < sensor} R(dir_m) (len_m, 0) + R(dir_sensor) lever, len = (l1, l2). Pure; RT safe.
[[nodiscard]] double artefact_reading(int sensor, const std::array<double, 3>& dir,
                                      const std::array<double, 3>& rate, const std::array<double, 3>& accel,
                                      double l1_m, double l2_m, const Eigen::Vector2d& lever_m) noexcept;

/// nullptr when c is usable, otherwise a static message naming the bad field.
[[nodiscard]] const char* validate(const JointKalmanConfig& c) noexcept;

/// The filter's settings for a loaded machine file (arm, joint models; valve dynamics as given).
[[nodiscard]] JointKalmanConfig joint_kalman_config(const MachineConfig& m,
                                                    const std::array<ValveDynamics, 3>& valve = {}) noexcept;

struct JointKalmanState {
  std::int64_t time_ns = 0;
  JointVector theta = JointVector::Zero();              ///< [rad]
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();      ///< [rad/s]
  Eigen::Vector3d gain = Eigen::Vector3d::Ones();       ///< k_1..3 [1]
  double cab_rad = 0.0;                                 ///< phi_4 [rad]
  Eigen::Vector3d theta_std = Eigen::Vector3d::Zero();  ///< [rad]
  Eigen::Vector3d omega_std = Eigen::Vector3d::Zero();  ///< [rad/s]
  bool valid = false;                                   ///< initialised from a sample of every sensor
};

class JointKalman {
 public:
  static constexpr int kQueueCapacity = 32;    ///< pending samples between two updates (angles and rates)
  static constexpr int kCommandCapacity = 64;  ///< command history (>= dead time / period + 2)

  explicit JointKalman(const JointKalmanConfig& c) noexcept;

  void reset() noexcept;
  /// An inclinometer angle (mapped to Eq. (1)'s sign, like Estimator::add_sample). Errors ignored.
  void add_sample(Sensor s, const SensorSample& sample) noexcept;
  /// An angular-rate sample of sensor s's link, psi_s' [rad/s], measured at time_ns.
  void add_rate_sample(Sensor s, double rate_rad_s, std::int64_t time_ns) noexcept;
  /// The duty sent to the valves at time_ns (boom, stick, bucket, [-1, 1]).
  void command(const std::array<double, 3>& duty, std::int64_t time_ns) noexcept;
  /// Predicts to now_ns and applies the pending samples.
  const JointKalmanState& update(std::int64_t now_ns) noexcept;

  [[nodiscard]] const JointKalmanState& state() const noexcept { return out_; }
  /// When sensor s measured its newest valid angle sample (SensorSample::time_ns), 0 = none yet
  /// [ns]: the loop's sensor-to-command age is the command frame's send time minus this.
  [[nodiscard]] std::int64_t newest_sample_ns(Sensor s) const noexcept {
    return s < kSensorCount ? newest_sample_ns_[s] : 0;
  }
  [[nodiscard]] const JointKalmanConfig& config() const noexcept { return c_; }
  [[nodiscard]] bool config_ok() const noexcept { return ok_; }

 private:
  static constexpr int kStates = 10;
  using Vec = Eigen::Matrix<double, kStates, 1>;
  using Mat = Eigen::Matrix<double, kStates, kStates>;
  struct Pending {
    std::int64_t time_ns = 0;
    double value = 0.0;
    Sensor sensor = kBoomSensor;
    bool rate = false;
  };
  struct Command {
    std::int64_t time_ns = 0;
    std::array<double, 3> duty{};
  };
  /// The duty of `joint` in force at t_ns (the newest command sent at or before it; 0 before any).
  [[nodiscard]] double duty_at(std::int64_t t_ns, std::size_t joint) const noexcept;
  void initialise() noexcept;
  /// Carries the mean x (and spool) from from_ns to to_ns; speed (if given) gets Eq. (9)'s m_j of
  /// the last sub-step.
  void propagate(Vec& x, std::array<double, 3>& spool, std::int64_t from_ns, std::int64_t to_ns,
                 std::array<double, 3>* speed = nullptr) const noexcept;
  /// Predicts p_ over dt_s from the mean x (the Jacobian at x, the model speeds m).
  void propagate_covariance(const Vec& x, double dt_s) noexcept;
  void correct(const Pending& p) noexcept;
  /// Updates artefact_rad_ from model_accel_ and the rates after a step of dt_s.
  void note_artefact(double dt_s) noexcept;
  void publish(std::int64_t now_ns, const Vec& x) noexcept;

  JointKalmanConfig c_;
  bool ok_ = false;
  std::int64_t delay_ns_ = 0;  // sensor_delay_s
  Vec x_ = Vec::Zero();
  Mat p_ = Mat::Zero();
  std::array<double, 3> spool_{};
  std::array<double, 3> model_speed_{};     // Eq. (9) at the newest mean step, for the Jacobian [rad/s]
  std::array<double, 3> model_accel_{};     // omega's change per second, averaged (note_artefact) [rad/s^2]
  std::array<double, 3> open_omega_{};      // the valve model's omega, open loop (no corrections) [rad/s]
  std::array<double, 3> fast_accel_{};      // its change per second over the sensor's filter [rad/s^2]
  std::array<Eigen::Vector2d, 3> lever_{};  // lever_m with the defaults filled in [m]
  std::array<double, 3> artefact_rad_{};    // the accelerometer artefact expected per link sensor [rad]
  std::array<std::int64_t, 3> excess_since_ns_{};  // since when a link sensor's residual exceeds its gate
  std::array<bool, 3> in_excess_{};
  std::array<std::int64_t, 3> last_accel_ns_{};  // a link sensor's previous angle sample (the cap's dt)
  std::int64_t driven_ns_ = 0;  // the newest command that drove a joint beyond its dead zone [ns]
  bool driven_ = false;
  std::int64_t t_ns_ = 0;
  bool initialised_ = false;
  std::array<Pending, kQueueCapacity> queue_{};
  int queued_ = 0;
  std::array<Command, kCommandCapacity> commands_{};
  int cmd_head_ = 0;
  int cmd_count_ = 0;
  std::array<double, kSensorCount> first_phi_{};  // newest angle per sensor before initialisation
  std::array<std::int64_t, kSensorCount> first_time_{};
  std::array<bool, kSensorCount> seen_{};
  std::array<std::int64_t, kSensorCount> newest_sample_ns_{};
  JointKalmanState out_;
};

}  // namespace exc::core
