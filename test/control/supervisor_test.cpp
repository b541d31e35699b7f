// The safety supervisor, rule by rule (docs/SAFETY.md), as timelines of inputs and expected
// outputs in injected time, like PX4's failsafe_test.cpp. A tiny fake PLC in the rig enables
// when the supervisor asks (one status period late) so the scenarios read like the real link.
#include "exc/control/supervisor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "exc/core/machine_config.hpp"

namespace exc::control {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kCycle = 10 * kMs;

struct Rig {
  Supervisor sup;
  core::EstimatedState est;
  SupervisorInputs in;
  SupervisorOutput out;
  bool plc_follows = true;       // the fake PLC enables when asked and goes neutral otherwise
  bool plc_streaming = true;     // PLC status frames arrive every cycle
  bool teleop_streaming = true;  // teleop commands arrive every cycle
  bool sensors_streaming = true;

  explicit Rig(const SupervisorConfig& c = {}) : sup(c) {
    for (auto& h : est.health) h = core::SensorHealth::kOk;
    est.valid = true;
    est.theta = core::JointVector(0.2, 1.5, 1.0);
    in.now_ns = 1'000 * kMs;
    in.plc.valid = true;
    in.plc.key_on = true;
    in.plc.state = PlcState::kNeutral;
    in.teleop.present = true;
    in.teleop.deadman = true;
    in.teleop.requested_mode = Mode::kJointTeleop;
  }

  const SupervisorOutput& step() {
    in.now_ns += kCycle;
    est.time_ns = in.now_ns;
    if (sensors_streaming) est.sample_age_ns.fill(3 * kMs);
    if (plc_streaming) in.plc.last_valid_ns = in.now_ns - 2 * kMs;
    // A streaming client's samples are accepted in the current control epoch (the gate stamps
    // them); a silent one's last sample keeps the epoch it came in.
    if (teleop_streaming) {
      in.teleop.receive_ns = in.now_ns - 4 * kMs;
      in.teleop.control_epoch = in.control_epoch;
    }
    out = sup.update(est, in);
    // What the PLC will report next cycle.
    if (plc_follows) in.plc.state = out.request_plc_enable ? PlcState::kEnabled : PlcState::kNeutral;
    in.task.enable = false;  // events last one cycle
    in.task.disable = false;
    return out;
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i) step();
  }
  const SupervisorOutput& enable() {
    in.task.enable = true;
    return step();
  }
  // Enable, then one cycle for the PLC to report enabled.
  void engage() {
    enable();
    step();
    ASSERT_TRUE(out.motion_allowed) << to_string(out.inhibit);
  }
};

void expect_stopped(const SupervisorOutput& o) {
  EXPECT_FALSE(o.motion_allowed);
  EXPECT_EQ(o.mode, Mode::kNeutral);
}

// One default per concept: the supervisor's and the estimator's thresholds default to
// the machine file's safety and PLC sections, so a default MachineConfig changes nothing.
TEST(SupervisorSetup, DefaultsAreTheMachineFilesDefaults) {
  const core::MachineConfig m;
  const SupervisorConfig from_file = supervisor_config_from(m);
  const SupervisorConfig defaults;
  EXPECT_EQ(from_file.sensor_stale_periods, defaults.sensor_stale_periods);
  EXPECT_EQ(from_file.teleop_timeout_s, defaults.teleop_timeout_s);
  EXPECT_EQ(from_file.plc_status_timeout_s, defaults.plc_status_timeout_s);
  EXPECT_EQ(from_file.cycle_period_s, defaults.cycle_period_s);
  EXPECT_EQ(from_file.command_deadline_s, defaults.command_deadline_s);
  EXPECT_EQ(from_file.max_plausible_rate_rad_s, defaults.max_plausible_rate_rad_s);
  const core::EstimatorConfig e = core::estimator_config(m);
  const core::EstimatorConfig e_defaults;
  EXPECT_EQ(e.stale_periods, e_defaults.stale_periods);
  EXPECT_EQ(e.max_jump_rad, e_defaults.max_jump_rad);
  EXPECT_EQ(e.max_rate_rad_s, e_defaults.max_rate_rad_s);
  EXPECT_EQ(e.frozen_time_s, e_defaults.frozen_time_s);
  EXPECT_EQ(e.sensor_period_s, e_defaults.sensor_period_s);
}

TEST(SupervisorSetup, IsAPlainCopyableValue) {
  EXPECT_TRUE(std::is_copy_assignable_v<Supervisor>);
  EXPECT_TRUE(std::is_copy_constructible_v<Supervisor>);
  EXPECT_TRUE(std::is_trivially_destructible_v<Supervisor>);  // owns no resources
  EXPECT_EQ(validate(SupervisorConfig{}), nullptr);
}

TEST(SupervisorStartUp, IsNeutralUntilAnExplicitEnable) {
  Rig r;
  for (int i = 0; i < 50; ++i) {
    r.step();
    expect_stopped(r.out);
    EXPECT_FALSE(r.out.request_plc_enable);
    EXPECT_FALSE(r.out.engaged);
    EXPECT_EQ(r.out.inhibit, Fault::kNotEnabled);
    EXPECT_EQ(r.out.fault, Fault::kNone);
  }
}

