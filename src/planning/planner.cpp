#include "exc/planning/planner.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace exc::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Below this |dtheta_j/ds| a joint does not move along the path: it sets no speed bound.
constexpr double kStill = 1e-9;
// Interior samples never stand still in the timing (a zero speed there would take forever).
constexpr double kMinSdot = 1e-3;

PlanResult fail(PlanStatus st, const char* why, double s = 0.0,
                const Eigen::Vector2d& at = Eigen::Vector2d::Zero()) noexcept {
  PlanResult r;
  r.status = st;
  r.reason = why;
  r.s_m = s;
  r.where_m = at;
  return r;
}

// The interval of path accelerations u = sddot allowed at x = sdot^2 by every joint's
// |theta'' x + theta' u| <= a. Empty when lo > hi.
void accel_interval(const core::JointVector& d1, const core::JointVector& d2, const Eigen::Vector3d& a,
                    double x, double& lo, double& hi) noexcept {
  lo = -kInf;
  hi = kInf;
  for (int j = 0; j < 3; ++j) {
    if (std::abs(d1[j]) < kStill) {
      if (std::abs(d2[j]) * x > a[j]) {
        lo = kInf;
        hi = -kInf;
      }
      continue;
    }
    double u1 = (-a[j] - d2[j] * x) / d1[j];
    double u2 = (a[j] - d2[j] * x) / d1[j];
    if (u1 > u2) std::swap(u1, u2);
    lo = std::max(lo, u1);
    hi = std::min(hi, u2);
  }
}

}  // namespace

const char* to_string(PlanStatus s) noexcept {
  switch (s) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInvalidRequest:
      return "invalid request";
    case PlanStatus::kUnreachable:
      return "unreachable";
    case PlanStatus::kOutsideLimits:
      return "outside the joint limits";
    case PlanStatus::kOutsideFence:
      return "outside the fence";
    case PlanStatus::kNotAtStart:
      return "not at the start";
    case PlanStatus::kTooFast:
      return "no feasible speed";
  }
  return "unknown";
}

Fence fence_from(const core::LimitsConfig& limits) noexcept {
  Fence f;
  f.tip = limits.workspace;
  f.efence = limits.efence;
  return f;
}

const char* fence_violation(const core::ArmParameters& arm, const Fence& f,
                            const core::JointVector& theta) noexcept {
  const core::ArmPose pose = core::forward_kinematics(arm, theta);
  const Eigen::Vector2d& tip = pose.bucket_tip_m;
  const Eigen::Vector2d& se = pose.stick_end_m;
  const double m = f.margin_m;
  if (tip.y() < f.tip.z_min_m + m) return "the bucket tip would go below the workspace depth floor";
  if (tip.y() > f.tip.z_max_m - m) return "the bucket tip would go above the workspace ceiling";
  if (tip.x() < f.tip.x_min_m + m) return "the bucket tip would cross the workspace near wall";
  if (tip.x() > f.tip.x_max_m - m) return "the bucket tip would cross the workspace far wall";
  if (f.efence.enabled) {
    const core::EfenceConfig& e = f.efence;
    if (tip.y() < e.depth_floor_m + m) return "the bucket tip would go below the e-fence depth floor";
    if (se.y() < e.depth_floor_m + m) return "the stick end would go below the e-fence depth floor";
    if (tip.y() > e.height_ceiling_m - m) return "the bucket tip would go above the e-fence ceiling";
    if (se.y() > e.height_ceiling_m - m) return "the stick end would go above the e-fence ceiling";
    if (tip.x() < e.near_wall_m + m) return "the bucket tip would cross the e-fence near wall";
    if (se.x() < e.near_wall_m + m) return "the stick end would cross the e-fence near wall";
    if (tip.x() > e.far_wall_m - m) return "the bucket tip would cross the e-fence far wall";
    if (se.x() > e.far_wall_m - m) return "the stick end would cross the e-fence far wall";
  }
  return nullptr;
}

