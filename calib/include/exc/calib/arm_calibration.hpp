// exc-calibrate-arm as a library: the Ceres solve of Eq. (7)-(8) over an in-memory data set,
// the excitation analysis of a pose set, and the pose planner. The CLI (exc_calibrate_arm_main.cpp)
// and the collection procedure through the daemon are thin layers over these functions.
//
// Parameters, in this order everywhere (index into the arrays below):
//   0 l1 [m], 1 l2 [m], 2 alpha1 [rad], 3 alpha2 [rad]   from stick-end displacements (Eq. 7)
//   4 alpha3 [rad], 5 bucket tip radius r [m]            from bucket-tip displacements
// alpha_i are what Eq. (1) sees: the mounting angle plus any sensor bias.
// Offline: allocates and throws (DataError for bad data); never call from the 100 Hz loop.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "exc/calib/arm_data.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::calib {

inline constexpr int kArmParams = 6;
inline constexpr std::array<const char*, kArmParams> kArmParamNames{
    "l1_m", "l2_m", "alpha1_deg", "alpha2_deg", "alpha3_deg", "bucket_tip_m"};

enum class RobustLoss : std::uint8_t { kNone = 0, kHuber, kCauchy };

struct ArmCalibrationOptions {
  double sigma_m = 0.002;  ///< standard deviation of one displacement component [m]
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_sigma = 3.0;     ///< the robust loss's scale, in sigmas
  double outlier_sigma = 5.0;        ///< a pair whose residual exceeds this many sigmas is named
  int starts = 8;                    ///< solves from the nominal values plus starts-1 random ones
  std::uint64_t seed = 1;            ///< of the random starts
  double length_interval = 0.10;     ///< random starts: lengths within +/- this fraction of nominal
  double alpha_interval_rad = 0.26;  ///< random starts: alphas within +/- this (15 deg)
  int surface_points = 31;           ///< loss-surface grid size per axis (Fig. 6)
};

/// Accuracy the calibration must reach, per parameter (SI units): the scale in which
/// excitation is judged. A standard deviation above it is reported as a weak parameter.
inline constexpr std::array<double, kArmParams> kArmParamGoal{0.01,
                                                              0.01,
                                                              0.2 * 3.14159265358979 / 180.0,
                                                              0.2 * 3.14159265358979 / 180.0,
                                                              0.5 * 3.14159265358979 / 180.0,
                                                              0.01};

struct PairResidual {
  int line = 0;
  std::string id_a, id_b;
  MeasuredPoint point = MeasuredPoint::kStickEnd;
  Eigen::Vector2d residual_m = Eigen::Vector2d::Zero();  ///< measured - model [m]
  bool outlier = false;
};

struct StartRecord {
  std::array<double, kArmParams> initial{};
  std::array<double, kArmParams> final_value{};
  double cost = 0.0;  ///< Ceres cost (robust, 1/2 sum of rho(r^2 / sigma^2))
  bool usable = false;
  int iterations = 0;
};

/// A grid of the paper's loss l = sum (R^x + R^z) [m^2] around the optimum over two parameters.
struct LossSurface {
  int param_x = 0, param_y = 1;  ///< indices into the parameter order
  std::vector<double> x, y;      ///< grid values (SI)
  std::vector<double> loss_m2;   ///< row-major, y index outer
};

struct ArmCalibrationResult {
  core::ArmParameters arm;                   ///< the nominal arm with the estimated fields replaced
  std::array<double, kArmParams> value{};    ///< estimates (SI)
  std::array<double, kArmParams> nominal{};  ///< the machine file's values before (SI)
  std::array<double, kArmParams> stddev{};   ///< from ceres::Covariance (NaN: not estimated)
  std::array<double, kArmParams> spread{};   ///< max - min over the starts that reached the best cost
  std::array<bool, kArmParams> estimated{};
  /// The parameters' covariance (SI, row-major, scaled as stddev is; NaN where not estimated):
  /// the loss-surface plot's sigma ellipse needs the correlation stddev alone drops.
  std::array<double, kArmParams * kArmParams> covariance{};
  double sigma_m = 0.0;  ///< the measurement's standard deviation the solve assumed [m] (options)
  int starts_at_best = 0;
  int starts_usable = 0;
  std::vector<StartRecord> starts;
  std::vector<PairResidual> residuals;
  double rms_m = 0.0;          ///< RMS of all residual components [m]
  double rms_inliers_m = 0.0;  ///< the same without the named outliers
  int poses_used = 0;
  int pairs_used = 0;
  std::vector<std::string> warnings;  ///< weak parameters, outliers, spread of the starts
  std::vector<LossSurface> surfaces;  ///< (l1, l2) and (alpha1, alpha2)
  std::string solver_report;          ///< Ceres' BriefReport of the best start
  bool usable = false;                ///< summary.IsSolutionUsable() of the best start
};

