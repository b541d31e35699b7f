// exc-kinematics: fk and ik round trips in-process and through the real program, and the clear
// errors (exit code 2) for unreachable targets, joint limits, bad arguments and bad machine files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "exc/core/machine_config.hpp"
#include "kinematics_cli.hpp"

namespace exc::tools {
namespace {

namespace fs = std::filesystem;
const std::string kZe205e = (fs::path(EXC_SOURCE_DIR) / "config" / "machines" / "ze205e.yaml").string();
const std::string kXe75d = (fs::path(EXC_SOURCE_DIR) / "config" / "machines" / "xe75d.yaml").string();

struct CliRun {
  int code = -1;
  std::string out;
  std::string err;
};

CliRun cli(const std::vector<std::string>& args) {
  std::ostringstream out;
  std::ostringstream err;
  CliRun r;
  r.code = run_kinematics_cli(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

/// The numbers of `"key": [a, b, ...]` or `"key": a` in the CLI's one-line JSON.
std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  const nlohmann::json j = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains(key)) {
    ADD_FAILURE() << "no " << key << " in " << json;
    return {};
  }
  if (j[key].is_number()) return {j[key].get<double>()};
  return j[key].get<std::vector<double>>();
}

std::string str(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

TEST(KinematicsCli, HelpExitsZeroAndShowsTheCommands) {
  const CliRun r = cli({"--help"});
  EXPECT_EQ(r.code, kExitOk);
  EXPECT_NE(r.out.find("exc-kinematics fk --machine FILE --phi"), std::string::npos);
  EXPECT_NE(r.out.find("exc-kinematics ik --machine FILE (--tip X Z | --stick-end X Z)"), std::string::npos);
  EXPECT_TRUE(r.err.empty());
  // Every option of both subcommands, and the defaults of those that have one.
  for (const char* option : {"--machine FILE", "--deg", "--json", "--cab PHI4", "--phi PHI1 PHI2 PHI3 PHI4",
                             "--theta THETA1 THETA2 THETA3", "--tip X Z", "--stick-end X Z",
                             "--bucket-angle A", "--version", "(default: 0)", "Exit status: 0"})
    EXPECT_NE(r.out.find(option), std::string::npos) << option << " not in\n" << r.out;
  EXPECT_EQ(r.out, kinematics_usage());
  // A subcommand's own help.
  const CliRun ik = cli({"ik", "--help"});
  EXPECT_EQ(ik.code, kExitOk);
  EXPECT_NE(ik.out.find("Usage: exc-kinematics ik"), std::string::npos) << ik.out;
  EXPECT_NE(ik.out.find("--bucket-angle A (required)"), std::string::npos) << ik.out;
}

TEST(KinematicsCli, VersionIsTheProjectVersion) {
  const CliRun r = cli({"--version"});
  EXPECT_EQ(r.code, kExitOk);
  EXPECT_EQ(r.out, std::string("exc-kinematics ") + EXC_PROJECT_VERSION + "\n");
}

TEST(KinematicsCli, JsonIsOneObjectWithTheDocumentedKeysInOrder) {
  const CliRun r = cli({"fk", "--machine", kZe205e, "--theta", "0.5", "1.5", "1", "--json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  ASSERT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  const auto j = nlohmann::ordered_json::parse(r.out);
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys,
            (std::vector<std::string>{"command", "machine", "machine_file", "phi_rad", "sensor_reading_rad",
                                      "theta_rad", "stick_end_m", "bucket_tip_m", "bucket_angle_rad",
                                      "within_joint_limits", "within_workspace", "singularity_measure"}));
  EXPECT_EQ(j["machine_file"], kZe205e);
  EXPECT_EQ(j["theta_rad"][1].get<double>(), 1.5);  // full precision, not a rounded print
  EXPECT_TRUE(j["within_joint_limits"].is_boolean());
}

TEST(KinematicsCli, AMachineFileNameNeedsNoEscapingByHand) {
  // A path with a quote and a backslash: the JSON library escapes it, the parse gives it back.
  const fs::path odd = fs::temp_directory_path() / ("exc \"kin\\" + std::to_string(::getpid()) + ".yaml");
  fs::copy_file(kZe205e, odd, fs::copy_options::overwrite_existing);
  const CliRun r = cli({"fk", "--machine", odd.string(), "--theta", "0.5", "1.5", "1", "--json"});
  fs::remove(odd);
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["machine_file"], odd.string());
}

TEST(KinematicsCli, FlagsTakeNoValueAndEmptyValuesAreNamed) {
  const CliRun flag = cli({"fk", "--machine", kZe205e, "--theta", "0", "1", "1", "--json=no"});
  EXPECT_EQ(flag.code, kExitUsage);
  EXPECT_NE(flag.err.find("--json: is a flag and takes no value"), std::string::npos) << flag.err;
  const CliRun empty = cli({"fk", "--machine=", "--theta", "0", "1", "1"});
  EXPECT_EQ(empty.code, kExitUsage);
  EXPECT_NE(empty.err.find("--machine: empty value"), std::string::npos) << empty.err;
  const CliRun empty2 = cli({"fk", "--machine", "", "--theta", "0", "1", "1"});
  EXPECT_EQ(empty2.code, kExitUsage);
  EXPECT_NE(empty2.err.find("--machine: empty value"), std::string::npos) << empty2.err;
  for (const char* bad : {"inf", "nan", "1e999", "0x10", "1,5", ""}) {
    const CliRun r = cli({"ik", "--machine", kZe205e, "--tip", "6", "0", "--bucket-angle", bad});
    EXPECT_EQ(r.code, kExitUsage) << bad;
    EXPECT_NE(r.err.find("--bucket-angle: not a finite number, got '" + std::string(bad) + "'"),
              std::string::npos)
        << r.err;
  }
}

TEST(KinematicsCli, FkOfSensorAnglesMatchesHandWorkedEq1) {
  // Level cab, no mounting offsets: theta1 = phi1, theta2 = pi - phi1 + phi2, theta3 = phi2 - phi3.
  const CliRun r = cli({"fk", "--machine", kZe205e, "--phi", "20", "-70", "-110", "0", "--deg", "--json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const auto theta = json_numbers(r.out, "theta_rad");
  ASSERT_EQ(theta.size(), 3U);
  constexpr double kDeg = std::numbers::pi / 180.0;
  EXPECT_NEAR(theta[0], 20 * kDeg, 1e-12);
  EXPECT_NEAR(theta[1], 90 * kDeg, 1e-12);
  EXPECT_NEAR(theta[2], 40 * kDeg, 1e-12);
  // Eq. (2) with theta2 = 90 deg: the stick is perpendicular to the boom.
  const auto end = json_numbers(r.out, "stick_end_m");
  EXPECT_NEAR(end[0], 5.7 * std::cos(20 * kDeg) + 2.925 * std::sin(20 * kDeg), 1e-12);
  EXPECT_NEAR(end[1], 5.7 * std::sin(20 * kDeg) - 2.925 * std::cos(20 * kDeg), 1e-12);
  // The bucket sensor is mapped with sign -1 on roll: its raw reading is -phi3.
  EXPECT_NEAR(json_numbers(r.out, "sensor_reading_rad")[2], 110 * kDeg, 1e-12);
  EXPECT_NEAR(json_numbers(r.out, "singularity_measure")[0], 1.0, 1e-12);
}

TEST(KinematicsCli, DegreesAndRadiansAgree) {
  const CliRun deg = cli({"fk", "--machine", kZe205e, "--theta", "25", "100", "60", "--deg", "--json"});
  constexpr double kDeg = std::numbers::pi / 180.0;
  const CliRun rad =
      cli({"fk", "--machine", kZe205e, "--theta", str(25 * kDeg), str(100 * kDeg), str(60 * kDeg), "--json"});
  ASSERT_EQ(deg.code, kExitOk) << deg.err;
  ASSERT_EQ(rad.code, kExitOk) << rad.err;
  const auto a = json_numbers(deg.out, "bucket_tip_m");
  const auto b = json_numbers(rad.out, "bucket_tip_m");
  EXPECT_NEAR(a[0], b[0], 1e-12);
  EXPECT_NEAR(a[1], b[1], 1e-12);
  // The text form prints degrees with --deg.
  const CliRun text = cli({"fk", "--machine", kZe205e, "--theta", "25", "100", "60", "--deg"});
  EXPECT_NE(text.out.find("theta         boom 25.0000  stick 100.0000  bucket 60.0000  [deg]"),
            std::string::npos)
      << text.out;
}

TEST(KinematicsCli, FkThenIkRoundTripsOverTheWorkspace) {
  for (const std::string& machine : {kZe205e, kXe75d}) {
    const core::MachineConfig m = core::load_machine_config(machine);
    const core::JointLimits& l = m.limits.joints;
    constexpr int kN = 3;
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < kN; ++j) {
        for (int k = 0; k < kN; ++k) {
          // Interior grid points (never exactly on a limit).
          const double f[3] = {(i + 0.5) / kN, (j + 0.5) / kN, (k + 0.5) / kN};
          std::vector<std::string> theta_in;
          theta_in.reserve(3);
          for (int q = 0; q < 3; ++q) theta_in.push_back(str(l.lower[q] + f[q] * (l.upper[q] - l.lower[q])));
          const CliRun fk =
              cli({"fk", "--machine", machine, "--theta", theta_in[0], theta_in[1], theta_in[2], "--json"});
          ASSERT_EQ(fk.code, kExitOk) << fk.err;
          const auto tip = json_numbers(fk.out, "bucket_tip_m");
          const double angle = json_numbers(fk.out, "bucket_angle_rad")[0];
          const CliRun ik = cli({"ik", "--machine", machine, "--tip", str(tip[0]), str(tip[1]),
                                 "--bucket-angle", str(angle), "--json"});
          // A grid point outside the workspace box is solved and reported, but exit 1 (the caller must see
          // it).
          const bool inside = fk.out.find("\"within_workspace\":true") != std::string::npos;
          ASSERT_EQ(ik.code, inside ? kExitOk : kExitNoSolution) << ik.err;
          const auto theta = json_numbers(ik.out, "theta_rad");
          for (int q = 0; q < 3; ++q)
            EXPECT_NEAR(theta[q], std::strtod(theta_in[q].c_str(), nullptr), 1e-9) << machine;
          // And the sensors that ik says would read so give the same joints back through fk --phi.
          const auto phi = json_numbers(ik.out, "phi_rad");
          const CliRun back = cli({"fk", "--machine", machine, "--phi", str(phi[0]), str(phi[1]), str(phi[2]),
                                   str(phi[3]), "--json"});
          const auto tip2 = json_numbers(back.out, "bucket_tip_m");
          EXPECT_NEAR(tip2[0], tip[0], 1e-9);
          EXPECT_NEAR(tip2[1], tip[1], 1e-9);
        }
      }
    }
  }
}

TEST(KinematicsCli, IkToATipOutsideTheWorkspaceExitsOneWithTheReason) {
  // A pose inside the joint limits whose tip is nearer than ze205e's near wall (x_min 1.5 m): the
  // daemon would refuse to go there, so "ik" must not exit 0 (it printed only "OUTSIDE").
  const CliRun fk = cli({"fk", "--machine", kZe205e, "--theta", "-35", "45", "40", "--deg", "--json"});
  ASSERT_EQ(fk.code, kExitOk) << fk.err;
  ASSERT_NE(fk.out.find("\"within_joint_limits\":true"), std::string::npos) << fk.out;
  ASSERT_NE(fk.out.find("\"within_workspace\":false"), std::string::npos) << fk.out;
  const auto tip = json_numbers(fk.out, "bucket_tip_m");
  const std::string angle = str(json_numbers(fk.out, "bucket_angle_rad")[0]);
  const CliRun r =
      cli({"ik", "--machine", kZe205e, "--tip", str(tip[0]), str(tip[1]), "--bucket-angle", angle});
  EXPECT_EQ(r.code, kExitNoSolution) << r.out << r.err;
  EXPECT_NE(r.out.find("workspace     OUTSIDE: tip x "), std::string::npos) << r.out;  // the report, still
  EXPECT_NE(r.err.find("exc-kinematics: error: the pose is outside the machine's workspace: tip x "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("nearer than the wall at 1.5000 m"), std::string::npos) << r.err;
}

TEST(KinematicsCli, AnglesBeyondATurnAndPositionsBeyondReachAreUsageErrors) {
  // fk --phi 1e308 printed NaN joint angles as "within" the limits and "inside" the workspace,
  // and exited 0.
  const struct {
    std::vector<std::string> args;
    std::string error;
  } cases[] = {
      {{"fk", "--machine", kZe205e, "--phi", "1e308", "-1e308", "1e308", "1e308"},
       "--phi: angle 1e+308 rad is more than one turn (|angle| <= 2 pi rad)"},
      {{"fk", "--machine", kZe205e, "--theta", "0", "400", "0", "--deg"},
       "--theta: angle 400 deg is more than one turn (|angle| <= 360 deg)"},
      {{"fk", "--machine", kZe205e, "--theta", "0", "1", "0", "--cab", "7"},
       "--cab: angle 7 rad is more than one turn"},
      {{"ik", "--machine", kZe205e, "--tip", "5", "0", "--bucket-angle", "1e308"},
       "--bucket-angle: angle 1e+308 rad"},
      {{"ik", "--machine", kZe205e, "--tip", "1e308", "0", "--bucket-angle", "0"},
       "--tip: 1e+308 m is more than 100 m from the boom foot"},
      {{"ik", "--machine", kZe205e, "--stick-end", "5", "-101", "--bucket-angle", "0"},
       "--stick-end: -101 m"},
  };
  for (const auto& c : cases) {
    const CliRun r = cli(c.args);
    EXPECT_EQ(r.code, kExitUsage) << c.error << ": " << r.err;
    EXPECT_NE(r.err.find("exc-kinematics: error: " + c.error), std::string::npos) << r.err;
  }
  EXPECT_EQ(cli({"fk", "--machine", kZe205e, "--theta", "0", "360", "-360", "--deg"}).code, kExitOk);
}

TEST(KinematicsCli, StickEndTargetAndCabTilt) {
  const CliRun r = cli({"ik", "--machine", kZe205e, "--stick-end", "6", "0.5", "--bucket-angle", "90",
                        "--cab", "5", "--deg", "--json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const auto end = json_numbers(r.out, "stick_end_m");
  EXPECT_NEAR(end[0], 6.0, 1e-9);
  EXPECT_NEAR(end[1], 0.5, 1e-9);
  EXPECT_NEAR(json_numbers(r.out, "phi_rad")[3], 5 * std::numbers::pi / 180.0, 1e-12);
}

TEST(KinematicsCli, UnreachableTargetIsAClearError) {
  const CliRun r = cli({"ik", "--machine", kZe205e, "--tip", "20", "0", "--bucket-angle", "0"});
  EXPECT_EQ(r.code, kExitNoSolution);
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("this arm reaches only between 2.7750 and 8.6250 m"), std::string::npos) << r.err;
}

TEST(KinematicsCli, SolutionOutsideTheJointLimitsIsAClearError) {
  // Reachable (8.6 m < l1 + l2) but nearly stretched: theta_2 far above the stick's 144 deg.
  const CliRun r = cli({"ik", "--machine", kZe205e, "--stick-end", "8.6", "0.2", "--bucket-angle", "0"});
  EXPECT_EQ(r.code, kExitNoSolution);
  EXPECT_NE(r.err.find("outside the joint limits: stick theta_2 ="), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("above its max 2.513274 rad"), std::string::npos) << r.err;
}

TEST(KinematicsCli, BadArgumentsExitWithCodeTwoAndNameTheFlag) {
  const std::vector<std::vector<std::string>> bad{
      {},
      {"fk"},
      {"fk", "--machine", kZe205e},
      {"fk", "--machine", kZe205e, "--phi", "1", "2", "3"},
      {"fk", "--machine", kZe205e, "--theta", "0", "1", "nan"},
      {"fk", "--machine", kZe205e, "--theta", "0", "1", "1", "--phi", "0", "0", "0", "0"},
      {"fk", "--machine", kZe205e, "--phi", "0", "0", "0", "0", "--cab", "1"},
      {"ik", "--machine", kZe205e, "--tip", "6", "0"},
      {"ik", "--machine", kZe205e, "--tip", "6", "0", "--stick-end", "6", "0", "--bucket-angle", "0"},
      {"ik", "fk", "--machine", kZe205e},
      {"fk", "--machine", kZe205e, "--theta", "0", "1", "1", "--frobnicate"},
      {"fk", "--machine", kZe205e, "--theta", "0", "1", "1", "--theta", "0", "1", "1"},
      {"fk", "--machine", kZe205e, "--theta", "0", "1", "1", "--deg=true"},
      {"--machine", kZe205e, "fk", "--theta", "0", "1", "1"},
      {"ik", "--machine", kZe205e, "--tip", "6", "0", "--bucket-angle", "0", "--phi", "0", "0", "0", "0"},
  };
  for (const auto& args : bad) {
    const CliRun r = cli(args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(r.code, kExitUsage) << joined;
    EXPECT_NE(r.err.find("exc-kinematics: error: "), std::string::npos) << joined;
    EXPECT_NE(r.err.find("--help"), std::string::npos) << joined;
  }
}

TEST(KinematicsCli, BadMachineFilesAreRefusedWithTheirPosition) {
  const CliRun missing = cli({"fk", "--machine", "/nonexistent/machine.yaml", "--theta", "0", "1", "1"});
  EXPECT_EQ(missing.code, kExitUsage);
  EXPECT_NE(missing.err.find("/nonexistent/machine.yaml: (no position): (file): cannot be read"),
            std::string::npos)
      << missing.err;

  const fs::path broken =
      fs::temp_directory_path() / ("exc_kinematics_cli_" + std::to_string(::getpid()) + ".yaml");
  {
    std::ifstream in(kZe205e);
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    text.replace(text.find("l1_m: 5.7"), 9, "l1_m: -1");
    std::ofstream(broken) << text;
  }
  const CliRun r = cli({"fk", "--machine", broken.string(), "--theta", "0", "1", "1"});
  fs::remove(broken);
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_NE(r.err.find(broken.string() + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(": arm.l1_m: must be in (0, 50] m (got -1)"), std::string::npos) << r.err;
}

// ---- the installed program itself ------------------------------------------------------------

CliRun program(const std::string& args) {
  const std::string cmd = std::string(EXC_KINEMATICS_EXE) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(KinematicsProgram, FkThenIkRoundTrip) {
  const CliRun fk = program("fk --machine " + kZe205e + " --phi 25 -80 -120 2 --deg --json");
  ASSERT_EQ(fk.code, 0) << fk.out;
  const auto theta = json_numbers(fk.out, "theta_rad");
  const auto tip = json_numbers(fk.out, "bucket_tip_m");
  const double angle = json_numbers(fk.out, "bucket_angle_rad")[0];
  const CliRun ik = program("ik --machine " + kZe205e + " --tip " + str(tip[0]) + " " + str(tip[1]) +
                            " --bucket-angle " + str(angle) + " --json");
  ASSERT_EQ(ik.code, 0) << ik.out;
  const auto back = json_numbers(ik.out, "theta_rad");
  for (int q = 0; q < 3; ++q) EXPECT_NEAR(back[q], theta[q], 1e-9);
  // The cab was pitched 2 deg for fk; ik assumes a level cab: the joints agree, phi1 differs.
  EXPECT_NEAR(json_numbers(ik.out, "phi_rad")[0] + 2 * std::numbers::pi / 180.0,
              json_numbers(fk.out, "phi_rad")[0], 1e-9);
}

TEST(KinematicsProgram, ExitCodesAndVersion) {
  EXPECT_EQ(program("ik --machine " + kZe205e + " --tip 30 0 --bucket-angle 0").code, 1);
  const CliRun bogus = program("fk --machine " + kZe205e + " --theta 0 1 1 --bogus");
  EXPECT_EQ(bogus.code, 2);
  EXPECT_NE(bogus.out.find("--bogus"), std::string::npos) << bogus.out;
  const CliRun seed = program("fk --machine " + kZe205e + " --theta 0 1 inf");
  EXPECT_EQ(seed.code, 2);
  EXPECT_NE(seed.out.find("--theta: not a finite number, got 'inf'"), std::string::npos) << seed.out;
  EXPECT_EQ(program("--help").code, 0);
  const CliRun version = program("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_EQ(version.out, std::string("exc-kinematics ") + EXC_PROJECT_VERSION + "\n");
}

}  // namespace
}  // namespace exc::tools
