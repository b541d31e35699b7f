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
//   cleaning the first transient_s after every change of duty (valve dead time, spool, the
//            arm's acceleration), samples within end_margin_rad of the joint's extreme angles
//            (end stops, reversals), and runs in which the joint stayed still (dead-zone runs);
//   held out every holdout_every-th block of holdout_block_s of each run: not used by either
//            stage, they give pwm_error (|p_f - p| with p_f = Eq. (10) at the measured theta and
//            omega).
// Offline: allocates and throws DataError; never call from the 100 Hz loop.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "exc/calib/joint_data.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::calib {

struct JointFitOptions {
  double p_ref = 0.6;            ///< reference duty of stage 1 (the data must have runs at it)
  double transient_s = 0.4;      ///< dropped after each change of duty [s]
  double end_margin_rad = 0.05;  ///< dropped near the joint's extreme angles [rad]
  double still_rad_s = 0.01;     ///< a run with median |omega| below this did not move
  int max_degree_omega = 5;
  int max_degree_vn = 3;
  double holdout_block_s = 0.5;
  int holdout_every = 3;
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

/// Least-squares polynomial of `degree` through (x, y) (column-pivoting QR on the Vandermonde
/// matrix).
[[nodiscard]] core::Polynomial fit_polynomial(const std::vector<double>& x, const std::vector<double>& y,
                                              int degree);

/// The joint_model section's provenance record of a fit (source exc-fit-joints, date, digest,
/// pwm_error_p95 of the fit, seconds of motion per joint); written by apply_joint_fit.
/// (calib/src/provenance.cpp)
[[nodiscard]] core::SectionProvenance joint_model_provenance(const JointFitResult& r,
                                                             const std::string& data_sha256_hex,
                                                             const std::string& date);

}  // namespace exc::calib