/// Solves Eq. (7) with the bounds of Eq. (8) for the data set; the machine file gives the nominal
/// values and the soft limits (where poses to add are looked for). Throws DataError (naming the
/// file and a line) for too few displacements or a degenerate pose set.
[[nodiscard]] ArmCalibrationResult calibrate_arm(const ArmData& data, const core::MachineConfig& machine,
                                                 const ArmCalibrationOptions& options = {});

/// The machine file with the calibrated arm and provenance (source exc-calibrate-arm, date,
/// sha256 digest of the data, RMS residual).
[[nodiscard]] core::MachineConfig apply_arm_calibration(const core::MachineConfig& machine,
                                                        const ArmCalibrationResult& result,
                                                        const std::string& data_sha256_hex,
                                                        const std::string& date);

/// What a solution contradicts about the machine, one sentence each ("" none); the CLI refuses to
/// write such a solution without --force. Checked:
///   - every measured pose's joint angles under the solved parameters (joint_angles_from_sensors)
///     inside the soft joint limits widened by limit_tolerance_rad: the poses were taken on the
///     machine, which its limits kept inside them (a sign flipped on every displacement solves to
///     alpha near 180 deg at a small residual, and puts every pose outside);
///   - l1, l2 and (when estimated) the bucket tip radius within length_tolerance of the machine
///     file's (nominal) values: drawings are not 10 % wrong, a bad pose can make them so;
///   - the RMS residual at most residual_sigmas * sigma_m: a model that fits the measurements only
///     that badly has absorbed a gross error somewhere (the outliers named in the warnings).
struct PlausibilityLimits {
  double limit_tolerance_rad = 5.0 * 3.14159265358979 / 180.0;
  double length_tolerance = 0.10;
  double residual_sigmas = 5.0;
};
[[nodiscard]] std::vector<std::string> implausibilities(const ArmCalibrationResult& result,
                                                        const ArmData& data,
                                                        const core::MachineConfig& machine,
                                                        const ArmCalibrationOptions& options,
                                                        const PlausibilityLimits& limits = {});

/// The terminal report.
[[nodiscard]] std::string format_arm_report(const ArmCalibrationResult& result);

// ---- planning ----------------------------------------------------------------------------
struct PlannedPose {
  std::string id;
  MeasuredPoint point = MeasuredPoint::kStickEnd;
  core::JointVector theta_rad = core::JointVector::Zero();
};

struct PlanOptions {
  int poses = 10;        ///< stick-end poses (>= 3)
  int bucket_poses = 4;  ///< tip poses (boom and stick held, bucket turned), 0 or >= 3
  double margin = 0.08;  ///< keep this fraction of each joint's range away from its soft limits
  /// Keep every pose's tip and stick end this far inside the workspace box [m], and the joint-space
  /// path the collect tool drives to it from the pose before at least half as far: the daemon's
  /// limits slow motion towards a wall inside its 0.3 m band and stop it at the wall, so a pose at
  /// the box's edge (or reached through it) is never reached.
  double workspace_margin_m = 0.4;
  int grid = 11;           ///< candidate grid per joint
  double sigma_m = 0.002;  ///< for the predicted standard deviations
  /// Where the ground is, as a height in S0 (the boom foot pin's frame, z up) [m]: minus the pin's
  /// height above the ground the machine stands on (ze205e on level ground: -2.0). Every pose's
  /// tip and stick end (and the path to it) then stay ground_clearance_m plus the workspace margin
  /// above it: a pose in the ground is never reached (the bucket digs in and stalls). NaN: no
  /// ground below the workspace box (the machine on a bench or at a pit edge, a simulator in air).
  double ground_z_m = std::numeric_limits<double>::quiet_NaN();
  double ground_clearance_m = 0.5;  ///< the bucket's body reaches below its tip and pin [m]
};

struct Plan {
  std::vector<PlannedPose> poses;
  std::array<double, kArmParams> predicted_stddev{};  ///< with all pairs (absolute positions)
};

/// Proposes well-spread poses inside the soft joint limits and the workspace box (and above the
/// ground, when given), chosen greedily for the largest det(J^T J) of the residuals (D-optimal),
/// J scaled by kArmParamGoal.
[[nodiscard]] Plan plan_poses(const core::MachineConfig& machine, const PlanOptions& options = {});

/// Why a planned pose cannot be taken on this machine, "" if it can: a joint outside the machine
/// file's soft limits, or (ground_z_m finite) its tip or stick end below the ground plus the
/// clearance, computed with the machine file's arm. E.g. "pose P01: boom 80.0 deg is outside the
/// soft limits -39.0..58.0 deg" or "pose P01: the tip would be 1.20 m below the ground".
[[nodiscard]] std::string unreachable_reason(const core::MachineConfig& machine, const PlannedPose& pose,
                                             double ground_z_m, double ground_clearance_m = 0.0);

/// CSV of a plan: `format,exc-arm-plan,1` then `plan,ID,POINT,THETA1_DEG,THETA2_DEG,THETA3_DEG`.
[[nodiscard]] std::string plan_to_csv(const Plan& plan);

}  // namespace exc::calib
