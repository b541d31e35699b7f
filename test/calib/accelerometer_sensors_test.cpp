// Sensors without a gyro, closed loop: ze205e with accelerometer-only inclinometers (the plant's
// `model: accelerometer`, dynamic_compensation 0: a plain static inclinometer that reads its site's
// acceleration as tilt) commissioned end to end through the in-process daemon (exc-bench's
// LockstepRig and RigLink: the ControlLoop excavatord runs, CAN frames to the simulated plant), judged
// by the plant's truth; and the supervisor's sensor faults (a real jump, a stuck sensor) still
// stopping the arm within their bounds, with accelerometer sensors and with fused ones.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/joint_fit.hpp"
#include "exc/rig/lockstep_rig.hpp"
#include "exc/rig/plant_source.hpp"

namespace exc::calib {
namespace {

sim::PlantConfig plant(bool accelerometer) {
  sim::PlantConfig p =
      rig::without_soil(rig::load_plant_source(std::string(EXC_SOURCE_DIR) + "/sim/plants/ze205e.yaml"));
  if (accelerometer) {
    p.inclinometer.model = sim::InclinometerModel::kAccelerometer;
    p.inclinometer.dynamic_compensation = 0.0;
  }
  return p;
}

// The nominal file, saying what is mounted (sensors.*.model).
core::MachineConfig nominal(bool accelerometer) {
  core::MachineConfig m =
      core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml");
  for (core::SensorMapping& s : m.sensors.sensor)
    s.model = accelerometer ? core::SensorModel::kAccelerometer : core::SensorModel::kFused;
  return m;
}

class Silent final : public Operator {
 public:
  void say(const std::string&) override {}
  std::optional<std::string> ask(const std::string&) override { return std::nullopt; }
};

TEST(AccelerometerSensors, Ze205eIsCommissionedEndToEndAndTheArmMatchesTheTruth) {
  const sim::PlantConfig p = plant(true);
  const core::MachineConfig nom = nominal(true);
  core::MachineConfig calibrated;
  core::ArmParameters truth;
  {
    rig::LockstepRig rig(p, nom, 42);
    rig::RigLink link(rig);
    PlanOptions po;
    po.poses = 8;
    po.bucket_poses = 4;
    ArmCollectOptions ao;
    ao.drive = true;
    ao.sim_truth = true;
    ao.seed = 1042;
    Silent op;
    const ArmCollectResult arm = collect_arm(link, nom, plan_poses(nom, po), ao, op);
    ASSERT_TRUE(arm.complete) << arm.reason;
    const ArmCalibrationResult fit = calibrate_arm(arm.data, nom);
    ASSERT_TRUE(fit.usable) << format_arm_report(fit);
    truth = rig.sim.true_arm_parameters();
    // The goal the fused sensors meet (arm_calibration_test, collect_test): 2 cm on each length.
    EXPECT_NEAR(fit.arm.l1_m, truth.l1_m, 0.02) << format_arm_report(fit);
    EXPECT_NEAR(fit.arm.l2_m, truth.l2_m, 0.02) << format_arm_report(fit);
    calibrated = apply_arm_calibration(nom, fit, "test", "2026-01-01");
  }
  {
    rig::LockstepRig rig(p, calibrated, 43);
    rig::RigLink link(rig);
    const SweepCollectResult sweeps = collect_sweeps(link, calibrated, SweepCollectOptions{});
    ASSERT_TRUE(sweeps.complete) << sweeps.reason;
    const JointFitResult jf = fit_joints(sweeps.data, calibrated);
    // The goal is 0.012 at worst; what the plain accelerometer reaches here is ~0.13 (its
    // readings while the joint moves carry the centripetal and ringing artefacts the fit sees).
    // This bounds what is reached, so that it cannot get worse unnoticed.
    std::cout << "accelerometer-only ze205e: pwm_error_p95 " << jf.pwm_error_p95 << "\n";
    EXPECT_LT(jf.pwm_error_p95, 0.2);
  }
}

// A fault injected while every joint moves in joint teleop (as exc-bench safety_latency does);
// returns the time [s] from the injection to the daemon's neutral, NaN if it did not stop in 3 s.
template <class Inject>
double time_to_neutral(bool accelerometer, Inject inject, control::Fault& fault) {
  rig::LockstepRig rig(plant(accelerometer), nominal(accelerometer), 5);
  EXPECT_TRUE(rig.engage());
  rig.commands.teleop({0.4, 0.4, 0.4}, true);
  rig.run(rig.runner.cycles_in(0.3));
  EXPECT_FALSE(rig.neutral()) << "the arm is not moving before the fault";
  const double t0 = rig.t_s();
  inject(rig);
  for (int i = 0; i < 300; ++i) {
    rig.cycle();
    if (rig.neutral()) {
      fault = rig.loop.supervision().fault;
      return rig.t_s() - t0;
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(AccelerometerSensors, AStuckSensorFaultsWithinFrozenTimeOnBothSensorKinds) {
  const double frozen = nominal(true).safety.frozen_time_s;
  for (const bool accel : {false, true}) {
    control::Fault f = control::Fault::kNone;
    const double t = time_to_neutral(
        accel, [](rig::LockstepRig& g) { g.sim.set_sensor_fault(1, sim::SensorFault::kFrozen); }, f);
    EXPECT_EQ(f, control::Fault::kSensorFrozen) << (accel ? "accelerometer" : "fused");
    // frozen_time from the last changed frame, the next frame (period + CAN delay), one cycle.
    EXPECT_LE(t, frozen + 0.01 + 0.005 + 0.01 + 1e-9) << (accel ? "accelerometer" : "fused");
  }
}

TEST(AccelerometerSensors, ARealJumpFaultsWithinItsBoundOnBothSensorKinds) {
  const core::MachineConfig m = nominal(true);
  // Fused: a step beyond max_jump faults at the next frame. Accelerometer on a moving arm: the
  // step opens a misreading episode; the reading does not come back, so it faults a quarter of
  // misreading_time_s after the excess ends (docs/SAFETY.md gives the bound).
  const std::array<std::pair<bool, double>, 2> cases{
      {{false, 0.01 + 0.005 + 0.01 + 1e-9}, {true, 0.1 + 0.25 * m.safety.misreading_time_s + 0.02}}};
  for (const auto& [accel, bound] : cases) {
    control::Fault f = control::Fault::kNone;
    const double t = time_to_neutral(
        accel, [](rig::LockstepRig& g) { g.sim.add_sensor_jump(0, 0.6); }, f);
    EXPECT_EQ(f, control::Fault::kSensorJump) << (accel ? "accelerometer" : "fused");
    EXPECT_LE(t, bound) << (accel ? "accelerometer" : "fused");
    std::cout << (accel ? "accelerometer" : "fused") << ": 0.6 rad boom jump -> neutral after " << t
              << " s\n";
  }
}

}  // namespace
}  // namespace exc::calib
