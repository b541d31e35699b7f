// exc-calibrate-arm and exc-fit-joints end to end, as programs, on temporary copies of a machine
// file: a good run updates it (with FILE.bak and a JSON report); every bad input exits 1 with
// FILE:LINE and leaves the machine file byte for byte as it was.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/gain_design.hpp"
#include "exc/calib/joint_data.hpp"

namespace exc::calib {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr
};

Result run(const std::string& cmd) {
  Result r;
  FILE* f = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) r.out.append(buf, n);
  const int st = pclose(f);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

class CalibCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exc_calib_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    machine_ = dir_ / "ze205e.yaml";
    fs::copy_file(std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml", machine_);
    original_ = slurp(machine_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Good data: the plan's poses on the ze205e truth, 2 mm noise.
  std::string arm_csv() const {
    const core::MachineConfig m = core::load_machine_config(machine_);
    core::ArmParameters t = m.arm;
    t.l1_m = 5.746;
    t.l2_m = 2.938;
    t.alpha1_rad = 2.13 * kDeg;
    t.alpha2_rad = -1.42 * kDeg;
    t.alpha3_rad = 3.04 * kDeg;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> n(0.0, 0.002);
    ArmData d;
    for (const PlannedPose& p : plan_poses(m, {}).poses) {
      CalibPose c;
      c.id = p.id;
      c.point = p.point;
      c.phi_rad = core::sensors_from_joint_angles(t, p.theta_rad, 0.01);
      const core::ArmPose pose = core::forward_kinematics(t, p.theta_rad);
      c.has_position = true;  // a total station: every pair is used
      c.position_m = (p.point == MeasuredPoint::kTip ? pose.bucket_tip_m : pose.stick_end_m) +
                     Eigen::Vector2d(n(rng), n(rng)) + Eigen::Vector2d(100.0, -3.0);
      d.poses.push_back(c);
    }
    return to_csv(d);
  }

  std::string arm(const std::string& args) const { return std::string(EXC_CALIBRATE_ARM_EXE) + " " + args; }
  void expect_untouched() const {
    EXPECT_EQ(slurp(machine_), original_);
    EXPECT_FALSE(fs::exists(machine_.string() + ".bak"));
  }

  fs::path dir_, machine_;
  std::string original_;
};

TEST_F(CalibCli, CalibrateArmUpdatesTheMachineFileWithProvenanceAndWritesTheReport) {
  spit(dir_ / "arm.csv", arm_csv());
  const Result r =
      run(arm("solve --no-plots --machine " + machine_.string() + " --data " + (dir_ / "arm.csv").string()));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("l1_m"), std::string::npos);
  EXPECT_EQ(slurp(machine_.string() + ".bak"), original_);
  const core::MachineConfig m = core::load_machine_config(machine_);
  EXPECT_NEAR(m.arm.l1_m, 5.746, 0.01);
  EXPECT_EQ(m.provenance.source, "exc-calibrate-arm");
  EXPECT_EQ(m.provenance.input_digest, "sha256:" + sha256_hex(slurp(dir_ / "arm.csv")));
  EXPECT_GT(m.provenance.residual_rms_m, 0.0);
  const nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "ze205e.calibrate-arm.json"));
  EXPECT_EQ(j["poses_used"], 14);
  EXPECT_TRUE(j["parameters"]["alpha1_deg"]["stddev"].is_number());
  EXPECT_EQ(j["residuals"].size(), 51u);  // every pair of positions: C(10, 2) + C(4, 2)
}

TEST_F(CalibCli, DrawsThePlotsOrSaysWhyNot) {
  spit(dir_ / "arm.csv", arm_csv());
  const Result r =
      run(arm("solve --machine " + machine_.string() + " --data " + (dir_ / "arm.csv").string()));
  ASSERT_EQ(r.code, 0) << r.out;
  const bool drawn = fs::exists(dir_ / "ze205e.calibrate-arm.loss_surface.png") &&
                     fs::exists(dir_ / "ze205e.calibrate-arm.residuals.png");
  EXPECT_TRUE(drawn || r.out.find("plots skipped: python3-matplotlib") != std::string::npos) << r.out;
}

