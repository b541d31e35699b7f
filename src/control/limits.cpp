#include "exc/control/limits.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

// Approach speeds within this of the cap count as satisfied: the workspace step's own rounding
// must not trip its final check and zero a good command.
constexpr double kSpeedTolerance = 1e-9;

// The velocity estimate's lag behind the truth (exc-bench estimator: 11-28 ms), counted in
// the e-fence's reaction time.
constexpr double kEstimateLagS = 0.02;
// The joint angle estimate's age at the cycle (Eq. (1) from each sensor's newest sample: up to a
// period old, plus the CAN delay; measured 30-35 ms behind the truth at speed on the plant), which
// the soft joint limits' stopping distance counts on top of the velocity estimate's lag.
constexpr double kJointEstimateLagS = 0.04;

// Allowed speed towards a limit at distance d: full speed outside the band, falling linearly to
// zero at the limit, zero beyond it (only motion away remains).
double band_cap(double full_speed, double d, double band) noexcept {
  return full_speed * std::clamp(d / band, 0.0, 1.0);
}

// The e-fence's cap on the approach speed at distance d: d / tau with tau = band / approach speed
// (approach_speed_m_s at band_m), at every distance, so the cap is continuous — a fast arm is
// slowed from far away (at 5 m/s tip speed from 3 m with the defaults) and never meets a step it
// could not follow through the valves' dead time and lag; it approaches the fence exponentially.
double fence_cap(const LimitSettings& s, double d) noexcept {
  return std::max(d, 0.0) * s.approach_speed_m_s / s.efence.band_m;
}

// How far a point approaching at v [m/s] travels after its demand goes to zero: the reaction
// time (dead time + spool lag + one period + the estimate's lag) at speed v, then braking at the
// deceleration the arm can take. The cap above alone assumed the demanded speed is the speed
// obtained and that it stops at once; neither is true on a plant whose joint model is off (the
// commissioned ze205e's boom rose at 0.6 rad/s on a 0.1 rad/s demand) or through 0.1 s of valve.
// The same model, in radians, stops a joint before its soft limit (joint_allowed).
double stop_distance(double v, double reaction_s, double deceleration) noexcept {
  const double a = std::max(v, 0.0);
  return a * reaction_s + a * a / (2.0 * deceleration);
}

double stop_distance(const LimitSettings& s, double v) noexcept {
  return stop_distance(v, s.efence_reaction_time_s, s.efence.deceleration_m_s2);
}

// The approach speed a fence at distance d allows, judged two ways, the worse one kept:
//  - the demand v itself: v <= k (d - stop_distance(v)), k = approach speed / band (the arm
//    reaches v, then needs stop_distance(v) to stop). Solved for v: (k / 2a) v^2 + (1 + kT) v
//    - k d = 0, taken in the form 2C / (B + sqrt(B^2 + 4AC)), which has no cancellation;
//  - the estimated speed v_est the arm has now, whatever it was asked for: the command sent now
//    acts only after the reaction time, so the fence is judged from where that carries the arm,
//    d - stop_distance(v_est).
// Both are continuous in d and v_est (no step to chatter on) and zero at and beyond the fence.
// With T = 0 and a = infinity both reduce to fence_cap(d).
double fence_allowed(const LimitSettings& s, double d, double v_est) noexcept {
  if (!(d > 0.0)) return 0.0;
  const double k = s.approach_speed_m_s / s.efence.band_m;
  const double a_coef = k / (2.0 * s.efence.deceleration_m_s2);
  const double b_coef = 1.0 + k * s.efence_reaction_time_s;
  const double c_coef = k * d;
  const double on_demand = 2.0 * c_coef / (b_coef + std::sqrt(b_coef * b_coef + 4.0 * a_coef * c_coef));
  return std::min(on_demand, fence_cap(s, d - stop_distance(s, v_est)));
}