const char* validate(const PlanSettings& s) noexcept {
  if (!s.joints.lower.allFinite() || !s.joints.upper.allFinite() ||
      !(s.joints.lower.array() < s.joints.upper.array()).all()) {
    return "planner: joint limits must be finite with lower < upper";
  }
  if (!s.max_speed_rad_s.allFinite() || !(s.max_speed_rad_s.array() > 0.0).all()) {
    return "planner: max_speed_rad_s must be > 0";
  }
  if (!s.max_accel_rad_s2.allFinite() || !(s.max_accel_rad_s2.array() > 0.0).all()) {
    return "planner: max_accel_rad_s2 must be > 0";
  }
  if (!(s.speed_fraction > 0.0 && s.speed_fraction <= 1.0)) return "planner: speed_fraction in (0, 1]";
  if (!(s.pump_share > 0.0 && std::isfinite(s.pump_share))) return "planner: pump_share must be > 0";
  if (!(s.sample_spacing_m > 1e-4 && std::isfinite(s.sample_spacing_m))) {
    return "planner: sample_spacing_m must be > 0.1 mm";
  }
  if (!(s.start_tolerance_rad > 0.0 && std::isfinite(s.start_tolerance_rad))) {
    return "planner: start_tolerance_rad must be > 0";
  }
  if (!(s.fence.margin_m >= 0.0 && std::isfinite(s.fence.margin_m))) return "planner: fence margin >= 0";
  return nullptr;
}

PlanSettings plan_settings_from(const core::LimitsConfig& limits) noexcept {
  PlanSettings s;
  s.joints = limits.joints;
  s.max_speed_rad_s = limits.max_speed_rad_s;
  s.fence = fence_from(limits);
  return s;
}

Planner::Planner(const core::ArmParameters& arm, const core::JointModels& models,
                 const PlanSettings& s) noexcept
    : arm_(arm), models_(models), s_(s), settings_error_(validate(s)) {}

core::IkStatus Planner::solve(PathPoint point, BucketMode bucket, const Eigen::Vector2d& p, double bucket_rad,
                              double theta3_hold_rad, const core::JointVector& seed,
                              core::JointVector& theta) const noexcept {
  if (!p.allFinite() || !std::isfinite(bucket_rad)) return core::IkStatus::kInvalidInput;
  if (bucket != BucketMode::kFree) {
    return point == PathPoint::kTip ? core::inverse_kinematics_tip(arm_, s_.joints, p, bucket_rad, theta)
                                    : core::inverse_kinematics(arm_, s_.joints, p, bucket_rad, theta);
  }
  // Free bucket: theta_3 is held; boom and stick alone place the point.
  core::JointLimits wide = s_.joints;
  wide.lower[2] = -1e9;
  wide.upper[2] = 1e9;
  if (point == PathPoint::kStickEnd) {
    const core::IkStatus st = core::inverse_kinematics(arm_, wide, p, 0.0, theta);
    if (st != core::IkStatus::kOk) return st;
    theta[2] = theta3_hold_rad;
    return core::within_limits(s_.joints, theta) ? core::IkStatus::kOk : core::IkStatus::kOutsideLimits;
  }
  // Tip with theta_3 held: bucket and stick are one rigid link; Newton on (theta_1, theta_2) from
  // the previous sample (a few iterations: samples are a few centimetres apart).
  core::JointVector t = seed;
  t[2] = theta3_hold_rad;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d e = p - core::forward_kinematics(arm_, t).bucket_tip_m;
    if (e.norm() < 1e-9) break;
    const Eigen::Matrix<double, 2, 3> jt = core::bucket_tip_jacobian(arm_, t);
    const Eigen::Matrix2d j2 = jt.leftCols<2>();
    if (std::abs(j2.determinant()) < 1e-6) return core::IkStatus::kUnreachable;
    const Eigen::Vector2d step = j2.inverse() * e;
    t[0] += std::clamp(step[0], -0.2, 0.2);
    t[1] += std::clamp(step[1], -0.2, 0.2);
  }
  if ((p - core::forward_kinematics(arm_, t).bucket_tip_m).norm() > 1e-6) return core::IkStatus::kUnreachable;
  theta = t;
  return core::within_limits(s_.joints, theta) ? core::IkStatus::kOk : core::IkStatus::kOutsideLimits;
}

