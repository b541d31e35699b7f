// The collect procedure of exc-calibrate-arm through the daemon: the in-process lock-step daemon
// (exc_rig's LockstepRig and its RigLink: the ControlLoop excavatord runs, CAN frames to the
// simulated plant), the tool driving the arm by joint teleop, displacements from the plant's
// truth plus 2 mm noise. And what happens on bad input: garbage typed by the operator, a fault
// in the middle of the poses, a plan outside the soft limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/joint_fit.hpp"
#include "exc/rig/lockstep_rig.hpp"
#include "exc/rig/plant_source.hpp"

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string plant_file(const std::string& name) {
  return std::string(EXC_SOURCE_DIR) + "/sim/plants/" + name + ".yaml";
}
core::MachineConfig machine_file(const std::string& name) {
  return core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/" + name + ".yaml");
}

/// An operator whose lines are given in advance; records what the tool said.
class ScriptedOperator final : public Operator {
 public:
  explicit ScriptedOperator(std::vector<std::string> lines = {}) : lines_(std::move(lines)) {}
  void say(const std::string& text) override { said += text + "\n"; }
  std::optional<std::string> ask(const std::string& prompt) override {
    said += prompt + "\n";
    if (next_ >= lines_.size()) return std::nullopt;
    return lines_[next_++];
  }
  std::string said;

 private:
  std::vector<std::string> lines_;
  std::size_t next_ = 0;
};

/// The nominal machine file believed by an in-process daemon on the plant (in air).
struct Machine {
  explicit Machine(const std::string& name, std::uint64_t seed = 7)
      : nominal(machine_file(name)),
        rig(rig::without_soil(rig::load_plant_source(plant_file(name))), nominal, seed),
        link(rig) {}
  core::MachineConfig nominal;
  rig::LockstepRig rig;
  rig::RigLink link;
};

Plan small_plan(const core::MachineConfig& m, int poses) {
  PlanOptions po;
  po.poses = poses;
  po.bucket_poses = 0;
  return plan_poses(m, po);
}

ArmCollectOptions driving() {
  ArmCollectOptions o;
  o.drive = true;
  o.sim_truth = true;
  o.seed = 3;
  return o;
}

TEST(ParseDisplacement, TakesTwoNumbersSeparatedByBlanksOrAComma) {
  std::string error;
  EXPECT_EQ(parse_displacement("0.512 -0.25", "stdin:1", error), Eigen::Vector2d(0.512, -0.25));
  EXPECT_EQ(parse_displacement("  1.5,2 ", "stdin:1", error), Eigen::Vector2d(1.5, 2.0));
  EXPECT_EQ(parse_displacement("-3e-1\t4", "stdin:1", error), Eigen::Vector2d(-0.3, 4.0));
}

TEST(ParseDisplacement, RefusesAnythingElseNamingWhereAndWhat) {
  std::string error;
  EXPECT_FALSE(parse_displacement("abc", "stdin:4", error));
  EXPECT_EQ(error, "stdin:4:1: DX: not a number, got 'abc'");
  EXPECT_FALSE(parse_displacement("0.5", "stdin:4", error));
  EXPECT_EQ(error, "stdin:4:4: expected two numbers DX DZ in metres, got '0.5'");
  EXPECT_FALSE(parse_displacement("0.5 nan", "stdin:4", error));
  EXPECT_EQ(error, "stdin:4:5: DZ: must be finite and within +/-50 m, got '0.5 nan'");
  EXPECT_FALSE(parse_displacement("0.5 1e9", "stdin:4", error));
  EXPECT_NE(error.find("within +/-50 m"), std::string::npos) << error;
  EXPECT_FALSE(parse_displacement("0.5 0.2 0.1", "stdin:4", error));
  EXPECT_EQ(error, "stdin:4:9: unexpected text after DX DZ, got '0.5 0.2 0.1'");
  EXPECT_FALSE(parse_displacement("0.5m 0.2", "stdin:4", error));
  EXPECT_NE(error.find("stdin:4:4: DX: unexpected character"), std::string::npos) << error;
  EXPECT_FALSE(parse_displacement("", "stdin:4", error));
  // "+1 2" is accepted now: one number grammar everywhere (input_files_test.cpp).
}