TEST(SupervisorStartUp, SensorsNotYetSeenBlockEnableButLatchNothing) {
  Rig r;
  for (auto& h : r.est.health) h = core::SensorHealth::kNeverSeen;
  r.est.valid = false;
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kNone);
  EXPECT_EQ(r.out.enable_blocker, Fault::kSensorMissing);
  EXPECT_EQ(r.out.enable_blocker_joint, 0);
  r.enable();
  EXPECT_TRUE(r.out.enable_refused);
  EXPECT_FALSE(r.out.engaged);
}

TEST(SupervisorEnable, ExplicitEnableRequestsPlcEnableAndMovesOncePlcReportsEnabled) {
  Rig r;
  r.step();
  r.enable();
  EXPECT_TRUE(r.out.engaged);
  EXPECT_TRUE(r.out.request_plc_enable);
  expect_stopped(r.out);
  // Rule 9: the sample held in the enable's cycle was sent before it; the next one arms.
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred);
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  EXPECT_EQ(r.out.mode, Mode::kJointTeleop);
  EXPECT_EQ(r.out.inhibit, Fault::kNone);
}

TEST(SupervisorEnable, TeleopSelectsCartesianMode) {
  Rig r;
  r.in.teleop.requested_mode = Mode::kCartesianTeleop;
  r.engage();
  EXPECT_EQ(r.out.mode, Mode::kCartesianTeleop);
  r.in.teleop.requested_mode = Mode::kNeutral;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kNoCommand);
  EXPECT_TRUE(r.out.engaged);
}

TEST(SupervisorEnable, AnEnableWithTheSticksDeflectedWaitsForThemToCentre) {
  Rig r;
  r.in.teleop.axes_neutral = false;  // the operator holds a stick over while enabling
  r.step();
  r.enable();
  r.steps(5);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred);
  EXPECT_TRUE(r.out.engaged);
  r.in.teleop.axes_neutral = true;  // sticks centred: armed
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  r.in.teleop.axes_neutral = false;  // and now a deflection drives
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
}

TEST(SupervisorEnable, ModesTheCallerCannotDriveAreRefused) {
  SupervisorConfig c;
  c.drivable_modes = 1u << static_cast<unsigned>(Mode::kJointTeleop);
  Rig r(c);
  r.in.teleop.requested_mode = Mode::kCartesianTeleop;
  r.step();
  r.enable();
  r.steps(2);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kInvalidRequest);
  r.in.teleop.requested_mode = Mode::kJointTeleop;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
}

TEST(SupervisorEnable, DisableStopsWithoutAFaultAndNeedsANewEnable) {
  Rig r;
  r.engage();
  r.in.task.disable = true;
  r.step();
  expect_stopped(r.out);
  EXPECT_FALSE(r.out.engaged);
  EXPECT_FALSE(r.out.request_plc_enable);
  EXPECT_EQ(r.out.fault, Fault::kNone);
  EXPECT_EQ(r.out.inhibit, Fault::kNotEnabled);
  r.steps(5);
  expect_stopped(r.out);
  r.engage();
}

TEST(SupervisorEnable, DisableWinsOverEnableInTheSameCycle) {
  Rig r;
  r.step();
  r.in.task.enable = true;
  r.in.task.disable = true;
  r.step();
  EXPECT_FALSE(r.out.engaged);
}

// ---- sensors ---------------------------------------------------------------------------------

struct SensorCase {
  core::SensorHealth health;
  Fault fault;
};

// Rule 8 (hand-over): client A engaged and went silent; client B takes control (the gate
// increments the control epoch) and enables with the stick at full deflection. B's enable must
// not inherit A's engagement: disengaged, then a fresh enable that waits for centred sticks.
TEST(SupervisorHandOver, AChangeOfControllingClientDisengagesAndNeedsCentredSticks) {
  Rig r;
  r.in.control_epoch = 1;  // A took control
  r.engage();
  r.teleop_streaming = false;  // A goes silent: the teleop timeout stops motion, still engaged
  r.steps(30);
  expect_stopped(r.out);
  EXPECT_TRUE(r.out.engaged);
  // B takes control after A's lapse, and its first sample is a full boom command.
  r.in.control_epoch = 2;
  r.teleop_streaming = true;
  r.in.teleop.axes_neutral = false;
  r.step();
  expect_stopped(r.out);
  EXPECT_FALSE(r.out.engaged);  // no inherited engagement
  EXPECT_EQ(r.out.inhibit, Fault::kNotEnabled);
  // B's explicit enable engages, but the deflected stick is not obeyed until it centres.
  r.enable();
  r.steps(5);
  expect_stopped(r.out);
  EXPECT_TRUE(r.out.engaged);
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred);
  r.in.teleop.axes_neutral = true;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
}

TEST(SupervisorHandOver, TheSameClientKeepsItsEngagement) {
  Rig r;
  r.in.control_epoch = 4;
  r.engage();
  r.steps(10);
  EXPECT_TRUE(r.out.motion_allowed);
  EXPECT_TRUE(r.out.engaged);
}

TEST(SupervisorHandOver, ControlReleasedDisengages) {
  Rig r;
  r.in.control_epoch = 1;
  r.engage();
  r.in.control_epoch = 2;  // the holder released control (disable) or it went to nobody
  r.step();
  expect_stopped(r.out);
  EXPECT_FALSE(r.out.engaged);
  EXPECT_FALSE(r.out.request_plc_enable);
}

