// The full procedures against the simulated plant in lock-step: poses from `plan`, phi averaged
// from the inclinometers' SSI2 frames, displacements from sim.truth() plus 2 mm seeded noise; and
// constant-duty sweeps through PLC command frames with theta and omega from the daemon's
// estimator. Loose bounds: the calibration's goals are figures for exc-bench, not thresholds here.
#include <gtest/gtest.h>

#include <numbers>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/joint_fit.hpp"
#include "sim_collect.hpp"

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string plant_file(const std::string& name) {
  return std::string(EXC_SOURCE_DIR) + "/sim/plants/" + name + ".yaml";
}
core::MachineConfig machine(const std::string& name) {
  return core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/" + name + ".yaml");
}

class SimArmCalibration : public ::testing::TestWithParam<const char*> {};

TEST_P(SimArmCalibration, CalibratesTheNominalFileCloseToThePlantsTruth) {
  const core::MachineConfig m = machine(GetParam());
  sim::SimBus bus(testing::plant_without_soil(plant_file(GetParam())), 11);
  const core::ArmParameters t = bus.true_arm_parameters();
  PlanOptions po;
  po.poses = 8;
  po.bucket_poses = 4;
  const ArmData data = testing::collect_arm_data(bus, m, plan_poses(m, po), 0.002, 5);
  const ArmCalibrationResult r = calibrate_arm(data, m);
  ASSERT_TRUE(r.usable) << format_arm_report(r);
  EXPECT_NEAR(r.arm.l1_m, t.l1_m, 0.02) << format_arm_report(r);
  EXPECT_NEAR(r.arm.l2_m, t.l2_m, 0.02);
  EXPECT_NEAR(r.arm.alpha1_rad, t.alpha1_rad, 0.4 * kDeg);
  EXPECT_NEAR(r.arm.alpha2_rad, t.alpha2_rad, 0.4 * kDeg);
  EXPECT_NEAR(r.arm.alpha3_rad, t.alpha3_rad, 1.0 * kDeg);
  // And the daemon's tip estimate improves a lot over random still poses.
  const double nominal_tip = testing::tip_error_mean(bus, m, m.arm, 10, 3);
  const double calibrated_tip = testing::tip_error_mean(bus, m, r.arm, 10, 3);
  EXPECT_LT(calibrated_tip, 0.03);
  EXPECT_LT(calibrated_tip, 0.3 * nominal_tip);
}

INSTANTIATE_TEST_SUITE_P(Plants, SimArmCalibration, ::testing::Values("ze205e", "xe75d"));

TEST(SimJointFit, FitsEveryJointFromSweepsOfTheSimulatedPlant) {
  const core::MachineConfig m = machine("ze205e");
  sim::SimBus bus(testing::plant_without_soil(plant_file("ze205e")), 21);
  const SweepData d = testing::collect_sweeps(bus, m, 0.6, {0.1, 0.18, 0.26, 0.34, 0.45, 0.7, 1.0}, 2.0);
  const JointFitResult r = fit_joints(d, m);
  for (std::size_t j = 0; j < 3; ++j) {
    const JointFit& f = r.joints[j];
    ASSERT_TRUE(f.fitted) << format_joint_report(r);
    EXPECT_LT(f.pwm_error_p95, 0.1) << "joint " << j << "\n" << format_joint_report(r);
    EXPECT_LT(f.seconds_of_motion, 180.0);
    // The plant's valves open between 0.18 and 0.25 (plus hysteresis): the fit finds that.
    EXPECT_GT(f.model.positive.deadzone, 0.15);
    EXPECT_LT(f.model.positive.deadzone, 0.32);
    EXPECT_GT(f.model.negative.deadzone, 0.15);
    EXPECT_LT(f.model.negative.deadzone, 0.32);
  }
  EXPECT_NO_THROW(core::validate_machine_config(apply_joint_fit(m, r, "x", "2026-12-15")));
}

}  // namespace
}  // namespace exc::calib
