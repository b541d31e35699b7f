// exc-calibrate-arm's solve and plan on synthetic data: phi synthesised from exc_core's forward
// model with the true parameters of sim/plants/ze205e.yaml, displacements with 2 mm noise.
#include "exc/calib/arm_calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

core::MachineConfig nominal() {
  return core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml");
}

core::ArmParameters truth() {
  core::ArmParameters a = nominal().arm;
  a.l1_m = 5.746;
  a.l2_m = 2.938;
  a.alpha1_rad = 2.13 * kDeg;
  a.alpha2_rad = -1.42 * kDeg;
  a.alpha3_rad = 3.04 * kDeg;
  a.bucket_tip_m = 1.47;
  return a;
}

// The plan's poses measured on a machine whose truth is `t`: phi with sensor noise, each
// displacement against the first pose of its point with noise_m per component.
ArmData synthesise(const Plan& plan, const core::ArmParameters& t, double noise_m, double phi_noise_rad,
                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  ArmData d;
  d.label = "synthetic.csv";
  d.last_line = static_cast<int>(plan.poses.size()) * 2 + 1;
  std::array<int, 2> first{-1, -1};
  std::array<Eigen::Vector2d, 2> first_pos;
  for (const PlannedPose& p : plan.poses) {
    CalibPose c;
    c.id = p.id;
    c.point = p.point;
    c.line = static_cast<int>(d.poses.size()) + 2;
    const double phi4 = 0.02 * n(rng);
    c.phi_rad = core::sensors_from_joint_angles(t, p.theta_rad, phi4);
    for (int k = 0; k < 4; ++k) c.phi_rad[k] += phi_noise_rad * n(rng);
    const core::ArmPose pose = core::forward_kinematics(t, p.theta_rad);
    const Eigen::Vector2d pos = p.point == MeasuredPoint::kTip ? pose.bucket_tip_m : pose.stick_end_m;
    const auto k = static_cast<std::size_t>(p.point);
    const int idx = static_cast<int>(d.poses.size());
    d.poses.push_back(c);
    if (first[k] < 0) {
      first[k] = idx;
      first_pos[k] = pos;
      continue;
    }
    d.pairs.push_back(
        {idx, first[k], pos - first_pos[k] + noise_m * Eigen::Vector2d(n(rng), n(rng)), c.line});
  }
  return d;
}

TEST(ArmCalibration, RecoversTheTrueParametersFromNoisyDisplacements) {
  const core::MachineConfig m = nominal();
  const Plan plan = plan_poses(m, {});
  const ArmData data = synthesise(plan, truth(), 0.002, 0.005 * kDeg, 7);
  const ArmCalibrationResult r = calibrate_arm(data, m);
  ASSERT_TRUE(r.usable) << r.solver_report;
  const core::ArmParameters t = truth();
  EXPECT_NEAR(r.arm.l1_m, t.l1_m, 0.01);
  EXPECT_NEAR(r.arm.l2_m, t.l2_m, 0.01);
  EXPECT_NEAR(r.arm.alpha1_rad, t.alpha1_rad, 0.2 * kDeg);
  EXPECT_NEAR(r.arm.alpha2_rad, t.alpha2_rad, 0.2 * kDeg);
  EXPECT_NEAR(r.arm.alpha3_rad, t.alpha3_rad, 0.5 * kDeg);
  EXPECT_NEAR(r.arm.bucket_tip_m, t.bucket_tip_m, 0.01);
  // The nominal file is 4.6 cm and 2 deg away: the solve moved it.
  EXPECT_GT(std::abs(r.arm.l1_m - m.arm.l1_m), 0.03);
  for (int i = 0; i < kArmParams; ++i) {
    EXPECT_TRUE(std::isfinite(r.stddev[static_cast<std::size_t>(i)]))
        << kArmParamNames[static_cast<std::size_t>(i)];
    EXPECT_LT(r.stddev[static_cast<std::size_t>(i)], kArmParamGoal[static_cast<std::size_t>(i)]);
  }
  EXPECT_GE(r.starts_at_best, r.starts_usable / 2);
  EXPECT_LT(r.rms_m, 0.004);
  EXPECT_LE(r.poses_used, 14);
  for (const PairResidual& p : r.residuals) EXPECT_FALSE(p.outlier) << "line " << p.line;
  ASSERT_EQ(r.surfaces.size(), 2u);
  // Fig. 6: the loss surface has its minimum at the optimum (the grid's centre).
  const LossSurface& s = r.surfaces[0];
  const auto n = s.x.size();
  const double centre = s.loss_m2[(n / 2) * n + n / 2];
  for (double v : s.loss_m2) EXPECT_GE(v, centre - 1e-12);
}

TEST(ArmCalibration, NamesAMistypedMeasurementAndIsNotPulledByIt) {
  const core::MachineConfig m = nominal();
  const Plan plan = plan_poses(m, {});
  ArmData data = synthesise(plan, truth(), 0.002, 0.0, 3);
  data.pairs[3].delta_m.x() += 0.25;  // 25 cm typo
  data.pairs[3].line = 42;
  const ArmCalibrationResult r = calibrate_arm(data, m);
  ASSERT_TRUE(r.usable);
  bool named = false;
  for (const std::string& w : r.warnings)
    named = named || w.find("synthetic.csv:42: outlier") != std::string::npos;
  EXPECT_TRUE(named) << format_arm_report(r);
  EXPECT_NEAR(r.arm.l1_m, 5.746, 0.015);
  EXPECT_NEAR(r.arm.l2_m, 2.938, 0.015);
}