// Rule 8, the sample's epoch: A hands over with its last sample centred and the deadman held,
// still fresh when B enables. It is A's command, not B's: it neither drives nor arms B.
TEST(SupervisorHandOver, ThePreviousHoldersFreshCentredSampleDoesNotArmTheNewHolder) {
  Rig r;
  r.in.control_epoch = 1;
  r.engage();
  r.teleop_streaming = false;  // A's last sample: centred, deadman held, accepted in epoch 1
  r.in.teleop.receive_ns = r.in.now_ns;
  r.in.control_epoch = 2;  // A released control
  r.step();
  EXPECT_FALSE(r.out.engaged);
  r.in.control_epoch = 3;  // B took control and enables 20 ms after A's sample
  r.enable();
  EXPECT_TRUE(r.out.engaged);
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kNoCommand) << to_string(r.out.inhibit);  // A's is no command for B
  // B's own first sample is deflected: no motion; B's centred one arms.
  r.teleop_streaming = true;
  r.in.teleop.axes_neutral = false;
  r.steps(5);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred);
  r.in.teleop.axes_neutral = true;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
  r.in.teleop.axes_neutral = false;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
}

// ---- rule 9: restart from neutral after any interruption ------------------------------------

// The stick is held over through the interruption; motion waits for a centred sample after it.
void expect_needs_neutral(Rig& r, const char* what) {
  r.in.teleop.axes_neutral = false;
  r.in.teleop.deadman = true;
  r.steps(5);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred) << what << ": " << to_string(r.out.inhibit);
  r.in.teleop.axes_neutral = true;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << what << ": " << to_string(r.out.inhibit);
  r.in.teleop.axes_neutral = false;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << what;
}

TEST(SupervisorNeutralStart, TheSampleHeldInTheEnablesCycleDoesNotArm) {
  Rig r;
  r.step();
  r.teleop_streaming = false;  // centred and fresh, but sent before the enable
  r.in.teleop.receive_ns = r.in.now_ns;
  r.enable();
  r.steps(3);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred) << to_string(r.out.inhibit);
  r.teleop_streaming = true;  // the next centred sample arms
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
}

TEST(SupervisorNeutralStart, DeadmanReleasedAndPressedAgainWithTheStickOver) {
  Rig r;
  r.engage();
  r.in.teleop.axes_neutral = false;
  r.step();
  ASSERT_TRUE(r.out.motion_allowed);
  r.in.teleop.deadman = false;
  r.step();
  EXPECT_EQ(r.out.inhibit, Fault::kDeadmanReleased);
  expect_needs_neutral(r, "deadman");
}

TEST(SupervisorNeutralStart, TeleopTimeoutThenRearmWithTheStickOver) {
  Rig r;
  r.engage();
  r.in.teleop.axes_neutral = false;
  r.step();
  r.teleop_streaming = false;
  r.steps(25);
  EXPECT_EQ(r.out.inhibit, Fault::kTeleopTimeout);
  r.teleop_streaming = true;
  r.in.teleop.deadman = false;  // the rearm of rule 4
  r.step();
  expect_needs_neutral(r, "timeout");
}

TEST(SupervisorNeutralStart, ARepeatedEnableWhileEngagedStopsAndReArms) {
  Rig r;
  r.engage();
  r.in.teleop.axes_neutral = false;
  r.step();
  ASSERT_TRUE(r.out.motion_allowed);
  r.enable();
  EXPECT_TRUE(r.out.engaged);
  EXPECT_FALSE(r.out.enable_refused);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kSticksNotCentred);
  expect_needs_neutral(r, "repeated enable");
}

TEST(SupervisorNeutralStart, AFaultThenEnableWithTheStickOver) {
  Rig r;
  r.engage();
  r.in.plc.operator_lever = true;
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kOperatorOverride);
  r.in.plc.operator_lever = false;
  r.in.teleop.axes_neutral = false;
  r.step();
  r.enable();
  EXPECT_TRUE(r.out.engaged);
  expect_needs_neutral(r, "fault");
}

TEST(SupervisorNeutralStart, ARefusedModeWithTheStickOverIsAnInterruption) {
  SupervisorConfig c;
  c.drivable_modes = 1u << static_cast<unsigned>(Mode::kJointTeleop);
  Rig r(c);
  r.engage();
  r.in.teleop.requested_mode = Mode::kCartesianTeleop;  // refused, stick over
  r.in.teleop.axes_neutral = false;
  r.step();
  EXPECT_EQ(r.out.inhibit, Fault::kInvalidRequest);
  r.in.teleop.requested_mode = Mode::kJointTeleop;
  expect_needs_neutral(r, "refused mode");
}

TEST(SupervisorNeutralStart, AStoppedAutomationTaskIsAnInterruption) {
  Rig r;
  r.engage();
  r.in.task.automation_mode = Mode::kTrajectory;
  r.step();
  ASSERT_TRUE(r.out.motion_allowed);
  r.in.teleop.deadman = false;  // stops the task: abort
  r.step();
  EXPECT_TRUE(r.out.abort_task);
  r.in.task.automation_mode = Mode::kNeutral;  // the task layer withdrew it
  expect_needs_neutral(r, "automation stopped");
}

