// Machine configuration: the machine file's schema (every field once, in file order) and its
// cross-field checks. Reading, writing, in-memory validation, comparison and the atomic save are
// the config engine's (exc/core/config_schema.hpp).
#include "exc/core/machine_config.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace exc::core {

namespace {

using config::closed;
using config::closed_open;
using config::format_hex;
using config::format_real;
using config::kDegrees;
using config::kMetres;
using config::kNoUnit;
using config::kRadPerS;
using config::kSeconds;
using config::open;
using config::open_closed;
using config::Range;
using config::Reporter;
using config::TextRule;
using config::Unit;

constexpr std::array<config::Choice<SlopePgn>, 2> kPgnChoices{
    {{"ssi2", SlopePgn::kSsi2}, {"ssi", SlopePgn::kSsi}}};
constexpr std::array<config::Choice<SlopeAxis>, 2> kAxisChoices{
    {{"pitch", SlopeAxis::kPitch}, {"roll", SlopeAxis::kRoll}}};

constexpr std::array<config::Choice<AntiWindup>, 3> kAntiWindupChoices{
    {{"none", AntiWindup::kNone},
     {"conditional_integration", AntiWindup::kConditionalIntegration},
     {"back_calculation", AntiWindup::kBackCalculation}}};

constexpr std::array<config::Choice<VelocityEstimatorKind>, 2> kEstimatorChoices{
    {{"slope", VelocityEstimatorKind::kSlope}, {"kalman", VelocityEstimatorKind::kKalman}}};

constexpr std::array<config::Choice<SensorModel>, 2> kSensorModelChoices{
    {{"fused", SensorModel::kFused}, {"accelerometer", SensorModel::kAccelerometer}}};

constexpr std::array<config::Choice<bool>, 2> kOnOffChoices{{{"true", true}, {"false", false}}};

constexpr std::array<const char*, 3> kJointNames{"boom", "stick", "bucket"};
constexpr std::array<const char*, 4> kSensorNames{"boom", "stick", "bucket", "cab"};

// The PID's gain keys and units. The position loops (trajectory, bucket lock, Cartesian) turn an
// angle error [rad] into a velocity [rad/s]: kp [1/s], ki [1/s^2], kd dimensionless. The velocity
// PID of Eq. (11) works on the normalised error (omega_d - omega) / |omega_m(theta)|, whose unit is
// the reference duty's speed at that angle ("unit normalised velocity", n.v.), so its keys carry
// that unit in their names and comments.
struct PidKeys {
  const char* kp = "kp";
  const char* ki = "ki";
  const char* kd = "kd";
  Unit kp_unit{"1/s"};
  Unit ki_unit{"1/s^2"};
  Unit kd_unit{};
};

template <class V>
void describe_pid(V& v, PidGains& p, double max_output, Unit out_unit, const PidKeys& keys = {}) {
  v.real(keys.kp, p.kp, closed(0, 1e4, keys.kp_unit), "proportional gain");
  v.real(keys.ki, p.ki, closed(0, 1e4, keys.ki_unit), "integral gain");
  v.real(keys.kd, p.kd, closed(0, 1e4, keys.kd_unit), "derivative gain");
  v.real("output_min", p.output_min, closed(-max_output, max_output, out_unit), "lower output clamp");
  v.real("output_max", p.output_max, closed(-max_output, max_output, out_unit), "upper output clamp");
  v.choice("anti_windup", p.anti_windup, kAntiWindupChoices,
           "none | conditional_integration | back_calculation");
  v.real("tracking_gain_per_s", p.tracking_gain, closed(0, 1e4, Unit{"1/s"}),
         "back-calculation kb, 0 = ki/kp");
}

// The FF-PID's velocity PID: gains per unit normalised velocity (n.v.); its output u is a
// correction of the normalised demand in FF-PID, a duty when it runs alone (exc/control/
// joint_velocity_controller.hpp).
const PidKeys kVelocityPidKeys{"kp_per_normalised", "ki_per_normalised_s", "kd_s_per_normalised",
                               Unit{"1/n.v."},      Unit{"1/(n.v. s)"},    Unit{"s/n.v."}};

template <class V>
void describe_machine(V& v, MachineConfig& c) {
  int schema_version = MachineConfig::kSchemaVersion;  // read and range-checked, never stored
  v.integer("schema_version", schema_version, MachineConfig::kSchemaVersion, MachineConfig::kSchemaVersion,
            "format of this file");
  v.text("name", c.name, TextRule::kNonEmpty, "short machine id");
  v.text("description", c.description, TextRule::kAny, "free text");
  v.section("provenance", "where these numbers came from", [&] {
    v.text("date", c.provenance.date, TextRule::kDate, "ISO 8601 date of the file");
    v.text("source", c.provenance.source, TextRule::kNonEmpty,
           "nominal | exc-calibrate-arm | exc-fit-joints | ...");
    v.text("input_digest", c.provenance.input_digest, TextRule::kAny, "digest of the calibration input data");
    v.real("residual_rms_m", c.provenance.residual_rms_m, closed(0, 100, kMetres),
           "RMS residual of the fit, 0 = none");
    // Per section (optional: files from before they existed keep the "nominal" defaults).
    v.section(
        "arm", "where the arm section came from",
        [&] {
          SectionProvenance& a = c.provenance.arm;
          v.text("date", a.date, TextRule::kDate, "ISO 8601 date of the calibration");
          v.text("source", a.source, TextRule::kNonEmpty, "nominal | exc-calibrate-arm");
          v.text("input_digest", a.input_digest, TextRule::kAny, "sha256 of the calibration data");
          v.real("residual_rms_m", a.statistic, closed(0, 100, kMetres), "RMS residual of Eq. (7), 0 = none");
          v.text("note", a.note, TextRule::kAny, "what the tool flagged (checks overridden with --force)",
                 config::kOptional);
        },
        config::kOptional);
    v.section(
        "joint_model", "where the joint_model section came from",
        [&] {
          SectionProvenance& j = c.provenance.joint_model;
          v.text("date", j.date, TextRule::kDate, "ISO 8601 date of the fit");
          v.text("source", j.source, TextRule::kNonEmpty, "nominal | exc-fit-joints");
          v.text("input_digest", j.input_digest, TextRule::kAny, "sha256 of the sweep data");
          v.real("pwm_error_p95", j.statistic, closed(0, 2, kNoUnit),
                 "held-out |p_f - p|, 95th percentile, fraction of full duty; 0 = none");
          v.section("seconds_of_motion_s", "sweep data per joint [s]", [&] {
            for (std::size_t k = 0; k < 3; ++k)
              v.real(kJointNames[k], j.seconds_of_motion_s[k], closed(0, 1e5, kSeconds), "seconds of motion");
          });
          v.text("note", j.note, TextRule::kAny, "what the tool flagged (goals the fit missed)",
                 config::kOptional);
        },
        config::kOptional);
    // The gains' own record: derived by a rule, or the template's; keys set by hand are named.
    v.section(
        "gains", "where the gains, the estimator's noise and the stop model came from",
        [&] {
          GainsProvenance& g = c.provenance.gains;
          v.text("source", g.source, TextRule::kNonEmpty, "nominal | derived");
          v.text("rule", g.rule, TextRule::kAny, "derivation rule and version, \"\" when nominal");
          v.text("overrides", g.overrides, TextRule::kAny,
                 "key paths set by hand, kept by the derivation, comma-separated");
          v.text("note", g.note, TextRule::kAny, "what the rule left as it was (not in the model)",
                 config::kOptional);
        },
        config::kOptional);
    v.section(
        "valves", "where velocity_estimate.valves came from",
        [&] {
          SectionProvenance& j = c.provenance.valves;
          v.text("date", j.date, TextRule::kDate, "ISO 8601 date of the fit");
          v.text("source", j.source, TextRule::kNonEmpty, "nominal | exc-fit-joints fit-timing | hand");
          v.text("input_digest", j.input_digest, TextRule::kAny, "sha256 of the timing data");
          v.real("fit_rms_rad_s", j.statistic, closed(0, 100, kRadPerS),
                 "RMS of the fitted responses' joint speed, 0 = none");
          v.section("seconds_of_motion_s", "timing excitations per joint [s]", [&] {
            for (std::size_t k = 0; k < 3; ++k)
              v.real(kJointNames[k], j.seconds_of_motion_s[k], closed(0, 1e5, kSeconds), "seconds of motion");
          });
          v.text("note", j.note, TextRule::kAny, "what the tool flagged", config::kOptional);
        },
        config::kOptional);
  });
  v.section("arm", "simplified arm model, Eq. (1)-(2)", [&] {
    v.real("l1_m", c.arm.l1_m, open_closed(0, 50, kMetres), "boom link, foot pin -> boom/stick pin");
    v.real("l2_m", c.arm.l2_m, open_closed(0, 50, kMetres), "stick link, boom/stick pin -> stick/bucket pin");
    v.real("alpha1_deg", c.arm.alpha1_rad, closed(-180, 180, kDegrees), "boom sensor mounting angle");
    v.real("alpha2_deg", c.arm.alpha2_rad, closed(-180, 180, kDegrees), "stick sensor mounting angle");
    v.real("alpha3_deg", c.arm.alpha3_rad, closed(-180, 180, kDegrees), "bucket sensor mounting angle");
    v.real("bucket_tip_m", c.arm.bucket_tip_m, open_closed(0, 20, kMetres), "stick/bucket pin -> bucket tip");
    v.real("bucket_bottom_deg", c.arm.bucket_bottom_rad, closed(-180, 180, kDegrees),
           "pin->tip line -> bucket floor angle");
  });
  v.section("sensors", "inclinometers: phi_i = sign * reading(axis)", [&] {
    for (std::size_t i = 0; i < kSensorNames.size(); ++i) {
      SensorMapping& s = c.sensors.sensor[i];
      v.section(kSensorNames[i], nullptr, [&] {
        v.address("source_address", s.source_address, "J1939 source address, 0..253");
        v.choice("pgn", s.pgn, kPgnChoices, "ssi2 (PGN 61481) | ssi (PGN 61459)");
        v.choice("axis", s.axis, kAxisChoices, "pitch | roll: the axis in the arm plane");
        v.sign("sign", s.sign, "+1 | -1");
        v.real("period_s", s.period_s, open_closed(0, 1, kSeconds), "transmit period");
        // Optional so that files written before the key load (as false: angles only).
        v.choice("rate_frame", s.rate_frame, kOnOffChoices, "true | false: also sends ARI (PGN 61482)",
                 config::kOptional);
        // Optional so that files written before the key load (as fused: the sensor they assumed).
        v.choice("model", s.model, kSensorModelChoices,
                 "fused (accelerometer + gyro) | accelerometer (no gyro: reads acceleration as tilt)",
                 config::kOptional);
      });
    }
  });
  v.section("limits", "soft limits, enforced in every mode", [&] {
    v.section("joints", "theta convention of exc/core/arm_model.hpp", [&] {
      // Per-joint plausibility: the boom cannot point below straight down or above straight up,
      // theta_2 must stay in (0, 180) deg for the IK branch, the bucket may swing a full turn.
      const std::array<Range, 3> ranges{closed(-90, 90, kDegrees), open(0, 180, kDegrees),
                                        closed(-180, 180, kDegrees)};
      for (std::size_t j = 0; j < 3; ++j) {
        const auto i = static_cast<Eigen::Index>(j);
        v.section(kJointNames[j], nullptr, [&] {
          v.real("min_deg", c.limits.joints.lower(i), ranges[j], "lower soft limit");
          v.real("max_deg", c.limits.joints.upper(i), ranges[j], "upper soft limit");
          v.real("max_speed_rad_s", c.limits.max_speed_rad_s(i), open_closed(0, 10, kRadPerS), "max |omega|");
          // The soft limits' stop model (optional: older files keep the defaults of
          // core::LimitsConfig). exc/control/limits.hpp, docs/SAFETY.md.
          v.real("stop_margin_deg", c.limits.joint_stop_margin_rad(i), closed(0, 10, kDegrees),
                 "the limiter stops the joint this far inside its soft limits", config::kOptional);
          v.real("deceleration_rad_s2", c.limits.joint_deceleration_rad_s2(i),
                 open_closed(0, 1000, config::Unit{"rad/s^2", 1.0L}),
                 "deceleration once the valve has closed (stopping distance w T + w^2 / 2a)",
                 config::kOptional);
        });
      }
    });
    v.section("workspace", "bucket tip box in S0", [&] {
      v.real("z_min_m", c.limits.workspace.z_min_m, closed(-100, 100, kMetres), "depth floor");
      v.real("z_max_m", c.limits.workspace.z_max_m, closed(-100, 100, kMetres), "ceiling");
      v.real("x_min_m", c.limits.workspace.x_min_m, closed(-100, 100, kMetres), "near virtual wall");
      v.real("x_max_m", c.limits.workspace.x_max_m, closed(-100, 100, kMetres), "far virtual wall");
    });
    v.section(
        "efence", "site e-fence on tip and stick end in S0, every mode",
        [&] {
          EfenceConfig& e = c.limits.efence;
          v.choice("enabled", e.enabled, kOnOffChoices, "true | false");
          v.real("depth_floor_m", e.depth_floor_m, closed(-100, 100, kMetres), "depth floor");
          v.real("height_ceiling_m", e.height_ceiling_m, closed(-100, 100, kMetres), "height ceiling");
          v.real("near_wall_m", e.near_wall_m, closed(-100, 100, kMetres), "near virtual wall");
          v.real("far_wall_m", e.far_wall_m, closed(-100, 100, kMetres), "far virtual wall");
          v.real("band_m", e.band_m, closed(0.05, 2, kMetres), "slow-down band inside each fence");
          // The stop model (optional: older files keep core::EfenceConfig's defaults).
          v.real("stop_margin_m", e.stop_margin_m, closed(0, 2, kMetres),
                 "the limiter stops tip and stick end this far inside each fence", config::kOptional);
          v.real("deceleration_m_s2", e.deceleration_m_s2, open_closed(0, 100, config::Unit{"m/s^2", 1.0L}),
                 "deceleration once the valves have closed (stopping distance v T + v^2 / 2a)",
                 config::kOptional);
        },
        config::kOptional);
  });
  v.section("joint_model", "Eq. (9): omega = omega_m(theta) * v_n(|p|); duty p as a fraction", [&] {
    for (std::size_t j = 0; j < 3; ++j) {
      JointModel& m = c.joint_model[j];
      v.section(kJointNames[j], nullptr, [&] {
        v.real("p_ref", m.p_ref, open_closed(0, 1, kNoUnit), "reference duty of the omega_m fit");
        v.real("theta_min_deg", m.theta_min_rad, closed(-360, 360, kDegrees), "fit valid from");
        v.real("theta_max_deg", m.theta_max_rad, closed(-360, 360, kDegrees), "fit valid to");
        for (int dir = 0; dir < 2; ++dir) {
          JointDirectionModel& d = dir == 0 ? m.positive : m.negative;
          v.section(
              dir == 0 ? "positive" : "negative", dir == 0 ? "duty > 0, theta increasing" : "duty < 0", [&] {
                v.poly("omega_m_rad_s", d.omega_m, "omega_m(theta [rad]) [rad/s], ascending powers");
                v.poly("v_n", d.v_n, "v_n(|p|), ascending powers, v_n(p_ref) = 1");
                v.real("deadzone", d.deadzone, closed_open(0, 1, kNoUnit), "|duty| where motion starts");
              });
        }
        // Optional: files without it have no mode below the loops (0).
        v.real("mode_hz", c.joint_mode_hz[j], closed(0, 100, Unit{"Hz"}),
               "the arm's ringing after a stop, 0 = none below the loops' bandwidth", config::kOptional);
      });
    }
  });
  v.section("gains", "controller gains", [&] {
    v.section("velocity",
              "Eq. (11)-(12): normalised velocity error (omega_d - omega) / |omega_m(theta)| -> a "
              "correction of the normalised demand, through v_n^-1 with the feedforward",
              [&] {
                for (std::size_t j = 0; j < 3; ++j) {
                  v.section(kJointNames[j], nullptr, [&] {
                    describe_pid(v, c.gains.velocity[j], 1.0, Unit{"n.v.; duty for PID alone"},
                                 kVelocityPidKeys);
                  });
                }
              });
    // Beyond gains.velocity: plain PID's own gains, the spool lead, the learnt dead-zone edge and
    // the dither, all optional so that files written before they existed still load (absent keys
    // keep GainsConfig's defaults, which reproduce the behaviour before the keys).
    v.section(
        "velocity_pid",
        "PID alone (the paper's comparison, Eq. (11) without feedforward): normalised velocity error -> "
        "duty; all gains 0 = use gains.velocity",
        [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(
                kJointNames[j], nullptr,
                [&] {
                  PidGains& p = c.gains.velocity_pid[j];
                  v.real("kp_duty_per_normalised", p.kp, closed(0, 1e4, Unit{"duty/n.v."}),
                         "proportional gain", config::kOptional);
                  v.real("ki_duty_per_normalised_s", p.ki, closed(0, 1e4, Unit{"duty/(n.v. s)"}),
                         "integral gain", config::kOptional);
                  v.real("kd_duty_s_per_normalised", p.kd, closed(0, 1e4, Unit{"duty s/n.v."}),
                         "derivative gain", config::kOptional);
                  v.real("output_min", p.output_min, closed(-1, 1, Unit{"duty"}), "lower duty clamp",
                         config::kOptional);
                  v.real("output_max", p.output_max, closed(-1, 1, Unit{"duty"}), "upper duty clamp",
                         config::kOptional);
                  v.choice("anti_windup", p.anti_windup, kAntiWindupChoices,
                           "none | conditional_integration | back_calculation", config::kOptional);
                  v.real("tracking_gain_per_s", p.tracking_gain, closed(0, 1e4, Unit{"1/s"}),
                         "back-calculation kb, 0 = ki/kp", config::kOptional);
                },
                config::kOptional);
          }
        },
        config::kOptional);
    v.section(
        "velocity_lead",
        "FF-PID's spool-lag compensation (beyond the paper): the feedforward's opening overdriven through "
        "a first-order spool model",
        [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(
                kJointNames[j], nullptr,
                [&] {
                  GainsConfig::VelocityLead& l = c.gains.velocity_lead[j];
                  v.choice("enabled", l.enabled, kOnOffChoices, "true | false", config::kOptional);
                  v.real("lag_s", l.lag_s, closed(0, 1, kSeconds),
                         "spool time constant, 0 = velocity_estimate.valves lag_s", config::kOptional);
                  v.real("target_s", l.target_s, open_closed(0, 1, kSeconds),
                         "time constant the compensated spool follows with", config::kOptional);
                  v.real("release", l.release, closed_open(0, 1, kNoUnit),
                         "|modelled opening| below which a stop is zero duty", config::kOptional);
                },
                config::kOptional);
          }
        },
        config::kOptional);
    v.section(
        "velocity_edge",
        "FF-PID's learnt dead-zone edge (beyond the paper): the edge offset learnt at low speed, kept "
        "across stops",
        [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(
                kJointNames[j], nullptr,
                [&] {
                  GainsConfig::VelocityEdge& e = c.gains.velocity_edge[j];
                  v.real("gain_per_s", e.gain_per_s, closed(0, 100, Unit{"duty/(n.v. s)"}),
                         "learning rate, 0 = off", config::kOptional);
                  v.real("band", e.band, closed_open(0, 0.5, Unit{"duty"}), "largest |offset|",
                         config::kOptional);
                  v.real("max_fraction", e.max_fraction, open_closed(0, 1, kNoUnit),
                         "learn while |omega_d| <= this fraction of |omega_m|", config::kOptional);
                  v.real("settle_s", e.settle_s, closed(0, 5, kSeconds),
                         "not within this long of a start or reversal", config::kOptional);
                  v.real("hysteresis", e.hysteresis, closed(0, 0.2, Unit{"duty"}),
                         "the pilot's play the duty is corrected for, 0 = off", config::kOptional);
                },
                config::kOptional);
          }
        },
        config::kOptional);
    v.section(
        "velocity_dither",
        "FF-PID's low-speed dither at the dead-zone edge (beyond the paper): a demand slower than the "
        "on-level's speed is a pulse train between an off-level inside the dead zone and an on-level "
        "beyond it; rule: margin = h, off_margin = 2 h (h the pilot's play), min_on_s = 0 (docs/CONTROL.md)",
        [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(
                kJointNames[j], nullptr,
                [&] {
                  GainsConfig::VelocityDither& d = c.gains.velocity_dither[j];
                  v.real("margin", d.margin, closed_open(0, 0.5, Unit{"duty"}),
                         "on-level beyond the fitted dead zone, 0 = off", config::kOptional);
                  v.real("off_margin", d.off_margin, closed(0, 1, Unit{"duty"}),
                         "off-level this far inside the dead zone (>= it: 0)", config::kOptional);
                  v.real("min_on_s", d.min_on_s, closed(0, 0.5, kSeconds),
                         "shortest on-pulse, 0 = one control period", config::kOptional);
                },
                config::kOptional);
          }
        },
        config::kOptional);
    v.section("trajectory", "Eq. (13): position error [rad] -> velocity [rad/s]", [&] {
      for (std::size_t j = 0; j < 3; ++j) {
        v.section(kJointNames[j], nullptr, [&] { describe_pid(v, c.gains.trajectory[j], 10.0, kRadPerS); });
      }
    });
    v.section("bucket_lock", "Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]",
              [&] { describe_pid(v, c.gains.bucket_lock, 10.0, kRadPerS); });
    // Optional (absent: the controllers' defaults, as before the keys existed).
    v.section(
        "cartesian", "Eq. (14): Cartesian teleop's joint position error [rad] -> velocity [rad/s]",
        [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(kJointNames[j], nullptr,
                      [&] { describe_pid(v, c.gains.cartesian[j], 10.0, kRadPerS); });
          }
        },
        config::kOptional);
    v.section(
        "task", "dig/grade controller: joint position error [rad] -> velocity correction [rad/s]",
        [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(kJointNames[j], nullptr, [&] {
              GainsConfig::TaskGains& g = c.gains.task[j];
              v.real("kp_per_s", g.kp_per_s, closed(0, 100, Unit{"1/s"}), "position feedback");
              v.real("ki_per_s2", g.ki_per_s2, closed(0, 1000, Unit{"1/s^2"}),
                     "its integral (soil loads, gravity)");
            });
          }
        },
        config::kOptional);
  });
  v.section("safety", "supervisor thresholds", [&] {
    v.real("sensor_stale_periods", c.safety.sensor_stale_periods, closed(1, 100, Unit{"periods"}),
           "stale after this many sensor periods without a frame");
    v.real("max_sensor_rate_rad_s", c.safety.max_sensor_rate_rad_s, open_closed(0, 50, kRadPerS),
           "implausible sensor rate");
    v.real("max_jump_deg", c.safety.max_jump_rad, open_closed(0, 180, kDegrees),
           "implausible step between frames");
    v.real("frozen_time_s", c.safety.frozen_time_s, open_closed(0, 600, kSeconds),
           "unchanged while moving -> frozen");
    // Optional so that files written before the key load (with the default).
    v.real("misreading_time_s", c.safety.misreading_time_s, open_closed(0, 10, kSeconds),
           "an accelerometer-only sensor may read implausibly this long while the arm moves and after",
           config::kOptional);
    v.real("teleop_timeout_s", c.safety.teleop_timeout_s, open_closed(0, 10, kSeconds),
           "teleop command too old -> stop");
    // Retired (no rule reads it): optional so that files without it load, still validated so
    // that a file carrying it loads as before.
    v.integer("consecutive_overruns_fault", c.safety.consecutive_overruns_fault, 1, 1000,
              "retired, no effect (the loop faults on plc.watchdog_s)", config::kOptional);
  });
  v.section("plc", "PLC link (PGN 0xFF10 command, 0xFF11 status)", [&] {
    v.address("source_address", c.plc.source_address, "the PLC's J1939 source address");
    v.address("daemon_address", c.plc.daemon_address, "our source address on command frames");
    // Bounded by what the hardware can do: at 250 kbit/s one 29-bit frame takes ~0.5 ms and the
    // four inclinometers need their share of the bus, so a command every 2 ms is the fastest a
    // PLC link can carry; 25 ms keeps two frames inside the PLC's 50 ms watchdog. (A period of
    // 1e-12 s once rounded to 0 ns and divided the pacer by zero.)
    v.real("command_period_s", c.plc.command_period_s, closed(0.002, 0.025, kSeconds),
           "command frame period = control period (well inside the PLC's 50 ms watchdog)");
    v.real("status_timeout_s", c.plc.status_timeout_s, open_closed(0, 10, kSeconds),
           "no status this long -> fault");
    // Optional so that files written before the key load (with the default, the PLC's 50 ms).
    v.real("watchdog_s", c.plc.watchdog_s, closed(0.005, 1, kSeconds),
           "the PLC's command watchdog: commands further apart -> fault", config::kOptional);
  });
  v.section(
      "velocity_estimate", "the joint velocity estimate control feeds back",
      [&] {
        v.choice("kind", c.velocity_estimate.kind, kEstimatorChoices,
                 "slope (least squares over the samples) | kalman (model-based, Eq. (9) through the valves)");
        v.section("valves", "valve chain timing the Kalman estimate models", [&] {
          for (std::size_t j = 0; j < 3; ++j) {
            v.section(kJointNames[j], nullptr, [&] {
              v.real("dead_time_s", c.velocity_estimate.valve[j].dead_time_s, closed(0, 0.3, kSeconds),
                     "command frame -> spool moves");
              v.real("lag_s", c.velocity_estimate.valve[j].lag_s, closed(0, 1, kSeconds),
                     "spool first-order time constant");
              // Per direction, as commissioning identifies them (core::ValveDirectionTiming).
              for (const bool pos : {true, false}) {
                ValveDirectionTiming& d =
                    pos ? c.velocity_estimate.valve[j].positive : c.velocity_estimate.valve[j].negative;
                v.section(pos ? "positive" : "negative",
                          pos ? "duty > 0 (theta up)" : "duty < 0 (theta down)", [&] {
                            v.real("dead_time_s", d.dead_time_s, closed(0, 0.3, kSeconds),
                                   "command frame -> first motion");
                            v.real("lag_s", d.lag_s, closed(0, 1, kSeconds),
                                   "spool first-order time constant");
                            v.real("hysteresis", d.hysteresis, closed(0, 0.3, kNoUnit),
                                   "pilot play, full width [duty]");
                            v.real("deadzone", d.deadzone, closed(0, 0.9, kNoUnit),
                                   "edge in pilot duty (opens at +h/2 rising, closes at -h/2 falling)");
                            v.real("deadzone_span", d.deadzone_span, closed(0, 0.5, kNoUnit),
                                   "edge's spread over the postures and loads measured");
                          });
              }
            });
          }
        });
        // Optional (absent: the filter's tuned defaults).
        v.section(
            "noise", "the Kalman estimate's measurement and process noise",
            [&] {
              v.real("angle_noise_deg", c.velocity_estimate.angle_noise_rad, open_closed(0, 5, kDegrees),
                     "an angle sample's std dev (sensor noise and quantisation)");
              v.real("accel_noise", c.velocity_estimate.accel_noise,
                     open_closed(0, 100, Unit{"rad/s^2/sqrt(Hz)"}),
                     "omega's process noise density (the joint model's error)");
            },
            config::kOptional);
        v.real("accelerometer_crossover_hz", c.velocity_estimate.accelerometer_crossover_hz,
               closed(0, 1, Unit{"Hz"}),
               "accelerometer-only sensors: slowest correction of the moving arm's model estimate, "
               "and the position loops' cap (0 = none)",
               config::kOptional);
      },
      config::kOptional);
}

