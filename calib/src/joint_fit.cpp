#include "exc/calib/joint_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <sstream>

namespace exc::calib {
namespace {

constexpr std::array<const char*, 3> kJoint{"boom", "stick", "bucket"};

// One constant-duty run of one joint (the others at zero duty).
struct Run {
  double duty = 0.0;
  std::size_t begin = 0, end = 0;  // sample indices [begin, end)
  bool moving = false;
  std::vector<std::size_t> fit, held;  // cleaned samples, split into fit and held-out
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// v_n(p) = 1 + sum_k a_k (p^k - p_ref^k), as ascending coefficients.
core::Polynomial vn_fit(const std::vector<std::pair<double, double>>& pts, double p_ref, int degree) {
  Eigen::MatrixXd a(static_cast<Eigen::Index>(pts.size()), degree);
  Eigen::VectorXd b(static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (int k = 1; k <= degree; ++k) {
      a(static_cast<Eigen::Index>(i), k - 1) = std::pow(pts[i].first, k) - std::pow(p_ref, k);
    }
    b(static_cast<Eigen::Index>(i)) = pts[i].second - 1.0;
  }
  const Eigen::VectorXd coef = a.colPivHouseholderQr().solve(b);
  core::Polynomial p;
  p.degree = degree;
  p.c[0] = 1.0;
  for (int k = 1; k <= degree; ++k) {
    p.c[static_cast<std::size_t>(k)] = coef(k - 1);
    p.c[0] -= coef(k - 1) * std::pow(p_ref, k);
  }
  return p;
}

bool nondecreasing(const core::Polynomial& p, double from, double to) {
  double prev = p(from);
  for (int k = 1; k <= 200; ++k) {
    const double v = p(from + (to - from) * k / 200.0);
    if (v < prev - 1e-12) return false;
    prev = v;
  }
  return true;
}

// Root of v_n in [lo, hi] (bisection), or the nearer end when v_n does not change sign there.
double deadzone_from(const core::Polynomial& p, double lo, double hi) {
  if (p(lo) >= 0.0) return lo;
  if (p(hi) <= 0.0) return hi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (p(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// omega from theta: the slope of a least-squares line through theta(t) over the samples of the
// run within half_window_s of sample k (NaN when the window does not fit inside the run). Over a
// constant-duty run the speed changes slowly with theta, so a line over a few tenths of a second
// is unbiased, and it averages the inclinometers' noise far better than the estimator's 6-sample
// slope; it also keeps the fit independent of the daemon's velocity estimate (the Kalman filter's
// omega leans on the very joint model that is being fitted).
double slope_at(const std::vector<SweepSample>& s, std::size_t j, std::size_t begin, std::size_t end,
                std::size_t k, double half_window_s) {
  const double tk = s[k].t_s;
  if (tk - s[begin].t_s < half_window_s || s[end - 1].t_s - tk < half_window_s) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::size_t a = k, b = k;
  while (a > begin && tk - s[a - 1].t_s <= half_window_s) --a;
  while (b + 1 < end && s[b + 1].t_s - tk <= half_window_s) ++b;
  double st = 0, sy = 0, stt = 0, sty = 0;
  const auto n = static_cast<double>(b - a + 1);
  for (std::size_t i = a; i <= b; ++i) {
    const double t = s[i].t_s - tk, y = s[i].theta_rad[j];
    st += t;
    sy += y;
    stt += t * t;
    sty += t * y;
  }
  const double den = n * stt - st * st;
  return n >= 3 && den > 0 ? (n * sty - st * sy) / den : std::numeric_limits<double>::quiet_NaN();
}

// Runs: maximal stretches of one non-zero duty on joint j with the other joints at zero, and the
// range of theta they covered (th_min, th_max).
std::vector<Run> constant_duty_runs(const std::vector<SweepSample>& s, std::size_t j, double& th_min,
                                    double& th_max) {
  std::vector<Run> runs;
  th_min = std::numeric_limits<double>::infinity();
  th_max = -th_min;
  for (std::size_t i = 0; i < s.size();) {
    const double p = s[i].duty[j];
    const bool alone = s[i].duty[(j + 1) % 3] == 0.0 && s[i].duty[(j + 2) % 3] == 0.0;
    if (p == 0.0 || !alone) {
      ++i;
      continue;
    }
    Run r;
    r.duty = p;
    r.begin = i;
    while (i < s.size() && s[i].duty[j] == p && s[i].duty[(j + 1) % 3] == 0.0 &&
           s[i].duty[(j + 2) % 3] == 0.0)
      ++i;
    r.end = i;
    for (std::size_t k = r.begin; k < r.end; ++k) {
      th_min = std::min(th_min, s[k].theta_rad[j]);
      th_max = std::max(th_max, s[k].theta_rad[j]);
    }
    runs.push_back(std::move(r));
  }
  return runs;
}

// The velocity of each sample of the runs: from theta (slope_at), or the data's own omega. NaN
// outside the runs.
std::vector<double> run_velocities(const std::vector<SweepSample>& s, std::size_t j,
                                   const std::vector<Run>& runs, const JointFitOptions& o) {
  std::vector<double> w(s.size(), std::numeric_limits<double>::quiet_NaN());
  for (const Run& r : runs) {
    for (std::size_t k = r.begin; k < r.end; ++k) {
      w[k] = o.velocity_window_s > 0 ? slope_at(s, j, r.begin, r.end, k, 0.5 * o.velocity_window_s)
                                     : s[k].omega_rad_s[j];
    }
  }
  return w;
}

// Cleaning and the held-out split of one run. A run is used up to its first anomaly: a stall (the
// joint still for stall_s while driven: an end stop, an obstruction, or a duty inside the dead
// zone from the start), a jump of theta or a gap in the samples (a sensor glitch, an estimate that
// was invalid); before a stall the last end_margin_rad of travel are dropped too (the end stop's
// cushion), before a jump the velocity window that straddles it. Fills r.fit, r.held, r.moving
// and the joint's seconds of motion and of runs.
void clean_run(const std::vector<SweepSample>& s, std::size_t j, const std::vector<double>& w,
               const JointFitOptions& o, Run& r, JointFit& jf) {
  const double hw = o.velocity_window_s > 0 ? 0.5 * o.velocity_window_s : 0.0;
  const double t0 = s[r.begin].t_s;
  std::size_t use_end = r.end;
  double stall_theta = std::numeric_limits<double>::quiet_NaN();
  std::size_t still_from = r.end;
  for (std::size_t k = r.begin + 1; k < r.end; ++k) {
    const double dt = s[k].t_s - s[k - 1].t_s;
    if (std::abs(s[k].theta_rad[j] - s[k - 1].theta_rad[j]) > o.jump_rad || dt > o.gap_s) {
      use_end = k;
      while (use_end > r.begin && s[k].t_s - s[use_end - 1].t_s <= hw + 1e-9) --use_end;
      break;
    }
    if (s[k].t_s - t0 < o.transient_s + hw || !std::isfinite(w[k])) continue;
    if (std::abs(w[k]) < o.still_rad_s) {
      if (still_from == r.end) still_from = k;
      if (s[k].t_s - s[still_from].t_s >= o.stall_s) {
        // The slope first reads still about half a window after the joint stopped; every
        // window reaching past the stop is biased, so the run ends a whole window earlier.
        use_end = still_from;
        while (use_end > r.begin && s[still_from].t_s - s[use_end - 1].t_s <= 2 * hw + 1e-9) --use_end;
        stall_theta = s[still_from].theta_rad[j];
        break;
      }
    } else {
      still_from = r.end;
    }
  }
  std::vector<double> speeds;
  for (std::size_t k = r.begin; k < use_end; ++k) {
    const double t = s[k].t_s - t0;
    const double th = s[k].theta_rad[j];
    // The transient, and a velocity window reaching into it.
    if (t < o.transient_s + hw || !std::isfinite(w[k])) continue;
    if (std::isfinite(stall_theta) && std::abs(th - stall_theta) < o.end_margin_rad) continue;  // cushion
    speeds.push_back(w[k]);
    const auto block = static_cast<long>(std::floor(t / o.holdout_block_s));
    (block % o.holdout_every == o.holdout_every - 1 ? r.held : r.fit).push_back(k);
  }
  const double med = median(speeds);
  r.moving = !speeds.empty() && med * r.duty > 0.0 && std::abs(med) >= o.still_rad_s;
  if (!r.moving) {
    r.fit.clear();
    r.held.clear();
  }
  if (r.moving) jf.seconds_of_motion += s[use_end - 1].t_s - t0;
  jf.seconds_of_runs += s[r.end - 1].t_s - t0;
}

// Stage 1 of one direction: omega_m(theta) through the p_ref samples (x, y), its degree by 5-fold
// cross-validation over the folds, then lowered until omega_m keeps the direction's sign over
// [lo, hi] (the machine file's rule). Fills the degree, the held-out RMS and the plotted samples.
core::Polynomial fit_omega_m(const std::vector<double>& x, const std::vector<double>& y,
                             const std::vector<int>& fold, double lo, double hi, double sign,
                             const JointFitOptions& o, DirectionFit& df) {
  std::vector<double> cv(static_cast<std::size_t>(o.max_degree_omega + 1),
                         std::numeric_limits<double>::infinity());
  for (int d = 0; d <= o.max_degree_omega; ++d) {
    double ss = 0.0;
    std::size_t n = 0;
    for (int f = 0; f < 5; ++f) {
      std::vector<double> xt, yt;
      for (std::size_t i = 0; i < x.size(); ++i)
        if (fold[i] != f) {
          xt.push_back(x[i]);
          yt.push_back(y[i]);
        }
      if (xt.size() < static_cast<std::size_t>(3 * (d + 1))) continue;
      const core::Polynomial p = fit_polynomial(xt, yt, d);
      for (std::size_t i = 0; i < x.size(); ++i)
        if (fold[i] == f) {
          ss += (p(x[i]) - y[i]) * (p(x[i]) - y[i]);
          ++n;
        }
    }
    if (n > 0) cv[static_cast<std::size_t>(d)] = std::sqrt(ss / static_cast<double>(n));
  }
  const double best_cv = *std::min_element(cv.begin(), cv.end());
  int deg = 0;
  while (cv[static_cast<std::size_t>(deg)] > best_cv * 1.02) ++deg;
  core::Polynomial pm = fit_polynomial(x, y, deg);
  while (deg > 0) {
    bool sign_ok = true;
    for (int k = 0; k <= 64; ++k) sign_ok = sign_ok && pm(lo + (hi - lo) * k / 64.0) * sign > 0.0;
    if (sign_ok) break;
    pm = fit_polynomial(x, y, --deg);
  }
  df.omega_degree = deg;
  df.omega_holdout_rms = cv[static_cast<std::size_t>(deg)];
  for (std::size_t i = 0; i < x.size(); i += std::max<std::size_t>(1, x.size() / 1500))
    df.stage1.emplace_back(x[i], y[i]);
  return pm;
}

// Stage 2's fit of one direction: v_n through df.levels, its degree by leave-one-level-out among
// the fits that are monotone above their dead zone (which lies between the largest still level
// below the smallest moving one and that moving one). Fills the degree and the dead zone.
core::Polynomial fit_vn(const JointFitOptions& o, double max_still, double min_moving, DirectionFit& df) {
  double best_err = std::numeric_limits<double>::infinity();
  std::vector<double> errs(static_cast<std::size_t>(o.max_degree_vn + 1),
                           std::numeric_limits<double>::infinity());
  for (int d = 1; d <= o.max_degree_vn; ++d) {
    if (df.levels.size() < static_cast<std::size_t>(d + 2)) break;
    double ss = 0.0;
    for (std::size_t leave = 0; leave < df.levels.size(); ++leave) {
      std::vector<std::pair<double, double>> pts;
      for (std::size_t i = 0; i < df.levels.size(); ++i)
        if (i != leave) pts.push_back(df.levels[i]);
      const core::Polynomial p = vn_fit(pts, o.p_ref, d);
      const double e = p(df.levels[leave].first) - df.levels[leave].second;
      ss += e * e;
    }
    const core::Polynomial p = vn_fit(df.levels, o.p_ref, d);
    const double dz = deadzone_from(p, max_still, min_moving);
    if (!nondecreasing(p, dz, 1.0) || !(dz < o.p_ref)) continue;
    errs[static_cast<std::size_t>(d)] = std::sqrt(ss / static_cast<double>(df.levels.size()));
  }
  for (int d = 1; d <= o.max_degree_vn; ++d) best_err = std::min(best_err, errs[static_cast<std::size_t>(d)]);
  int vdeg = 1;
  while (vdeg < o.max_degree_vn && errs[static_cast<std::size_t>(vdeg)] > best_err * 1.02) ++vdeg;
  const core::Polynomial best_vn = vn_fit(df.levels, o.p_ref, vdeg);
  df.vn_degree = vdeg;
  df.deadzone = deadzone_from(best_vn, max_still, min_moving);
  return best_vn;
}

// The two stages of Eq. (9)-(10) for one direction (dir 0 positive, 1 negative) of joint j:
// omega_m from the p_ref runs, then one v per run (the median of omega / omega_m(theta)) and v_n
// through them. Narrows [valid_lo, valid_hi] to the range the p_ref runs covered. False, with a
// warning, if the data cannot support the fit (the machine file's model is then kept).
bool fit_direction(const std::vector<SweepSample>& s, std::size_t j, const std::vector<Run>& runs,
                   const std::vector<double>& w, const JointFitOptions& o, int dir, JointFit& jf,
                   JointFitResult& res, double& valid_lo, double& valid_hi) {
  const double sign = dir == 0 ? 1.0 : -1.0;
  DirectionFit& df = jf.direction[static_cast<std::size_t>(dir)];
  std::vector<double> x, y;
  std::vector<int> fold;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Run& r : runs) {
    if (!r.moving || std::abs(std::abs(r.duty) - o.p_ref) > 1e-9 || r.duty * sign < 0) continue;
    for (std::size_t k : r.fit) {
      x.push_back(s[k].theta_rad[j]);
      y.push_back(w[k]);
      fold.push_back(static_cast<int>(std::floor((s[k].t_s - s[r.begin].t_s) / o.holdout_block_s)) % 5);
      lo = std::min(lo, x.back());
      hi = std::max(hi, x.back());
    }
  }
  if (x.size() < 20 || hi - lo < 0.1) {
    res.warnings.push_back(std::string(kJoint[j]) + (dir == 0 ? " positive" : " negative") +
                           ": too little motion at p_ref = " + std::to_string(o.p_ref) +
                           " (need a run through the joint's range); the machine file's model is kept");
    return false;
  }
  valid_lo = std::max(valid_lo, lo);
  valid_hi = std::min(valid_hi, hi);
  const core::Polynomial pm = fit_omega_m(x, y, fold, lo, hi, sign, o, df);
  jf.samples_used += static_cast<int>(x.size());
  // Stage 2: one v per run, the median of omega / omega_m(theta).
  df.levels.clear();
  double min_moving = 1.0;
  for (const Run& r : runs) {
    if (r.duty * sign < 0) continue;
    const double ap = std::abs(r.duty);
    if (!r.moving) {
      df.still_levels.push_back(ap);
      continue;
    }
    std::vector<double> v;
    for (std::size_t k : r.fit) v.push_back(w[k] / pm(s[k].theta_rad[j]));
    if (v.size() < 5) continue;
    df.levels.emplace_back(ap, median(v));
    min_moving = std::min(min_moving, ap);
    if (std::abs(ap - o.p_ref) > 1e-9) jf.samples_used += static_cast<int>(v.size());
  }
  double max_still = 0.0;
  for (double p : df.still_levels)
    if (p < min_moving) max_still = std::max(max_still, p);
  std::sort(df.levels.begin(), df.levels.end());
  if (df.levels.size() < 3) {
    res.warnings.push_back(std::string(kJoint[j]) + (dir == 0 ? " positive" : " negative") +
                           ": fewer than 3 moving duty levels; the machine file's model is kept");
    return false;
  }
  const core::Polynomial best_vn = fit_vn(o, max_still, min_moving, df);
  df.fitted = true;
  core::JointDirectionModel& m = dir == 0 ? jf.model.positive : jf.model.negative;
  m.omega_m = pm;
  m.v_n = best_vn;
  m.deadzone = df.deadzone;
  return true;
}

// Held-out samples of a fitted joint: Eq. (10) at the measured theta and omega against the duty
// applied. Fills the joint's error statistics and returns the errors.
std::vector<double> score_holdout(const std::vector<SweepSample>& s, std::size_t j,
                                  const std::vector<Run>& runs, const std::vector<double>& w, JointFit& jf) {
  std::vector<double> errors;
  for (const Run& r : runs) {
    if (!r.moving) continue;
    for (std::size_t k : r.held) {
      const double th = s[k].theta_rad[j];
      if (th < jf.model.theta_min_rad || th > jf.model.theta_max_rad) continue;
      const double pf = jf.model.feedforward_duty(th, w[k]);
      errors.push_back(std::abs(pf - r.duty));
      if (errors.size() % 4 == 0) jf.holdout.push_back({r.duty, pf, th});
    }
  }
  jf.holdout_samples = static_cast<int>(errors.size());
  jf.pwm_error_p95 = percentile(errors, 0.95);
  jf.pwm_error_mean = errors.empty() ? 0.0
                                     : std::accumulate(errors.begin(), errors.end(), 0.0) /
                                           static_cast<double>(errors.size());
  return errors;
}

// Joint j from the sweep data: its runs, their cleaning, both directions, the held-out score.
// Leaves the machine file's model (jf.fitted false, a warning) where the data does not support a
// fit. Appends the held-out errors to all_errors.
void fit_one_joint(const SweepData& data, const core::MachineConfig& machine, const JointFitOptions& o,
                   std::size_t j, JointFitResult& res, std::vector<double>& all_errors) {
  const auto& s = data.samples;
  JointFit& jf = res.joints[j];
  jf.model = machine.joint_model[j];
  double th_min = 0.0, th_max = 0.0;
  std::vector<Run> runs = constant_duty_runs(s, j, th_min, th_max);
  if (runs.empty()) {
    res.warnings.push_back(std::string(kJoint[j]) +
                           ": no constant-duty runs; the machine file's model is kept");
    return;
  }
  const std::vector<double> w = run_velocities(s, j, runs, o);
  for (Run& r : runs) clean_run(s, j, w, o, r, jf);
  double valid_lo = th_min, valid_hi = th_max;
  for (int dir = 0; dir < 2; ++dir) {
    if (!fit_direction(s, j, runs, w, o, dir, jf, res, valid_lo, valid_hi)) {
      jf.model = machine.joint_model[j];
      return;
    }
  }
  jf.fitted = true;
  jf.model.p_ref = o.p_ref;
  jf.model.theta_min_rad = valid_lo;
  jf.model.theta_max_rad = valid_hi;
  const std::vector<double> errors = score_holdout(s, j, runs, w, jf);
  all_errors.insert(all_errors.end(), errors.begin(), errors.end());
}

// Each fitted joint whose held-out p95 PWM error misses the goal: named in goals_missed and warned.
void record_missed_goals(const JointFitOptions& o, JointFitResult& res) {
  for (std::size_t j = 0; j < 3; ++j) {
    const JointFit& f = res.joints[j];
    if (!f.fitted || !(f.pwm_error_p95 > o.pwm_error_goal)) continue;
    std::ostringstream m;
    m << kJoint[j] << " pwm_error_p95 " << std::setprecision(2) << f.pwm_error_p95 << " above the goal "
      << o.pwm_error_goal;
    res.goals_missed.push_back(m.str());
    res.warnings.push_back(m.str() + " (goal missed: more sweep data, or finer levels near the dead zone)");
  }
}

}  // namespace

core::Polynomial fit_polynomial(const std::vector<double>& x, const std::vector<double>& y, int degree) {
  Eigen::MatrixXd a(static_cast<Eigen::Index>(x.size()), degree + 1);
  Eigen::VectorXd b(static_cast<Eigen::Index>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    double xp = 1.0;
    for (int k = 0; k <= degree; ++k) {
      a(static_cast<Eigen::Index>(i), k) = xp;
      xp *= x[i];
    }
    b(static_cast<Eigen::Index>(i)) = y[i];
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  core::Polynomial p;
  p.degree = degree;
  for (int k = 0; k <= degree; ++k) p.c[static_cast<std::size_t>(k)] = c(k);
  return p;
}

JointFitResult fit_joints(const SweepData& data, const core::MachineConfig& machine,
                          const JointFitOptions& o) {
  JointFitResult res;
  std::vector<double> all_errors;
  for (std::size_t j = 0; j < 3; ++j) fit_one_joint(data, machine, o, j, res, all_errors);
  if (std::none_of(res.joints.begin(), res.joints.end(), [](const JointFit& f) { return f.fitted; })) {
    throw DataError(
        data.label, data.lines.empty() ? 0 : data.lines.back(), 0,
        "no joint could be fitted: each needs constant-duty runs in both directions, one at p_ref through "
        "its range and >= 3 moving duty levels (calib/README.md)");
  }
  res.pwm_error_p95 = percentile(all_errors, 0.95);
  record_missed_goals(o, res);
  // The machine file's rules (v_n(p_ref) = 1, monotone v_n, the sign of omega_m) must accept it.
  core::MachineConfig check = machine;
  for (std::size_t j = 0; j < 3; ++j) check.joint_model[j] = res.joints[j].model;
  try {
    core::validate_machine_config(check);
  } catch (const core::ConfigError& e) {
    throw DataError(data.label, 0, 0, std::string("the fitted joint model is refused: ") + e.what());
  }
  return res;
}

core::MachineConfig apply_joint_fit(const core::MachineConfig& machine, const JointFitResult& r,
                                    const std::string& data_sha256_hex, const std::string& date) {
  core::MachineConfig out = machine;
  for (std::size_t j = 0; j < 3; ++j) out.joint_model[j] = r.joints[j].model;
  note_calibration(out, "joint model fitted", date);
  write_joint_provenance(out, joint_model_provenance(r, data_sha256_hex, date));
  return out;
}

JointModelProvenance joint_model_provenance(const JointFitResult& r, const std::string& data_sha256_hex,
                                            const std::string& date) {
  JointModelProvenance p;
  p.date = date;
  p.data_digest = "sha256:" + data_sha256_hex;
  p.pwm_error_p95 = r.pwm_error_p95;
  for (const std::string& g : r.goals_missed) p.note += (p.note.empty() ? "goal missed: " : "; ") + g;
  for (std::size_t j = 0; j < 3; ++j) {
    const JointFit& f = r.joints[j];
    JointModelProvenance::Joint& q = p.joints[j];
    q.fitted = f.fitted;
    q.pwm_error_p95 = f.pwm_error_p95;
    q.holdout_samples = f.holdout_samples;
    q.seconds_of_motion = f.seconds_of_motion;
    q.seconds_of_runs = f.seconds_of_runs;
    for (std::size_t d = 0; d < 2; ++d) {
      q.omega_degree[d] = f.direction[d].omega_degree;
      q.vn_degree[d] = f.direction[d].vn_degree;
      q.deadzone[d] = f.direction[d].deadzone;
    }
  }
  return p;
}

void write_joint_provenance(core::MachineConfig& m, const JointModelProvenance& p) {
  m.provenance.date = p.date;
  m.provenance.source = p.source;
  m.provenance.input_digest = p.data_digest;
  // residual_rms_m is the arm calibration's [m] and stays. The joint model's own record
  // (provenance.joint_model): a later arm calibration keeps it.
  m.provenance.joint_model.date = p.date;
  m.provenance.joint_model.source = p.source;
  m.provenance.joint_model.input_digest = p.data_digest;
  m.provenance.joint_model.statistic = p.pwm_error_p95;
  m.provenance.joint_model.note = p.note;
  for (std::size_t k = 0; k < 3; ++k)
    m.provenance.joint_model.seconds_of_motion_s[k] = p.joints[k].seconds_of_motion;
}

nlohmann::json to_json(const JointModelProvenance& p) {
  nlohmann::json j;
  j["date"] = p.date;
  j["source"] = p.source;
  j["data_digest"] = p.data_digest;
  j["pwm_error_p95"] = p.pwm_error_p95;
  j["note"] = p.note;
  for (std::size_t k = 0; k < 3; ++k) {
    const JointModelProvenance::Joint& q = p.joints[k];
    nlohmann::json e;
    e["fitted"] = q.fitted;
    e["pwm_error_p95"] = q.pwm_error_p95;
    e["holdout_samples"] = q.holdout_samples;
    e["seconds_of_motion"] = q.seconds_of_motion;
    e["seconds_of_runs"] = q.seconds_of_runs;
    e["omega_m_degree"] = {q.omega_degree[0], q.omega_degree[1]};
    e["v_n_degree"] = {q.vn_degree[0], q.vn_degree[1]};
    e["deadzone"] = {q.deadzone[0], q.deadzone[1]};
    j["joints"][kJoint[k]] = e;
  }
  return j;
}

std::string format_joint_report(const JointFitResult& r) {
  std::ostringstream o;
  o << std::fixed;
  o << "exc-fit-joints: pwm_error_p95 " << std::setprecision(4) << r.pwm_error_p95 << " (held-out samples)\n";
  o << "  joint   dir  omega_m deg  cv rms [rad/s]  v_n deg  deadzone  levels  seconds  pwm p95\n";
  for (std::size_t j = 0; j < 3; ++j) {
    const JointFit& f = r.joints[j];
    if (!f.fitted) {
      o << "  " << std::left << std::setw(7) << kJoint[j] << std::right
        << " (not fitted: machine file kept)\n";
      continue;
    }
    for (int d = 0; d < 2; ++d) {
      const DirectionFit& df = f.direction[static_cast<std::size_t>(d)];
      o << "  " << std::left << std::setw(7) << (d == 0 ? kJoint[j] : "") << std::right << std::setw(4)
        << (d == 0 ? "+" : "-") << std::setw(12) << df.omega_degree << std::setw(16) << std::setprecision(4)
        << df.omega_holdout_rms << std::setw(9) << df.vn_degree << std::setw(10) << std::setprecision(3)
        << df.deadzone << std::setw(8) << df.levels.size();
      if (d == 0) {
        o << std::setw(9) << std::setprecision(1) << f.seconds_of_motion << std::setw(9)
          << std::setprecision(4) << f.pwm_error_p95;
      }
      o << "\n";
    }
  }
  for (const std::string& w : r.warnings) o << "  warning: " << w << "\n";
  return o.str();
}

}  // namespace exc::calib