TEST(SupervisorNeutralStart, WaitingForThePlcIsNotAnInterruption) {
  Rig r;
  r.plc_follows = false;  // the PLC reports enabled two cycles after the request
  r.step();
  r.enable();
  r.step();  // a centred sample after the enable, the PLC still neutral
  EXPECT_EQ(r.out.inhibit, Fault::kPlcNotEnabled);
  r.in.teleop.axes_neutral = false;
  r.step();
  EXPECT_EQ(r.out.inhibit, Fault::kPlcNotEnabled);
  r.in.plc.state = PlcState::kEnabled;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
}

TEST(SupervisorNeutralStart, ANeutralCommandSelectingNoModeIsNotAnInterruption) {
  Rig r;
  r.engage();
  r.in.teleop.requested_mode = Mode::kNeutral;  // deadman held, sticks centred, no mode
  r.steps(3);
  EXPECT_EQ(r.out.inhibit, Fault::kNoCommand);
  r.in.teleop.requested_mode = Mode::kJointTeleop;
  r.in.teleop.axes_neutral = false;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
}

TEST(SupervisorNeutralStart, AutomationHeldWithCentredSticksRunsOnThroughItsOwnStart) {
  Rig r;
  r.engage();
  r.in.task.automation_mode = Mode::kDig;
  for (int i = 0; i < 20; ++i) {
    r.step();
    EXPECT_TRUE(r.out.motion_allowed) << i << ": " << to_string(r.out.inhibit);
  }
}

class SupervisorSensorHealth : public ::testing::TestWithParam<SensorCase> {};

TEST_P(SupervisorSensorHealth, FaultsThatSensorInTheSameCycleLatchedUntilClearedAndEnabled) {
  for (int sensor = 0; sensor < core::kSensorCount; ++sensor) {
    Rig r;
    r.engage();
    r.est.health[static_cast<std::size_t>(sensor)] = GetParam().health;
    r.est.valid = false;
    r.step();
    expect_stopped(r.out);
    EXPECT_EQ(r.out.fault, GetParam().fault) << "sensor " << sensor;
    EXPECT_EQ(r.out.fault_joint, sensor);
    EXPECT_EQ(r.out.fault_time_ns, r.in.now_ns);
    EXPECT_FALSE(r.out.request_plc_enable);
    // Refused while present.
    r.enable();
    EXPECT_TRUE(r.out.enable_refused);
    EXPECT_EQ(r.out.enable_blocker, GetParam().fault);
    // Healthy again: still latched until the operator enables.
    r.est.health[static_cast<std::size_t>(sensor)] = core::SensorHealth::kOk;
    r.est.valid = true;
    r.steps(10);
    expect_stopped(r.out);
    EXPECT_EQ(r.out.fault, GetParam().fault);
    EXPECT_EQ(r.out.inhibit, GetParam().fault);
    EXPECT_EQ(r.out.enable_blocker, Fault::kNone);
    r.engage();
    EXPECT_EQ(r.out.fault, Fault::kNone);
    EXPECT_EQ(r.out.fault_joint, kNoJoint);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryHealthVerdict, SupervisorSensorHealth,
                         ::testing::Values(SensorCase{core::SensorHealth::kStale, Fault::kSensorStale},
                                           SensorCase{core::SensorHealth::kFrozen, Fault::kSensorFrozen},
                                           SensorCase{core::SensorHealth::kJump, Fault::kSensorJump},
                                           SensorCase{core::SensorHealth::kError, Fault::kSensorError},
                                           SensorCase{core::SensorHealth::kNeverSeen,
                                                      Fault::kSensorMissing}));

TEST(SupervisorSensors, SampleOlderThanTwoAndAHalfPeriodsIsStaleEvenIfTheEstimatorSaysOk) {
  Rig r;
  r.engage();
  r.sensors_streaming = false;
  r.est.sample_age_ns = {3 * kMs, 3 * kMs, 25 * kMs, 3 * kMs};  // exactly 2.5 periods: still fresh
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  r.est.sample_age_ns[2] = 26 * kMs;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kSensorStale);
  EXPECT_EQ(r.out.fault_joint, 2);
  // The numbers for the fault text: that sample's age and the limit (2.5 periods of 10 ms).
  EXPECT_NEAR(r.out.fault_value, 0.026, 1e-9);
  EXPECT_NEAR(r.out.fault_limit, 0.025, 1e-9);
}