// ---- rules across fields -----------------------------------------------------------------------

std::string deg_text(double rad) {
  const auto deg = static_cast<double>(static_cast<long double>(rad) * 180.0L / config::kPiL);
  return format_real(std::round(deg * 1e6) / 1e6);
}

void check_joint_limits(const MachineConfig& c, const Reporter& rep) {
  for (std::size_t j = 0; j < 3; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const std::string base = std::string("limits.joints.") + kJointNames[j];
    if (!(c.limits.joints.upper(i) > c.limits.joints.lower(i))) {
      rep.fail(base + ".max_deg",
               "must be greater than min_deg (" + deg_text(c.limits.joints.lower(i)) + " deg)");
    } else if (!(2.0 * c.limits.joint_stop_margin_rad(i) <
                 c.limits.joints.upper(i) - c.limits.joints.lower(i))) {
      // The limiter stops the joint stop_margin_deg inside each soft limit: room must be left between.
      rep.fail(base + ".stop_margin_deg",
               "must be less than half of max_deg - min_deg (" +
                   deg_text(0.5 * (c.limits.joints.upper(i) - c.limits.joints.lower(i))) + " deg)");
    }
  }
}

void check_workspace(const MachineConfig& c, const Reporter& rep) {
  const WorkspaceLimits& w = c.limits.workspace;
  if (!(w.z_max_m > w.z_min_m))
    rep.fail("limits.workspace.z_max_m", "must be greater than z_min_m (" + format_real(w.z_min_m) + " m)");
  if (!(w.x_max_m > w.x_min_m))
    rep.fail("limits.workspace.x_max_m", "must be greater than x_min_m (" + format_real(w.x_min_m) + " m)");
}

