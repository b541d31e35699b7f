#include "exc/calib/arm_calibration.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

#include "exc/calib/arm_residuals.hpp"

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Params = std::array<double, kArmParams>;
using Jacobian = Eigen::Matrix<double, Eigen::Dynamic, kArmParams>;

Params params_of(const core::ArmParameters& a) {
  return {a.l1_m, a.l2_m, a.alpha1_rad, a.alpha2_rad, a.alpha3_rad, a.bucket_tip_m};
}

core::ArmParameters arm_of(core::ArmParameters base, const Params& x) {
  base.l1_m = x[0];
  base.l2_m = x[1];
  base.alpha1_rad = x[2];
  base.alpha2_rad = x[3];
  base.alpha3_rad = x[4];
  base.bucket_tip_m = x[5];
  return base;
}

bool is_angle(int i) {
  return i >= 2 && i <= 4;
}
double display(int i, double v) {
  return is_angle(i) ? v / kDeg : v;
}

// The residual of one displacement in metres (not divided by sigma), with its 2x6 Jacobian.
Eigen::Vector2d residual(MeasuredPoint point, const core::SensorAngles& phi_a,
                         const core::SensorAngles& phi_b, const Eigen::Vector2d& delta, const Params& x,
                         Eigen::Matrix<double, 2, 6>* jac) {
  Eigen::Vector2d r;
  double* jp[2];
  Eigen::Matrix<double, 2, 4, Eigen::RowMajor> ja;
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> jb;
  jp[0] = ja.data();
  jp[1] = jb.data();
  const double* blocks[2] = {x.data(), x.data() + 4};
  if (point == MeasuredPoint::kStickEnd) {
    ceres::AutoDiffCostFunction<StickEndDisplacementResidual, 2, kArmBlock> cf(
        new StickEndDisplacementResidual(phi_a, phi_b, delta, 1.0));
    cf.Evaluate(blocks, r.data(), jac != nullptr ? jp : nullptr);
    jb.setZero();
  } else {
    ceres::AutoDiffCostFunction<TipDisplacementResidual, 2, kArmBlock, kBucketBlock> cf(
        new TipDisplacementResidual(phi_a, phi_b, delta, 1.0));
    cf.Evaluate(blocks, r.data(), jac != nullptr ? jp : nullptr);
  }
  if (jac != nullptr) {
    jac->leftCols<4>() = ja;
    jac->rightCols<2>() = jb;
  }
  return r;
}

// J (rows: residual components in sigma units, columns: parameters in goal units).
Jacobian scaled_jacobian(const ArmData& data, const Params& x, double sigma) {
  Jacobian j(2 * static_cast<Eigen::Index>(data.pairs.size()), kArmParams);
  for (std::size_t k = 0; k < data.pairs.size(); ++k) {
    const Displacement& d = data.pairs[k];
    const CalibPose& a = data.poses[static_cast<std::size_t>(d.a)];
    const CalibPose& b = data.poses[static_cast<std::size_t>(d.b)];
    Eigen::Matrix<double, 2, 6> jk;
    (void)residual(a.point, a.phi_rad, b.phi_rad, d.delta_m, x, &jk);
    j.middleRows<2>(2 * static_cast<Eigen::Index>(k)) = jk;
  }
  for (int i = 0; i < kArmParams; ++i) j.col(i) *= kArmParamGoal[static_cast<std::size_t>(i)] / sigma;
  return j;
}

// Standard deviation of each parameter in goal units from the information matrix H = J^T J of
// the estimated columns (others infinite).
Params stddev_ratio(const Eigen::Matrix<double, 6, 6>& h, const std::array<bool, kArmParams>& est) {
  std::vector<int> idx;
  for (int i = 0; i < kArmParams; ++i)
    if (est[static_cast<std::size_t>(i)]) idx.push_back(i);
  const auto n = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd hs(n, n);
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b)
      hs(a, b) = h(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
  Params out;
  out.fill(std::numeric_limits<double>::infinity());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(hs);
  if (es.info() != Eigen::Success ||
      !(es.eigenvalues().minCoeff() > 1e-12 * std::max(1.0, es.eigenvalues().maxCoeff()))) {
    return out;
  }
  const Eigen::MatrixXd cov =
      es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  for (Eigen::Index a = 0; a < n; ++a)
    out[static_cast<std::size_t>(idx[static_cast<std::size_t>(a)])] = std::sqrt(cov(a, a));
  return out;
}

struct Candidate {
  core::JointVector theta;
};

// Whether p lies inside the workspace box by at least `margin` [m].
bool inside_box(const core::WorkspaceLimits& w, const Eigen::Vector2d& p, double margin) {
  return p.x() >= w.x_min_m + margin && p.x() <= w.x_max_m - margin && p.y() >= w.z_min_m + margin &&
         p.y() <= w.z_max_m - margin;
}

// Whether the straight joint-space path from a to b (what drive_to commands, every joint heading
// for its target) keeps the tip and the stick end inside the box by `margin`: the daemon's
// workspace limit acts on both, and a path through a wall stalls the collect at the wall.
bool path_inside(const core::MachineConfig& m, const core::ArmParameters& arm, const core::JointVector& a,
                 const core::JointVector& b, double margin) {
  constexpr int kSamples = 24;
  for (int i = 1; i < kSamples; ++i) {
    const core::JointVector t = a + (b - a) * (static_cast<double>(i) / kSamples);
    const core::ArmPose pose = core::forward_kinematics(arm, t);
    if (!inside_box(m.limits.workspace, pose.stick_end_m, margin) ||
        !inside_box(m.limits.workspace, pose.bucket_tip_m, margin))
      return false;
  }
  return true;
}

