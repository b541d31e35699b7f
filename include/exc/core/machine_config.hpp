// Machine configuration: everything the daemon believes about one machine (arm parameters, sensor
// mapping, limits, joint model, gains, safety and PLC settings), loaded from config/machines/*.yaml.
//
// File format (schema_version 1, written out in config/machines/ze205e.yaml):
//   - every required key must be present (docs/CONFIG.md: which are optional, their defaults) and
//     every unknown key is refused, at every nesting level; keys carry
//     their unit as a suffix: `_deg` angles in degrees, `_m` metres, `_s` seconds, `_rad_s`
//     angular rates in rad/s. The structs below hold SI units (radians, metres, seconds).
//   - polynomial coefficients are lists in ascending powers; omega_m's argument is theta in rad.
//   - read, written and checked by the config engine (exc/core/config_schema.hpp), whose rules
//     (duplicate keys, quoted numbers, octal-looking integers, anchors, a second document ...)
//     apply here; a bad file is refused with a ConfigError whose what() reads
//       FILE:LINE:COLUMN: KEY.PATH: rule broken
//     (1-based line and column), or `FILE: (no position): KEY.PATH: rule broken` when the
//     offending node carries no mark (e.g. an empty file, a missing file, a directory).
//
// Exact round trip: save(x) then load gives back x field for field. Plain numbers are written in
// their shortest exact decimal form; angles are written in degrees with as many digits as the
// radian value needs to come back bit-identical (degree -> radian conversion in long double).
//
// Threading / real time: loading, validating and saving allocate and throw; they are start-up and
// CLI operations, never called from the 100 Hz loop. The loaded structs are plain values that the
// loop may read freely.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "exc/core/arm_model.hpp"
#include "exc/core/config_schema.hpp"
#include "exc/core/config_structs.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/joint_model.hpp"
#include "exc/core/pid.hpp"