void check_efence(const MachineConfig& c, const Reporter& rep) {
  const EfenceConfig& e = c.limits.efence;
  if (!(e.height_ceiling_m > e.depth_floor_m + 2 * e.band_m)) {
    rep.fail("limits.efence.height_ceiling_m", "must be more than two bands (" + format_real(2 * e.band_m) +
                                                   " m) above depth_floor_m (" +
                                                   format_real(e.depth_floor_m) + " m)");
  }
  if (!(e.far_wall_m > e.near_wall_m + 2 * e.band_m)) {
    rep.fail("limits.efence.far_wall_m", "must be more than two bands (" + format_real(2 * e.band_m) +
                                             " m) beyond near_wall_m (" + format_real(e.near_wall_m) + " m)");
  }
}

void check_addresses(const MachineConfig& c, const Reporter& rep) {
  // Every device on the bus needs its own source address, or frames would be attributed to the
  // wrong sensor (a silent, dangerous mix-up).
  std::vector<std::pair<std::string, unsigned>> addresses;
  for (std::size_t i = 0; i < kSensorNames.size(); ++i) {
    addresses.emplace_back(std::string("sensors.") + kSensorNames[i] + ".source_address",
                           c.sensors.sensor[i].source_address);
  }
  addresses.emplace_back("plc.source_address", c.plc.source_address);
  addresses.emplace_back("plc.daemon_address", c.plc.daemon_address);
  for (std::size_t a = 0; a < addresses.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (addresses[a].second == addresses[b].second) {
        rep.fail(addresses[a].first,
                 "address " + format_hex(addresses[a].second) + " is already used by " + addresses[b].first);
      }
    }
  }
}