// Joint poses on a grid inside the soft limits (with a margin) whose stick end and tip stay in
// the workspace box by `box_margin`.
std::vector<Candidate> candidate_poses(const core::MachineConfig& m, const core::ArmParameters& arm, int grid,
                                       double margin, double box_margin, bool vary_bucket,
                                       const core::JointVector& hold) {
  std::vector<Candidate> out;
  const core::JointLimits& l = m.limits.joints;
  auto at = [&](int j, int k) {
    const double lo = l.lower[j] + margin * (l.upper[j] - l.lower[j]);
    const double hi = l.upper[j] - margin * (l.upper[j] - l.lower[j]);
    return grid <= 1 ? 0.5 * (lo + hi) : lo + (hi - lo) * k / (grid - 1);
  };
  auto inside = [&](const Eigen::Vector2d& p) { return inside_box(m.limits.workspace, p, box_margin); };
  if (vary_bucket) {
    for (int k = 0; k < grid; ++k) {
      core::JointVector t = hold;
      t[2] = at(2, k);
      if (inside(core::forward_kinematics(arm, t).bucket_tip_m)) out.push_back({t});
    }
    return out;
  }
  for (int a = 0; a < grid; ++a) {
    for (int b = 0; b < grid; ++b) {
      core::JointVector t(at(0, a), at(1, b), 0.5 * (l.lower[2] + l.upper[2]));
      const core::ArmPose pose = core::forward_kinematics(arm, t);
      if (inside(pose.stick_end_m) && inside(pose.bucket_tip_m)) out.push_back({t});
    }
  }
  return out;
}

Eigen::Matrix<double, 2, 6> scaled_pair_rows(MeasuredPoint point, const core::ArmParameters& arm,
                                             const core::JointVector& ta, const core::JointVector& tb,
                                             double phi4, double sigma) {
  const core::SensorAngles pa = core::sensors_from_joint_angles(arm, ta, phi4);
  const core::SensorAngles pb = core::sensors_from_joint_angles(arm, tb, phi4);
  Eigen::Matrix<double, 2, 6> j;
  (void)residual(point, pa, pb, Eigen::Vector2d::Zero(), params_of(arm), &j);
  for (int i = 0; i < kArmParams; ++i) j.col(i) *= kArmParamGoal[static_cast<std::size_t>(i)] / sigma;
  return j;
}

std::string theta_text(const core::JointVector& t) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(0) << "theta = (" << t[0] / kDeg << ", " << t[1] / kDeg << ", "
    << t[2] / kDeg << ") deg";
  return o.str();
}

