#include "exc/calib/report.hpp"

#include "exc/core/file_output.hpp"
#include "exc/core/run_program.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <system_error>

#ifndef EXC_CALIB_PLOT_SCRIPT
#define EXC_CALIB_PLOT_SCRIPT ""
#endif
#ifndef EXC_CALIB_INSTALLED_PLOT_SCRIPT
#define EXC_CALIB_INSTALLED_PLOT_SCRIPT ""
#endif

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

double display(int i, double v) {
  return i >= 2 && i <= 4 ? v / kDeg : v;
}

}  // namespace

nlohmann::json to_json(const ArmCalibrationResult& r, const std::string& label, const std::string& sha) {
  nlohmann::json j;
  j["tool"] = "exc-calibrate-arm";
  j["data"] = label;
  j["data_sha256"] = sha;
  j["usable"] = r.usable;
  j["solver"] = r.solver_report;
  j["poses_used"] = r.poses_used;
  j["pairs_used"] = r.pairs_used;
  j["rms_residual_m"] = r.rms_m;
  j["rms_residual_inliers_m"] = r.rms_inliers_m;
  j["sigma_m"] = r.sigma_m;  // the residuals' sigma band in the plot
  j["starts"] = static_cast<int>(r.starts.size());
  j["starts_usable"] = r.starts_usable;
  j["starts_at_best"] = r.starts_at_best;
  for (int i = 0; i < kArmParams; ++i) {
    const auto k = static_cast<std::size_t>(i);
    nlohmann::json p;
    p["nominal"] = display(i, r.nominal[k]);
    p["value"] = display(i, r.value[k]);
    p["estimated"] = r.estimated[k];
    p["stddev"] = num(r.estimated[k] ? display(i, r.stddev[k]) : NAN);
    p["spread_of_starts"] = num(r.estimated[k] ? display(i, r.spread[k]) : NAN);
    p["goal"] = display(i, kArmParamGoal[k]);
    j["parameters"][kArmParamNames[k]] = p;
  }
  for (const StartRecord& s : r.starts) {
    nlohmann::json e;
    for (int i = 0; i < kArmParams; ++i) {
      e["initial"].push_back(display(i, s.initial[static_cast<std::size_t>(i)]));
      e["final"].push_back(display(i, s.final_value[static_cast<std::size_t>(i)]));
    }
    e["cost"] = s.cost;
    e["usable"] = s.usable;
    e["iterations"] = s.iterations;
    j["start_results"].push_back(e);
  }
  j["residuals"] = nlohmann::json::array();
  for (const PairResidual& p : r.residuals) {
    j["residuals"].push_back({{"line", p.line},
                              {"a", p.id_a},
                              {"b", p.id_b},
                              {"point", to_string(p.point)},
                              {"dx_m", p.residual_m.x()},
                              {"dz_m", p.residual_m.y()},
                              {"outlier", p.outlier}});
  }
  j["warnings"] = r.warnings;
  for (const LossSurface& s : r.surfaces) {
    nlohmann::json e;
    e["x_name"] = kArmParamNames[static_cast<std::size_t>(s.param_x)];
    e["y_name"] = kArmParamNames[static_cast<std::size_t>(s.param_y)];
    for (double v : s.x) e["x"].push_back(display(s.param_x, v));
    for (double v : s.y) e["y"].push_back(display(s.param_y, v));
    e["loss_m2"] = s.loss_m2;
    // The pair's 2 x 2 covariance in the displayed units: the plot's sigma ellipse (null when
    // the solve could not compute it).
    const auto px = static_cast<std::size_t>(s.param_x), py = static_cast<std::size_t>(s.param_y);
    const double ux = display(s.param_x, 1.0), uy = display(s.param_y, 1.0);
    e["covariance"] = {{num(r.covariance[px * kArmParams + px] * ux * ux),
                        num(r.covariance[px * kArmParams + py] * ux * uy)},
                       {num(r.covariance[py * kArmParams + px] * uy * ux),
                        num(r.covariance[py * kArmParams + py] * uy * uy)}};
    e["optimum"] = {display(s.param_x, r.value[static_cast<std::size_t>(s.param_x)]),
                    display(s.param_y, r.value[static_cast<std::size_t>(s.param_y)])};
    j["loss_surfaces"].push_back(e);
  }
  return j;
}