void check_gains(const MachineConfig& c, const Reporter& rep) {
  auto check_pid = [&](const PidGains& g, const std::string& base) {
    if (!(g.output_max > g.output_min)) {
      rep.fail(base + ".output_max", "must be greater than output_min (" + format_real(g.output_min) + ")");
    }
    if (const char* broken = validate(g)) rep.fail(base, broken);
  };
  for (std::size_t j = 0; j < 3; ++j) {
    check_pid(c.gains.velocity[j], std::string("gains.velocity.") + kJointNames[j]);
    check_pid(c.gains.velocity_pid[j], std::string("gains.velocity_pid.") + kJointNames[j]);
    if (!(c.gains.velocity_pid[j].output_min <= 0.0 && c.gains.velocity_pid[j].output_max >= 0.0)) {
      rep.fail(std::string("gains.velocity_pid.") + kJointNames[j] + ".output_min",
               "the duty clamp must contain 0 (output_min <= 0 <= output_max)");
    }
    // The edge offset must leave the shifted inverse monotone: well inside the dead zone to p_ref.
    const JointModel& jm = c.joint_model[j];
    const double span = jm.p_ref - std::max(jm.positive.deadzone, jm.negative.deadzone);
    if (c.gains.velocity_edge[j].band > 0.5 * span) {
      rep.fail(std::string("gains.velocity_edge.") + kJointNames[j] + ".band",
               "must be at most half of p_ref - deadzone (" + format_real(0.5 * span) + ")");
    }
    check_pid(c.gains.trajectory[j], std::string("gains.trajectory.") + kJointNames[j]);
  }
  check_pid(c.gains.bucket_lock, "gains.bucket_lock");
}