TEST(SupervisorSensors, EveryFaultCarriesItsNumbersAndAnEnableAfterwardsClearsThem) {
  Rig r;
  r.engage();
  r.est.theta[1] = 3.5;  // beyond the plausible stick range
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kAngleImplausible);
  EXPECT_EQ(r.out.fault_joint, 1);
  EXPECT_EQ(r.out.fault_value, 3.5);
  EXPECT_EQ(r.out.fault_limit, SupervisorConfig{}.plausible_range.upper[1]);
  r.est.theta[1] = 1.5;
  r.engage();
  EXPECT_TRUE(std::isnan(r.out.fault_value));
  r.est.omega[0] = -9.0;
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kRateImplausible);
  EXPECT_EQ(r.out.fault_value, -9.0);
  EXPECT_EQ(r.out.fault_limit, SupervisorConfig{}.max_plausible_rate_rad_s);
  // A sensor never heard has no age; the enable blocker says which one.
  r.est.omega[0] = 0.0;
  r.est.health[3] = core::SensorHealth::kNeverSeen;
  r.est.sample_age_ns[3] = core::kNeverHeardNs;
  r.est.valid = false;
  r.sensors_streaming = false;
  r.enable();
  EXPECT_TRUE(r.out.enable_refused);
  EXPECT_EQ(r.out.enable_blocker, Fault::kSensorMissing);
  EXPECT_EQ(r.out.enable_blocker_joint, 3);
  EXPECT_TRUE(std::isnan(r.out.enable_blocker_value));
}

TEST(SupervisorSensors, AnEstimateNotOfThisCycleIsInvalid) {
  Rig r;
  r.engage();
  // The estimator did not run: its time stamp and sample ages are from 30 ms ago.
  r.in.now_ns += kCycle;
  r.est.time_ns = r.in.now_ns - 30 * kMs;
  r.in.plc.last_valid_ns = r.in.now_ns;
  r.in.teleop.receive_ns = r.in.now_ns;
  r.out = r.sup.update(r.est, r.in);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kSensorStale);  // 30 + 3 ms > 25 ms: the sensors are judged first
  EXPECT_NE(r.out.conditions & fault_bit(Fault::kEstimatorInvalid), 0u);
}

TEST(SupervisorSensors, EstimatorInvalidFlagFaults) {
  Rig r;
  r.engage();
  r.est.valid = false;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kEstimatorInvalid);
}

TEST(SupervisorSensors, ImplausibleAngleFaultsThatJoint) {
  Rig r;
  r.engage();
  r.est.theta[1] = 3.0;  // stick beyond its range + margin (2.81 rad)
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kAngleImplausible);
  EXPECT_EQ(r.out.fault_joint, 1);
}

TEST(SupervisorSensors, ImplausibleRateFaultsThatJoint) {
  Rig r;
  r.engage();
  // The one default, shared with the machine file's safety section (config_structs.hpp).
  const double max_rate = core::SafetyConfig{}.max_sensor_rate_rad_s;
  EXPECT_EQ(SupervisorConfig{}.max_plausible_rate_rad_s, max_rate);
  r.est.omega[2] = -(max_rate - 0.1);
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);  // fast, but possible
  r.est.omega[2] = -(max_rate + 0.1);
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kRateImplausible);
  EXPECT_EQ(r.out.fault_joint, 2);
}

// Rule 10: an accelerometer-only sensor on a moving arm may read an implausible angle or rate for
// up to misreading_time_s; beyond that, and at once for a fused (or a still) sensor, it is a fault.
TEST(SupervisorSensors, AnImplausibleRateFromADynamicAccelerometerSensorFaultsOnlyOnceItPersists) {
  Rig r;
  r.engage();
  const double window = SupervisorConfig{}.misreading_time_s;
  const int cycles = static_cast<int>(std::lround(window * 1e9 / static_cast<double>(kCycle)));
  r.est.dynamic[2] = true;  // the bucket sensor: theta_3 and its rate come from stick and bucket
  r.est.omega[2] = 6.0;
  r.steps(cycles);
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
  r.steps(2);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kRateImplausible);
  EXPECT_EQ(r.out.fault_joint, 2);
}

TEST(SupervisorSensors, ABreakInTheImplausibleRateRestartsTheWindowAndAStillSensorFaultsAtOnce) {
  Rig r;
  r.engage();
  const double window = SupervisorConfig{}.misreading_time_s;
  const int cycles = static_cast<int>(std::lround(window * 1e9 / static_cast<double>(kCycle)));
  r.est.dynamic[0] = true;  // the boom sensor: theta_1 and theta_2
  r.est.theta[1] = 3.5;     // beyond the plausible range
  r.steps(cycles - 5);
  r.est.theta[1] = 1.5;  // back: the misreading ended
  r.step();
  r.est.theta[1] = 3.5;
  r.steps(cycles - 5);
  EXPECT_TRUE(r.out.motion_allowed) << to_string(r.out.inhibit);
  r.est.dynamic[0] = false;  // the arm has been still for the window: the reading is the tilt
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kAngleImplausible);
  EXPECT_EQ(r.out.fault_joint, 1);
}

TEST(SupervisorSensors, NonFiniteAngleIsImplausible) {
  Rig r;
  r.engage();
  r.est.theta[0] = std::numeric_limits<double>::quiet_NaN();
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kAngleImplausible);
  EXPECT_EQ(r.out.fault_joint, 0);
}

// ---- PLC -------------------------------------------------------------------------------------

TEST(SupervisorPlc, WatchdogTrippedWhileEnabledFaults) {
  Rig r;
  r.engage();
  r.plc_follows = false;
  r.in.plc.state = PlcState::kWatchdog;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kPlcWatchdog);
  EXPECT_FALSE(r.out.request_plc_enable);
}