// The soft joint limit's cap on joint j's speed towards a limit at distance d [rad] (the limit
// less the joint's stop margin), w_est the joint's estimated speed towards it, the worse of:
//  - the demand: the linear band min(max_speed, d / joint_stop_time_s), as it always was. A joint
//    that obtains what it is asked approaches exponentially with that time constant, which covers
//    its valve's reaction (the calibration sweep's margins are planned on it);
//  - the estimate: the joint at w_est goes on for w_est T + w_est^2 / 2 alpha after a demand of
//    zero (T its valve's dead time + spool lag + period + the estimate's lag): the speed allowed is
//    what the band allows from where that leaves it, on the rest of the stop time. The old rule
//    trusted the demand: the commissioned ze205e's boom rose at 0.6 rad/s by the truth on a
//    0.1 rad/s demand (the fitted model's dead-zone edge is off) and ran into its soft limit.
// Continuous in d and w_est; zero at and beyond d = 0; with T = 0 and alpha = infinity the
// estimate's judgement is the demand's at w_est = 0.
double joint_allowed(const LimitSettings& s, int j, double d, double w_est) noexcept {
  if (!(d > 0.0)) return 0.0;
  const double t_react = s.joint_reaction_time_s[j];
  const double stop = stop_distance(w_est, t_react, s.joint_deceleration_rad_s2[j]);
  const double on_demand = std::min(s.max_speed_rad_s[j], d / s.joint_stop_time_s);
  const double on_estimate = std::max(d - stop, 0.0) / (s.joint_stop_time_s - t_react);
  return std::min(on_demand, on_estimate);
}

struct Wall {
  Eigen::RowVector3d g;  // d(distance to the wall)/d(theta): n^T J_tip
  double allowed = 0.0;  // max approach speed [m/s]; infinity outside the band
  std::uint32_t bit = 0;
  bool beyond = false;  // at or beyond the wall: no joint may carry the point further in
};

bool violated(const Wall& w, const Eigen::Vector3d& omega) noexcept {
  return w.g.dot(omega) < -w.allowed - kSpeedTolerance;
}

constexpr std::size_t kWalls = 8;  // floor, ceiling, near, far: for the tip, then for the stick end
// Wall-by-wall passes before the exact solve takes over (best_vertex) [-].
constexpr int kWallPasses = 16;

bool feasible_all(const std::array<Wall, kWalls>& walls, const Eigen::Vector3d& v) noexcept {
  for (const Wall& wall : walls) {
    if (violated(wall, v)) return false;
  }
  return true;
}

// The vertex enumeration described at its call site. Planes: s_j = 0, s_j = 1 (j = 0..2) and
// a_k . s = -allowed_k for walls in their band, a_kj = g_kj w_j. At most C(14, 3) = 364 tiny
// solves, no allocation. Falls back to standing still, which is always feasible.
Eigen::Vector3d best_vertex(const std::array<Wall, kWalls>& walls, const Eigen::Vector3d& w) noexcept {
  std::array<Eigen::RowVector3d, 6 + kWalls> n;
  std::array<double, 6 + kWalls> rhs{};
  int planes = 0;
  for (int j = 0; j < 3; ++j) {
    n[static_cast<std::size_t>(planes)] = Eigen::RowVector3d::Unit(j);
    rhs[static_cast<std::size_t>(planes++)] = 0.0;
    n[static_cast<std::size_t>(planes)] = Eigen::RowVector3d::Unit(j);
    rhs[static_cast<std::size_t>(planes++)] = 1.0;
  }
  for (const Wall& wall : walls) {
    if (!std::isfinite(wall.allowed)) continue;
    n[static_cast<std::size_t>(planes)] = wall.g.cwiseProduct(w.transpose());
    rhs[static_cast<std::size_t>(planes++)] = -wall.allowed;
  }
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double best_value = 0.0;
  for (int a = 0; a < planes; ++a) {
    for (int b = a + 1; b < planes; ++b) {
      for (int c = b + 1; c < planes; ++c) {
        Eigen::Matrix3d m;
        m << n[static_cast<std::size_t>(a)], n[static_cast<std::size_t>(b)], n[static_cast<std::size_t>(c)];
        if (std::abs(m.determinant()) < 1e-12) continue;
        const Eigen::Vector3d s =
            m.inverse() * Eigen::Vector3d(rhs[static_cast<std::size_t>(a)], rhs[static_cast<std::size_t>(b)],
                                          rhs[static_cast<std::size_t>(c)]);
        if ((s.array() < -1e-12).any() || (s.array() > 1.0 + 1e-12).any()) continue;
        const Eigen::Vector3d v = w.cwiseProduct(s.cwiseMax(0.0).cwiseMin(1.0));
        if (!feasible_all(walls, v)) continue;
        const double value = v.cwiseAbs().sum();
        if (value > best_value) {
          best_value = value;
          best = v;
        }
      }
    }
  }
  return best;
}

}  // namespace

LimitSettings limit_settings_from(const core::LimitsConfig& c) noexcept {
  LimitSettings s;
  static_cast<core::LimitsConfig&>(s) = c;
  return s;
}