ceres::LossFunction* make_loss(const ArmCalibrationOptions& o) {
  switch (o.loss) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(o.loss_scale_sigma);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(o.loss_scale_sigma);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

// Build the problem of Eq. (7)-(8) on x (arm block x[0..3], bucket block x[4..5]).
void BuildArmProblem(const ArmData& data, const ArmCalibrationOptions& o, bool bucket, Params& x,
                     ceres::Problem& problem) {
  for (const Displacement& d : data.pairs) {
    const CalibPose& a = data.poses[static_cast<std::size_t>(d.a)];
    const CalibPose& b = data.poses[static_cast<std::size_t>(d.b)];
    if (a.point == MeasuredPoint::kStickEnd) {
      problem.AddResidualBlock(
          StickEndDisplacementResidual::Create(a.phi_rad, b.phi_rad, d.delta_m, o.sigma_m), make_loss(o),
          x.data());
    } else if (bucket) {
      problem.AddResidualBlock(TipDisplacementResidual::Create(a.phi_rad, b.phi_rad, d.delta_m, o.sigma_m),
                               make_loss(o), x.data(), x.data() + 4);
    }
  }
  // Eq. (8): l1 > 0, l2 > 0, -pi <= alpha1, alpha2 <= pi (and the same for alpha3, r > 0).
  for (int i = 0; i < 2; ++i) problem.SetParameterLowerBound(x.data(), i, 0.05);
  for (int i = 2; i < 4; ++i) {
    problem.SetParameterLowerBound(x.data(), i, -std::numbers::pi);
    problem.SetParameterUpperBound(x.data(), i, std::numbers::pi);
  }
  if (bucket) {
    problem.SetParameterLowerBound(x.data() + 4, 0, -std::numbers::pi);
    problem.SetParameterUpperBound(x.data() + 4, 0, std::numbers::pi);
    problem.SetParameterLowerBound(x.data() + 4, 1, 0.05);
  }
}

ceres::Solver::Summary SolveArmProblem(ceres::Problem& problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return summary;
}

double paper_loss(const ArmData& data, const Params& x) {
  double l = 0.0;  // Eq. (8): sum of R^x + R^z over the pairs [m^2]
  for (const Displacement& d : data.pairs) {
    const CalibPose& a = data.poses[static_cast<std::size_t>(d.a)];
    const CalibPose& b = data.poses[static_cast<std::size_t>(d.b)];
    l += residual(a.point, a.phi_rad, b.phi_rad, d.delta_m, x, nullptr).squaredNorm();
  }
  return l;
}

// Separate so calibrate_arm reads as its steps: which pairs and poses the data holds and whether
// that is enough for Eq. (7) (and for the bucket block). Throws DataError naming the shortfall.
// Returns whether the bucket block (alpha3, tip radius) is estimated.
bool check_measurement_counts(const ArmData& data, ArmCalibrationResult& res) {
  const int n_stick = data.count(MeasuredPoint::kStickEnd);
  const int n_tip = data.count(MeasuredPoint::kTip);
  int stick_poses = 0, tip_poses = 0;
  {
    std::vector<bool> used(data.poses.size(), false);
    for (const Displacement& d : data.pairs)
      used[static_cast<std::size_t>(d.a)] = used[static_cast<std::size_t>(d.b)] = true;
    for (std::size_t i = 0; i < data.poses.size(); ++i) {
      if (!used[i]) continue;
      (data.poses[i].point == MeasuredPoint::kStickEnd ? stick_poses : tip_poses)++;
    }
  }
  const int line = std::max(1, data.last_line);
  if (n_stick < 3 || stick_poses < 3) {
    throw DataError(data.label, line, 0,
                    "too few stick-end measurements: " + std::to_string(n_stick) + " displacements over " +
                        std::to_string(stick_poses) +
                        " poses; Eq. (7) needs >= 3 displacements over >= 3 poses for l1, l2, alpha1, alpha2 "
                        "(`exc-calibrate-arm plan` proposes poses)");
  }
  if (n_tip > 0 && (n_tip < 2 || tip_poses < 3)) {
    throw DataError(data.label, line, 0,
                    "too few bucket-tip measurements: " + std::to_string(n_tip) + " displacements over " +
                        std::to_string(tip_poses) +
                        " poses; alpha3 and the tip radius need >= 2 over >= 3 poses");
  }
  const bool bucket = n_tip > 0;
  res.estimated = {true, true, true, true, bucket, bucket};
  res.poses_used = stick_poses + tip_poses;
  res.pairs_used = n_stick + n_tip;
  return bucket;
}

// Separate because it is a refusal before any solve: a pose set whose information matrix at the
// nominal values is singular cannot determine the parameters, whatever the starts.
void refuse_degenerate_set(const ArmData& data, const ArmCalibrationResult& res, double sigma) {
  const Jacobian j = scaled_jacobian(data, res.nominal, sigma);
  const Eigen::Matrix<double, 6, 6> h = j.transpose() * j;
  const Params ratio = stddev_ratio(h, res.estimated);
  for (int i = 0; i < kArmParams; ++i) {
    if (res.estimated[static_cast<std::size_t>(i)] && !std::isfinite(ratio[static_cast<std::size_t>(i)])) {
      const int first = data.poses.empty() ? std::max(1, data.last_line) : data.poses.front().line;
      throw DataError(
          data.label, first, 0,
          "degenerate pose set: the displacements do not determine the parameters (rank-deficient "
          "Jacobian; the poses are too close together or move only one joint): spread the boom and "
          "stick over their range (`exc-calibrate-arm plan`)");
    }
  }
}

struct BestStart {
  Params x{};
  double cost = std::numeric_limits<double>::infinity();
  ceres::Solver::Summary summary;
};

// The multi-start over the "reasonable interval" around the nominal values: one Ceres solve per
// start (the first at the nominal values), every start recorded in res.starts, the lowest usable
// cost kept. Separate because the draws of the seeded generator fix which starts are tried.
BestStart solve_from_starts(const ArmData& data, const ArmCalibrationOptions& o, bool bucket,
                            ArmCalibrationResult& res) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BestStart best;
  for (int s = 0; s < std::max(1, o.starts); ++s) {
    Params x = res.nominal;
    if (s > 0) {
      x[0] *= 1.0 + o.length_interval * u(rng);
      x[1] *= 1.0 + o.length_interval * u(rng);
      x[2] += o.alpha_interval_rad * u(rng);
      x[3] += o.alpha_interval_rad * u(rng);
      if (bucket) {
        x[4] += o.alpha_interval_rad * u(rng);
        x[5] *= 1.0 + o.length_interval * u(rng);
      }
    }
    StartRecord rec;
    rec.initial = x;
    ceres::Problem problem;
    BuildArmProblem(data, o, bucket, x, problem);
    const ceres::Solver::Summary summary = SolveArmProblem(problem);
    rec.final_value = x;
    rec.cost = summary.final_cost;
    rec.usable = summary.IsSolutionUsable();
    rec.iterations = static_cast<int>(summary.iterations.size());
    res.starts.push_back(rec);
    if (rec.usable && rec.cost < best.cost) {
      best.cost = rec.cost;
      best.x = x;
      best.summary = summary;
    }
  }
  return best;
}