TEST_F(CalibCli, BadArmDataExitsOneNamingFileAndLineAndLeavesTheMachineFileUntouched) {
  const std::string good = arm_csv();
  const std::string header = "format,exc-arm-calibration,1\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"", ":1: empty data file"},
      {"format,something-else,1\n", ":1:1: wrong header"},
      {header + "pose,A,stick_end,30,nan,-100,0\n", ":2:21: phi2_deg: must be finite"},
      {header + "pose,A,stick_end,30,-60,-100,0\npose,B,stick_end,35,-60,-100,0\npair,A,B,0.1,0.1\n",
       ":4: too few stick-end measurements"},
      {header +
           "pose,A,stick_end,30,-60,-100,0\npose,B,stick_end,30,-60,-100,0\npose,C,stick_end,30,-60,-100,0\n"
           "pose,D,stick_end,30,-60,-100,0\npair,A,B,0,0\npair,A,C,0,0\npair,A,D,0,0\n",
       ":2: degenerate pose set"},
  };
  for (const auto& [text, expected] : cases) {
    spit(dir_ / "bad.csv", text);
    const Result r = run(
        arm("solve --no-plots --machine " + machine_.string() + " --data " + (dir_ / "bad.csv").string()));
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find((dir_ / "bad.csv").string() + expected), std::string::npos)
        << "want " << expected << "\n"
        << r.out;
    expect_untouched();
  }
  const Result missing =
      run(arm("solve --machine " + machine_.string() + " --data " + (dir_ / "none.csv").string()));
  EXPECT_EQ(missing.code, 1);
  expect_untouched();
}

TEST_F(CalibCli, PlanWritesPosesInsideTheSoftLimits) {
  const Result r = run(arm("plan --no-ground --machine " + machine_.string() +
                           " --poses 6 --bucket-poses 3 --out " + (dir_ / "plan.csv").string()));
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string plan = slurp(dir_ / "plan.csv");
  EXPECT_EQ(plan.rfind("format,exc-arm-plan,1\n", 0), 0u);
  int rows = 0;
  for (std::size_t p = plan.find("\nplan,"); p != std::string::npos; p = plan.find("\nplan,", p + 1)) ++rows;
  EXPECT_EQ(rows, 9);
  expect_untouched();
}

// Sweeps of one joint from a known model, as the CSV exc-fit-joints reads.
std::string sweep_csv(bool interrupted) {
  SweepData d;
  double t = 0.0;
  auto runp = [&](double p, double th, double seconds) {
    for (double s = 0; s < seconds; s += 0.01, t += 0.01) {
      const double v = std::abs(p) <= 0.22 ? 0.0 : std::pow((std::abs(p) - 0.22) / 0.38, 1.2);
      const double w = (p > 0 ? 0.5 : -0.6) * v * (s < 0.3 ? s / 0.3 : 1.0);
      th += w * 0.01;
      SweepSample smp;
      smp.t_s = t;
      smp.theta_rad = {th, 1.6, 0.8};
      smp.omega_rad_s = {w, 0, 0};
      smp.duty = {p, 0, 0};
      d.samples.push_back(smp);
    }
    return th;
  };
  const double top = runp(0.6, -0.6, 3.2);
  (void)runp(-0.6, top, 2.6);
  for (double p : {0.1, 0.2, 0.26, 0.3, 0.35, 0.45, 0.8, 1.0}) {
    (void)runp(p, -0.5, 1.5);
    (void)runp(-p, 0.9, 1.5);
  }
  std::string csv = to_csv(d);
  if (interrupted) csv += std::to_string(t + 0.01) + ",0,1.6,0.8,0,0,0,0,0,0,fault:plc_timeout\n";
  return csv;
}