LimitSettings limit_settings_from(const core::MachineConfig& m) noexcept {
  LimitSettings s = limit_settings_from(m.limits);
  double valve = 0.0;  // the slowest joint's valve chain: any joint may carry a point to a fence
  for (const core::ValveTimingConfig& v : m.velocity_estimate.valve) {
    valve = std::max(valve, v.dead_time_s + v.lag_s);
  }
  s.efence_reaction_time_s = valve + m.plc.command_period_s + kEstimateLagS;
  for (std::size_t j = 0; j < 3; ++j) {
    const core::ValveTimingConfig& v = m.velocity_estimate.valve[j];
    s.joint_reaction_time_s[static_cast<Eigen::Index>(j)] =
        v.dead_time_s + v.lag_s + m.plc.command_period_s + kJointEstimateLagS;
  }
  return s;
}

const char* validate(const LimitSettings& s) noexcept {
  if (!s.joints.lower.allFinite() || !s.joints.upper.allFinite() ||
      !(s.joints.lower.array() < s.joints.upper.array()).all()) {
    return "limits: joint limits must be finite with lower < upper for every joint";
  }
  if (!s.max_speed_rad_s.allFinite() || !(s.max_speed_rad_s.array() > 0.0).all()) {
    return "limits: max_speed_rad_s must be finite and > 0 for every joint";
  }
  const Workspace& w = s.workspace;
  if (!std::isfinite(w.z_min_m) || !std::isfinite(w.z_max_m) || !(w.z_min_m < w.z_max_m)) {
    return "limits: workspace needs finite z_min_m < z_max_m";
  }
  if (!std::isfinite(w.x_min_m) || !std::isfinite(w.x_max_m) || !(w.x_min_m < w.x_max_m)) {
    return "limits: workspace needs finite x_min_m < x_max_m";
  }
  const core::EfenceConfig& e = s.efence;
  if (e.enabled &&
      (!std::isfinite(e.depth_floor_m) || !std::isfinite(e.height_ceiling_m) ||
       !std::isfinite(e.near_wall_m) || !std::isfinite(e.far_wall_m) ||
       !(e.depth_floor_m < e.height_ceiling_m) || !(e.near_wall_m < e.far_wall_m) || !(e.band_m > 0.0))) {
    return "limits: efence needs finite depth_floor_m < height_ceiling_m, near_wall_m < far_wall_m, band_m > "
           "0";
  }
  if (!std::isfinite(s.joint_stop_time_s) || !(s.joint_stop_time_s > 0.0))
    return "limits: joint_stop_time_s must be > 0";
  if (!std::isfinite(s.workspace_band_m) || !(s.workspace_band_m > 0.0)) {
    return "limits: workspace_band_m must be > 0";
  }
  if (!std::isfinite(s.approach_speed_m_s) || !(s.approach_speed_m_s > 0.0)) {
    return "limits: approach_speed_m_s must be > 0";
  }
  if (!std::isfinite(e.stop_margin_m) || !(e.stop_margin_m >= 0.0)) {
    return "limits: efence.stop_margin_m must be >= 0";
  }
  if (!std::isfinite(s.efence_reaction_time_s) || !(s.efence_reaction_time_s >= 0.0)) {
    return "limits: efence_reaction_time_s must be >= 0";
  }
  if (!(e.deceleration_m_s2 > 0.0)) return "limits: efence.deceleration_m_s2 must be > 0";
  if (!s.joint_stop_margin_rad.allFinite() || !(s.joint_stop_margin_rad.array() >= 0.0).all() ||
      !(2.0 * s.joint_stop_margin_rad.array() < (s.joints.upper - s.joints.lower).array()).all()) {
    return "limits: joint stop margins must be >= 0 and leave room between the soft limits";
  }
  if (!(s.joint_deceleration_rad_s2.array() > 0.0).all()) {
    return "limits: joint decelerations must be > 0";
  }
  if (!s.joint_reaction_time_s.allFinite() || !(s.joint_reaction_time_s.array() >= 0.0).all() ||
      !(s.joint_reaction_time_s.array() < s.joint_stop_time_s).all()) {
    return "limits: joint reaction times must be >= 0 and below joint_stop_time_s";
  }
  return nullptr;
}

Eigen::Matrix<double, 2, 3> tip_jacobian(const core::ArmParameters& arm,
                                         const core::JointVector& theta) noexcept {
  return core::bucket_tip_jacobian(arm, theta);  // one implementation: exc/core/arm_kinematics.hpp
}

LimitResult limit_joint_velocity(const core::ArmParameters& arm, const LimitSettings& s,
                                 const core::JointVector& theta,
                                 const Eigen::Vector3d& omega_desired) noexcept {
  return limit_joint_velocity(arm, s, theta, omega_desired, Eigen::Vector3d::Zero());
}