void check_joint_models(const MachineConfig& c, const Reporter& rep) {
  for (std::size_t j = 0; j < 3; ++j) {
    const JointModel& m = c.joint_model[j];
    const std::string base = std::string("joint_model.") + kJointNames[j];
    if (!(m.theta_max_rad > m.theta_min_rad)) {
      rep.fail(base + ".theta_max_deg",
               "must be greater than theta_min_deg (" + deg_text(m.theta_min_rad) + " deg)");
    }
    for (int dir = 0; dir < 2; ++dir) {
      const JointDirectionModel& d = dir == 0 ? m.positive : m.negative;
      const std::string dbase = base + (dir == 0 ? ".positive" : ".negative");
      if (!(d.deadzone < m.p_ref)) {
        rep.fail(dbase + ".deadzone", "must be below p_ref (" + format_real(m.p_ref) + ")");
      }
      // Eq. (9) normalises v_n to 1 at the reference duty; the feedforward inverts v_n, so it
      // must not decrease between the dead zone and full duty.
      const double at_ref = d.v_n(m.p_ref);
      if (!(std::abs(at_ref - 1.0) <= 1e-3)) {
        rep.fail(dbase + ".v_n", "v_n(p_ref = " + format_real(m.p_ref) + ") must be 1, Eq. (9) (got " +
                                     format_real(at_ref) + ")");
      }
      constexpr int kSamples = 64;
      double prev = d.v_n(d.deadzone);
      for (int k = 1; k <= kSamples; ++k) {
        const double p = d.deadzone + (1.0 - d.deadzone) * k / kSamples;
        const double v = d.v_n(p);
        if (!(v >= prev - 1e-12)) {
          rep.fail(dbase + ".v_n",
                   "must not decrease on [deadzone, 1] (falls at |p| = " + format_real(p) + ")");
        }
        prev = v;
      }
      // omega_m carries the direction: a positive duty must move theta up everywhere the fit is
      // valid, or the feedforward would push the joint the wrong way.
      for (int k = 0; k <= kSamples; ++k) {
        const double th = m.theta_min_rad + (m.theta_max_rad - m.theta_min_rad) * k / kSamples;
        const double omega = d.omega_m(th);
        const bool ok = dir == 0 ? omega > 0 : omega < 0;
        if (!ok) {
          rep.fail(dbase + ".omega_m_rad_s", std::string("must be ") + (dir == 0 ? "> 0" : "< 0") +
                                                 " on [theta_min, theta_max] (is " + format_real(omega) +
                                                 " rad/s at theta = " + deg_text(th) + " deg)");
        }
      }
    }
  }
}