// Spread of the solutions that reached the best minimum, and a warning for starts that ended
// elsewhere: how much the answer depends on where the solver started.
void record_start_spread(double best_cost, ArmCalibrationResult& res) {
  Params lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  int elsewhere = 0;
  for (const StartRecord& r : res.starts) {
    if (!r.usable) continue;
    ++res.starts_usable;
    if (r.cost <= best_cost * (1.0 + 1e-6) + 1e-9) {
      ++res.starts_at_best;
      for (int i = 0; i < kArmParams; ++i) {
        lo[static_cast<std::size_t>(i)] =
            std::min(lo[static_cast<std::size_t>(i)], r.final_value[static_cast<std::size_t>(i)]);
        hi[static_cast<std::size_t>(i)] =
            std::max(hi[static_cast<std::size_t>(i)], r.final_value[static_cast<std::size_t>(i)]);
      }
    } else {
      ++elsewhere;
    }
  }
  for (int i = 0; i < kArmParams; ++i) {
    res.spread[static_cast<std::size_t>(i)] =
        res.estimated[static_cast<std::size_t>(i)]
            ? hi[static_cast<std::size_t>(i)] - lo[static_cast<std::size_t>(i)]
            : 0.0;
  }
  if (elsewhere > 0) {
    res.warnings.push_back(std::to_string(elsewhere) + " of " + std::to_string(res.starts_usable) +
                           " starts ended in a worse local minimum (the best is kept)");
  }
}

// Residuals per pair at the solution, the RMS with and without outliers, each outlier named with
// its line: what the technician re-measures.
void record_pair_residuals(const ArmData& data, const ArmCalibrationOptions& o, bool bucket,
                           const Params& best, ArmCalibrationResult& res) {
  double ss = 0.0, ss_in = 0.0;
  int n_in = 0;
  for (const Displacement& d : data.pairs) {
    const CalibPose& a = data.poses[static_cast<std::size_t>(d.a)];
    const CalibPose& b = data.poses[static_cast<std::size_t>(d.b)];
    if (a.point == MeasuredPoint::kTip && !bucket) continue;
    PairResidual pr;
    pr.line = d.line;
    pr.id_a = a.id;
    pr.id_b = b.id;
    pr.point = a.point;
    pr.residual_m = residual(a.point, a.phi_rad, b.phi_rad, d.delta_m, best, nullptr);
    pr.outlier = pr.residual_m.norm() > o.outlier_sigma * o.sigma_m;
    ss += pr.residual_m.squaredNorm();
    if (!pr.outlier) {
      ss_in += pr.residual_m.squaredNorm();
      ++n_in;
    } else {
      std::ostringstream w;
      w << std::fixed << std::setprecision(1) << data.label << ":" << pr.line << ": outlier: displacement "
        << pr.id_a << " -> " << pr.id_b << " (" << to_string(pr.point) << ") misses the model by "
        << pr.residual_m.norm() * 1000.0 << " mm (" << pr.residual_m.norm() / o.sigma_m
        << " sigma); down-weighted by the robust loss — check the measurement";
      res.warnings.push_back(w.str());
    }
    res.residuals.push_back(pr);
  }
  res.rms_m = res.residuals.empty() ? 0.0 : std::sqrt(ss / (2.0 * static_cast<double>(res.residuals.size())));
  res.rms_inliers_m = n_in == 0 ? 0.0 : std::sqrt(ss_in / (2.0 * n_in));
}

// Standard deviations from ceres::Covariance at the solution, scaled by the reduced chi^2 when it
// exceeds 1 (the measurements scatter more than sigma says). NaN where it cannot be computed.
void record_stddev(const ArmData& data, const ArmCalibrationOptions& o, bool bucket, const BestStart& best,
                   ArmCalibrationResult& res) {
  res.stddev.fill(kNaN);
  res.covariance.fill(kNaN);
  res.sigma_m = o.sigma_m;
  Params x = best.x;
  ceres::Problem problem;
  BuildArmProblem(data, o, bucket, x, problem);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks{{x.data(), x.data()}};
  if (bucket) {
    blocks.emplace_back(x.data() + 4, x.data() + 4);
    blocks.emplace_back(x.data(), x.data() + 4);
  }
  const int m = 2 * res.pairs_used;
  const int n = bucket ? 6 : 4;
  const double chi2_dof = m > n ? 2.0 * best.cost / (m - n) : 1.0;
  const double scale = std::sqrt(std::max(1.0, chi2_dof));
  if (cov.Compute(blocks, &problem)) {
    double c4[16];
    if (cov.GetCovarianceBlock(x.data(), x.data(), c4)) {
      for (int i = 0; i < 4; ++i)
        res.stddev[static_cast<std::size_t>(i)] = scale * std::sqrt(std::max(0.0, c4[i * 5]));
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 4; ++k)
          res.covariance[static_cast<std::size_t>(i * kArmParams + k)] = scale * scale * c4[i * 4 + k];
    }
    double c2[4];
    if (bucket && cov.GetCovarianceBlock(x.data() + 4, x.data() + 4, c2)) {
      res.stddev[4] = scale * std::sqrt(std::max(0.0, c2[0]));
      res.stddev[5] = scale * std::sqrt(std::max(0.0, c2[3]));
      for (int i = 0; i < 2; ++i)
        for (int k = 0; k < 2; ++k)
          res.covariance[static_cast<std::size_t>((4 + i) * kArmParams + 4 + k)] =
              scale * scale * c2[i * 2 + k];
    }
  } else {
    res.warnings.push_back("ceres::Covariance could not be computed: the solution is not well determined");
  }
}