TEST(ArmCollectThroughTheDaemon, RecoversTheHiddenOffsetsOfZe205e) {
  Machine m("ze205e");
  PlanOptions po;
  po.poses = 8;
  po.bucket_poses = 4;
  const Plan plan = plan_poses(m.nominal, po);
  ScriptedOperator op;
  int callbacks = 0;
  const ArmCollectResult r =
      collect_arm(m.link, m.nominal, plan, driving(), op, nullptr, [&](const ArmData&) { ++callbacks; });
  ASSERT_TRUE(r.complete) << r.reason << "\n" << op.said;
  EXPECT_EQ(callbacks, 12);
  ASSERT_EQ(r.data.poses.size(), 12u);
  EXPECT_EQ(r.data.pairs.size(), 10u);  // each pose against the first of its point
  // The poses were reached (tolerance 0.02 rad, plus what the arm does while stopping).
  for (std::size_t i = 0; i < plan.poses.size(); ++i)
    for (Eigen::Index j = 0; j < 3; ++j)
      EXPECT_NEAR(r.reached_theta_rad[i][static_cast<std::size_t>(j)], plan.poses[i].theta_rad[j], 0.05)
          << plan.poses[i].id << " joint " << j;
  // Every pose was averaged over a window the inclinometers judged still.
  ASSERT_EQ(r.stillness.size(), 12u);
  for (const Stillness& s : r.stillness) EXPECT_TRUE(s.still(driving())) << s.describe(driving());
  // Stopped at the end: neutral, disabled.
  EXPECT_TRUE(m.rig.neutral());
  EXPECT_FALSE(m.link.state()->enabled);

  const ArmCalibrationResult c = calibrate_arm(r.data, m.nominal);
  ASSERT_TRUE(c.usable) << format_arm_report(c);
  const core::ArmParameters t = m.rig.sim.true_arm_parameters();
  EXPECT_NEAR(c.arm.l1_m, t.l1_m, 0.02) << format_arm_report(c);
  EXPECT_NEAR(c.arm.l2_m, t.l2_m, 0.02);
  EXPECT_NEAR(c.arm.alpha1_rad, t.alpha1_rad, 0.4 * kDeg);
  EXPECT_NEAR(c.arm.alpha2_rad, t.alpha2_rad, 0.4 * kDeg);
  EXPECT_NEAR(c.arm.alpha3_rad, t.alpha3_rad, 1.0 * kDeg);
  // The nominal file is off by more than that, so the bounds above say something.
  EXPECT_GT(std::abs(m.nominal.arm.alpha1_rad - t.alpha1_rad), 1.0 * kDeg);
}

// The rig's link, recording the plant's true joint angles at every cycle (what the procedure sees
// is unchanged).
class TruthRecordingLink final : public MachineLink {
 public:
  explicit TruthRecordingLink(Machine& m) : m_(m) {}
  bool advance() override {
    const bool ok = m_.link.advance();
    received_ = m_.link.received();
    state_ = m_.link.state();
    status_ = m_.link.task_status();
    truth_ = m_.link.truth();
    if (state_) theta.push_back({time_s(*state_), m_.rig.sim.truth().theta_rad});
    return ok;
  }
  bool send_teleop(const std::array<double, 3>& axes, bool deadman) override {
    return m_.link.send_teleop(axes, deadman);
  }
  std::int64_t send_task(int kind, std::span<const double> params) override {
    return m_.link.send_task(kind, params);
  }
  [[nodiscard]] std::string describe() const override { return m_.link.describe(); }
  std::vector<std::pair<double, std::array<double, 3>>> theta;

 private:
  Machine& m_;
};