// The machine file's schema (see exc/core/config_schema.hpp for the engine's contract).
struct MachineSchema {
  using Value = MachineConfig;
  static constexpr const char* kKind = "machine file";
  static constexpr const char* kHeader =
      "# excavatord machine configuration. Units are in the key names (_deg degrees, _m metres,\n"
      "# _s seconds, _rad_s rad/s) or in [brackets]; n.v. = unit normalised velocity (Eq. (11)).\n"
      "# Every key, its range, default and who sets it: docs/CONFIG.md. Frames: docs/FRAMES.md.\n";
  // Deepest valid path: root, joint_model, joint, direction, coefficient list.
  static constexpr int kMaxDepth = 5;
  template <class V>
  static void describe(V& v, MachineConfig& c) {
    describe_machine(v, c);
  }
  static constexpr std::array<config::Check<MachineConfig>, 6> kChecks{{
      {"joint limits: max above min", check_joint_limits},
      {"workspace: max above min", check_workspace},
      {"efence: ceiling above floor, far wall beyond near wall", check_efence},
      {"bus addresses: one device each", check_addresses},
      {"gains: output_max above output_min, PID rules", check_gains},
      {"joint model: Eq. (9) shape", check_joint_models},
  }};
  // Who sets what (the "Set by" column of docs/CONFIG.md). The technician installs the machine: names,
  // wiring, the site's limits. The calibration tools write what they measure or derive (exc-fit-joints
  // derive: the gains of calib/src/gain_design.cpp's slots()). "expert" keys follow from tests
  // across plants, not from this machine: change them only with the figures that justify it.
  static constexpr auto kOwners = std::to_array<config::Owner>({
      {"", "technician"},
      {"schema_version", "every tool (the format's version)"},
      {"provenance", "the tool that wrote the section"},
      {"provenance.arm", "exc-calibrate-arm"},
      {"provenance.joint_model", "exc-fit-joints"},
      {"provenance.gains", "exc-fit-joints (fit, derive)"},
      {"provenance.gains.overrides", "expert (keys the derivation keeps as set by hand)"},
      {"provenance.valves", "exc-fit-joints fit-timing"},
      {"arm", "exc-calibrate-arm (nominal: technician, from the maker's drawing)"},
      {"sensors", "technician (wiring)"},
      {"limits", "technician (site)"},
      {"limits.joints.*.stop_margin_deg", "expert"},
      {"limits.joints.*.deceleration_rad_s2", "expert"},
      {"limits.efence.stop_margin_m", "expert"},
      {"limits.efence.deceleration_m_s2", "expert"},
      {"joint_model", "exc-fit-joints"},
      {"joint_model.*.mode_hz", "expert"},
      {"gains", "exc-fit-joints (derive, rule simc/3)"},
      {"gains.*.*.output_min", "expert (speed limits)"},
      {"gains.*.*.output_max", "expert (speed limits)"},
      {"gains.bucket_lock.output_min", "expert (speed limits)"},
      {"gains.bucket_lock.output_max", "expert (speed limits)"},
      {"gains.*.*.anti_windup", "expert"},
      {"gains.*.*.tracking_gain_per_s", "expert"},
      {"gains.velocity_lead.*.enabled", "expert"},
      {"gains.velocity_lead.*.lag_s", "expert"},
      {"gains.velocity_lead.*.release", "expert"},
      {"gains.velocity_edge", "expert (derive writes the boom's gain_per_s and hysteresis)"},
      {"gains.velocity_dither.*.min_on_s", "expert"},
      {"gains.task", "expert (designed and reported by derive, not written)"},
      {"safety", "expert"},
      {"plc.command_period_s", "expert"},
      {"velocity_estimate", "expert"},
      {"gains.velocity_edge.boom.gain_per_s", "exc-fit-joints (derive)"},
      {"gains.velocity_edge.boom.hysteresis", "exc-fit-joints (derive)"},
      {"velocity_estimate.valves", "exc-fit-joints fit-timing"},
      {"velocity_estimate.noise.angle_noise_deg", "exc-fit-joints (derive)"},
  });
};

}  // namespace