TEST_F(CalibCli, FitJointsUpdatesTheJointModelOrRefusesAnInterruptedSweep) {
  spit(dir_ / "sweeps.csv", sweep_csv(true));
  const std::string cmd =
      std::string(EXC_FIT_JOINTS_EXE) + " --no-plots --machine " + machine_.string() + " --data ";
  const Result bad = run(cmd + (dir_ / "sweeps.csv").string());
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find((dir_ / "sweeps.csv").string() + ":"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("sweep interrupted"), std::string::npos) << bad.out;
  expect_untouched();
  spit(dir_ / "empty.csv", "");
  EXPECT_EQ(run(cmd + (dir_ / "empty.csv").string()).code, 1);
  expect_untouched();

  spit(dir_ / "sweeps.csv", sweep_csv(false));
  const Result good = run(cmd + (dir_ / "sweeps.csv").string());
  ASSERT_EQ(good.code, 0) << good.out;
  const core::MachineConfig m = core::load_machine_config(machine_);
  EXPECT_EQ(m.provenance.source, "exc-fit-joints");
  EXPECT_NEAR(m.joint_model[0].positive.deadzone, 0.22, 0.05);
  EXPECT_NEAR(m.joint_model[0].positive.omega_m(0.2), 0.5, 0.02);
  EXPECT_EQ(slurp(machine_.string() + ".bak"), original_);
  const nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "ze205e.fit-joints.json"));
  EXPECT_TRUE(j["joints"]["boom"]["fitted"].get<bool>());
  EXPECT_FALSE(j["joints"]["stick"]["fitted"].get<bool>());
  EXPECT_TRUE(j["pwm_error_p95"].is_number());
}

TEST_F(CalibCli, FitJointsWritesTheGainsItsRuleDerivesFromTheFittedModelAndKeepsOverrides) {
  // The valves of this machine are slower than the template's; one gain was set by hand.
  core::MachineConfig start = core::load_machine_config(machine_);
  // (The shipped file carries identified, per-direction timing: the rule reads those; its dead
  // time counts from the command frame, so it holds the loop's own delay too.)
  for (core::ValveDirectionTiming* d :
       {&start.velocity_estimate.valve[0].positive, &start.velocity_estimate.valve[0].negative}) {
    d->dead_time_s = 0.09;
    d->lag_s = 0.2;
  }
  start.gains.trajectory[1].kp = 3.75;
  start.provenance.gains.overrides = "gains.trajectory.stick.kp";
  core::save_machine_config(start, machine_);
  spit(dir_ / "sweeps.csv", sweep_csv(false));
  const Result fit = run(std::string(EXC_FIT_JOINTS_EXE) + " --no-plots --machine " + machine_.string() +
                         " --data " + (dir_ / "sweeps.csv").string());
  ASSERT_EQ(fit.code, 0) << fit.out;
  EXPECT_NE(fit.out.find("gain rule"), std::string::npos) << fit.out;
  const core::MachineConfig m = core::load_machine_config(machine_);
  EXPECT_EQ(m.provenance.gains.source, "derived");
  EXPECT_EQ(m.provenance.gains.rule, gain_rule_name());
  EXPECT_EQ(m.provenance.gains.overrides, "gains.trajectory.stick.kp");
  EXPECT_EQ(m.gains.trajectory[1].kp, 3.75);
  // The written gains are the rule's on the written model (deriving again changes nothing), and
  // the slower boom valve slows the position loops below what the template's valves allow.
  EXPECT_EQ(core::first_difference(rederive_gains(m), m), "");
  const core::MachineConfig template_valves = core::parse_machine_config(original_, "ze205e.yaml");
  EXPECT_LT(m.gains.trajectory[0].kp, rederive_gains(template_valves).gains.trajectory[0].kp);
  // The bucket lock acts on the bucket's loop: the boom's slower valve leaves it as it was.
  EXPECT_EQ(m.gains.bucket_lock.kp, rederive_gains(template_valves).gains.bucket_lock.kp);

  // derive alone: from a model edited by hand; a degenerate one refused, nothing written.
  core::MachineConfig edited = m;
  edited.velocity_estimate.valve[2].positive.lag_s = 0.0;
  edited.velocity_estimate.valve[2].negative.lag_s = 0.0;
  core::save_machine_config(edited, dir_ / "bad.yaml");
  const Result bad = run(std::string(EXC_FIT_JOINTS_EXE) + " derive --machine " +
                         (dir_ / "bad.yaml").string() + " --out " + (dir_ / "out.yaml").string());
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("bucket.lag_s"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(dir_ / "out.yaml"));
  // A slower bucket spool, per direction and in the lag the velocity lead and the estimate model.
  edited.velocity_estimate.valve[2].positive.lag_s = 0.2;
  edited.velocity_estimate.valve[2].negative.lag_s = 0.2;
  edited.velocity_estimate.valve[2].lag_s = 0.2;
  core::save_machine_config(edited, dir_ / "slow.yaml");
  const Result good = run(std::string(EXC_FIT_JOINTS_EXE) + " derive --machine " +
                          (dir_ / "slow.yaml").string() + " --out " + (dir_ / "out.yaml").string());
  ASSERT_EQ(good.code, 0) << good.out;
  const core::MachineConfig out = core::load_machine_config(dir_ / "out.yaml");
  // derive writes what the rule gives, and says so in the file's own record.
  EXPECT_EQ(out.provenance.source, "exc-fit-joints derive");
  core::MachineConfig expected = rederive_gains(edited);
  expected.provenance.date = out.provenance.date;
  expected.provenance.source = out.provenance.source;
  EXPECT_EQ(core::first_difference(expected, out), "");
  EXPECT_LT(out.gains.bucket_lock.kp, m.gains.bucket_lock.kp);
}