namespace exc::core {

/// Where one calibrated section's numbers came from (provenance.arm, provenance.joint_model):
/// each calibration tool writes only its own, so a second calibration keeps the first's record.
struct SectionProvenance {
  std::string date = "1970-01-01";  ///< ISO 8601 date of the calibration
  std::string source = "nominal";   ///< "nominal", "exc-calibrate-arm", "exc-fit-joints", ...
  std::string input_digest;         ///< "sha256:<hex>" of the calibration data ("" when nominal)
  /// Fit statistic: arm residual_rms_m (RMS residual of Eq. 7 [m]); joint_model pwm_error_p95
  /// (95th percentile of |p_f - p| over held-out samples, fraction of full duty). 0: none.
  double statistic = 0.0;
  /// joint_model only: seconds of motion of the sweeps per joint [s] (0: none).
  std::array<double, 3> seconds_of_motion_s{};
  /// What the tool flagged about this calibration ("" none): a goal the fit missed, a check the
  /// operator overrode with --force. Written so that the file itself says it is not a clean one.
  std::string note;
};

/// Where the gains came from (provenance.gains): "nominal" (the template's hand-tuned values) or
/// "derived" (exc/calib/gain_design.hpp's rule from the identified model), and which keys a person
/// set by hand: the derivation keeps those and names them here.
struct GainsProvenance {
  std::string source = "nominal";  ///< "nominal" | "derived"
  std::string rule;                ///< the rule and its version ("" when nominal), e.g. "simc-pm60/1"
  /// Key paths set by hand that the derivation keeps, comma-separated, e.g.
  /// "gains.trajectory.boom.kp, limits.joints.boom.deceleration_rad_s2" ("" none).
  std::string overrides;
  /// What the rule could not derive from the model and left as it was ("" nothing).
  std::string note;
};

/// Where the numbers came from (written by the calibration CLIs). The top-level fields describe
/// the file's last change (whichever tool wrote it); `arm` and `joint_model` say separately where
/// each calibrated section came from. Both are optional in the file (files written before they
/// existed load with "nominal" records).
struct Provenance {
  std::string date = "1970-01-01";  ///< ISO 8601 date (YYYY-MM-DD, optionally followed by T...)
  std::string source = "nominal";   ///< "nominal", "exc-calibrate-arm", "exc-fit-joints", ...
  std::string input_digest;         ///< digest of the calibration input data ("" when nominal)
  double residual_rms_m = 0.0;      ///< RMS residual of the fit that produced the file [m] (0: none)
  SectionProvenance arm;            ///< the arm section (exc-calibrate-arm)
  SectionProvenance joint_model;    ///< the joint_model section (exc-fit-joints)
  GainsProvenance gains;            ///< the gains, the estimator's noise and the stop model
  /// velocity_estimate.valves (exc-fit-joints fit-timing); statistic: RMS of the fitted responses'
  /// joint speed over all excitations [rad/s]; seconds_of_motion_s: the excitations' per joint.
  SectionProvenance valves;
};

/// Which J1939 slope frame an inclinometer sends.
enum class SlopePgn : std::uint8_t {
  kSsi2 = 0,  ///< PGN 61481, 1/32768 deg/bit (YAML: ssi2)
  kSsi = 1,   ///< PGN 61459, 0.002 deg/bit (YAML: ssi)
};
/// Which of the sensor's two axes lies in the arm plane.
enum class SlopeAxis : std::uint8_t {
  kPitch = 0,  ///< YAML: pitch
  kRoll = 1,   ///< YAML: roll
};

[[nodiscard]] const char* to_string(SlopePgn p) noexcept;
[[nodiscard]] const char* to_string(SlopeAxis a) noexcept;

/// How an inclinometer gets its angle (YAML sensors.<s>.model). It decides how the supervisor's
/// plausibility rules and the estimator read it (docs/SENSORS.md, docs/SAFETY.md).
enum class SensorModel : std::uint8_t {
  kFused = 0,          ///< YAML: fused — accelerometer + gyro fused inside the sensor (dynamic)
  kAccelerometer = 1,  ///< YAML: accelerometer — no gyro: reads its site's acceleration a as tilt
                       ///< (about a/g rad, through the sensor's filter) while the link moves
};

[[nodiscard]] const char* to_string(SensorModel m) noexcept;

/// Mapping of one inclinometer to phi_i of Eq. (1): phi_i = sign * (reading of `axis`).
struct SensorMapping {
  std::uint8_t source_address = 0xE2;  ///< J1939 source address, 0..253
  SlopePgn pgn = SlopePgn::kSsi2;      ///< frame the sensor sends
  SlopeAxis axis = SlopeAxis::kPitch;  ///< axis in the arm plane
  int sign = 1;                        ///< +1 or -1: sensor axis sense -> S0 convention
  double period_s = 0.01;              ///< nominal transmit period [s] (staleness is counted in it)
  /// The sensor also sends Angular Rate Information (ARI, PGN 61482) from the same address, once
  /// per angle frame (YAML rate_frame, optional, default false). Independent of pgn. When true the
  /// daemon feeds the in-plane rate (same axis and sign) to the velocity estimate, and a missing
  /// rate stream is a stale sensor (docs/SENSORS.md).
  bool rate_frame = false;
  /// What the sensor is (YAML model, optional, default fused: files written before the key load as
  /// the sensor they were written for).
  SensorModel model = SensorModel::kFused;
};

/// The four inclinometers, indexed by exc::core::Sensor (boom, stick, bucket, cab). The defaults
/// are the convention shared with the simulator.
struct SensorsConfig {
  std::array<SensorMapping, 4> sensor{{
      {0xE2, SlopePgn::kSsi2, SlopeAxis::kPitch, 1, 0.01, false},  // boom
      {0xE3, SlopePgn::kSsi2, SlopeAxis::kPitch, 1, 0.01, false},  // stick
      {0xE4, SlopePgn::kSsi2, SlopeAxis::kRoll, -1, 0.01, false},  // bucket
      {0xE5, SlopePgn::kSsi2, SlopeAxis::kPitch, 1, 0.01, false},  // cab
  }};
};

struct GainsConfig {
  static constexpr AntiWindup kCond = AntiWindup::kConditionalIntegration;
  /// Joint velocity PID of Eq. (11)-(12), per joint, on the NORMALISED error
  /// e_n = (omega_d - omega) / |omega_m(theta)| -> duty [fraction]: kp [duty per unit normalised
  /// velocity] (YAML kp_per_normalised), ki [duty / (unit n.v. s)] (ki_per_normalised_s), kd
  /// [duty s / unit n.v.] (kd_s_per_normalised), output clamp [duty fraction, within +/-1].
  /// Defaults: exc/control/joint_velocity_controller.hpp's tuned JointVelocityGains.
  std::array<PidGains, 3> velocity{{{0.4, 3.0, 0.0, -0.5, 0.5, kCond, 0.0},
                                    {0.4, 3.0, 0.0, -0.5, 0.5, kCond, 0.0},
                                    {0.4, 3.0, 0.0, -0.5, 0.5, kCond, 0.0}}};
  /// PID alone's own gains (YAML gains.velocity_pid, optional): the paper's plain PID of Eq. (11),
  /// the normalised error -> duty, no feedforward; kp [duty / unit n.v.], ki [duty / (unit n.v.
  /// s)], kd [duty s / unit n.v.], clamp [duty]. All three gains 0 = PID alone uses `velocity`
  /// (how files from before this section behaved).
  std::array<PidGains, 3> velocity_pid{{{0.0, 0.0, 0.0, -1.0, 1.0, kCond, 0.0},
                                        {0.0, 0.0, 0.0, -1.0, 1.0, kCond, 0.0},
                                        {0.0, 0.0, 0.0, -1.0, 1.0, kCond, 0.0}}};
  /// FF-PID's spool-lag compensation per joint (YAML gains.velocity_lead, optional;
  /// exc/control/joint_velocity_controller.hpp's SpoolLead).
  struct VelocityLead {
    bool enabled = true;
    double lag_s = 0.0;      ///< spool time constant [s]; 0 = velocity_estimate.valves.<joint>.lag_s
    double target_s = 0.03;  ///< time constant the compensated spool follows with [s]
    double release = 0.01;   ///< |modelled opening| below which a stop is zero duty [1]
  };
  /// Defaults: off on the boom (its 1.6 Hz ringing), on for stick and bucket (as before the keys).
  std::array<VelocityLead, 3> velocity_lead{{{false, 0.0, 0.03, 0.01}, {}, {}}};
  /// FF-PID's learnt dead-zone edge per joint (YAML gains.velocity_edge, optional;
  /// DeadZoneEdge): gain 0 = off.
  struct VelocityEdge {
    double gain_per_s = 0.0;     ///< [duty / (unit n.v. s)]
    double band = 0.05;          ///< |offset| at most [duty]
    double max_fraction = 0.25;  ///< learn while |omega_d| <= this fraction of |omega_m| [1]
    double settle_s = 0.3;       ///< not within this long of a start or reversal [s]
    double hysteresis = 0.0;     ///< the pilot's play the duty is corrected for [duty]; 0 = off
  };
  std::array<VelocityEdge, 3> velocity_edge{};
  /// FF-PID's low-speed dither at the dead-zone edge per joint (YAML gains.velocity_dither,
  /// optional; EdgeDither): margin 0 = off.
  struct VelocityDither {
    double margin = 0.0;      ///< on-level beyond the fitted dead zone [duty]
    double off_margin = 1.0;  ///< off-level this far inside the dead zone [duty]; >= it: 0
    double min_on_s = 0.0;    ///< shortest on-pulse [s]; 0 = one control period
  };
  std::array<VelocityDither, 3> velocity_dither{};
  /// Trajectory position PID of Eq. (13), per joint: error [rad] -> velocity correction [rad/s];
  /// kp [1/s], ki [1/s^2], kd [1], output clamp [rad/s].
  std::array<PidGains, 3> trajectory{{{2.0, 0.1, 0.0, -0.5, 0.5, kCond, 0.0},
                                      {2.0, 0.1, 0.0, -0.5, 0.5, kCond, 0.0},
                                      {2.0, 0.1, 0.0, -0.5, 0.5, kCond, 0.0}}};
  /// Bucket lock of Eq. (15): bucket-angle error [rad] -> bucket joint velocity [rad/s].
  PidGains bucket_lock{3.0, 0.2, 0.0, -1.0, 1.0, kCond, 0.0};
  /// Cartesian teleop's position PID of Eq. (14), per joint (YAML gains.cartesian, optional):
  /// joint error [rad] -> velocity correction [rad/s]; kp [1/s], ki [1/s^2], kd [1], clamp [rad/s].
  /// Defaults: exc/control/cartesian_teleop.hpp's CartesianTeleopSettings::position.
  std::array<PidGains, 3> cartesian{{{2.5, 0.0, 0.0, -0.3, 0.3, kCond, 0.0},
                                     {2.5, 0.0, 0.0, -0.3, 0.3, kCond, 0.0},
                                     {2.5, 0.0, 0.0, -0.4, 0.4, kCond, 0.0}}};
  /// The dig/grade controller's joint position feedback (YAML gains.task, optional;
  /// exc/control/dig_grade_controller.hpp's TaskControllerSettings kp_per_s / ki_per_s2).
  struct TaskGains {
    double kp_per_s = 2.5;   ///< position feedback [1/s]
    double ki_per_s2 = 1.5;  ///< its integral [1/s^2]
  };
  std::array<TaskGains, 3> task{};
};

/// Which joint velocity estimate the control loop feeds back (exc/core/estimator.hpp's slope over
/// the inclinometer samples, or exc/core/joint_kalman.hpp's model-based filter).
enum class VelocityEstimatorKind : std::uint8_t { kSlope = 0, kKalman = 1 };

/// One joint's valve chain as the Kalman estimate models it (core::ValveDynamics).
/// One direction of one valve as commissioning identifies it (exc-fit-joints fit-timing, from the
/// duty steps and dead-zone staircases of collect-timing; docs/CALIBRATION.md). The model: the
/// command passes the pilot's play (width `hysteresis`), the spool target opens past `deadzone`
/// (in pilot duty: the command opens at deadzone + hysteresis/2 rising and closes at
/// deadzone - hysteresis/2 falling), follows it `dead_time_s` later through a first-order lag of
/// `lag_s`, and the joint speed is the opening's power law times omega_m(theta) of the joint model.
struct ValveDirectionTiming {
  double dead_time_s = 0.03;   ///< command frame -> first motion in the inclinometers [s]
  double lag_s = 0.08;         ///< spool first-order time constant [s]
  double hysteresis = 0.04;    ///< the pilot's play, full width [fraction of duty]
  double deadzone = 0.18;      ///< dead-zone edge in pilot duty (the play's centre) [fraction]
  double deadzone_span = 0.0;  ///< edge's spread over the postures/loads measured [fraction]
};

struct ValveTimingConfig {
  double dead_time_s = 0.03;      ///< command frame -> spool starts to move [s] (the Kalman estimate's)
  double lag_s = 0.08;            ///< first-order time constant of the spool [s] (the Kalman estimate's)
  ValveDirectionTiming positive;  ///< duty > 0 (theta up)
  ValveDirectionTiming negative;  ///< duty < 0 (theta down)
};

/// The velocity estimate used for control (YAML section velocity_estimate, optional).
struct VelocityEstimateConfig {
  VelocityEstimatorKind kind = VelocityEstimatorKind::kKalman;
  std::array<ValveTimingConfig, 3> valve{};  ///< boom, stick, bucket
  /// The Kalman estimate's noise (YAML velocity_estimate.noise, optional; core::JointKalmanConfig):
  double angle_noise_rad = 2.5e-4;  ///< measurement: an angle sample's std dev [rad]
  double accel_noise = 0.5;         ///< process: omega's noise density [rad/s^2 / sqrt(Hz)]
  /// Accelerometer-only sensors (YAML velocity_estimate.accelerometer_crossover_hz, optional): while
  /// the arm moves, their readings correct the identified joint model's estimate no faster than a
  /// first-order filter of this corner (core::JointKalmanConfig::accelerometer_crossover_hz), and
  /// the position loops close no faster than it allows (the daemon's loop mapping); 0 = no cap
  /// (the readings weighed by their predicted artefact alone) [Hz].
  double accelerometer_crossover_hz = 0.05;
};

/// Nominal joint models of a 20 t class machine (published speeds, dead zone 0.2,
/// p_ref 0.6), valid over the default joint limits.
[[nodiscard]] JointModels nominal_joint_models();

/// Everything the daemon believes about one machine. Defaults: a nominal ZE205E-10.
struct MachineConfig {
  static constexpr int kSchemaVersion = 1;
  std::string name = "ze205e";                              ///< short machine id
  std::string description = "Zoomlion ZE205E-10, nominal";  ///< free text
  Provenance provenance;                                    ///< where the numbers came from
  ArmParameters arm;                                        ///< Eq. (1)-(2) parameters
  SensorsConfig sensors;                                    ///< inclinometer mapping
  LimitsConfig limits;                                      ///< joint, speed and workspace limits
  JointModels joint_model = nominal_joint_models();         ///< Eq. (9) per joint (boom, stick, bucket)
  /// The arm's lightly damped mode each joint's motion rings at after a stop (YAML
  /// joint_model.<joint>.mode_hz, optional) [Hz]; 0 = none below the loops' bandwidth. The gain
  /// derivation keeps that joint's velocity loop well below it (exc/calib/gain_design.hpp).
  std::array<double, 3> joint_mode_hz{};
  GainsConfig gains;                         ///< controller gains
  SafetyConfig safety;                       ///< supervisor thresholds
  PlcConfig plc;                             ///< PLC link
  VelocityEstimateConfig velocity_estimate;  ///< the estimate control feeds back
};

/// Reads, parses and validates a machine file. Throws ConfigError (file, line, column, rule).
[[nodiscard]] MachineConfig load_machine_config(const std::filesystem::path& file);

/// Parses and validates YAML text; `file_label` names it in error messages.
[[nodiscard]] MachineConfig parse_machine_config(std::string_view yaml_text, const std::string& file_label);

/// Validates an in-memory configuration with the same rules as load (errors have no position).
void validate_machine_config(const MachineConfig& config);

/// The YAML text save writes (commented, units in the keys).
[[nodiscard]] std::string to_yaml_string(const MachineConfig& config);

/// Validates, then writes atomically: FILE.tmp.XXXXXX in the same directory, fsync, the old FILE
/// (if any) hard-linked to FILE.bak, rename over FILE, fsync of the directory. On any failure the
/// previous FILE is untouched. Throws ConfigError (invalid config) or std::system_error (I/O).
/// The comment block at the top of the FILE being replaced (the lines before the first key: what
/// machine this is, where its numbers came from) is kept; a new file gets the standard header.
void save_machine_config(const MachineConfig& config, const std::filesystem::path& file);

/// The leading comment block of a machine file's text (every line up to the first that is neither
/// a comment nor blank), "" when it has none.
[[nodiscard]] std::string leading_comment_block(std::string_view yaml_text);

/// Key path of the first field where a and b differ (e.g. "arm.l1_m"), "" when every field is
/// equal. Polynomials compare degree and coefficients up to the degree.
[[nodiscard]] std::string first_difference(const MachineConfig& a, const MachineConfig& b);

/// The machine file's key reference (docs/CONFIG.md's table): every key with its type, unit,
/// range, required or optional, default and who sets it, from the schema itself.
[[nodiscard]] std::string machine_config_reference();

/// The estimator's settings from a machine file: arm, safety thresholds, and the longest sensor
/// period (staleness is judged against the slowest sensor). velocity_window keeps its default.
[[nodiscard]] EstimatorConfig estimator_config(const MachineConfig& config) noexcept;

[[nodiscard]] inline bool operator==(const MachineConfig& a, const MachineConfig& b) {
  return first_difference(a, b).empty();
}

}  // namespace exc::core
