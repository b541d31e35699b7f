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
  const auto& s = data.samples;
  std::vector<double> all_errors;
  for (std::size_t j = 0; j < 3; ++j) {
    JointFit& jf = res.joints[j];
    jf.model = machine.joint_model[j];
    // Runs: maximal stretches of one non-zero duty on joint j with the other joints at zero.
    std::vector<Run> runs;
    double th_min = std::numeric_limits<double>::infinity(), th_max = -th_min;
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
    if (runs.empty()) {
      res.warnings.push_back(std::string(kJoint[j]) +
                             ": no constant-duty runs; the machine file's model is kept");
      continue;
    }
    // Cleaning and the held-out split.
    for (Run& r : runs) {
      const double t0 = s[r.begin].t_s;
      std::vector<double> speeds;
      for (std::size_t k = r.begin; k < r.end; ++k) {
        const double t = s[k].t_s - t0;
        const double th = s[k].theta_rad[j];
        if (t < o.transient_s) continue;                                                 // transient
        if (th < th_min + o.end_margin_rad || th > th_max - o.end_margin_rad) continue;  // end stops
        speeds.push_back(s[k].omega_rad_s[j]);
        const auto block = static_cast<long>(std::floor(t / o.holdout_block_s));
        (block % o.holdout_every == o.holdout_every - 1 ? r.held : r.fit).push_back(k);
      }
      const double med = median(speeds);
      r.moving = !speeds.empty() && med * r.duty > 0.0 && std::abs(med) >= o.still_rad_s;
      if (r.moving) jf.seconds_of_motion += s[r.end - 1].t_s - t0;
    }
    // Per direction.
    bool ok = true;
    std::array<core::Polynomial, 2> omega_m;
    double valid_lo = th_min + o.end_margin_rad, valid_hi = th_max - o.end_margin_rad;
    for (int dir = 0; dir < 2 && ok; ++dir) {
      const double sign = dir == 0 ? 1.0 : -1.0;
      DirectionFit& df = jf.direction[static_cast<std::size_t>(dir)];
      std::vector<double> x, y;
      std::vector<int> fold;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const Run& r : runs) {
        if (!r.moving || std::abs(std::abs(r.duty) - o.p_ref) > 1e-9 || r.duty * sign < 0) continue;
        for (std::size_t k : r.fit) {
          x.push_back(s[k].theta_rad[j]);
          y.push_back(s[k].omega_rad_s[j]);
          fold.push_back(static_cast<int>(std::floor((s[k].t_s - s[r.begin].t_s) / o.holdout_block_s)) % 5);
          lo = std::min(lo, x.back());
          hi = std::max(hi, x.back());
        }
      }
      if (x.size() < 20 || hi - lo < 0.1) {
        res.warnings.push_back(std::string(kJoint[j]) + (dir == 0 ? " positive" : " negative") +
                               ": too little motion at p_ref = " + std::to_string(o.p_ref) +
                               " (need a run through the joint's range); the machine file's model is kept");
        ok = false;
        break;
      }
      valid_lo = std::max(valid_lo, lo);
      valid_hi = std::min(valid_hi, hi);
      // Stage 1: degree by 5-fold cross-validation.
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
      // The sign of omega_m must hold over the valid range (machine file rule); lower the degree
      // until it does.
      core::Polynomial pm = fit_polynomial(x, y, deg);
      while (deg > 0) {
        bool sign_ok = true;
        for (int k = 0; k <= 64; ++k) sign_ok = sign_ok && pm(lo + (hi - lo) * k / 64.0) * sign > 0.0;
        if (sign_ok) break;
        pm = fit_polynomial(x, y, --deg);
      }
      omega_m[static_cast<std::size_t>(dir)] = pm;
      df.omega_degree = deg;
      df.omega_holdout_rms = cv[static_cast<std::size_t>(deg)];
      for (std::size_t i = 0; i < x.size(); i += std::max<std::size_t>(1, x.size() / 1500))
        df.stage1.emplace_back(x[i], y[i]);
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
        for (std::size_t k : r.fit) v.push_back(s[k].omega_rad_s[j] / pm(s[k].theta_rad[j]));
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
        ok = false;
        break;
      }
      // Degree by leave-one-level-out; monotone fits only.
      core::Polynomial best_vn;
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
      for (int d = 1; d <= o.max_degree_vn; ++d)
        best_err = std::min(best_err, errs[static_cast<std::size_t>(d)]);
      int vdeg = 1;
      while (vdeg < o.max_degree_vn && errs[static_cast<std::size_t>(vdeg)] > best_err * 1.02) ++vdeg;
      best_vn = vn_fit(df.levels, o.p_ref, vdeg);
      df.vn_degree = vdeg;
      df.deadzone = deadzone_from(best_vn, max_still, min_moving);
      df.fitted = true;
      core::JointDirectionModel& m = dir == 0 ? jf.model.positive : jf.model.negative;
      m.omega_m = pm;
      m.v_n = best_vn;
      m.deadzone = df.deadzone;
    }
    if (!ok) {
      jf.model = machine.joint_model[j];
      continue;
    }
    jf.fitted = true;
    jf.model.p_ref = o.p_ref;
    jf.model.theta_min_rad = valid_lo;
    jf.model.theta_max_rad = valid_hi;
    // Held-out samples: Eq. (10) at the measured theta and omega against the duty applied.
    std::vector<double> errors;
    for (const Run& r : runs) {
      if (!r.moving) continue;
      for (std::size_t k : r.held) {
        const double th = s[k].theta_rad[j];
        if (th < valid_lo || th > valid_hi) continue;
        const double pf = jf.model.feedforward_duty(th, s[k].omega_rad_s[j]);
        errors.push_back(std::abs(pf - r.duty));
        if (errors.size() % 4 == 0) jf.holdout.push_back({r.duty, pf, th});
      }
    }
    jf.holdout_samples = static_cast<int>(errors.size());
    jf.pwm_error_p95 = percentile(errors, 0.95);
    jf.pwm_error_mean = errors.empty() ? 0.0
                                       : std::accumulate(errors.begin(), errors.end(), 0.0) /
                                             static_cast<double>(errors.size());
    all_errors.insert(all_errors.end(), errors.begin(), errors.end());
  }
  if (std::none_of(res.joints.begin(), res.joints.end(), [](const JointFit& f) { return f.fitted; })) {
    throw DataError(
        data.label, data.lines.empty() ? 0 : data.lines.back(), 0,
        "no joint could be fitted: each needs constant-duty runs in both directions, one at p_ref through "
        "its range and >= 3 moving duty levels (calib/README.md)");
  }
  res.pwm_error_p95 = percentile(all_errors, 0.95);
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
  out.provenance.date = date;
  out.provenance.source = "exc-fit-joints";
  out.provenance.input_digest = "sha256:" + data_sha256_hex;
  // residual_rms_m is the arm calibration's [m]; the joint fit's statistics go to the report.
  out.provenance.joint_model = joint_model_provenance(r, data_sha256_hex, date);
  return out;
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