// ---- public API ------------------------------------------------------------------------------

const char* to_string(SlopePgn p) noexcept {
  return p == SlopePgn::kSsi ? "ssi" : "ssi2";
}
const char* to_string(SlopeAxis a) noexcept {
  return a == SlopeAxis::kRoll ? "roll" : "pitch";
}

const char* to_string(SensorModel m) noexcept {
  return m == SensorModel::kAccelerometer ? "accelerometer" : "fused";
}

JointModels nominal_joint_models() {
  // Published 20 t class figures: boom ~0.4 rad/s up / 0.7 down, stick 0.6-0.85 (out is the
  // cylinder's faster rod-side stroke), bucket ~0.8 curl / faster dump.
  JointModels m{nominal_joint_model(0.4, 0.7, 0.2, 0.6), nominal_joint_model(0.85, 0.6, 0.2, 0.6),
                nominal_joint_model(0.8, 1.0, 0.2, 0.6)};
  const JointLimits limits;
  for (std::size_t j = 0; j < 3; ++j) {
    m[j].theta_min_rad = limits.lower(static_cast<Eigen::Index>(j));
    m[j].theta_max_rad = limits.upper(static_cast<Eigen::Index>(j));
  }
  return m;
}

EstimatorConfig estimator_config(const MachineConfig& config) noexcept {
  EstimatorConfig e;
  e.arm = config.arm;
  e.sensor_period_s = 0.0;
  for (const SensorMapping& s : config.sensors.sensor)
    e.sensor_period_s = std::max(e.sensor_period_s, s.period_s);
  e.stale_periods = config.safety.sensor_stale_periods;
  e.max_jump_rad = config.safety.max_jump_rad;
  e.max_rate_rad_s = config.safety.max_sensor_rate_rad_s;
  e.frozen_time_s = config.safety.frozen_time_s;
  for (std::size_t i = 0; i < e.rate_frames.size(); ++i) {
    e.rate_frames[i] = config.sensors.sensor[i].rate_frame;
    e.accelerometer[i] = config.sensors.sensor[i].model == SensorModel::kAccelerometer;
  }
  e.misreading_time_s = config.safety.misreading_time_s;
  // The fastest each link can turn: the sum of the soft speed limits of the joints inboard of it
  // (the limits stage caps every command at them), with a quarter for a load or gravity overrun.
  for (std::size_t i = 0; i < 3; ++i) {
    double v = 0.0;
    for (std::size_t j = 0; j <= i; ++j) v += config.limits.max_speed_rad_s(static_cast<Eigen::Index>(j));
    e.link_speed_rad_s[i] = 1.25 * v;
  }
  return e;
}