// Stillness judged on the sensors through the real loop, on both plants and several seeds (the
// plant's sensor noise and the daemon's): every pose is taken, not after the timeout, and over
// each window judged still the plant's true joint angles moved less than the threshold allows
// (their least-squares slope, taken as measure_stillness takes phi's).
TEST(ArmCollectThroughTheDaemon, StillnessOnTheSensorsHoldsByThePlantsTruthAcrossSeeds) {
  for (const char* plant : {"ze205e", "xe75d"})
    for (std::uint64_t seed : {1, 2, 3}) {
      Machine m(plant, seed);
      TruthRecordingLink link(m);
      ArmCollectOptions o = driving();
      o.seed = seed;
      ScriptedOperator op;
      double worst_true_slope = 0.0;
      const ArmCollectResult r =
          collect_arm(link, m.nominal, small_plan(m.nominal, 4), o, op, nullptr, [&](const ArmData&) {
            // The true theta over the window just averaged, as phi-like samples.
            std::vector<lcm::ArmStateSnapshot> window;
            for (const auto& [t, th] : link.theta)
              if (t > time_s(*link.state()) - o.average_s) {
                lcm::ArmStateSnapshot s;
                s.time_ns = std::llround(t * 1e9);
                s.phi = {th[0], th[1], th[2], 0.0};
                window.push_back(s);
              }
            const Stillness truth = measure_stillness(window);
            EXPECT_TRUE(truth.still(o))
                << plant << " seed " << seed << " (true theta): " << truth.describe(o);
            for (double v : truth.slope_rad_s) worst_true_slope = std::max(worst_true_slope, std::abs(v));
          });
      ASSERT_TRUE(r.complete) << plant << " seed " << seed << ": " << r.reason;
      double worst_slope = 0.0, longest_wait = 0.0;
      for (std::size_t i = 0; i < r.stillness.size(); ++i) {
        EXPECT_TRUE(r.stillness[i].still(o)) << r.stillness[i].describe(o);
        for (double v : r.stillness[i].slope_rad_s) worst_slope = std::max(worst_slope, std::abs(v));
        longest_wait = std::max(longest_wait, r.wait_still_s[i]);
        EXPECT_LT(r.wait_still_s[i], 0.5 * o.still_timeout_s) << plant << " seed " << seed << " pose " << i;
      }
      std::cout << plant << " seed " << seed << ": worst |phi slope| " << worst_slope
                << " rad/s, worst true |theta slope| " << worst_true_slope << " rad/s, longest wait "
                << longest_wait << " s\n";
    }
}

TEST(ArmCollectThroughTheDaemon, GarbageTypedByTheOperatorIsRefusedThenStopsTheProcedure) {
  Machine m("ze205e");
  ArmCollectOptions o = driving();
  o.sim_truth = false;  // the operator types the displacements
  // Pose 2: one refused entry, then a good one; pose 3: garbage three times.
  ScriptedOperator op({"abc", "0.40 -0.10", "1,2,3", "x y", "0.3"});
  const ArmCollectResult r = collect_arm(m.link, m.nominal, small_plan(m.nominal, 4), o, op);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.reason.find("no valid displacement after 3 attempts"), std::string::npos) << r.reason;
  EXPECT_NE(op.said.find("stdin:1:1: DX: not a number, got 'abc'"), std::string::npos) << op.said;
  // The data so far is kept: two poses, the typed displacement of the second.
  ASSERT_EQ(r.data.poses.size(), 2u);
  ASSERT_EQ(r.data.pairs.size(), 1u);
  EXPECT_EQ(r.data.pairs[0].delta_m, Eigen::Vector2d(0.40, -0.10));
  EXPECT_TRUE(m.rig.neutral());
  EXPECT_FALSE(m.link.state()->enabled);
}

TEST(ArmCollectThroughTheDaemon, AFaultMidCollectStopsNeutralKeepsTheDataAndSaysWhy) {
  Machine m("ze205e");
  const ArmCollectResult r =
      collect_arm(m.link, m.nominal, small_plan(m.nominal, 5), driving(),
                  *std::make_unique<ScriptedOperator>(), nullptr, [&](const ArmData& d) {
                    // The stick's inclinometer dies after the second pose.
                    if (d.poses.size() == 2) m.rig.sim.set_sensor_fault(1, sim::SensorFault::kStopped);
                  });
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.reason.find("fault"), std::string::npos) << r.reason;
  EXPECT_EQ(r.data.poses.size(), 2u);
  EXPECT_TRUE(m.rig.neutral());
  EXPECT_NEAR(m.rig.sim.truth().duty[0], 0.0, 1e-12);
}

TEST(ArmCollectThroughTheDaemon, AStopRequestEndsItAtOnce) {
  Machine m("ze205e");
  std::atomic<bool> stop{false};
  ScriptedOperator op;
  const ArmCollectResult r = collect_arm(m.link, m.nominal, small_plan(m.nominal, 4), driving(), op, &stop,
                                         [&](const ArmData&) { stop = true; });
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.reason, "stop requested (Ctrl-C)");
  EXPECT_EQ(r.data.poses.size(), 1u);
  EXPECT_TRUE(m.rig.neutral());
}

TEST(ArmCollectThroughTheDaemon, APlanOutsideTheSoftLimitsIsRefusedBeforeAnythingMoves) {
  Machine m("ze205e");
  Plan plan = small_plan(m.nominal, 3);
  plan.poses[1].theta_rad[1] = m.nominal.limits.joints.upper[1] + 0.1;
  ScriptedOperator op;
  const ArmCollectResult r = collect_arm(m.link, m.nominal, plan, driving(), op);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.reason.find("outside the machine file's soft joint limits"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("(joint 2): refused before anything moved"), std::string::npos) << r.reason;
  EXPECT_TRUE(r.data.poses.empty());
}