TEST(SupervisorPlc, WatchdogStateFromBeforeTheEnableIsClearedByOurEnableRequest) {
  // After a daemon restart the PLC sits in watchdog state until it sees an enable request: that
  // must not refuse the enable that is needed to clear it.
  Rig r;
  r.plc_follows = false;
  r.in.plc.state = PlcState::kWatchdog;
  r.steps(3);
  EXPECT_EQ(r.out.enable_blocker, Fault::kNone);
  r.enable();
  EXPECT_TRUE(r.out.engaged);
  r.step();  // the PLC has not reacted yet: within its grace time
  EXPECT_TRUE(r.out.engaged);
  EXPECT_EQ(r.out.inhibit, Fault::kPlcNotEnabled);
  r.in.plc.state = PlcState::kEnabled;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
}

TEST(SupervisorPlc, PlcThatDoesNotEnableWithinItsGraceTimeFaults) {
  Rig r;
  r.plc_follows = false;
  r.step();
  r.enable();
  const std::int64_t t0 = r.in.now_ns;
  while (r.in.now_ns - t0 < 200 * kMs) {
    r.step();
    ASSERT_TRUE(r.out.engaged) << (r.in.now_ns - t0) / kMs << " ms";
    EXPECT_EQ(r.out.inhibit, Fault::kPlcNotEnabled);
  }
  r.step();  // 210 ms
  EXPECT_FALSE(r.out.engaged);
  EXPECT_EQ(r.out.fault, Fault::kPlcNotEnabled);
}

TEST(SupervisorPlc, PlcDroppingToNeutralWhileEnabledFaults) {
  Rig r;
  r.engage();
  r.plc_follows = false;
  r.in.plc.state = PlcState::kNeutral;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kPlcNotEnabled);
}

TEST(SupervisorPlc, EStopStateOrInputFaultsAndBlocksEnableUntilReleased) {
  for (bool by_input : {false, true}) {
    Rig r;
    r.engage();
    r.plc_follows = false;
    if (by_input) {
      r.in.plc.estop_input = true;
    } else {
      r.in.plc.state = PlcState::kEStop;
    }
    r.step();
    expect_stopped(r.out);
    EXPECT_EQ(r.out.fault, Fault::kPlcEStop);
    r.enable();
    EXPECT_TRUE(r.out.enable_refused);
    EXPECT_EQ(r.out.enable_blocker, Fault::kPlcEStop);
    r.in.plc.estop_input = false;
    r.in.plc.state = PlcState::kNeutral;
    r.plc_follows = true;
    r.step();
    EXPECT_EQ(r.out.fault, Fault::kPlcEStop);  // still latched
    r.engage();
  }
}

TEST(SupervisorPlc, StatusOlderThan100MsFaults) {
  Rig r;
  r.engage();
  r.plc_streaming = false;  // last status at now - 2 ms
  const std::int64_t last = r.in.plc.last_valid_ns;
  while (r.in.now_ns + kCycle - last <= 100 * kMs) {
    r.step();
    ASSERT_TRUE(r.out.motion_allowed) << (r.in.now_ns - last) / kMs << " ms";
  }
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kPlcStatusStale);
  EXPECT_GT(r.in.now_ns - last, 100 * kMs);
  EXPECT_LE(r.in.now_ns - last, 110 * kMs);
}

TEST(SupervisorPlc, NoStatusEverBlocksEnable) {
  Rig r;
  r.in.plc.valid = false;
  r.enable();
  EXPECT_TRUE(r.out.enable_refused);
  EXPECT_EQ(r.out.enable_blocker, Fault::kPlcStatusStale);
}

TEST(SupervisorPlc, KeyOffFaults) {
  Rig r;
  r.engage();
  r.in.plc.key_on = false;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kPlcKeyOff);
}

// ---- operator override -------------------------------------------------------------------------

TEST(SupervisorOperator, CabLeverMakesAutomationYieldAtOnceUntilReleasedAndEnabled) {
  Rig r;
  r.engage();
  r.in.task.automation_mode = Mode::kDig;
  r.step();
  EXPECT_EQ(r.out.mode, Mode::kDig);
  r.in.plc.operator_lever = true;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kOperatorOverride);
  EXPECT_TRUE(r.out.abort_task);
  // While the operator holds the lever, enabling is refused.
  r.enable();
  EXPECT_TRUE(r.out.enable_refused);
  EXPECT_EQ(r.out.enable_blocker, Fault::kOperatorOverride);
  r.in.plc.operator_lever = false;
  r.steps(3);
  EXPECT_EQ(r.out.fault, Fault::kOperatorOverride);
  expect_stopped(r.out);
  // Enabled again, the dig request that was left standing is not resumed.
  r.enable();
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kAutomationBlocked);
  EXPECT_TRUE(r.out.abort_task);
  r.in.task.automation_mode = Mode::kNeutral;
  r.step();
  EXPECT_EQ(r.out.mode, Mode::kJointTeleop);
  r.in.task.automation_mode = Mode::kDig;  // a new task
  r.step();
  EXPECT_EQ(r.out.mode, Mode::kDig);
}

TEST(SupervisorOperator, CabLeverAlsoStopsRemoteTeleop) {
  Rig r;
  r.engage();
  r.in.plc.operator_lever = true;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kOperatorOverride);
}

// ---- teleop ------------------------------------------------------------------------------------