TEST_F(CalibCli, PlanSaysWhereTheGroundIsAndKeepsEveryPoseAboveIt) {
  const Result none = run(arm("plan --machine " + machine_.string() + " --out " + (dir_ / "p.csv").string()));
  EXPECT_EQ(none.code, 2) << none.out;
  EXPECT_NE(none.out.find("--ground-z-m"), std::string::npos) << none.out;
  EXPECT_FALSE(fs::exists(dir_ / "p.csv"));
  // ze205e's boom foot pin stands 2.0 m above level ground (sim/plants/ze205e.yaml).
  const Result r = run(arm("plan --ground-z-m -2.0 --machine " + machine_.string() +
                           " --poses 8 --bucket-poses 4 --out " + (dir_ / "p.csv").string()));
  ASSERT_EQ(r.code, 0) << r.out;
  const core::MachineConfig m = core::load_machine_config(machine_);
  const Plan plan = load_plan(dir_ / "p.csv");
  ASSERT_EQ(plan.poses.size(), 12u);
  for (const PlannedPose& p : plan.poses) {
    const core::ArmPose pose = core::forward_kinematics(m.arm, p.theta_rad);
    EXPECT_GE(pose.bucket_tip_m.y(), -2.0 + 0.5) << p.id;
    EXPECT_GE(pose.stick_end_m.y(), -2.0 + 0.5) << p.id;
  }
  // Without the ground the same plan puts tips into it (what a new user met on --bus sim).
  ASSERT_EQ(run(arm("plan --no-ground --machine " + machine_.string() + " --poses 8 --bucket-poses 4 --out " +
                    (dir_ / "q.csv").string()))
                .code,
            0);
  double lowest = 1e9;
  for (const PlannedPose& p : load_plan(dir_ / "q.csv").poses)
    lowest = std::min(lowest, core::forward_kinematics(m.arm, p.theta_rad).bucket_tip_m.y());
  EXPECT_LT(lowest, -2.0);
}