namespace {

// Step 1, speed: one factor for all joints keeps the direction of motion.
void limit_speed(const LimitSettings& s, Eigen::Vector3d& w, std::uint32_t& active) noexcept {
  double scale = 1.0;
  for (int j = 0; j < 3; ++j) {
    if (std::abs(w[j]) > s.max_speed_rad_s[j]) scale = std::min(scale, s.max_speed_rad_s[j] / std::abs(w[j]));
  }
  if (scale < 1.0) {
    w *= scale;
    active |= limit_bit::kSpeed;
  }
}

// Step 2, soft joint limits, judged on the demand and on the estimate (joint_allowed); only the
// component towards the limit is capped. Per joint, so separate from the walls' coupled problem.
void limit_joints(const LimitSettings& s, const core::JointVector& theta,
                  const Eigen::Vector3d& omega_estimated, Eigen::Vector3d& w,
                  std::uint32_t& active) noexcept {
  for (int j = 0; j < 3; ++j) {
    const double m = s.joint_stop_margin_rad[j];
    if (w[j] > 0.0) {
      const double cap = joint_allowed(s, j, s.joints.upper[j] - m - theta[j], omega_estimated[j]);
      if (w[j] > cap) {
        w[j] = cap;
        active |= limit_bit::joint_upper(j);
      }
    } else if (w[j] < 0.0) {
      const double cap = joint_allowed(s, j, theta[j] - s.joints.lower[j] - m, -omega_estimated[j]);
      if (-w[j] > cap) {
        w[j] = -cap;
        active |= limit_bit::joint_lower(j);
      }
    }
  }
}

// Without an e-fence and with the tip outside every band of the box no wall can act (every cap
// is infinite): the Jacobians are not needed (cost only).
bool box_near(const LimitSettings& s, const core::ArmPose& pose) noexcept {
  const Workspace& b = s.workspace;
  return pose.bucket_tip_m.y() - b.z_min_m < s.workspace_band_m ||
         b.z_max_m - pose.bucket_tip_m.y() < s.workspace_band_m ||
         pose.bucket_tip_m.x() - b.x_min_m < s.workspace_band_m ||
         b.x_max_m - pose.bucket_tip_m.x() < s.workspace_band_m;
}

// Step 3's geometry: each boundary as a linear constraint on the joint speeds, with its cap.
std::array<Wall, kWalls> workspace_walls(const core::ArmParameters& arm, const LimitSettings& s,
                                         const core::JointVector& theta, const core::ArmPose& pose,
                                         const Eigen::Vector3d& omega_estimated) noexcept {
  const Workspace& b = s.workspace;
  const core::EfenceConfig& e = s.efence;
  const Eigen::Matrix<double, 2, 3> jt = tip_jacobian(arm, theta);
  const Eigen::Matrix<double, 2, 3> js = core::jacobian(arm, theta).topRows<2>();
  // Inward normals: floor and near wall push +z / +x, ceiling and far wall -z / -x.
  const std::array<Eigen::Vector2d, 4> normal{Eigen::Vector2d(0, 1), Eigen::Vector2d(0, -1),
                                              Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0)};
  const std::array<std::uint32_t, 4> bits{limit_bit::kFloor, limit_bit::kCeiling, limit_bit::kNearWall,
                                          limit_bit::kFarWall};
  // Signed distances inside each boundary (the tip's is the nearer of box and fence).
  const std::array<double, 4> box{pose.bucket_tip_m.y() - b.z_min_m, b.z_max_m - pose.bucket_tip_m.y(),
                                  pose.bucket_tip_m.x() - b.x_min_m, b.x_max_m - pose.bucket_tip_m.x()};
  const auto fence_distance = [&](const Eigen::Vector2d& p) {
    // The limiter stops efence.stop_margin_m short of each fence: what the valves' dead time and
    // lag carry the arm on after the demand reaches zero (the plant's truth must stay inside).
    const double m = e.stop_margin_m;
    return std::array<double, 4>{p.y() - e.depth_floor_m - m, e.height_ceiling_m - p.y() - m,
                                 p.x() - e.near_wall_m - m, e.far_wall_m - p.x() - m};
  };
  const std::array<double, 4> tip_fence = fence_distance(pose.bucket_tip_m);
  const std::array<double, 4> stick_fence = fence_distance(pose.stick_end_m);
  std::array<Wall, kWalls> walls;
  for (std::size_t k = 0; k < 4; ++k) {
    // Tip: the workspace box, or the e-fence where it is nearer (each with its own band).
    const double d = box[k];
    const double band = s.workspace_band_m;
    std::uint32_t bit = bits[k];
    double allowed =
        d >= band ? std::numeric_limits<double>::infinity() : band_cap(s.approach_speed_m_s, d, band);
    walls[k].g = normal[k].transpose() * jt;
    if (e.enabled) {
      const double fence = fence_allowed(s, tip_fence[k], -walls[k].g.dot(omega_estimated));
      if (fence < allowed) {
        allowed = fence;
        bit |= limit_bit::kEfence;
      }
    }
    walls[k].allowed = allowed;
    walls[k].bit = bit;
    walls[k].beyond = e.enabled && tip_fence[k] <= 0.0;  // the e-fence only: the box keeps its rule
    // Stick end: the e-fence only.
    Wall& w2 = walls[k + 4];
    w2.g = normal[k].transpose() * js;
    w2.allowed = e.enabled ? fence_allowed(s, stick_fence[k], -w2.g.dot(omega_estimated))
                           : std::numeric_limits<double>::infinity();
    w2.bit = bits[k] | limit_bit::kEfence | limit_bit::kStickEnd;
    w2.beyond = e.enabled && stick_fence[k] <= 0.0;
  }
  return walls;
}