TEST(SupervisorTeleop, CommandOlderThan200MsStopsWithoutLatchingAndNeedsDeadmanRearm) {
  Rig r;
  r.engage();
  r.teleop_streaming = false;
  const std::int64_t last = r.in.teleop.receive_ns;
  while (r.in.now_ns + kCycle - last <= 200 * kMs) {
    r.step();
    ASSERT_TRUE(r.out.motion_allowed) << (r.in.now_ns - last) / kMs << " ms";
  }
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kTeleopTimeout);
  EXPECT_EQ(r.out.fault, Fault::kNone);  // not latched
  EXPECT_TRUE(r.out.engaged);
  EXPECT_TRUE(r.out.request_plc_enable);
  // The link comes back with the deadman still held: no surprise motion.
  r.teleop_streaming = true;
  r.steps(3);
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kDeadmanRearm);
  r.in.teleop.deadman = false;
  r.step();
  EXPECT_EQ(r.out.inhibit, Fault::kDeadmanReleased);
  r.in.teleop.deadman = true;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  EXPECT_EQ(r.out.mode, Mode::kJointTeleop);
}

TEST(SupervisorTeleop, TimeoutWithDeadmanReleasedNeedsNoRearm) {
  Rig r;
  r.engage();
  r.in.teleop.deadman = false;
  r.step();
  r.teleop_streaming = false;
  r.steps(25);
  EXPECT_EQ(r.out.inhibit, Fault::kTeleopTimeout);
  r.teleop_streaming = true;
  r.in.teleop.deadman = true;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
}

TEST(SupervisorTeleop, DeadmanReleaseStopsInTheSameCycleAndPressResumes) {
  Rig r;
  r.engage();
  r.in.teleop.deadman = false;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kDeadmanReleased);
  EXPECT_EQ(r.out.fault, Fault::kNone);
  EXPECT_TRUE(r.out.engaged);
  r.in.teleop.deadman = true;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
}

TEST(SupervisorTeleop, NoTeleopClientMeansNoMotion) {
  Rig r;
  r.in.teleop.present = false;
  r.enable();
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kNoCommand);
}

TEST(SupervisorTeleop, ReceiveTimeInTheFutureBeyondOneCycleIsNotFresh) {
  Rig r;
  r.engage();
  r.teleop_streaming = false;
  r.in.teleop.receive_ns = r.in.now_ns + kCycle + 5 * kMs;  // stamped mid-cycle: fine
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  r.in.teleop.receive_ns = r.in.now_ns + 50 * kMs;
  r.step();
  EXPECT_EQ(r.out.inhibit, Fault::kTeleopTimeout);
}

TEST(SupervisorTeleop, TeleopMayNotSelectAnAutomationMode) {
  Rig r;
  r.engage();
  r.in.teleop.requested_mode = Mode::kDig;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kInvalidRequest);
}

// ---- automation --------------------------------------------------------------------------------

TEST(SupervisorAutomation, TaskModeWinsOverTeleopAndNeedsTheDeadman) {
  Rig r;
  r.engage();
  r.in.task.automation_mode = Mode::kGrade;
  r.step();
  EXPECT_EQ(r.out.mode, Mode::kGrade);
  r.in.teleop.deadman = false;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kDeadmanReleased);
  EXPECT_TRUE(r.out.abort_task);
  r.in.teleop.deadman = true;
  r.step();  // cancelled, not paused
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kAutomationBlocked);
}

TEST(SupervisorAutomation, WithoutDeadmanRequirementRunsWithoutTeleop) {
  SupervisorConfig c;
  c.automation_requires_deadman = false;
  Rig r(c);
  r.in.teleop.present = false;
  r.in.task.automation_mode = Mode::kCalibrationSweep;
  r.enable();  // enable and task together: waiting for the PLC is not an abort
  EXPECT_FALSE(r.out.abort_task);
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  EXPECT_EQ(r.out.mode, Mode::kCalibrationSweep);
}

TEST(SupervisorAutomation, TaskMayNotSelectATeleopMode) {
  Rig r;
  r.engage();
  r.in.task.automation_mode = Mode::kJointTeleop;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.inhibit, Fault::kInvalidRequest);
}

TEST(SupervisorAutomation, FaultDuringAutomationAbortsTheTask) {
  Rig r;
  r.engage();
  r.in.task.automation_mode = Mode::kTrajectory;
  r.step();
  EXPECT_EQ(r.out.mode, Mode::kTrajectory);
  r.in.bus_off = true;
  r.step();
  expect_stopped(r.out);
  EXPECT_TRUE(r.out.abort_task);
  EXPECT_EQ(r.out.fault, Fault::kBusOff);
}

// ---- the loop and the bus ---------------------------------------------------------------------

TEST(SupervisorLoop, ACommandGapBeyondThePlcDeadlineFaultsOneWithinItDoesNot) {
  Rig r;
  r.engage();
  const SupervisorConfig c;
  // A 40 ms gap (a 30 ms stall on a 10 ms period) is inside the PLC's 50 ms: no fault.
  r.in.command_gap_ns = static_cast<std::int64_t>(c.command_deadline_s * 1e9) - 10'000'000;
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  r.in.command_gap_ns = static_cast<std::int64_t>(c.command_deadline_s * 1e9);  // at the deadline: on time
  r.step();
  EXPECT_TRUE(r.out.motion_allowed);
  r.in.command_gap_ns = static_cast<std::int64_t>(c.command_deadline_s * 1e9) + 1'000'000;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kOverrun);
  EXPECT_DOUBLE_EQ(r.out.fault_limit, c.command_deadline_s);
  EXPECT_NEAR(r.out.fault_value, c.command_deadline_s + 0.001, 1e-12);
  r.in.command_gap_ns = 10'000'000;
  r.steps(3);
  EXPECT_EQ(r.out.fault, Fault::kOverrun);
  expect_stopped(r.out);
  r.engage();
}