// The combination of the estimated parameters the poses excite least (the smallest singular
// vector of the scaled Jacobian j), as text: " +0.71 l1 -0.70 alpha1".
std::string least_excited_combination(const Jacobian& j, const ArmCalibrationResult& res) {
  std::vector<int> idx;
  for (int i = 0; i < kArmParams; ++i)
    if (res.estimated[static_cast<std::size_t>(i)]) idx.push_back(i);
  Eigen::MatrixXd js(j.rows(), static_cast<Eigen::Index>(idx.size()));
  for (std::size_t c = 0; c < idx.size(); ++c) js.col(static_cast<Eigen::Index>(c)) = j.col(idx[c]);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(js, Eigen::ComputeThinV);
  const Eigen::VectorXd v = svd.matrixV().col(svd.matrixV().cols() - 1);
  std::ostringstream comb;
  comb << std::showpos << std::setprecision(2);
  for (std::size_t c = 0; c < idx.size(); ++c) {
    if (std::abs(v[static_cast<Eigen::Index>(c)]) > 0.2)
      comb << " " << v[static_cast<Eigen::Index>(c)] << " "
           << kArmParamNames[static_cast<std::size_t>(idx[c])];
  }
  return comb.str();
}

// Poses that would fix the weak parameters: greedily, three candidates each paired with the first
// measured pose of the point, each chosen to lower the worst weak standard deviation most (h, the
// information matrix, grows by each pick). "" if the data has no pose of that point.
std::string poses_that_would_fix(const ArmData& data, const core::MachineConfig& machine,
                                 const ArmCalibrationOptions& o, const std::vector<int>& weak,
                                 Eigen::Matrix<double, 6, 6> h, const ArmCalibrationResult& res) {
  const bool tip_weak = std::all_of(weak.begin(), weak.end(), [](int i) { return i >= 4; });
  const MeasuredPoint point = tip_weak ? MeasuredPoint::kTip : MeasuredPoint::kStickEnd;
  const CalibPose* ref = nullptr;
  for (const CalibPose& p : data.poses)
    if (p.point == point && ref == nullptr) ref = &p;
  if (ref == nullptr) return {};
  std::string hint;
  const core::JointVector tref = core::joint_angles_from_sensors(res.arm, ref->phi_rad);
  const std::vector<Candidate> cands =
      candidate_poses(machine, res.arm, 9, 0.05, PlanOptions{}.workspace_margin_m, tip_weak, tref);
  std::array<bool, kArmParams> est = res.estimated;
  Params before = stddev_ratio(h, est);
  for (int pick = 0; pick < 3 && !cands.empty(); ++pick) {
    double best_score = std::numeric_limits<double>::infinity();
    std::size_t best_c = 0;
    Eigen::Matrix<double, 6, 6> best_h = h;
    for (std::size_t c = 0; c < cands.size(); ++c) {
      const Eigen::Matrix<double, 2, 6> rows =
          scaled_pair_rows(point, res.arm, cands[c].theta, tref, ref->phi_rad[3], o.sigma_m);
      const Eigen::Matrix<double, 6, 6> h2 = h + rows.transpose() * rows;
      const Params r2 = stddev_ratio(h2, est);
      double score = 0.0;
      for (int w : weak) score = std::max(score, r2[static_cast<std::size_t>(w)]);
      if (score < best_score) {
        best_score = score;
        best_c = c;
        best_h = h2;
      }
    }
    h = best_h;
    hint += (pick == 0 ? "" : "; ") + theta_text(cands[best_c].theta);
  }
  const Params after = stddev_ratio(h, est);
  std::ostringstream o2;
  o2 << std::setprecision(2);
  for (int w : weak) {
    const auto k = static_cast<std::size_t>(w);
    o2 << " " << kArmParamNames[k] << " " << display(w, before[k] * kArmParamGoal[k]) << " -> "
       << display(w, after[k] * kArmParamGoal[k]) << ";";
  }
  return "poses that would fix it (" + std::string(to_string(point)) + ", measured against pose '" + ref->id +
         "'): " + hint + " (predicted standard deviation" + o2.str() + ")";
}

// Weak parameters: standard deviation above its goal. One warning names them, the combination
// the poses do not excite and poses that would fix it: the technician's next measurement.
void warn_weak_parameters(const ArmData& data, const core::MachineConfig& machine,
                          const ArmCalibrationOptions& o, const Params& best, ArmCalibrationResult& res) {
  const Jacobian j = scaled_jacobian(data, best, o.sigma_m);
  const Eigen::Matrix<double, 6, 6> h = j.transpose() * j;
  std::vector<int> weak;
  for (int i = 0; i < kArmParams; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (res.estimated[k] && std::isfinite(res.stddev[k]) && res.stddev[k] > kArmParamGoal[k])
      weak.push_back(i);
  }
  if (weak.empty()) return;
  const std::string comb = least_excited_combination(j, res);
  const std::string hint = poses_that_would_fix(data, machine, o, weak, h, res);
  std::ostringstream w;
  w << std::setprecision(3) << "weakly excited:";
  for (int i : weak) {
    const auto k = static_cast<std::size_t>(i);
    w << " " << kArmParamNames[k] << " (standard deviation " << display(i, res.stddev[k]) << " > goal "
      << display(i, kArmParamGoal[k]) << ")";
  }
  w << "; the poses barely constrain the combination" << comb << ". " << hint;
  res.warnings.push_back(w.str());
}