// Step 3's fast path: wall by wall, slowing only the joints that carry the point in.
void slow_towards_walls(const std::array<Wall, kWalls>& walls, Eigen::Vector3d& w,
                        std::uint32_t& active) noexcept {
  // Each correction only slows joints (never reverses one), so joint limits stay met; a
  // correction for one wall may slow a joint that kept another wall satisfied, hence passes.
  for (int pass = 0; pass < kWallPasses; ++pass) {
    bool changed = false;
    for (const Wall& wall : walls) {
      if (wall.beyond) {
        // At or beyond the wall a net motion away is not enough: the joints do not follow their
        // demands in the exact ratio (valves, load), so a joint carrying the point in would drag
        // it further across. Each such joint stops.
        for (int j = 0; j < 3; ++j) {
          if (wall.g[j] * w[j] < 0.0) {
            w[j] = 0.0;
            active |= wall.bit;
            changed = true;
          }
        }
        continue;
      }
      if (!violated(wall, w)) continue;
      double good = 0.0;  // approach contributions away from the wall (>= 0)
      double bad = 0.0;   // contributions into it (< 0)
      for (int j = 0; j < 3; ++j) {
        const double c = wall.g[j] * w[j];
        (c > 0.0 ? good : bad) += c;
      }
      // good + f * bad = -allowed  ->  f = (allowed + good) / -bad, in [0, 1) when violated.
      const double f = std::clamp((wall.allowed + good) / -bad, 0.0, 1.0);
      for (int j = 0; j < 3; ++j) {
        if (wall.g[j] * w[j] < 0.0) w[j] *= f;
      }
      active |= wall.bit;
      changed = true;
    }
    if (!changed) break;
  }
}

}  // namespace

LimitResult limit_joint_velocity(const core::ArmParameters& arm, const LimitSettings& s,
                                 const core::JointVector& theta, const Eigen::Vector3d& omega_desired,
                                 const Eigen::Vector3d& omega_estimated) noexcept {
  LimitResult r;
  if (!theta.allFinite() || !omega_desired.allFinite() || !omega_estimated.allFinite()) {
    r.active = limit_bit::kInvalidInput;
    return r;  // omega zero
  }
  Eigen::Vector3d w = omega_desired;
  limit_speed(s, w, r.active);                           // 1. speed
  limit_joints(s, theta, omega_estimated, w, r.active);  // 2. soft joint limits

  // 3. Workspace walls on the bucket tip, and the site e-fence on the tip and the stick end.
  if (s.workspace_enabled) {
    const core::ArmPose pose = core::forward_kinematics(arm, theta);
    if (s.efence.enabled || box_near(s, pose)) {
      const std::array<Wall, kWalls> walls = workspace_walls(arm, s, theta, pose, omega_estimated);
      slow_towards_walls(walls, w, r.active);
      // Alternating corrections converge only geometrically when a joint helps one wall and hurts
      // the other. Then solve the problem exactly instead: per-joint factors s in [0, 1]^3 on the
      // current command, every wall's approach within its cap, keeping the most joint speed
      // (max sum |w_j| s_j). It is a linear programme in three variables whose feasible set holds
      // s = 0, so its optimum lies on a vertex: enumerate them.
      if (!feasible_all(walls, w)) {
        r.active |= limit_bit::kConflict;
        w = best_vertex(walls, w);
      }
    }
  }
  r.omega = w;
  return r;
}

}  // namespace exc::control