PlanResult Planner::plan(const CartesianPath& path, const core::JointVector& theta_now,
                         control::JointTrajectory& out) noexcept {
  out.count = 0;
  out.has_accel = false;
  if (settings_error_ != nullptr) return fail(PlanStatus::kInvalidRequest, settings_error_);
  if (!theta_now.allFinite()) return fail(PlanStatus::kInvalidRequest, "the current pose is not finite");
  if (path.count < 1 || !path.start.allFinite() || !std::isfinite(path.bucket_start_rad)) {
    return fail(PlanStatus::kInvalidRequest, "empty or non-finite path");
  }
  const double length = path.length();
  if (!std::isfinite(length) || length < 1e-4) {
    return fail(PlanStatus::kInvalidRequest, "the path has no length (nothing to do)");
  }
  const int n = std::clamp(static_cast<int>(std::ceil(length / s_.sample_spacing_m)) + 1, 3, kMaxSamples);
  core::JointVector seed = theta_now;
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double s = length * static_cast<double>(k) / static_cast<double>(n - 1);
    Eigen::Vector2d p;
    double b = 0.0;
    path.sample(s, p, b);
    core::JointVector th;
    const core::IkStatus st = solve(path.point, path.bucket, p, b, theta_now[2], seed, th);
    if (st == core::IkStatus::kUnreachable) {
      return fail(PlanStatus::kUnreachable,
                  path.point == PathPoint::kTip ? "the bucket tip cannot reach a point of the path"
                                                : "the stick end cannot reach a point of the path",
                  s, p);
    }
    if (st == core::IkStatus::kOutsideLimits) {
      return fail(PlanStatus::kOutsideLimits, "a point of the path needs a joint beyond its soft limit", s,
                  p);
    }
    if (st != core::IkStatus::kOk) return fail(PlanStatus::kInvalidRequest, "non-finite path point", s, p);
    // Keep the angles continuous with the previous sample (IK wraps into a principal range).
    for (int j = 0; j < 3; ++j) {
      while (th[j] - seed[j] > M_PI) th[j] -= 2 * M_PI;
      while (th[j] - seed[j] < -M_PI) th[j] += 2 * M_PI;
    }
    if (k == 0 && ((th - theta_now).cwiseAbs().array() > s_.start_tolerance_rad).any()) {
      return fail(PlanStatus::kNotAtStart, "the path does not start at the arm's current pose", s, p);
    }
    if (const char* why = fence_violation(arm_, s_.fence, th))
      return fail(PlanStatus::kOutsideFence, why, s, p);
    theta_[i] = th;
    s_at_[i] = s;
    seed = th;
  }
  return time_scale(n, out);
}

PlanResult Planner::plan_joint_move(const core::JointVector& from, const core::JointVector& to,
                                    control::JointTrajectory& out) noexcept {
  out.count = 0;
  out.has_accel = false;
  if (settings_error_ != nullptr) return fail(PlanStatus::kInvalidRequest, settings_error_);
  if (!from.allFinite() || !to.allFinite()) return fail(PlanStatus::kInvalidRequest, "non-finite joint move");
  if (!core::within_limits(s_.joints, to)) {
    return fail(PlanStatus::kOutsideLimits, "the joint move ends beyond a soft limit");
  }
  // Path parameter: joint-space distance [rad] (sdot in rad/s).
  const double length = (to - from).norm();
  if (length < 1e-6) return fail(PlanStatus::kInvalidRequest, "the joint move has no length (nothing to do)");
  const int n = std::clamp(static_cast<int>(std::ceil(length / 0.02)) + 1, 3, kMaxSamples);
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double f = static_cast<double>(k) / static_cast<double>(n - 1);
    theta_[i] = from + f * (to - from);
    s_at_[i] = f * length;
    // The start may lie in a slow-down band or (after the soil pushed it) just beyond a limit; the
    // move must not go further out, so only samples after the first are checked.
    if (k > 0) {
      if (const char* why = fence_violation(arm_, s_.fence, theta_[i])) {
        return fail(PlanStatus::kOutsideFence, why, s_at_[i]);
      }
    }
  }
  return time_scale(n, out);
}