TEST(ArmCalibration, WithoutBucketMeasurementsKeepsAlpha3AndTheTip) {
  const core::MachineConfig m = nominal();
  PlanOptions po;
  po.bucket_poses = 0;
  const ArmData data = synthesise(plan_poses(m, po), truth(), 0.002, 0.0, 5);
  const ArmCalibrationResult r = calibrate_arm(data, m);
  ASSERT_TRUE(r.usable);
  EXPECT_FALSE(r.estimated[4]);
  EXPECT_EQ(r.arm.alpha3_rad, m.arm.alpha3_rad);
  EXPECT_EQ(r.arm.bucket_tip_m, m.arm.bucket_tip_m);
  EXPECT_NEAR(r.arm.l1_m, 5.746, 0.01);
}

TEST(ArmCalibration, TooFewPosesIsADataErrorNamingTheFile) {
  const core::MachineConfig m = nominal();
  PlanOptions po;
  po.poses = 3;
  po.bucket_poses = 0;
  ArmData data = synthesise(plan_poses(m, po), truth(), 0.002, 0.0, 1);  // 2 pairs
  try {
    (void)calibrate_arm(data, m);
    FAIL() << "accepted";
  } catch (const DataError& e) {
    EXPECT_EQ(e.file(), "synthetic.csv");
    EXPECT_GT(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("too few stick-end"), std::string::npos) << e.what();
  }
}

TEST(ArmCalibration, ADegenerateSetIsRefused) {
  const core::MachineConfig m = nominal();
  Plan plan;
  for (int i = 0; i < 6; ++i)
    plan.poses.push_back({"S" + std::to_string(i), MeasuredPoint::kStickEnd, {0.3, 1.9, 0.8}});
  const ArmData data = synthesise(plan, truth(), 0.0, 0.0, 1);
  try {
    (void)calibrate_arm(data, m);
    FAIL() << "accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic.csv:2: degenerate pose set"), std::string::npos)
        << e.what();
  }
}

TEST(ArmCalibration, PosesThatBarelyMoveTheStickGiveAWarningNamingTheParameterAndPosesToAdd) {
  const core::MachineConfig m = nominal();
  Plan plan;
  // The boom swings, the stick and bucket stay: l2 and alpha2 are nearly confounded with l1 / alpha1.
  for (int i = 0; i < 6; ++i) {
    plan.poses.push_back(
        {"S" + std::to_string(i), MeasuredPoint::kStickEnd, {-0.3 + 0.2 * i, 1.6 + 0.01 * (i % 2), 0.8}});
  }
  const ArmData data = synthesise(plan, truth(), 0.002, 0.0, 2);
  const ArmCalibrationResult r = calibrate_arm(data, m);
  std::string all;
  for (const std::string& w : r.warnings) all += w + "\n";
  EXPECT_NE(all.find("weakly excited"), std::string::npos) << all;
  EXPECT_NE(all.find("poses that would fix it"), std::string::npos) << all;
  EXPECT_NE(all.find("theta = ("), std::string::npos) << all;
}

TEST(ArmPlan, PosesAreInsideTheSoftLimitsSpreadAndPredictedToMeetTheGoals) {
  const core::MachineConfig m = nominal();
  const Plan plan = plan_poses(m, {});
  ASSERT_EQ(plan.poses.size(), 14u);
  for (const PlannedPose& p : plan.poses) {
    EXPECT_TRUE(core::within_limits(m.limits.joints, p.theta_rad)) << p.id;
  }
  for (std::size_t a = 0; a < plan.poses.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b)
      EXPECT_GT((plan.poses[a].theta_rad - plan.poses[b].theta_rad).norm(), 1e-3);
  }
  for (int i = 0; i < kArmParams; ++i) {
    EXPECT_LT(plan.predicted_stddev[static_cast<std::size_t>(i)], kArmParamGoal[static_cast<std::size_t>(i)])
        << kArmParamNames[static_cast<std::size_t>(i)];
  }
  const std::string csv = plan_to_csv(plan);
  EXPECT_EQ(csv.rfind("format,exc-arm-plan,1\n", 0), 0u);
}

TEST(ArmCalibration, TheMachineFileGetsTheArmAndProvenance) {
  const core::MachineConfig m = nominal();
  const ArmData data = synthesise(plan_poses(m, {}), truth(), 0.002, 0.0, 9);
  const ArmCalibrationResult r = calibrate_arm(data, m);
  const core::MachineConfig out = apply_arm_calibration(m, r, std::string(64, 'a'), "2026-12-15");
  EXPECT_EQ(out.provenance.source, "exc-calibrate-arm");
  EXPECT_EQ(out.provenance.input_digest, "sha256:" + std::string(64, 'a'));
  EXPECT_DOUBLE_EQ(out.provenance.residual_rms_m, r.rms_m);
  EXPECT_EQ(out.arm.l1_m, r.arm.l1_m);
  EXPECT_NO_THROW(core::validate_machine_config(out));
  // The description says what was calibrated when (the first field that differs), the dates too.
  EXPECT_EQ(core::first_difference(out, m), "description");
  EXPECT_EQ(out.description.find("not yet calibrated"), std::string::npos) << out.description;
  EXPECT_NE(out.description.find("arm calibrated 2026-12-15"), std::string::npos) << out.description;
  core::MachineConfig same_words = out;
  same_words.description = m.description;
  EXPECT_EQ(core::first_difference(same_words, m), "provenance.date");
  // A second calibration replaces its own note, it does not pile them up.
  const core::MachineConfig again = apply_arm_calibration(out, r, std::string(64, 'a'), "2026-12-16");
  EXPECT_EQ(again.description.find("2026-12-15"), std::string::npos) << again.description;
  EXPECT_NE(again.description.find("arm calibrated 2026-12-16"), std::string::npos) << again.description;
}

}  // namespace
}  // namespace exc::calib