MachineConfig parse_machine_config(std::string_view yaml_text, const std::string& file_label) {
  return config::parse_text<MachineSchema>(yaml_text, file_label);
}

MachineConfig load_machine_config(const std::filesystem::path& file) {
  return config::load_file<MachineSchema>(file);
}

void validate_machine_config(const MachineConfig& config) {
  config::validate<MachineSchema>(config);
}

std::string to_yaml_string(const MachineConfig& config) {
  return config::to_yaml<MachineSchema>(config);
}

std::string leading_comment_block(std::string_view text) {
  std::size_t end = 0;
  while (end < text.size()) {
    const std::size_t nl = text.find('\n', end);
    const std::string_view line = text.substr(end, nl == std::string_view::npos ? text.npos : nl - end);
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string_view::npos && line[first] != '#') break;
    if (nl == std::string_view::npos) return {};  // comments only: not a machine file's header
    end = nl + 1;
  }
  return std::string(text.substr(0, end));
}

namespace {

// Where a line's "  # comment" starts (outside a double-quoted scalar), npos if it has none.
std::size_t comment_start(std::string_view line) {
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '\\') {
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (!quoted && c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return i;
    }
  }
  return std::string_view::npos;
}

// Walks a block-style YAML text's key lines, calling f(line_index, key_path, comment_pos).
template <class F>
void for_each_key_line(const std::vector<std::string>& lines, F&& f) {
  std::vector<std::pair<std::size_t, std::string>> stack;  // (indent, key)
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string& line = lines[n];
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos || line[indent] == '#') continue;
    const std::size_t colon = line.find(':', indent);
    if (colon == std::string::npos) continue;
    while (!stack.empty() && stack.back().first >= indent) stack.pop_back();
    stack.emplace_back(indent, line.substr(indent, colon - indent));
    std::string path;
    for (const auto& [i, k] : stack) path += (path.empty() ? "" : ".") + k;
    f(n, path, comment_start(line));
  }
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    out.push_back(text.substr(at, nl == std::string::npos ? std::string::npos : nl - at));
    if (nl == std::string::npos) break;
    at = nl + 1;
  }
  return out;
}

// The new text with the replaced file's own words kept: its header block and, key by key, its
// comments (hand-written units and notes a shipped file carries beyond the schema's docs).
std::string keep_comments(const std::string& fresh, const std::string& old) {
  std::map<std::string, std::string> comments;
  const std::vector<std::string> old_lines = split_lines(old);
  for_each_key_line(old_lines, [&](std::size_t n, const std::string& path, std::size_t c) {
    if (c != std::string::npos) comments[path] = old_lines[n].substr(c);
  });
  std::vector<std::string> lines = split_lines(fresh);
  for_each_key_line(lines, [&](std::size_t n, const std::string& path, std::size_t c) {
    const auto it = comments.find(path);
    if (it == comments.end()) return;
    std::string body = lines[n].substr(0, c);
    while (!body.empty() && body.back() == ' ') body.pop_back();
    lines[n] = body + "  " + it->second;
  });
  const std::string header = leading_comment_block(old);
  std::string out = header.empty() ? leading_comment_block(fresh) : header;
  const std::size_t skip = split_lines(leading_comment_block(fresh)).size();
  for (std::size_t n = skip; n < lines.size(); ++n) out += lines[n] + "\n";
  return out;
}

}  // namespace

void save_machine_config(const MachineConfig& config, const std::filesystem::path& file) {
  // A calibration rewrites numbers, not the machine's story: the replaced file's header (which
  // machine, what its nominal values are based on) and its comments stay. A file that cannot be
  // read (none yet, not a regular file) gets the schema's; the save itself reports the rest.
  std::string text = to_yaml_string(config);
  std::error_code ec;
  if (std::filesystem::is_regular_file(file, ec)) {
    try {
      text = keep_comments(text, config::read_file(file, MachineSchema::kKind));
    } catch (const std::exception&) {
      text = to_yaml_string(config);
    }
  }
  config::save_text<MachineSchema>(config, text, file);
}

std::string first_difference(const MachineConfig& a, const MachineConfig& b) {
  return config::first_difference<MachineSchema>(a, b);
}

std::string machine_config_reference() {
  // Defaults of a value-initialised MachineConfig: what an absent optional key keeps.
  return config::reference<MachineSchema>();
}

}  // namespace exc::core