TEST_F(CalibCli, AnOutputThatIsAnInputIsRefusedAndNothingIsLost) {
  const fs::path data = dir_ / "arm.csv";
  spit(data, arm_csv());
  const std::string measurements = slurp(data);
  const std::string solve = "solve --no-plots --machine " + machine_.string() + " --data " + data.string();
  // --report over the data file, over the machine file, through a symlink and a second spelling.
  fs::create_symlink(data, dir_ / "link.csv");
  for (const std::string& report : {data.string(), machine_.string(), (dir_ / "link.csv").string(),
                                    (dir_ / "." / "arm.csv").string(), machine_.string() + ".bak"}) {
    const Result r = run(arm(solve + " --report " + report));
    EXPECT_EQ(r.code, 2) << report << "\n" << r.out;
    EXPECT_TRUE(r.out.find("refusing to overwrite an input") != std::string::npos ||
                r.out.find("two outputs cannot be one file") != std::string::npos)
        << r.out;
    EXPECT_EQ(slurp(data), measurements);
    expect_untouched();
  }
  // The data file named as the machine file's backup is refused too (the save would replace it).
  const Result bak =
      run(arm("solve --no-plots --machine " + machine_.string() + " --data " + machine_.string() + ".bak"));
  EXPECT_NE(bak.code, 0);
  // plan --out over the machine file.
  const Result plan =
      run(arm("plan --no-ground --machine " + machine_.string() + " --out " + machine_.string()));
  EXPECT_EQ(plan.code, 2) << plan.out;
  expect_untouched();
  // exc-fit-joints --report over its data.
  spit(dir_ / "sweeps.csv", sweep_csv(false));
  const std::string sweeps = slurp(dir_ / "sweeps.csv");
  const Result fit =
      run(std::string(EXC_FIT_JOINTS_EXE) + " --no-plots --machine " + machine_.string() + " --data " +
          (dir_ / "sweeps.csv").string() + " --report " + (dir_ / "sweeps.csv").string());
  EXPECT_EQ(fit.code, 2) << fit.out;
  EXPECT_EQ(slurp(dir_ / "sweeps.csv"), sweeps);
  expect_untouched();
}

TEST_F(CalibCli, AnUnwritableReportLeavesTheMachineFileAsItWas) {
  spit(dir_ / "arm.csv", arm_csv());
  const Result r =
      run(arm("solve --no-plots --machine " + machine_.string() + " --data " + (dir_ / "arm.csv").string() +
              " --report " + (dir_ / "no-such-dir" / "r.json").string()));
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("is unchanged"), std::string::npos) << r.out;
  expect_untouched();
  spit(dir_ / "sweeps.csv", sweep_csv(false));
  const Result fit =
      run(std::string(EXC_FIT_JOINTS_EXE) + " --no-plots --machine " + machine_.string() + " --data " +
          (dir_ / "sweeps.csv").string() + " --report " + (dir_ / "no-such-dir" / "r.json").string());
  EXPECT_EQ(fit.code, 3) << fit.out;
  expect_untouched();
  // No temporary is left behind.
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".XXXX"), std::string::npos) << e.path();
}

TEST_F(CalibCli, TheSavedFileKeepsItsTextAndSaysWhatWasCalibratedWhen) {
  spit(dir_ / "arm.csv", arm_csv());
  ASSERT_EQ(
      run(arm("solve --no-plots --machine " + machine_.string() + " --data " + (dir_ / "arm.csv").string()))
          .code,
      0);
  const std::string text = slurp(machine_);
  const core::MachineConfig before = core::parse_machine_config(original_, "original");
  const core::MachineConfig m = core::load_machine_config(machine_);
  EXPECT_EQ(text.rfind(core::leading_comment_block(original_), 0), 0u) << text.substr(0, 400);
  EXPECT_EQ(text.find("e+0"), std::string::npos);
  EXPECT_NE(text.find("      max_deg: 58  # upper soft limit\n"), std::string::npos);
  EXPECT_EQ(m.description.find("not yet calibrated"), std::string::npos) << m.description;
  EXPECT_NE(m.description.find("arm calibrated " + utc_date_today()), std::string::npos) << m.description;
  EXPECT_EQ(m.provenance.date, utc_date_today());
  EXPECT_EQ(m.provenance.arm.date, utc_date_today());
  // The joint model is still the nominal one, of the nominal file's date (not 1970-01-01).
  EXPECT_EQ(m.provenance.joint_model.source, "nominal");
  EXPECT_EQ(m.provenance.joint_model.date, before.provenance.date);
  // Then the joints: the description says both, the arm's record stays.
  spit(dir_ / "sweeps.csv", sweep_csv(false));
  const Result fit = run(std::string(EXC_FIT_JOINTS_EXE) + " --no-plots --machine " + machine_.string() +
                         " --data " + (dir_ / "sweeps.csv").string());
  ASSERT_EQ(fit.code, 0) << fit.out;
  const core::MachineConfig j = core::load_machine_config(machine_);
  EXPECT_NE(j.description.find("arm calibrated " + utc_date_today()), std::string::npos) << j.description;
  EXPECT_NE(j.description.find("joint model fitted " + utc_date_today()), std::string::npos) << j.description;
  EXPECT_EQ(j.provenance.joint_model.date, utc_date_today());
  EXPECT_EQ(slurp(machine_).find("e+0"), std::string::npos);
}