TEST(SupervisorLoop, BusOffFaultsAndBlocksEnableWhilePresent) {
  Rig r;
  r.engage();
  r.in.bus_off = true;
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kBusOff);
  r.enable();
  EXPECT_TRUE(r.out.enable_refused);
  r.in.bus_off = false;
  r.engage();
}

TEST(SupervisorLoop, TimeGoingBackwardsFaults) {
  Rig r;
  r.engage();
  r.in.now_ns -= 3 * kCycle;  // step() adds one cycle: net two cycles back
  r.step();
  expect_stopped(r.out);
  EXPECT_EQ(r.out.fault, Fault::kClockError);
}

// ---- latching details --------------------------------------------------------------------------

TEST(SupervisorLatch, FirstFaultIsKeptAndEveryConditionIsReported) {
  Rig r;
  r.engage();
  r.in.command_gap_ns = 500'000'000;
  r.step();
  r.in.bus_off = true;
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kOverrun);
  EXPECT_NE(r.out.conditions & fault_bit(Fault::kBusOff), 0u);
  EXPECT_NE(r.out.conditions & fault_bit(Fault::kOverrun), 0u);
  EXPECT_EQ(r.out.conditions & fault_bit(Fault::kSensorStale), 0u);
}

TEST(SupervisorLatch, AnEnableInTheCycleOfTheFaultDoesNotClearIt) {
  Rig r;
  r.engage();
  r.plc_follows = false;
  r.in.plc.state = PlcState::kWatchdog;  // a fault that does not block enables
  r.in.task.enable = true;
  r.step();
  EXPECT_FALSE(r.out.engaged);
  EXPECT_TRUE(r.out.enable_refused);
  EXPECT_EQ(r.out.fault, Fault::kPlcWatchdog);
  EXPECT_EQ(r.out.enable_blocker, Fault::kPlcWatchdog);
  r.plc_follows = true;
  r.engage();  // a later enable does
}

TEST(SupervisorLatch, InvalidConfigurationRefusesEverything) {
  SupervisorConfig c;
  c.teleop_timeout_s = -1.0;
  EXPECT_NE(validate(c), nullptr);
  Rig r(c);
  r.enable();
  EXPECT_TRUE(r.out.enable_refused);
  EXPECT_EQ(r.out.enable_blocker, Fault::kConfigInvalid);
}

TEST(SupervisorLatch, SameInputsGiveTheSameOutputs) {
  Rig a;
  a.engage();
  Rig b = a;  // a snapshot of supervisor and inputs
  for (int i = 0; i < 40; ++i) {
    if (i == 10) a.in.teleop.deadman = b.in.teleop.deadman = false;
    if (i == 20) a.in.command_gap_ns = b.in.command_gap_ns = 90'000'000;
    a.step();
    b.step();
    ASSERT_EQ(a.out.motion_allowed, b.out.motion_allowed);
    ASSERT_EQ(a.out.inhibit, b.out.inhibit);
    ASSERT_EQ(a.out.fault, b.out.fault);
  }
  EXPECT_EQ(a.out.fault, Fault::kOverrun);
}

TEST(SupervisorLatch, ResetReturnsToStartUp) {
  Rig r;
  r.engage();
  r.in.bus_off = true;
  r.step();
  r.sup.reset();
  r.in.bus_off = false;
  r.step();
  EXPECT_EQ(r.out.fault, Fault::kNone);
  EXPECT_EQ(r.out.inhibit, Fault::kNotEnabled);
}

TEST(SupervisorConfigFrom, MirrorsTheMachineFilesSafetySettings) {
  core::MachineConfig m;
  m.safety.teleop_timeout_s = 0.3;
  m.safety.sensor_stale_periods = 3.0;
  m.plc.watchdog_s = 0.08;
  m.plc.status_timeout_s = 0.15;
  m.sensors.sensor[2].period_s = 0.02;
  const SupervisorConfig c = supervisor_config_from(m, 0.25);
  EXPECT_EQ(validate(c), nullptr);
  EXPECT_EQ(c.teleop_timeout_s, 0.3);
  EXPECT_EQ(c.sensor_stale_periods, 3.0);
  EXPECT_EQ(c.command_deadline_s, 0.08);
  EXPECT_EQ(c.plc_status_timeout_s, 0.15);
  EXPECT_EQ(c.sensor_period_s[2], 0.02);
  EXPECT_DOUBLE_EQ(c.plausible_range.upper[1], m.limits.joints.upper[1] + 0.25);
  EXPECT_DOUBLE_EQ(c.plausible_range.lower[0], m.limits.joints.lower[0] - 0.25);
}

}  // namespace
}  // namespace exc::control
