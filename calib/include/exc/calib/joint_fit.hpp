// exc-fit-joints as a library: the paper's two-stage least squares (Section III-B) over an
// in-memory SweepData, with automatic cleaning, per joint and per direction.
//
//   stage 1  omega_m(theta): polynomial least squares over the samples at |duty| = p_ref;
//   stage 2  v_n(|p|) = omega / omega_m(theta) per constant-duty run (its median), polynomial
//            least squares constrained to v_n(p_ref) = 1 (Eq. 9), written
//            v_n(p) = 1 + sum_k a_k (p^k - p_ref^k);
//   degrees  chosen by held-out error (stage 1: 5-fold over time blocks; stage 2: leave one duty
//            level out), the lowest degree within 2 % of the best; v_n must not decrease on
//            [deadzone, 1];
//   dead zone the root of v_n between the largest duty that did not move the joint and the
//            smallest that did;
//   velocity the slope of theta(t) over velocity_window_s inside the run (not the daemon's
//            omega estimate, which is noisier and, as a Kalman filter's, leans on the old model);
//   cleaning the first transient_s (+ half the window) after every change of duty (valve dead
//            time, spool, the arm's acceleration); a run ends at its first stall (still for
//            stall_s while driven: an end stop; the last end_margin_rad before it dropped), jump
//            of theta or gap in the samples; runs in which the joint stayed still (dead-zone runs)
//            count as "did not move" for the dead zone;
//   held out every holdout_every-th block of holdout_block_s of each run: not used by either
//            stage, they give pwm_error (|p_f - p| with p_f = Eq. (10) at the measured theta and
//            omega).
// Offline: allocates and throws DataError; never call from the 100 Hz loop.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "exc/calib/joint_data.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::calib {

struct JointFitOptions {
  double p_ref = 0.6;            ///< reference duty of stage 1 (the data must have runs at it)
  double transient_s = 0.4;      ///< dropped after each change of duty [s]
  double end_margin_rad = 0.05;  ///< dropped before a stall (an end stop's cushion) [rad]
  double still_rad_s = 0.01;     ///< slower is still: a run with median |omega| below this did not move
  double stall_s = 0.3;          ///< still this long while driven: the run ends there (end stop) [s]
  double jump_rad = 0.1;         ///< a step of theta between two samples beyond this ends the run [rad]
  double gap_s = 0.05;           ///< so does a gap between two samples longer than this [s]
  /// omega of a sample = slope of theta(t) over this window centred on it, inside its run [s];
  /// 0 uses the data's own omega column (the daemon's estimate).
  double velocity_window_s = 0.4;
  int max_degree_omega = 5;
  int max_degree_vn = 3;
  double holdout_block_s = 0.5;
  int holdout_every = 3;
  /// The accuracy a fitted joint is meant to reach: its held-out pwm_error_p95 at most this (the
  /// paper's 0.01 of full duty). A joint above it is still written (its model is the best the data
  /// give) but flagged: in the report, on stderr and in provenance.joint_model.note.
  double pwm_error_goal = 0.01;
};

struct DirectionFit {
  bool fitted = false;
  int omega_degree = 0;
  int vn_degree = 0;
  double omega_holdout_rms = 0.0;  ///< cross-validated RMS of stage 1 [rad/s]
  double deadzone = 0.0;
  std::vector<std::pair<double, double>> levels;  ///< (|p|, v) medians of the moving runs
  std::vector<double> still_levels;               ///< |p| of runs that did not move the joint
  std::vector<std::pair<double, double>> stage1;  ///< (theta, omega) samples at p_ref (subsampled)
};

struct JointFit {
  bool fitted = false;
  core::JointModel model;
  std::array<DirectionFit, 2> direction;  ///< 0 positive, 1 negative
  double seconds_of_motion = 0.0;         ///< duration of the runs in which the joint moved [s]
  double seconds_of_runs = 0.0;           ///< duration of all its constant-duty runs, still ones too [s]
  int samples_used = 0;
  int holdout_samples = 0;
  double pwm_error_p95 = 0.0;  ///< of |p_f - p| over the held-out samples [duty fraction]
  double pwm_error_mean = 0.0;
  std::vector<std::array<double, 3>> holdout;  ///< (p, p_f, theta), subsampled, for Fig. 7
};

struct JointFitResult {
  std::array<JointFit, 3> joints;
  double pwm_error_p95 = 0.0;  ///< over the held-out samples of every fitted joint
  std::vector<std::string> warnings;
  /// Fitted joints whose pwm_error_p95 exceeds options.pwm_error_goal, one line each
  /// ("boom pwm_error_p95 0.028 above the goal 0.01"); also in warnings.
  std::vector<std::string> goals_missed;
};

/// Fits every joint that has runs in both directions (the others keep the machine file's model,
/// with a warning). Throws DataError when no joint can be fitted or a fitted model is refused by
/// the machine file's rules.
[[nodiscard]] JointFitResult fit_joints(const SweepData& data, const core::MachineConfig& machine,
                                        const JointFitOptions& options = {});

/// The machine file with the fitted joint models and provenance (source exc-fit-joints; the
/// arm's residual_rms_m is kept when the arm was calibrated).
[[nodiscard]] core::MachineConfig apply_joint_fit(const core::MachineConfig& machine,
                                                  const JointFitResult& result,
                                                  const std::string& data_sha256_hex,
                                                  const std::string& date);

[[nodiscard]] std::string format_joint_report(const JointFitResult& result);

/// Provenance of the joint-model section: what the fit wrote it from and how well it predicts.
struct JointModelProvenance {
  struct Joint {
    bool fitted = false;
    double pwm_error_p95 = 0.0;  ///< held-out |p_f - p|, 95th percentile [duty fraction]
    int holdout_samples = 0;
    double seconds_of_motion = 0.0;     ///< [s]
    double seconds_of_runs = 0.0;       ///< [s]
    std::array<int, 2> omega_degree{};  ///< stage 1, positive / negative direction
    std::array<int, 2> vn_degree{};     ///< stage 2
    std::array<double, 2> deadzone{};   ///< found from the data [duty fraction]
  };
  std::string date;  ///< YYYY-MM-DD
  std::string source = "exc-fit-joints";
  std::string data_digest;     ///< "sha256:<64 hex>" of the sweep data (CSV or log bytes)
  double pwm_error_p95 = 0.0;  ///< over every fitted joint's held-out samples
  std::string note;            ///< "goal missed: boom pwm_error_p95 0.028 above the goal 0.01", or ""
  std::array<Joint, 3> joints;
};

/// The provenance block of a fit (the one place it is assembled; the machine file's per-section
/// provenance takes it as is).
[[nodiscard]] JointModelProvenance joint_model_provenance(const JointFitResult& result,
                                                          const std::string& data_sha256_hex,
                                                          const std::string& date);
/// Writes p into the machine file: the one function through which the joint fit's provenance
/// reaches it: the file-level block (date, source, input_digest) and the section's own
/// provenance.joint_model (date, source, digest, pwm_error_p95, seconds of motion per joint); the
/// full statistics go to the report (to_json below).
void write_joint_provenance(core::MachineConfig& machine, const JointModelProvenance& p);
[[nodiscard]] nlohmann::json to_json(const JointModelProvenance& p);

/// Least-squares polynomial of `degree` through (x, y) (column-pivoting QR on the Vandermonde
/// matrix).
[[nodiscard]] core::Polynomial fit_polynomial(const std::vector<double>& x, const std::vector<double>& y,
                                              int degree);

}  // namespace exc::calib