nlohmann::json to_json(const JointFitResult& r, const std::string& label, const std::string& sha) {
  static constexpr const char* kJoint[3] = {"boom", "stick", "bucket"};
  nlohmann::json j;
  j["tool"] = "exc-fit-joints";
  j["data"] = label;
  j["data_sha256"] = sha;
  j["pwm_error_p95"] = r.pwm_error_p95;
  double worst_seconds = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const JointFit& f = r.joints[k];
    nlohmann::json e;
    e["fitted"] = f.fitted;
    e["seconds_of_motion"] = f.seconds_of_motion;
    e["samples_used"] = f.samples_used;
    e["holdout_samples"] = f.holdout_samples;
    e["pwm_error_p95"] = f.pwm_error_p95;
    e["pwm_error_mean"] = f.pwm_error_mean;
    e["p_ref"] = f.model.p_ref;
    e["theta_min_rad"] = f.model.theta_min_rad;
    e["theta_max_rad"] = f.model.theta_max_rad;
    if (f.fitted) worst_seconds = std::max(worst_seconds, f.seconds_of_motion);
    for (int d = 0; d < 2; ++d) {
      const DirectionFit& df = f.direction[static_cast<std::size_t>(d)];
      const core::JointDirectionModel& m = d == 0 ? f.model.positive : f.model.negative;
      nlohmann::json g;
      g["omega_m_degree"] = df.omega_degree;
      g["omega_m_cv_rms_rad_s"] = df.omega_holdout_rms;
      g["v_n_degree"] = df.vn_degree;
      g["deadzone"] = m.deadzone;
      for (int c = 0; c <= m.omega_m.degree; ++c)
        g["omega_m"].push_back(m.omega_m.c[static_cast<std::size_t>(c)]);
      for (int c = 0; c <= m.v_n.degree; ++c) g["v_n"].push_back(m.v_n.c[static_cast<std::size_t>(c)]);
      g["levels"] = df.levels;
      g["still_levels"] = df.still_levels;
      g["stage1"] = df.stage1;
      e[d == 0 ? "positive" : "negative"] = g;
    }
    e["holdout"] = f.holdout;
    j["joints"][kJoint[k]] = e;
  }
  j["sweep_seconds_per_joint"] = worst_seconds;
  j["warnings"] = r.warnings;
  j["goals_missed"] = r.goals_missed;
  return j;
}

void write_file_atomically(const std::filesystem::path& file, const std::string& text) {
  // The one atomic save (exc/core/file_output.hpp): a unique temporary, never a fixed FILE.tmp
  // that a planted link could redirect; a device, FIFO or directory as FILE refused.
  exc::core::atomic_save(file, text);
}

std::string draw_plots(const std::string& kind, const std::filesystem::path& report_json,
                       const std::filesystem::path& out_dir) {
  std::string script;
  std::error_code ec;
  if (const char* env = std::getenv("EXC_CALIB_PLOT_SCRIPT"); env != nullptr && *env != '\0') {
    script = env;
  } else {
    for (const char* c : {EXC_CALIB_PLOT_SCRIPT, EXC_CALIB_INSTALLED_PLOT_SCRIPT}) {
      if (*c != '\0' && std::filesystem::is_regular_file(c, ec)) {
        script = c;
        break;
      }
    }
  }
  if (script.empty()) return "plots skipped: plot_calibration.py not found";
  // Debian's interpreter first: that is where python3-matplotlib installs (a python3 earlier on
  // PATH, e.g. a pyenv shim, may not have it).
  const std::string python = std::filesystem::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
  // An argument vector, no shell: a path with a quote or ';' in it must not become a command.
  const core::ProgramResult run =
      core::run_program({python, script, kind, report_json.string(), out_dir.string()});
  if (!run.started || run.exit_code < 0) return "plots skipped: python3 could not be run";
  const int code = run.exit_code;
  if (code == 3)
    return "plots skipped: python3-matplotlib is not installed (apt-get install python3-matplotlib)";
  if (code != 0) return "plots skipped: plot_calibration.py failed (exit " + std::to_string(code) + ")";
  return "plots written to " + out_dir.string();
}

}  // namespace exc::calib
