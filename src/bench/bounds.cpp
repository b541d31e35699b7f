// Lower bounds on the headline figures (bounds.hpp; the derivations: docs/CONTROL.md "Bounds").
#include "bounds.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace exc::bench {
namespace {

constexpr int kPostures = 64;  // theta samples over the soft limits for the fastest posture

// Speed [rad/s, signed like x] of a spool opening x in [-1, 1] (x > 0: the positive side).
double speed_of(const JointBound& jb, double x) {
  const ValveBound& v = x >= 0.0 ? jb.positive : jb.negative;
  const double a = std::min(std::abs(x), 1.0) * 64.0;
  const auto i = static_cast<std::size_t>(std::min(a, 63.0));
  const double f = a - static_cast<double>(i);
  const double s = v.shape[i] + f * (v.shape[i + 1] - v.shape[i]);
  return (x >= 0.0 ? 1.0 : -1.0) * v.max_speed_rad_s * s;
}

// The opening whose speed is w (bisection on the monotone shape); +-1 beyond the valve's reach.
double opening_for(const JointBound& jb, double w) {
  if (w == 0.0) return 0.0;
  const double sign = w > 0.0 ? 1.0 : -1.0;
  if (std::abs(w) >= std::abs(speed_of(jb, sign))) return sign;
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::abs(speed_of(jb, sign * mid)) < std::abs(w) ? lo : hi) = mid;
  }
  return sign * 0.5 * (lo + hi);
}

ValveBound valve_bound(const core::MachineConfig& m, int joint, double sign, double sensing_s) {
  const auto j = static_cast<std::size_t>(joint);
  const core::JointModel& jm = m.joint_model[j];
  const core::ValveDirectionTiming& t =
      sign > 0 ? m.velocity_estimate.valve[j].positive : m.velocity_estimate.valve[j].negative;
  ValveBound v;
  v.observed_delay_s = std::max(t.dead_time_s, 0.0);
  v.control_delay_s = std::max(t.dead_time_s - sensing_s, 0.0);
  v.lag_s = std::max(t.lag_s, 1e-4);
  const double lo = m.limits.joints.lower[joint], hi = m.limits.joints.upper[joint];
  // The fastest posture: the one the bound may assume (a slower one would only raise it).
  double theta_fast = lo;
  for (int k = 0; k <= kPostures; ++k) {
    const double th = lo + (hi - lo) * k / kPostures;
    const double w = std::abs(jm.velocity(th, sign));
    if (std::isfinite(w) && w > v.max_speed_rad_s) {
      v.max_speed_rad_s = w;
      theta_fast = th;
    }
  }
  const double dz = sign > 0 ? jm.positive.deadzone : jm.negative.deadzone;
  double running = 0.0;  // the shape is made monotone upwards: a faster valve, a lower bound
  for (std::size_t i = 0; i < v.shape.size(); ++i) {
    const double p = dz + (1.0 - dz) * static_cast<double>(i) / 64.0;
    const double w = std::abs(jm.velocity(theta_fast, sign * p));
    if (std::isfinite(w) && v.max_speed_rad_s > 0.0) running = std::max(running, w / v.max_speed_rad_s);
    v.shape[i] = std::min(running, 1.0);
  }
  v.shape.back() = 1.0;
  const double edge = std::clamp(dz + 0.5 * std::max(t.deadzone_span, 0.0), 0.0, 1.0);
  const double we = std::abs(jm.velocity(theta_fast, sign * edge));
  v.edge_speed_rad_s = std::isfinite(we) ? we : 0.0;
  return v;
}

double min_control_delay(const core::MachineConfig& m) {
  if (!valve_timing_identified(m)) return std::numeric_limits<double>::quiet_NaN();
  double d = std::numeric_limits<double>::infinity();
  for (int j = 0; j < 3; ++j) {
    const JointBound jb = joint_bound(m, j);
    d = std::min({d, jb.positive.control_delay_s, jb.negative.control_delay_s});
  }
  return d;
}

}  // namespace

std::string fmt_bound(double v) {
  if (!std::isfinite(v)) return "none";
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(v) >= 1e-3 || v == 0.0 ? "%.4f" : "%.1e", v);
  return buf;
}

std::string fmt_ratio(double figure, double bound) {
  if (!std::isfinite(figure) || !std::isfinite(bound) || !(bound > 0.0)) return "n/a";
  const double q = figure / bound;
  char buf[32];
  std::snprintf(buf, sizeof buf, q < 10.0 ? "%.1f" : "%.0f", q);
  return buf;
}

double sensing_share_s(const core::MachineConfig& m) {
  double period = 0.0;
  for (const core::SensorMapping& s : m.sensors.sensor) period = std::max(period, s.period_s);
  return 2.0 * period + m.plc.command_period_s;
}

bool valve_timing_identified(const core::MachineConfig& m) {
  return !m.provenance.valves.source.empty() && m.provenance.valves.source != "nominal";
}

JointBound joint_bound(const core::MachineConfig& m, int joint) {
  const double sensing = sensing_share_s(m);
  return {valve_bound(m, joint, 1.0, sensing), valve_bound(m, joint, -1.0, sensing),
          valve_timing_identified(m)};
}