TEST(ArmCollectThroughTheDaemon, AnOperatorWhoQuitsStopsTheProcedure) {
  Machine m("ze205e");
  ArmCollectOptions o;  // the operator drives and types
  ScriptedOperator op({"q"});
  const ArmCollectResult r = collect_arm(m.link, m.nominal, small_plan(m.nominal, 3), o, op);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.reason, "stopped by the operator at pose " + small_plan(m.nominal, 3).poses[0].id);
}

TEST(LoadPlan, ReadsWhatPlanWritesAndRefusesABadRowWithItsLine) {
  const core::MachineConfig m = machine_file("ze205e");
  const Plan p = small_plan(m, 4);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "exc_collect_test";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "plan.csv") << plan_to_csv(p); }
  const Plan back = load_plan(dir / "plan.csv");
  ASSERT_EQ(back.poses.size(), p.poses.size());
  for (std::size_t i = 0; i < p.poses.size(); ++i) {
    EXPECT_EQ(back.poses[i].id, p.poses[i].id);
    EXPECT_NEAR(back.poses[i].theta_rad[0], p.poses[i].theta_rad[0], 0.01 * kDeg);  // 2 decimals in degrees
  }
  {
    std::ofstream(dir / "bad.csv")
        << "format,exc-arm-plan,1\nplan,P01,stick_end,10,100,50\nplan,P02,elbow,1,2,3\n";
  }
  try {
    (void)load_plan(dir / "bad.csv");
    FAIL() << "accepted a bad point";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3:10: point: 'elbow' must be stick_end or tip"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace exc::calib

namespace exc::calib {
namespace {

TEST(SweepCollectThroughTheDaemon, RunsTheScheduleAsSweepTasksAndTheFitUsesIt) {
  Machine m("ze205e", 21);
  SweepCollectOptions o;
  o.levels = {0.1, 0.18, 0.26, 0.34, 0.45, 0.7, 1.0};
  o.run_s = 2.0;
  std::vector<std::string> lines;
  const SweepCollectResult r =
      collect_sweeps(m.link, m.nominal, o, nullptr, [&](const std::string& l) { lines.push_back(l); });
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  ASSERT_TRUE(r.complete) << r.reason << "\n" << all;
  EXPECT_EQ(r.runs, 3 * (2 + 2 * 7));  // per joint: stage 1 both ways, 7 levels both ways
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_GT(r.motion_s[j], 10.0) << j;
    EXPECT_LT(r.motion_s[j], 180.0) << j;
  }
  // Only one joint is ever commanded at a time, and only at the scheduled duties.
  for (const SweepSample& s : r.data.samples) {
    int moving = 0;
    for (double d : s.duty) moving += d != 0.0 ? 1 : 0;
    EXPECT_LE(moving, 1);
  }
  EXPECT_TRUE(m.rig.neutral());
  const JointFitResult f = fit_joints(r.data, m.nominal);
  for (std::size_t j = 0; j < 3; ++j) {
    ASSERT_TRUE(f.joints[j].fitted) << format_joint_report(f) << all;
    EXPECT_LT(f.joints[j].pwm_error_p95, 0.1) << format_joint_report(f);
  }
}

TEST(SweepCollectThroughTheDaemon, AFaultMidSweepGoesNeutralKeepsTheDataAndSaysWhy) {
  Machine m("ze205e", 22);
  SweepCollectOptions o;
  o.levels = {0.3};
  bool injected = false;
  const SweepCollectResult r = collect_sweeps(m.link, m.nominal, o, nullptr, [&](const std::string& line) {
    // In the second stage-1 run of the boom, its inclinometer starts reporting an error.
    if (!injected && line.find("sweep boom at -0.60") != std::string::npos &&
        line.find("running") != std::string::npos) {
      m.rig.sim.set_sensor_fault(0, sim::SensorFault::kError);
      injected = true;
    }
  });
  ASSERT_TRUE(injected);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.reason.find("fault"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("during the sweep boom at -0.60"), std::string::npos) << r.reason;
  EXPECT_FALSE(r.data.samples.empty());
  EXPECT_TRUE(m.rig.neutral());
  EXPECT_EQ(m.rig.sim.truth().duty[0], 0.0);
}

/// The rig's link with an inclinometer that stops for a while: a transient fault (a loose plug, a
/// stalled host) injected when asked, cleared by itself after `cycles` control cycles.
class TransientFaultLink final : public MachineLink {
 public:
  TransientFaultLink(rig::RigLink& inner, sim::SimBus& sim) : inner_(inner), sim_(sim) {}
  void inject(int sensor, int cycles) {
    sensor_ = sensor;
    left_ = cycles;
    ++injected;
    sim_.set_sensor_fault(sensor, sim::SensorFault::kStopped);
  }
  bool advance() override {
    const bool ok = inner_.advance();
    if (left_ > 0 && --left_ == 0) sim_.set_sensor_fault(sensor_, sim::SensorFault::kNone);
    received_ = inner_.received();
    state_ = inner_.state();
    status_ = inner_.task_status();
    truth_ = inner_.truth();
    return ok;
  }
  bool send_teleop(const std::array<double, 3>& axes, bool deadman) override {
    return inner_.send_teleop(axes, deadman);
  }
  std::int64_t send_task(int kind, std::span<const double> params) override {
    return inner_.send_task(kind, params);
  }
  [[nodiscard]] std::string describe() const override { return inner_.describe(); }
  int injected = 0;

 private:
  rig::RigLink& inner_;
  sim::SimBus& sim_;
  int sensor_ = 0, left_ = 0;
};

TEST(ArmCollectThroughTheDaemon, ATransientFaultPausesThePoseAndTheProcedureGoesOn) {
  Machine m("ze205e");
  TransientFaultLink link(m.link, m.rig.sim);
  ScriptedOperator op;
  const ArmCollectResult r =
      collect_arm(link, m.nominal, small_plan(m.nominal, 5), driving(), op, nullptr, [&](const ArmData& d) {
        // The stick's inclinometer silent for 0.5 s after the second pose.
        if (d.poses.size() == 2 && link.injected == 0) link.inject(1, 50);
      });
  ASSERT_EQ(link.injected, 1);
  ASSERT_TRUE(r.complete) << r.reason << "\n" << op.said;
  EXPECT_EQ(r.pauses, 1);
  EXPECT_EQ(r.data.poses.size(), 5u);
  EXPECT_NE(op.said.find("paused: pose P03: daemon fault"), std::string::npos) << op.said;
  EXPECT_NE(op.said.find("the fault cleared"), std::string::npos) << op.said;
  EXPECT_TRUE(m.rig.neutral());
}

TEST(ArmCollectThroughTheDaemon, AFaultThatDoesNotClearStopsAndResumeContinuesFromThePartialData) {
  PlanOptions po;
  po.poses = 6;
  po.bucket_poses = 3;
  Machine m("ze205e");
  const Plan plan = plan_poses(m.nominal, po);
  ArmCollectOptions o = driving();
  o.fault_wait_s = 3.0;
  ScriptedOperator op;
  ArmResume partial;
  const ArmCollectResult first =
      collect_arm(m.link, m.nominal, plan, o, op, nullptr, [&](const ArmResume& d) {
        partial = d;  // what the CLI writes to the .partial file
        if (d.data.poses.size() == 4) m.rig.sim.set_sensor_fault(1, sim::SensorFault::kStopped);
      });
  ASSERT_FALSE(first.complete);
  EXPECT_NE(first.reason.find("did not clear within 3 s"), std::string::npos) << first.reason;
  ASSERT_EQ(partial.data.poses.size(), 4u);
  // Through the file, as --resume reads it.
  const std::string file = ::testing::TempDir() + "arm_resume.csv.partial";
  std::ofstream(file) << to_csv(partial.data) << resume_refs_csv(partial);
  const ArmResume back = load_arm_resume(file);
  EXPECT_TRUE(back.has_ref[0]);
  EXPECT_EQ(back.ref_m[0], partial.ref_m[0]);
  // The sensor is fixed; the same daemon and plant, the rest of the plan.
  m.rig.sim.set_sensor_fault(1, sim::SensorFault::kNone);
  const ArmCollectResult rest = collect_arm(m.link, m.nominal, plan, o, op, nullptr, {}, &back);
  ASSERT_TRUE(rest.complete) << rest.reason;
  ASSERT_EQ(rest.data.poses.size(), 9u);
  EXPECT_EQ(rest.data.pairs.size(), 7u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(rest.data.poses[i].id, partial.data.poses[i].id);
  // The resumed data calibrates the arm as one uninterrupted run would (plant truth).
  const ArmCalibrationResult c = calibrate_arm(rest.data, m.nominal);
  ASSERT_TRUE(c.usable);
  const core::ArmParameters t = m.rig.sim.true_arm_parameters();
  EXPECT_NEAR(c.arm.l1_m, t.l1_m, 0.02) << format_arm_report(c);
  EXPECT_NEAR(c.arm.alpha1_rad, t.alpha1_rad, 0.4 * kDeg) << format_arm_report(c);
  EXPECT_NEAR(c.arm.bucket_tip_m, t.bucket_tip_m, 0.02) << format_arm_report(c);
}

TEST(ArmCollectThroughTheDaemon, TheOperatorsPlanIsCheckedAgainstTheSoftLimitsAndTheGroundUpFront) {
  Machine m("ze205e");
  Plan plan = small_plan(m.nominal, 3);
  plan.poses[2].theta_rad[0] = 80.0 * kDeg;  // boom 80 deg, the file allows 58
  ArmCollectOptions o;                       // the operator drives and types
  ScriptedOperator op({"", "0 0", "", "0 0"});
  const ArmCollectResult r = collect_arm(m.link, m.nominal, plan, o, op);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.reason.find("pose P03: boom 80.0 deg is outside the machine file's soft joint limits"),
            std::string::npos)
      << r.reason;
  EXPECT_EQ(op.said, "");  // nobody was asked to bring the arm anywhere
  // A pose whose tip is in the ground, with the ground said.
  Plan low = small_plan(m.nominal, 3);
  low.poses[0].theta_rad = core::JointVector(-30 * kDeg, 140 * kDeg, 60 * kDeg);
  ArmCollectOptions g = driving();
  g.ground_z_m = -2.0;
  const ArmCollectResult rg = collect_arm(m.link, m.nominal, low, g, op);
  EXPECT_FALSE(rg.complete);
  EXPECT_NE(rg.reason.find("below the ground (z = -2.00 m"), std::string::npos) << rg.reason;
  EXPECT_TRUE(rg.data.poses.empty());
}

TEST(ArmCollectThroughTheDaemon, APoseInTheSoilIsReportedWithTheMeasuredReason) {
  // The plant with its soil (the ground 2 m below the boom foot), a pose 1 m into it.
  core::MachineConfig nominal = machine_file("ze205e");
  rig::LockstepRig rig(rig::load_plant_source(plant_file("ze205e")), nominal, 7);
  rig::RigLink link(rig);
  Plan plan;
  plan.poses.push_back(
      {"P01", MeasuredPoint::kStickEnd, core::JointVector(-30 * kDeg, 140 * kDeg, 60 * kDeg)});
  ArmCollectOptions o = driving();
  o.move_timeout_s = 20.0;
  ScriptedOperator op;
  const ArmCollectResult r = collect_arm(link, nominal, plan, o, op);
  ASSERT_FALSE(r.complete);
  EXPECT_NE(r.reason.find("pose P01: not reached within 20 s: the "), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("deg short of its target"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("deep in the soil"), std::string::npos) << r.reason;
  std::cout << r.reason << "\n";  // the figure docs/CALIBRATION.md quotes
}

TEST(SweepCollectThroughTheDaemon, ATransientFaultPausesTheRunAndItIsRunAgain) {
  Machine m("ze205e", 22);
  TransientFaultLink link(m.link, m.rig.sim);
  SweepCollectOptions o;
  o.levels = {0.3};
  o.joints = {false, true, false};
  const SweepCollectResult r = collect_sweeps(link, m.nominal, o, nullptr, [&](const std::string& line) {
    if (link.injected == 0 && line.find("sweep stick at -0.60") != std::string::npos &&
        line.find("running") != std::string::npos)
      link.inject(2, 40);
  });
  ASSERT_EQ(link.injected, 1);
  ASSERT_TRUE(r.complete) << r.reason;
  EXPECT_EQ(r.pauses, 1);
  EXPECT_EQ(r.runs, 5);  // 4 scheduled, one again
  // The interrupted run is left out of the rows; the repeated one is there.
  const std::vector<std::pair<int, double>> runs = runs_in(r.data);
  EXPECT_NE(std::find(runs.begin(), runs.end(), std::pair<int, double>(1, -0.6)), runs.end());
  // And a resume skips what the data already holds.
  SweepCollectOptions again = o;
  again.done_runs = runs;
  const SweepCollectResult none = collect_sweeps(m.link, m.nominal, again);
  EXPECT_TRUE(none.complete) << none.reason;
  EXPECT_EQ(none.runs, 0);
}

}  // namespace
}  // namespace exc::calib