// Fig. 6: the paper's loss on a grid around the optimum over (l1, l2) and (alpha1, alpha2).
std::vector<LossSurface> loss_surfaces(const ArmData& data, const ArmCalibrationOptions& o,
                                       const Params& best) {
  std::vector<LossSurface> out;
  for (const auto& [px, py, half] : {std::tuple<int, int, double>{0, 1, 0.05}, {2, 3, 1.0 * kDeg}}) {
    LossSurface s;
    s.param_x = px;
    s.param_y = py;
    const int n = std::max(3, o.surface_points);
    for (int k = 0; k < n; ++k) {
      const double f = -1.0 + 2.0 * k / (n - 1);
      s.x.push_back(best[static_cast<std::size_t>(px)] + half * f);
      s.y.push_back(best[static_cast<std::size_t>(py)] + half * f);
    }
    for (double yv : s.y) {
      for (double xv : s.x) {
        Params x = best;
        x[static_cast<std::size_t>(px)] = xv;
        x[static_cast<std::size_t>(py)] = yv;
        s.loss_m2.push_back(paper_loss(data, x));
      }
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

ArmCalibrationResult calibrate_arm(const ArmData& data, const core::MachineConfig& machine,
                                   const ArmCalibrationOptions& o) {
  ArmCalibrationResult res;
  res.nominal = params_of(machine.arm);
  const bool bucket = check_measurement_counts(data, res);
  refuse_degenerate_set(data, res, o.sigma_m);

  const BestStart best = solve_from_starts(data, o, bucket, res);
  res.usable = std::isfinite(best.cost);
  if (!res.usable) {
    res.solver_report = res.starts.empty() ? "" : "no start gave a usable solution";
    res.value = res.nominal;
    return res;
  }
  res.solver_report = best.summary.BriefReport();
  res.value = best.x;
  res.arm = arm_of(machine.arm, best.x);

  record_start_spread(best.cost, res);
  record_pair_residuals(data, o, bucket, best.x, res);
  record_stddev(data, o, bucket, best, res);
  warn_weak_parameters(data, machine, o, best.x, res);
  if (!bucket) {
    res.warnings.push_back(
        "no bucket-tip measurements: alpha3 and bucket_tip_m keep the machine file's values (see "
        "calib/README.md)");
  }
  res.surfaces = loss_surfaces(data, o, best.x);
  return res;
}

core::MachineConfig apply_arm_calibration(const core::MachineConfig& machine, const ArmCalibrationResult& r,
                                          const std::string& data_sha256_hex, const std::string& date) {
  core::MachineConfig out = machine;
  out.arm = r.arm;
  note_calibration(out, "arm calibrated", date);
  out.provenance.date = date;
  out.provenance.source = "exc-calibrate-arm";
  out.provenance.input_digest = "sha256:" + data_sha256_hex;
  out.provenance.residual_rms_m = r.rms_m;
  // The arm section's own record: a later joint fit rewrites the top-level fields, not this.
  out.provenance.arm.date = date;
  out.provenance.arm.source = "exc-calibrate-arm";
  out.provenance.arm.input_digest = out.provenance.input_digest;
  out.provenance.arm.statistic = r.rms_m;
  return out;
}

std::vector<std::string> implausibilities(const ArmCalibrationResult& r, const ArmData& data,
                                          const core::MachineConfig& machine, const ArmCalibrationOptions& o,
                                          const PlausibilityLimits& pl) {
  std::vector<std::string> out;
  static constexpr const char* kJointName[3] = {"boom", "stick", "bucket"};
  const core::JointLimits& lim = machine.limits.joints;
  int outside = 0;
  std::string first;
  for (const CalibPose& p : data.poses) {
    const core::JointVector th = core::joint_angles_from_sensors(r.arm, p.phi_rad);
    for (Eigen::Index j = 0; j < 3; ++j) {
      // The bucket is only determined by alpha3 when tip poses were measured.
      if (j == 2 && !r.estimated[4]) continue;
      const double mid = 0.5 * (lim.lower[j] + lim.upper[j]);
      const double t = mid + std::remainder(th[j] - mid, 2.0 * std::numbers::pi);  // nearest turn
      if (t >= lim.lower[j] - pl.limit_tolerance_rad && t <= lim.upper[j] + pl.limit_tolerance_rad) continue;
      if (outside++ == 0) {
        std::ostringstream m;
        m << std::fixed << std::setprecision(1) << "pose " << p.id << " (line " << p.line
          << "): " << kJointName[j] << " " << t / kDeg << " deg, soft limits " << lim.lower[j] / kDeg << ".."
          << lim.upper[j] / kDeg << " deg";
        first = m.str();
      }
      break;
    }
  }
  if (outside > 0) {
    out.push_back(std::to_string(outside) + " of " + std::to_string(data.poses.size()) +
                  " measured poses lie outside the soft joint limits under the solved offsets (first: " +
                  first + "): a sign or a sensor axis of the data is wrong");
  }
  for (int i : {0, 1, 5}) {
    const auto k = static_cast<std::size_t>(i);
    if (!r.estimated[k] || !(r.nominal[k] > 0.0)) continue;
    const double rel = r.value[k] / r.nominal[k] - 1.0;
    if (std::abs(rel) <= pl.length_tolerance) continue;
    std::ostringstream m;
    m << std::fixed << std::setprecision(3) << kArmParamNames[k] << " " << r.value[k] << " m is "
      << std::setprecision(0) << std::abs(rel) * 100 << " % " << (rel > 0 ? "above" : "below")
      << " the machine file's " << std::setprecision(3) << r.nominal[k] << " m (more than "
      << std::setprecision(0) << pl.length_tolerance * 100 << " %)";
    out.push_back(m.str());
  }
  if (r.rms_m > pl.residual_sigmas * o.sigma_m) {
    std::ostringstream m;
    m << std::fixed << std::setprecision(1) << "RMS residual " << r.rms_m * 1000 << " mm is more than "
      << pl.residual_sigmas << " x the measurement noise (" << o.sigma_m * 1000
      << " mm): a gross measurement error (see the outliers named above)";
    out.push_back(m.str());
  }
  return out;
}

std::string format_arm_report(const ArmCalibrationResult& r) {
  std::ostringstream o;
  o << "exc-calibrate-arm: " << r.pairs_used << " displacements over " << r.poses_used << " poses; "
    << r.starts_at_best << " of " << r.starts.size() << " starts reached the best minimum\n";
  o << "  " << r.solver_report << "\n";
  o << "  parameter        nominal    calibrated   std dev    spread of starts\n";
  for (int i = 0; i < kArmParams; ++i) {
    const auto k = static_cast<std::size_t>(i);
    o << "  " << std::left << std::setw(14) << kArmParamNames[k] << std::right << std::fixed
      << std::setprecision(is_angle(i) ? 3 : 4) << std::setw(10) << display(i, r.nominal[k]);
    if (r.estimated[k]) {
      o << std::setw(13) << display(i, r.value[k]) << std::setw(11) << display(i, r.stddev[k])
        << std::setw(12) << std::scientific << std::setprecision(1) << display(i, r.spread[k]) << std::fixed;
    } else {
      o << "   (not estimated)";
    }
    o << "\n";
  }
  o << std::setprecision(2) << "  RMS residual " << r.rms_m * 1000.0 << " mm (without outliers "
    << r.rms_inliers_m * 1000.0 << " mm)\n";
  for (const std::string& w : r.warnings) o << "  warning: " << w << "\n";
  return o.str();
}

Plan plan_poses(const core::MachineConfig& file_machine, const PlanOptions& po) {
  if (po.poses < 3) throw DataError("plan", 0, 0, "--poses must be >= 3 (Eq. 7 needs three poses)");
  if (po.bucket_poses != 0 && po.bucket_poses < 3)
    throw DataError("plan", 0, 0, "--bucket-poses must be 0 or >= 3");
  // The ground is a floor of the box the poses and the paths between them keep to.
  core::MachineConfig machine = file_machine;
  if (std::isfinite(po.ground_z_m)) {
    double& floor = machine.limits.workspace.z_min_m;
    floor = std::max(floor, po.ground_z_m + po.ground_clearance_m);
    if (floor >= machine.limits.workspace.z_max_m)
      throw DataError("plan", 0, 0, "the ground (--ground-z-m) lies above the workspace box's ceiling");
  }
  const core::ArmParameters& arm = machine.arm;
  const std::vector<Candidate> cands = candidate_poses(
      machine, arm, po.grid, po.margin, po.workspace_margin_m, false, core::JointVector::Zero());
  if (static_cast<int>(cands.size()) < po.poses) {
    throw DataError("plan", 0, 0,
                    "the soft limits, the workspace box and the ground leave only " +
                        std::to_string(cands.size()) + " candidate poses");
  }
  // Greedy D-optimal design over all pairs of the chosen poses (absolute positions; a laser
  // measuring each pose against the first gives the same ranking in practice).
  std::vector<std::size_t> chosen;
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  auto info_with = [&](std::size_t c) {
    Eigen::Matrix<double, 6, 6> h2 = h;
    for (std::size_t k : chosen) {
      const auto rows =
          scaled_pair_rows(MeasuredPoint::kStickEnd, arm, cands[c].theta, cands[k].theta, 0.0, po.sigma_m);
      h2 += rows.transpose() * rows;
    }
    return h2;
  };
  for (int n = 0; n < po.poses; ++n) {
    double best = -std::numeric_limits<double>::infinity();
    std::size_t best_c = 0;
    for (std::size_t c = 0; c < cands.size(); ++c) {
      if (std::find(chosen.begin(), chosen.end(), c) != chosen.end()) continue;
      // The collect tool drives the poses in this order: the way from the one before must be open.
      if (!chosen.empty() &&
          !path_inside(machine, arm, cands[chosen.back()].theta, cands[c].theta, 0.5 * po.workspace_margin_m))
        continue;
      double score = 0.0;
      if (chosen.empty()) {
        // First pose: the most central one (a comfortable reference).
        const core::JointVector mid = 0.5 * (machine.limits.joints.lower + machine.limits.joints.upper);
        score = -(cands[c].theta - mid).head<2>().norm();
      } else {
        const Eigen::Matrix4d h4 = info_with(c).topLeftCorner<4, 4>() + 1e-6 * Eigen::Matrix4d::Identity();
        score = std::log(h4.determinant());
      }
      if (score > best) {
        best = score;
        best_c = c;
      }
    }
    if (!std::isfinite(best)) {
      throw DataError("plan", 0, 0,
                      "no pose " + std::to_string(n + 1) + " of " + std::to_string(po.poses) +
                          " can be reached from the one before inside the workspace box (" +
                          std::to_string(cands.size()) + " candidates; lower --poses or widen the box)");
    }
    h = info_with(best_c);
    chosen.push_back(best_c);
  }
  Plan plan;
  for (std::size_t n = 0; n < chosen.size(); ++n) {
    std::ostringstream id;
    id << "P" << std::setw(2) << std::setfill('0') << n + 1;
    plan.poses.push_back({id.str(), MeasuredPoint::kStickEnd, cands[chosen[n]].theta});
  }
  // Bucket poses: boom and stick held at the chosen pose with the highest stick end, the bucket
  // turned evenly through its range; each tip displacement then isolates alpha3 and r.
  if (po.bucket_poses > 0) {
    std::size_t hold = chosen.front();
    for (std::size_t c : chosen) {
      if (core::stick_end_position(arm, cands[c].theta).y() >
          core::stick_end_position(arm, cands[hold].theta).y())
        hold = c;
    }
    const std::vector<Candidate> bc = candidate_poses(machine, arm, po.bucket_poses, po.margin,
                                                      po.workspace_margin_m, true, cands[hold].theta);
    std::vector<core::JointVector> tips;
    for (const Candidate& c : bc) tips.push_back(c.theta);
    if (static_cast<int>(tips.size()) < 3)
      throw DataError("plan", 0, 0, "no room for the bucket poses in the workspace box");
    for (std::size_t n = 0; n < tips.size(); ++n) {
      std::ostringstream id;
      id << "B" << std::setw(2) << std::setfill('0') << n + 1;
      plan.poses.push_back({id.str(), MeasuredPoint::kTip, tips[n]});
      for (std::size_t k = 0; k < n; ++k) {
        const auto rows = scaled_pair_rows(MeasuredPoint::kTip, arm, tips[n], tips[k], 0.0, po.sigma_m);
        h += rows.transpose() * rows;
      }
    }
  }
  const std::array<bool, kArmParams> est{true, true, true, true, po.bucket_poses > 0, po.bucket_poses > 0};
  const Params ratio = stddev_ratio(h, est);
  for (int i = 0; i < kArmParams; ++i) {
    const auto k = static_cast<std::size_t>(i);
    plan.predicted_stddev[k] = est[k] ? ratio[k] * kArmParamGoal[k] : kNaN;
  }
  return plan;
}

std::string unreachable_reason(const core::MachineConfig& m, const PlannedPose& p, double ground_z_m,
                               double clearance_m) {
  static constexpr const char* kJointName[3] = {"boom", "stick", "bucket"};
  const core::JointLimits& lim = m.limits.joints;
  std::ostringstream o;
  o << std::fixed << std::setprecision(1);
  for (Eigen::Index j = 0; j < 3; ++j) {
    if (p.theta_rad[j] >= lim.lower[j] && p.theta_rad[j] <= lim.upper[j]) continue;
    o << "pose " << p.id << ": " << kJointName[j] << " " << p.theta_rad[j] / kDeg
      << " deg is outside the machine file's soft joint limits " << lim.lower[j] / kDeg << ".."
      << lim.upper[j] / kDeg << " deg (joint " << j + 1 << ")";
    return o.str();
  }
  if (std::isfinite(ground_z_m)) {
    const core::ArmPose pose = core::forward_kinematics(m.arm, p.theta_rad);
    const double tip_below = ground_z_m + clearance_m - pose.bucket_tip_m.y();
    const double pin_below = ground_z_m + clearance_m - pose.stick_end_m.y();
    if (tip_below > 0.0 || pin_below > 0.0) {
      const bool tip = tip_below >= pin_below;
      const double z = tip ? pose.bucket_tip_m.y() : pose.stick_end_m.y();
      o << std::setprecision(2) << "pose " << p.id << ": the " << (tip ? "bucket tip" : "stick end")
        << " would be at z = " << z << " m, "
        << (z < ground_z_m ? std::abs(ground_z_m - z) : std::abs(z - ground_z_m)) << " m "
        << (z < ground_z_m ? "below" : "above") << " the ground (z = " << ground_z_m << " m, " << clearance_m
        << " m clearance needed)";
      return o.str();
    }
  }
  return {};
}

std::string plan_to_csv(const Plan& plan) {
  std::ostringstream o;
  o << "format,exc-arm-plan,1\n";
  o << "# plan,ID,POINT,THETA1_DEG,THETA2_DEG,THETA3_DEG: bring the arm there, let it settle, average\n";
  o << "# phi1..phi4 and measure POINT; write the poses and displacements as calib/README.md says.\n";
  o << std::fixed << std::setprecision(2);
  for (const PlannedPose& p : plan.poses) {
    o << "plan," << p.id << ',' << to_string(p.point) << ',' << p.theta_rad[0] / kDeg << ','
      << p.theta_rad[1] / kDeg << ',' << p.theta_rad[2] / kDeg << '\n';
  }
  return o.str();
}

}  // namespace exc::calib