double velocity_tracking_bound(const std::vector<double>& demand, double period_s, const JointBound& jb,
                               bool predictable) {
  if (demand.empty() || !(period_s > 0.0) || !jb.identified) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = demand.size();
  double sum = 0.0;
  if (predictable) {
    // Only the start is unknown: the speed stays 0 until the first non-zero demand's frame has
    // passed the valve (the side it opens), exact from then on.
    std::size_t k0 = n;
    for (std::size_t k = 0; k < n && k0 == n; ++k)
      if (demand[k] != 0.0) k0 = k;
    const double delay =
        k0 < n && demand[k0] > 0.0 ? jb.positive.control_delay_s : jb.negative.control_delay_s;
    for (std::size_t k = k0; k < n; ++k) {
      if (static_cast<double>(k + 1) * period_s > static_cast<double>(k0) * period_s + delay + 1e-12) break;
      sum += std::abs(demand[k]);
    }
    return sum / static_cast<double>(n);
  }
  // Each change of the demand is answered by the side of the valve that is open before or after
  // it (both on a reversal): that side's control delay; the spool moves with the lag of the side
  // it is on (the shorter one while it crosses from one to the other).
  struct Change {
    double known_s;  // when the spool can first act on it
    double w;
  };
  std::vector<Change> changes;
  double before = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (demand[k] == before) continue;
    double d = std::numeric_limits<double>::infinity();
    for (const double side : {before, demand[k]}) {
      if (side > 0.0) d = std::min(d, jb.positive.control_delay_s);
      if (side < 0.0) d = std::min(d, jb.negative.control_delay_s);
    }
    changes.push_back({static_cast<double>(k) * period_s + d, demand[k]});
    before = demand[k];
  }
  const int sub = 20;
  const double h = period_s / sub;
  double x = 0.0;        // the spool's opening, signed
  double w_known = 0.0;  // the demand the spool acts on now
  std::size_t next = 0;  // the first change not yet known
  for (std::size_t k = 0; k < n; ++k) {
    for (int s = 0; s < sub; ++s) {
      const double t = (static_cast<double>(k) + (s + 0.5) / sub) * period_s;
      // The newest change already known (a later one known sooner supersedes an earlier one).
      for (std::size_t c = next; c < changes.size(); ++c)
        if (t >= changes[c].known_s) {
          w_known = changes[c].w;
          next = c + 1;
        }
      const double goal = opening_for(jb, w_known);
      const double lag = goal * x < 0.0 || (goal == 0.0 && x == 0.0)
                             ? std::min(jb.positive.lag_s, jb.negative.lag_s)
                             : ((goal != 0.0 ? goal : x) > 0.0 ? jb.positive.lag_s : jb.negative.lag_s);
      // Full rate towards the goal's opening, stopped on it.
      const double u = goal > x ? 1.0 : -1.0;
      const double moved = u + (x - u) * std::exp(-h / lag);
      x = (goal - x) * (goal - moved) <= 0.0 ? goal : moved;
    }
    sum += std::abs(speed_of(jb, x) - demand[k]);
  }
  return sum / static_cast<double>(n);
}

std::array<double, 3> tip_levers(const core::ArmParameters& arm, const core::JointVector& theta) {
  std::array<double, 3> out{};
  constexpr double kH = 1e-5;
  for (int j = 0; j < 3; ++j) {
    core::JointVector a = theta, b = theta;
    a[j] -= kH;
    b[j] += kH;
    out[static_cast<std::size_t>(j)] =
        (core::forward_kinematics(arm, b).bucket_tip_m - core::forward_kinematics(arm, a).bucket_tip_m)
            .norm() /
        (2.0 * kH);
  }
  return out;
}

double previewed_start_bound(const core::MachineConfig& m, const core::JointVector& theta,
                             const std::array<bool, 3>& moving) {
  if (!valve_timing_identified(m)) return std::numeric_limits<double>::quiet_NaN();
  const std::array<double, 3> lever = tip_levers(m.arm, theta);
  double out = 0.0;
  for (int j = 0; j < 3; ++j) {
    if (!moving[static_cast<std::size_t>(j)]) continue;
    const JointBound jb = joint_bound(m, j);
    const double per_dir = std::min(jb.positive.edge_speed_rad_s * jb.positive.observed_delay_s,
                                    jb.negative.edge_speed_rad_s * jb.negative.observed_delay_s);
    out = std::max(out, lever[static_cast<std::size_t>(j)] * per_dir);
  }
  return out;
}

double unannounced_corner_bound(const core::MachineConfig& m, double speed_m_s, int corners, double period_s,
                                int samples) {
  if (samples <= 0 || !(period_s > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  // The growth over the delay, integrated in time (speed * delay^2 / 2 a corner) and spread over
  // the run's samples: the loop's grid can fall either side of a delay shorter than its period.
  const double delay = min_control_delay(m);
  return corners * 0.5 * speed_m_s * delay * delay / (samples * period_s);
}

std::array<std::array<double, 2>, 3> joint_speed_limits(const core::MachineConfig& m) {
  std::array<std::array<double, 2>, 3> out{};
  for (int j = 0; j < 3; ++j) {
    const JointBound jb = joint_bound(m, j);
    const double limit = m.limits.max_speed_rad_s[j];
    out[static_cast<std::size_t>(j)] = {std::min(jb.positive.max_speed_rad_s, limit),
                                        std::min(jb.negative.max_speed_rad_s, limit)};
  }
  return out;
}

double stroke_time_bound(const std::vector<core::JointVector>& path,
                         const std::array<std::array<double, 2>, 3>& speed) {
  double t = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    double step = 0.0;
    for (int j = 0; j < 3; ++j) {
      const double d = path[i][j] - path[i - 1][j];
      const double v = speed[static_cast<std::size_t>(j)][d >= 0.0 ? 0 : 1];
      if (v > 0.0) step = std::max(step, std::abs(d) / v);
    }
    t += step;
  }
  return t;
}

}  // namespace exc::bench