PlanResult Planner::time_scale(int n, control::JointTrajectory& out) noexcept {
  const double ds = s_at_[1] - s_at_[0];
  // Path derivatives by finite differences (central inside, one-sided at the ends).
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const auto lo = static_cast<std::size_t>(std::max(k - 1, 0));
    const auto hi = static_cast<std::size_t>(std::min(k + 1, n - 1));
    d1_[i] = (theta_[hi] - theta_[lo]) / (s_at_[hi] - s_at_[lo]);
    const auto c = static_cast<std::size_t>(std::clamp(k, 1, n - 2));
    d2_[i] = (theta_[c + 1] - 2.0 * theta_[c] + theta_[c - 1]) / (ds * ds);
  }
  // The speed-limit curve: joint speeds (Eq. (9) at full duty, derated; the soft limits) and the
  // pump's shared flow, then the largest sdot^2 at which the joint accelerations can still be met.
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    double sdot = kInf;
    double flow_per_sdot = 0.0;  // sum_j |theta'_j| / vfull_j
    for (int j = 0; j < 3; ++j) {
      const double d = d1_[i][j];
      if (std::abs(d) < kStill) continue;
      const double vfull = models_[static_cast<std::size_t>(j)].velocity(theta_[i][j], d > 0.0 ? 1.0 : -1.0);
      if (!(vfull * d > 0.0)) {
        return fail(PlanStatus::kTooFast, "a joint model gives no speed in a direction the path needs",
                    s_at_[i]);
      }
      const double v = std::min(s_.max_speed_rad_s[j], s_.speed_fraction * std::abs(vfull));
      sdot = std::min(sdot, v / std::abs(d));
      flow_per_sdot += std::abs(d) / std::abs(vfull);
    }
    if (flow_per_sdot > 0.0) sdot = std::min(sdot, s_.pump_share * s_.speed_fraction / flow_per_sdot);
    double x = std::isfinite(sdot) ? sdot * sdot : 1e6;
    double lo = 0.0;
    double hi = 0.0;
    accel_interval(d1_[i], d2_[i], s_.max_accel_rad_s2, x, lo, hi);
    if (lo > hi) {
      double a = 0.0;
      double b = x;
      for (int it = 0; it < 40; ++it) {
        const double m = 0.5 * (a + b);
        accel_interval(d1_[i], d2_[i], s_.max_accel_rad_s2, m, lo, hi);
        (lo > hi ? b : a) = m;
      }
      x = a;
    }
    sdot_max_[i] = x;  // sdot^2 bound
  }
  // Forward (accelerating) then backward (braking) pass on x = sdot^2, at rest at both ends.
  std::array<double, kMaxSamples>& x = sdot_;
  x[0] = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    double lo = 0.0;
    double hi = 0.0;
    accel_interval(d1_[i], d2_[i], s_.max_accel_rad_s2, x[i], lo, hi);
    const double u = lo > hi ? 0.0 : std::max(hi, 0.0);
    x[i + 1] = std::min(sdot_max_[i + 1], x[i] + 2.0 * u * ds);
  }
  x[static_cast<std::size_t>(n - 1)] = 0.0;
  for (int k = n - 1; k > 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    double lo = 0.0;
    double hi = 0.0;
    accel_interval(d1_[i], d2_[i], s_.max_accel_rad_s2, x[i], lo, hi);
    const double u = lo > hi ? 0.0 : std::min(lo, 0.0);
    x[i - 1] = std::min(x[i - 1], x[i] - 2.0 * u * ds);
  }
  out.count = 0;
  double t = 0.0;
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const bool end = k == 0 || k == n - 1;
    const double sdot = end ? 0.0 : std::max(std::sqrt(std::max(x[i], 0.0)), kMinSdot);
    if (k > 0) {
      const double prev = k - 1 == 0 ? 0.0 : std::max(std::sqrt(std::max(x[i - 1], 0.0)), kMinSdot);
      t += 2.0 * ds / std::max(prev + sdot, 2.0 * kMinSdot);
    }
    control::TrajectoryPoint p;
    p.time_s = t;
    p.theta = theta_[i];
    p.omega = d1_[i] * sdot;
    if (!out.push(p)) return fail(PlanStatus::kInvalidRequest, "too many samples");
  }
  PlanResult r;
  r.duration_s = t;
  return r;
}

}  // namespace exc::planning