TEST_F(CalibCli, AFitThatMissesItsGoalIsFlaggedInTheReportOnStderrAndInProvenance) {
  spit(dir_ / "sweeps.csv", sweep_csv(false));
  const std::string cmd = std::string(EXC_FIT_JOINTS_EXE) + " --no-plots --machine " + machine_.string() +
                          " --data " + (dir_ / "sweeps.csv").string();
  const Result met = run(cmd);
  ASSERT_EQ(met.code, 0) << met.out;
  const double p95 =
      nlohmann::json::parse(slurp(dir_ / "ze205e.fit-joints.json"))["joints"]["boom"]["pwm_error_p95"];
  EXPECT_EQ(met.out.find("goal missed"), std::string::npos) << met.out;
  EXPECT_EQ(core::load_machine_config(machine_).provenance.joint_model.note, "");
  // The same data against a goal it misses.
  std::ostringstream goal;
  goal << p95 / 2;
  const Result missed = run(cmd + " --pwm-error-goal " + goal.str());
  ASSERT_EQ(missed.code, 0) << missed.out;
  EXPECT_NE(missed.out.find("exc-fit-joints: goal missed: boom pwm_error_p95"), std::string::npos)
      << missed.out;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "ze205e.fit-joints.json"));
  ASSERT_EQ(j["goals_missed"].size(), 1u);
  EXPECT_NE(core::load_machine_config(machine_).provenance.joint_model.note.find("goal missed: boom"),
            std::string::npos);
}

TEST_F(CalibCli, AnImplausibleSolutionIsRefusedUnlessForcedAndThenSaysSo) {
  const core::MachineConfig m = core::load_machine_config(machine_);
  // Every displacement with its signs flipped: solves at a small residual, alpha near 180 deg.
  ArmData flipped = load_arm_data([&] {
    spit(dir_ / "good.csv", arm_csv());
    return dir_ / "good.csv";
  }());
  for (CalibPose& p : flipped.poses) p.position_m = -p.position_m;
  spit(dir_ / "flipped.csv", to_csv(flipped));
  const std::string solve = "solve --no-plots --machine " + machine_.string() + " --data ";
  const Result r = run(arm(solve + (dir_ / "flipped.csv").string()));
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("outside the soft joint limits under the solved offsets"), std::string::npos) << r.out;
  expect_untouched();
  // One tip pose measured 0.7 m off.
  ArmData bad = flipped;
  bad = load_arm_data(dir_ / "good.csv");
  for (CalibPose& p : bad.poses)
    if (p.point == MeasuredPoint::kTip) {
      p.position_m.x() += 0.7;
      break;
    }
  spit(dir_ / "bad_tip.csv", to_csv(bad));
  const Result b = run(arm(solve + (dir_ / "bad_tip.csv").string()));
  EXPECT_EQ(b.code, 5) << b.out;
  EXPECT_NE(b.out.find("RMS residual"), std::string::npos) << b.out;
  expect_untouched();
  // The good data passes every check.
  const Result g = run(arm(solve + (dir_ / "good.csv").string() + " --dry-run"));
  EXPECT_EQ(g.code, 0) << g.out;
  EXPECT_EQ(g.out.find("implausible"), std::string::npos) << g.out;
  // --force writes the flipped one, and the file says so.
  const Result f = run(arm(solve + (dir_ / "flipped.csv").string() + " --force"));
  ASSERT_EQ(f.code, 0) << f.out;
  EXPECT_NE(core::load_machine_config(machine_).provenance.arm.note.find("--force"), std::string::npos);
  (void)m;
}

}  // namespace
}  // namespace exc::calib
