// Machine configuration: the shipped files load, broken files are refused with file, line, column
// and the rule broken, save is atomic and round-trips every field exactly.
#include "exc/core/machine_config.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

namespace exc::core {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

const fs::path kMachines = fs::path(EXC_SOURCE_DIR) / "config" / "machines";
const fs::path kData = fs::path(EXC_SOURCE_DIR) / "test" / "core" / "data" / "machine_config";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

/// A fresh directory per test, removed afterwards.
class MachineConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "exc_machine_config_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    base_ = read_text(kMachines / "ze205e.yaml");
    ASSERT_FALSE(base_.empty());
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// 1-based line and column of `needle`'s character `offset` in `text` (which must contain it once).
  static std::pair<int, int> position(const std::string& text, const std::string& needle,
                                      std::size_t offset = 0) {
    const std::size_t at = text.find(needle);
    EXPECT_NE(at, std::string::npos) << needle;
    EXPECT_EQ(text.find(needle, at + 1), std::string::npos) << "ambiguous needle " << needle;
    const std::size_t pos = at + offset;
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n');
    const std::size_t line_start = text.rfind('\n', pos == 0 ? 0 : pos - 1);
    const std::size_t col = line_start == std::string::npos || pos == 0 ? pos + 1 : pos - line_start;
    return {static_cast<int>(line), static_cast<int>(col)};
  }

  /// The base file with `from` replaced once by `to`.
  std::string mutate(const std::string& from, const std::string& to) const {
    std::string t = base_;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    EXPECT_EQ(t.find(from, at + 1), std::string::npos) << "ambiguous " << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  }

  /// Loads `text` from a file and expects a refusal at line:column naming key and rule.
  void expect_refused(const std::string& text, int line, int column, const std::string& key,
                      const std::string& rule) {
    const fs::path file = dir_ / "machine.yaml";
    write_text(file, text);
    try {
      (void)load_machine_config(file);
      ADD_FAILURE() << "accepted a file that breaks: " << key << ": " << rule;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      const std::string prefix =
          file.string() + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
      EXPECT_EQ(what.rfind(prefix, 0), 0U) << what << "\n  expected prefix " << prefix;
      EXPECT_NE(what.find(key + ": "), std::string::npos) << what;
      EXPECT_NE(what.find(rule), std::string::npos) << what;
      EXPECT_EQ(e.file(), file.string());
      EXPECT_EQ(e.line(), line);
      EXPECT_EQ(e.column(), column);
      EXPECT_EQ(e.key_path(), key);
    }
  }

  /// Same, for refusals that have no position.
  static void expect_refused_without_position(const fs::path& file, const std::string& key,
                                              const std::string& rule) {
    try {
      (void)load_machine_config(file);
      ADD_FAILURE() << "accepted " << file;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what, file.string() + ": (no position): " + key + ": " + e.rule());
      EXPECT_NE(e.rule().find(rule), std::string::npos) << what;
      EXPECT_EQ(e.line(), 0);
    }
  }

  fs::path dir_;
  std::string base_;
};

// ---- the shipped files ---------------------------------------------------------------------------

TEST(ShippedMachines, Ze205eLoadsWithTheNominalGeometry) {
  const MachineConfig c = load_machine_config(kMachines / "ze205e.yaml");
  EXPECT_EQ(c.name, "ze205e");
  EXPECT_EQ(c.provenance.source, "nominal");
  EXPECT_EQ(c.arm.l1_m, 5.7);
  EXPECT_EQ(c.arm.l2_m, 2.925);
  EXPECT_EQ(c.arm.bucket_tip_m, 1.47);
  EXPECT_EQ(c.arm.alpha1_rad, 0.0);
  // Soft limits a few degrees inside the 20 t class's stroke ends (boom -43..62 deg, stick
  // 36..148 deg, bucket -35..130 deg), leaving room for uncalibrated sensor offsets.
  EXPECT_NEAR(c.limits.joints.lower[0], -39 * kDeg, 1e-15);
  EXPECT_NEAR(c.limits.joints.upper[0], 58 * kDeg, 1e-15);
  EXPECT_NEAR(c.limits.joints.lower[1], 40 * kDeg, 1e-15);
  EXPECT_NEAR(c.limits.joints.upper[1], 144 * kDeg, 1e-15);
  EXPECT_NEAR(c.limits.joints.upper[2] - c.limits.joints.lower[2], 157 * kDeg, 1e-12);
  // The sensor convention shared with the simulator.
  const std::array<unsigned, 4> addresses{0xE2, 0xE3, 0xE4, 0xE5};
  const std::array<int, 4> signs{1, 1, -1, 1};
  const std::array<SlopeAxis, 4> axes{SlopeAxis::kPitch, SlopeAxis::kPitch, SlopeAxis::kRoll,
                                      SlopeAxis::kPitch};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(c.sensors.sensor[i].source_address, addresses[i]) << i;
    EXPECT_EQ(c.sensors.sensor[i].sign, signs[i]) << i;
    EXPECT_EQ(c.sensors.sensor[i].axis, axes[i]) << i;
    EXPECT_EQ(c.sensors.sensor[i].pgn, SlopePgn::kSsi2) << i;
    EXPECT_DOUBLE_EQ(c.sensors.sensor[i].period_s, 0.01);
  }
  EXPECT_DOUBLE_EQ(c.safety.sensor_stale_periods, 2.5);
  EXPECT_DOUBLE_EQ(c.safety.teleop_timeout_s, 0.2);
  EXPECT_EQ(c.safety.consecutive_overruns_fault, 2);
  // The nominal joint model: v_n normalised at p_ref, omega_m signed like the motion.
  for (const JointModel& m : c.joint_model) {
    EXPECT_NEAR(m.positive.v_n(m.p_ref), 1.0, 1e-12);
    EXPECT_GT(m.positive.omega_m(0.5), 0.0);
    EXPECT_LT(m.negative.omega_m(0.5), 0.0);
  }
}

TEST(ShippedMachines, Xe75dLoadsAndIsTheSmallerMachine) {
  const MachineConfig small = load_machine_config(kMachines / "xe75d.yaml");
  const MachineConfig large = load_machine_config(kMachines / "ze205e.yaml");
  EXPECT_EQ(small.name, "xe75d");
  EXPECT_EQ(small.arm.l1_m, 3.7);
  EXPECT_EQ(small.arm.l2_m, 1.95);
  EXPECT_NEAR(small.arm.bucket_tip_m, 1.0, 1e-12);
  EXPECT_LT(small.limits.workspace.x_max_m, large.limits.workspace.x_max_m);
  EXPECT_GT(small.limits.workspace.z_min_m, large.limits.workspace.z_min_m);
}

TEST(ShippedMachines, TheInClassDefaultsAreValid) {
  EXPECT_NO_THROW(validate_machine_config(MachineConfig{}));
}

TEST(ShippedMachines, EstimatorSettingsComeFromTheFile) {
  MachineConfig c = load_machine_config(kMachines / "ze205e.yaml");
  c.sensors.sensor[kCabSensor].period_s = 0.02;
  c.safety.max_jump_rad = 0.2;
  const EstimatorConfig e = estimator_config(c);
  EXPECT_EQ(e.arm.l1_m, c.arm.l1_m);
  EXPECT_DOUBLE_EQ(e.sensor_period_s, 0.02);  // the slowest sensor
  EXPECT_DOUBLE_EQ(e.max_jump_rad, 0.2);
  EXPECT_DOUBLE_EQ(e.stale_periods, c.safety.sensor_stale_periods);
  EXPECT_DOUBLE_EQ(e.max_rate_rad_s, c.safety.max_sensor_rate_rad_s);
  EXPECT_DOUBLE_EQ(e.frozen_time_s, c.safety.frozen_time_s);
}

// ---- broken files ----------------------------------------------------------------------------

TEST_F(MachineConfigFiles, MissingKeyIsReportedAtItsMapping) {
  const std::string text =
      mutate("  l2_m: 2.925  # stick link, boom/stick pin -> stick/bucket pin [m]\n", "");
  const auto [line, col] = position(text, "  l1_m: 5.7", 2);
  expect_refused(text, line, col, "arm.l2_m", "required key missing");
}

TEST_F(MachineConfigFiles, MissingSectionIsReportedAtTheTopLevel) {
  std::string text = base_;
  text.erase(text.find("plc:"));
  const auto [line, col] = position(text, "schema_version:");
  expect_refused(text, line, col, "plc", "required key missing");
}

TEST_F(MachineConfigFiles, WrongTypesAreRefused) {
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: [5.7]");
    const auto [line, col] = position(text, "l1_m: [5.7]", 6);
    expect_refused(text, line, col, "arm.l1_m", "expected a number, got a sequence");
  }
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: \"5.7\"");
    const auto [line, col] = position(text, "l1_m: \"5.7\"", 6);
    expect_refused(text, line, col, "arm.l1_m", "expected a number, got the quoted string");
  }
  {
    const std::string text = mutate("l2_m: 2.925", "l2_m: long");
    const auto [line, col] = position(text, "l2_m: long", 6);
    expect_refused(text, line, col, "arm.l2_m", "expected a number, got \"long\"");
  }
  {
    const std::string text = mutate("consecutive_overruns_fault: 2", "consecutive_overruns_fault: 2.5");
    const auto [line, col] = position(text, "consecutive_overruns_fault: 2.5", 28);
    expect_refused(text, line, col, "safety.consecutive_overruns_fault", "expected an integer");
  }
  {
    const std::string text = mutate("name: \"ze205e\"", "name: {first: ze}");
    const auto [line, col] = position(text, "name: {first", 6);
    expect_refused(text, line, col, "name", "expected a string, got a mapping");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("provenance:");
    const std::size_t end = text.find("arm:");
    text.replace(at, end - at, "provenance: yesterday\n");
    const auto [line, col] = position(text, "provenance: yesterday", 12);
    expect_refused(text, line, col, "provenance", "expected a mapping, got \"yesterday\"");
  }
}

TEST_F(MachineConfigFiles, ChoicesSignsAndAddressesAreChecked) {
  {
    const std::string text = mutate("    pgn: ssi2  # ssi2 (PGN 61481) | ssi (PGN 61459)\n    axis: roll",
                                    "    pgn: ssi3  # ssi2 (PGN 61481) | ssi (PGN 61459)\n    axis: roll");
    const auto [line, col] = position(text, "ssi3", 0);
    expect_refused(text, line, col, "sensors.bucket.pgn", "must be one of: ssi2, ssi");
  }
  {
    const std::string text = mutate("    sign: -1", "    sign: 2");
    const auto [line, col] = position(text, "    sign: 2", 10);
    expect_refused(text, line, col, "sensors.bucket.sign", "must be +1 or -1");
  }
  {
    const std::string text = mutate("source_address: 0xE5", "source_address: 254");
    const auto [line, col] = position(text, "source_address: 254", 16);
    expect_refused(text, line, col, "sensors.cab.source_address", "[0, 253]");
  }
  {
    const std::string text = mutate("source_address: 0xE3", "source_address: 0xE2");
    const std::size_t stick_at = text.find("  stick:", text.find("sensors:"));  // not provenance's
    const std::string stick_part = text.substr(stick_at);
    const auto [line, col] = position(stick_part, "source_address: 0xE2", 16);
    const int stick_line =
        static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(stick_at), '\n'));
    expect_refused(text, stick_line + line, col, "sensors.stick.source_address",
                   "address 0xE2 is already used by sensors.boom.source_address");
  }
}

// The defects a new user's first tries found, each refused by the one engine.
TEST_F(MachineConfigFiles, DoubledSignsAndNonIntegersAreRefused) {
  {
    // std::from_chars after the first '-' would read "-1" and flip it to +1.
    const std::string text = mutate("    sign: -1", "    sign: --1");
    const auto [line, col] = position(text, "    sign: --1", 10);
    expect_refused(text, line, col, "sensors.bucket.sign", "expected an integer, got \"--1\"");
  }
  {
    const std::string text = mutate("consecutive_overruns_fault: 2", "consecutive_overruns_fault: 1.5");
    const auto [line, col] = position(text, "consecutive_overruns_fault: 1.5", 28);
    expect_refused(text, line, col, "safety.consecutive_overruns_fault", "expected an integer, got \"1.5\"");
  }
  {
    const std::string text = mutate("source_address: 0xE4", "source_address: 010");
    const auto [line, col] = position(text, "source_address: 010", 16);
    expect_refused(text, line, col, "sensors.bucket.source_address", "a leading zero is not allowed");
  }
  {
    // Hex is documented for addresses, not for counts.
    const std::string text = mutate("consecutive_overruns_fault: 2", "consecutive_overruns_fault: 0x2");
    const auto [line, col] = position(text, "consecutive_overruns_fault: 0x2", 28);
    expect_refused(text, line, col, "safety.consecutive_overruns_fault", "hexadecimal is not allowed here");
  }
  {
    const std::string text = mutate("consecutive_overruns_fault: 2", "consecutive_overruns_fault: \"2\"");
    const auto [line, col] = position(text, "consecutive_overruns_fault: \"2\"", 28);
    expect_refused(text, line, col, "safety.consecutive_overruns_fault",
                   "expected an integer, got the quoted string");
  }
}

TEST_F(MachineConfigFiles, AnchorsAliasesAndTagsAreRefused) {
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: &l 5.7");
    const auto [line, col] = position(text, "l1_m: &l 5.7", 6);
    expect_refused(text, line, col, "(document)",
                   "anchors and aliases (&, *) are not allowed in a machine file");
  }
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: !!float 5.7");
    const auto [line, col] = position(text, "l1_m: !!float", 6);
    expect_refused(text, line, col, "(document)", "YAML tags");
  }
}

TEST_F(MachineConfigFiles, NotANumberAndInfinityAreRefused) {
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: .nan");
    const auto [line, col] = position(text, "l1_m: .nan", 6);
    expect_refused(text, line, col, "arm.l1_m", "must be a finite number (got .nan)");
  }
  {
    const std::string text = mutate("frozen_time_s: 0.5", "frozen_time_s: .inf");
    const auto [line, col] = position(text, "frozen_time_s: .inf", 15);
    expect_refused(text, line, col, "safety.frozen_time_s", "must be a finite number (got .inf)");
  }
  {
    const std::string text = mutate("alpha2_deg: 0", "alpha2_deg: -.Inf");
    const auto [line, col] = position(text, "alpha2_deg: -.Inf", 12);
    expect_refused(text, line, col, "arm.alpha2_deg", "must be a finite number");
  }
}

TEST_F(MachineConfigFiles, NegativeAndZeroLengthsAreRefused) {
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: -5.7");
    const auto [line, col] = position(text, "l1_m: -5.7", 6);
    expect_refused(text, line, col, "arm.l1_m", "must be in (0, 50] m (got -5.7)");
  }
  {
    const std::string text = mutate("bucket_tip_m: 1.47", "bucket_tip_m: 0");
    const auto [line, col] = position(text, "bucket_tip_m: 0", 14);
    expect_refused(text, line, col, "arm.bucket_tip_m", "must be in (0, 20] m (got 0)");
  }
}

TEST_F(MachineConfigFiles, AnglesOutOfRangeAreRefused) {
  {
    const std::string text = mutate("alpha1_deg: 0", "alpha1_deg: 200");
    const auto [line, col] = position(text, "alpha1_deg: 200", 12);
    expect_refused(text, line, col, "arm.alpha1_deg", "must be in [-180, 180] deg (got 200)");
  }
  {
    const std::string text = mutate(" max_deg: 144", " max_deg: 180");
    const auto [line, col] = position(text, " max_deg: 180", 10);
    expect_refused(text, line, col, "limits.joints.stick.max_deg", "must be in (0, 180) deg (got 180)");
  }
  {
    const std::string text = mutate(" max_deg: 58", " max_deg: -50");
    const auto [line, col] = position(text, " max_deg: -50", 10);
    expect_refused(text, line, col, "limits.joints.boom.max_deg", "must be greater than min_deg (-39 deg)");
  }
}

TEST_F(MachineConfigFiles, UnknownKeysAreRefusedAtEveryLevel) {
  {
    const std::string text = base_ + "colour: yellow\n";
    const auto [line, col] = position(text, "colour: yellow");
    expect_refused(text, line, col, "colour", "unknown key (expected one of: schema_version, name,");
  }
  {
    const std::string text =
        mutate("  boom:\n    source_address: 0xE2", "  boom:\n    offset_deg: 1\n    source_address: 0xE2");
    const auto [line, col] = position(text, "offset_deg: 1");
    expect_refused(text, line, col, "sensors.boom.offset_deg", "unknown key");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("      deadzone: 0.2", text.find("joint_model:"));
    text.insert(at, "      hysteresis: 0.077\n");
    const auto [line, col] = position(text, "hysteresis: 0.077");
    expect_refused(text, line, col, "joint_model.boom.positive.hysteresis", "unknown key");
  }
  {
    const std::string text = mutate("  l1_m: 5.7", "  l1_m: 5.7\n  l1_m: 6.0");
    const auto [line, col] = position(text, "l1_m: 6.0");
    expect_refused(text, line, col, "arm.l1_m", "duplicate key");
  }
}

TEST_F(MachineConfigFiles, ListSizesAreChecked) {
  std::string text = base_;
  const std::size_t at = text.find("omega_m_rad_s: [0.4]");
  ASSERT_NE(at, std::string::npos);
  {
    std::string t = text;
    t.replace(at, std::string("omega_m_rad_s: [0.4]").size(), "omega_m_rad_s: []");
    const auto [line, col] = position(t, "omega_m_rad_s: []", 15);
    expect_refused(t, line, col, "joint_model.boom.positive.omega_m_rad_s",
                   "must list 1 to 8 coefficients (got 0)");
  }
  {
    std::string t = text;
    t.replace(at, std::string("omega_m_rad_s: [0.4]").size(), "omega_m_rad_s: [0.4, 0, 0, 0, 0, 0, 0, 0, 0]");
    const auto [line, col] = position(t, "omega_m_rad_s: [0.4, 0", 15);
    expect_refused(t, line, col, "joint_model.boom.positive.omega_m_rad_s", "(got 9)");
  }
  {
    std::string t = text;
    t.replace(at, std::string("omega_m_rad_s: [0.4]").size(), "omega_m_rad_s: [0.4, x]");
    const auto [line, col] = position(t, "omega_m_rad_s: [0.4, x]", 21);
    expect_refused(t, line, col, "joint_model.boom.positive.omega_m_rad_s[1]", "expected a number");
  }
}

TEST_F(MachineConfigFiles, JointModelRulesAreChecked) {
  {
    const std::string text = mutate("omega_m_rad_s: [-0.7]", "omega_m_rad_s: [0.7]");
    const auto [line, col] = position(text, "omega_m_rad_s: [0.7]", 15);
    expect_refused(text, line, col, "joint_model.boom.negative.omega_m_rad_s",
                   "must be < 0 on [theta_min, theta_max]");
  }
  {
    // A polynomial that changes sign inside the valid range: 0.4 - 1.0 * theta crosses 0 at 0.4 rad.
    const std::string text = mutate("omega_m_rad_s: [0.4]", "omega_m_rad_s: [0.4, -1.0]");
    const auto [line, col] = position(text, "omega_m_rad_s: [0.4, -1.0]", 15);
    expect_refused(text, line, col, "joint_model.boom.positive.omega_m_rad_s", "must be > 0");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("v_n: [-0.5, 2.5]");
    text.replace(at, 16, "v_n: [-0.5, 2.4]");
    const auto [line, col] = position(text, "v_n: [-0.5, 2.4]", 5);
    expect_refused(text, line, col, "joint_model.boom.positive.v_n", "v_n(p_ref = 0.6) must be 1");
  }
  {
    const std::string text = mutate("theta_max_deg: 62", "theta_max_deg: -60");
    const auto [line, col] = position(text, "theta_max_deg: -60", 15);
    expect_refused(text, line, col, "joint_model.boom.theta_max_deg", "must be greater than theta_min_deg");
  }
}

TEST_F(MachineConfigFiles, GainsAreChecked) {
  {
    std::string text = base_;
    text.replace(text.find("anti_windup: conditional_integration"), 36, "anti_windup: clamp");
    const auto [line, col] = position(text, "anti_windup: clamp", 13);
    expect_refused(text, line, col, "gains.velocity.boom.anti_windup",
                   "must be one of: none, conditional_integration, back_calculation (got \"clamp\")");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("output_max: 0.5", text.find("trajectory:"));
    text.replace(at, 15, "output_max: -0.6");
    const auto [line, col] = position(text, "output_max: -0.6", 12);
    expect_refused(text, line, col, "gains.trajectory.boom.output_max",
                   "must be greater than output_min (-0.5)");
  }
  {
    const std::string text = mutate(
        "  bucket_lock:  # Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]\n    kp: 8.39",
        "  bucket_lock:  # Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]\n    kp: -3");
    const auto [line, col] = position(text, "kp: -3", 4);
    expect_refused(text, line, col, "gains.bucket_lock.kp", "must be in [0, 10000] 1/s (got -3)");
  }
}

// gains.velocity_pid / velocity_lead / velocity_edge: read, optional (a file
// without them keeps the defaults: plain PID on gains.velocity, the lead on stick and bucket, no
// edge), and checked with the file's position.
TEST_F(MachineConfigFiles, VelocityStageKeysAreReadOptionalAndChecked) {
  const MachineConfig shipped = load_machine_config(kMachines / "ze205e.yaml");
  // The shipped gains are the gain rule's (provenance.gains, docs/CONTROL.md), written to three digits.
  EXPECT_EQ(shipped.provenance.gains.source, "derived");
  EXPECT_EQ(shipped.gains.velocity_pid[1].kp, 0.347);
  EXPECT_EQ(shipped.gains.velocity_pid[1].ki, 2.41);
  EXPECT_FALSE(shipped.gains.velocity_lead[0].enabled);
  EXPECT_TRUE(shipped.gains.velocity_lead[2].enabled);
  // The boom's learnt edge and play inverse: on at the rule's values (the identified play; the
  // inverse is off in Cartesian teleop, see the file's comment).
  EXPECT_EQ(shipped.gains.velocity_edge[0].gain_per_s, 1.0);
  EXPECT_EQ(shipped.gains.velocity_edge[0].hysteresis, 0.0424);
  EXPECT_EQ(shipped.gains.velocity_edge[1].gain_per_s, 0.0);
  for (std::size_t j = 0; j < 3;
       ++j) {  // the low-speed dither: on, by the rule margin ~h, off_margin 2 margin
    EXPECT_GT(shipped.gains.velocity_dither[j].margin, 0.03);
    EXPECT_LT(shipped.gains.velocity_dither[j].margin, 0.05);
    EXPECT_NEAR(shipped.gains.velocity_dither[j].off_margin, 2.0 * shipped.gains.velocity_dither[j].margin,
                1e-3);
    EXPECT_EQ(shipped.gains.velocity_dither[j].min_on_s, 0.0);
  }
  {
    // Without the three sections: the defaults.
    std::string text = base_;
    const std::size_t from = text.find("  velocity_pid:");
    const std::size_t to = text.find("  trajectory:  # Eq. (13)");
    ASSERT_NE(from, std::string::npos);
    ASSERT_LT(from, to);
    text.erase(from, to - from);
    const fs::path file = dir_ / "old.yaml";
    write_text(file, text);
    const MachineConfig old = load_machine_config(file);
    const GainsConfig d;
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(old.gains.velocity_pid[j].kp, 0.0);
      EXPECT_EQ(old.gains.velocity_pid[j].ki, 0.0);
      EXPECT_EQ(old.gains.velocity_lead[j].enabled, d.velocity_lead[j].enabled);
      EXPECT_EQ(old.gains.velocity_edge[j].gain_per_s, 0.0);
      EXPECT_EQ(old.gains.velocity_edge[j].hysteresis, 0.0);
      EXPECT_EQ(old.gains.velocity_dither[j].margin, 0.0);  // no section: the dither off, as before it
    }
    EXPECT_FALSE(old.gains.velocity_lead[0].enabled);
    EXPECT_TRUE(old.gains.velocity_lead[1].enabled);
  }
  {
    std::string text = base_;
    // The stick's (the boom's carries the rule's play).
    const std::size_t at = text.find("hysteresis: 0  #", text.find("  velocity_edge:"));
    text.replace(at, 13, "hysteresis: 0.5");
    const auto [line, col] = position(text, "hysteresis: 0.5", 12);
    expect_refused(text, line, col, "gains.velocity_edge.stick.hysteresis", "must be in [0, 0.2]");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("off_margin: ", text.find("  velocity_dither:"));  // the boom's
    text.replace(at, text.find(' ', at + 12) - at, "off_margin: 1.5");
    const auto [line, col] = position(text, "off_margin: 1.5", 12);
    expect_refused(text, line, col, "gains.velocity_dither.boom.off_margin", "must be in [0, 1]");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("enabled: false", text.find("  velocity_lead:"));
    text.replace(at, 14, "enabled: maybe");
    const auto [line, col] = position(text, "enabled: maybe", 9);
    expect_refused(text, line, col, "gains.velocity_lead.boom.enabled", "must be one of: true, false");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("target_s: 0.03", text.find("  velocity_lead:"));
    text.replace(at, 14, "target_s: 0");
    const auto [line, col] = position(text, "target_s: 0  #", 10);
    expect_refused(text, line, col, "gains.velocity_lead.boom.target_s", "must be in (0, 1]");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("output_min: -1", text.find("  velocity_pid:"));
    text.replace(at, 14, "output_min: 0.2");
    const auto [line, col] = position(text, "output_min: 0.2", 12);
    expect_refused(text, line, col, "gains.velocity_pid.boom.output_min", "the duty clamp must contain 0");
  }
  {
    std::string text = base_;
    const std::size_t at = text.find("band: 0.05", text.find("  velocity_edge:"));
    text.replace(at, 10, "band: 0.3");
    const auto [line, col] = position(text, "band: 0.3", 6);
    expect_refused(text, line, col, "gains.velocity_edge.boom.band",
                   "must be at most half of p_ref - deadzone");
  }
}

TEST_F(MachineConfigFiles, DeepNestingIsRefused) {
  {
    const std::string text = mutate("l1_m: 5.7", "l1_m: [[[[[[[[5.7]]]]]]]]");
    // root (1), arm (2), then the lists: the fourth '[' is the sixth level.
    const auto [line, col] = position(text, "l1_m: [[[[", 9);
    expect_refused(text, line, col, "(document)", "nested 6 levels deep; the schema never nests more than 5");
  }
  {
    // Far beyond anything the schema allows: the parser's own recursion guard refuses it.
    const std::string text = "arm: " + std::string(100000, '[');
    write_text(dir_ / "machine.yaml", text);
    try {
      (void)load_machine_config(dir_ / "machine.yaml");
      ADD_FAILURE() << "accepted deep nesting";
    } catch (const ConfigError& e) {
      EXPECT_GT(e.line(), 0) << e.what();
      EXPECT_EQ(e.key_path(), "(document)");
      EXPECT_NE(std::string(e.what()).find("nested deeper than the YAML parser allows"), std::string::npos)
          << e.what();
    }
  }
}

TEST_F(MachineConfigFiles, SyntaxErrorsCarryTheParsersPosition) {
  const std::string text = read_text(kData / "syntax_error.yaml");
  // yaml-cpp notices the unclosed flow sequence where it meets the next key's colon.
  const auto [line, col] = position(text, ": 2.925", 0);
  expect_refused(text, line, col, "(syntax)", "not valid YAML: end of sequence flow not found");
}

TEST_F(MachineConfigFiles, OtherDocumentShapesAreRefused) {
  {
    const std::string text = base_ + "---\nname: second\n";
    const auto [line, col] = position(text, "name: second");
    expect_refused(text, line, col, "(document)", "more than one YAML document");
  }
  {
    const std::string text = "- arm\n- sensors\n";
    expect_refused(text, 1, 1, "(document)", "expected a mapping at the top level, got a sequence");
  }
  {
    const std::string text = mutate("schema_version: 1", "schema_version: 2");
    const auto [line, col] = position(text, "schema_version: 2", 16);
    expect_refused(text, line, col, "schema_version", "must be in [1, 1] (got 2)");
  }
  {
    const std::string text = mutate("\n  date: \"", "\n  date: \"14.12.");  // the file's, not a section's
    const auto [line, col] = position(text, "\n  date: \"14.12.", 9);
    expect_refused(text, line, col, "provenance.date", "must be an ISO 8601 date");
  }
}

TEST_F(MachineConfigFiles, EmptyMissingAndDirectoryAreRefusedWithoutPosition) {
  expect_refused_without_position(kData / "empty.yaml", "(document)", "file is empty");
  expect_refused_without_position(kData / "comments_only.yaml", "(document)", "file is empty");
  expect_refused_without_position(kData, "(file)", "is a directory");
  expect_refused_without_position(dir_ / "no_such_machine.yaml", "(file)",
                                  "cannot be read: No such file or directory");
}

// ---- save and round trip -------------------------------------------------------------------------

/// Every field, compared independently of first_difference().
void expect_identical(const MachineConfig& a, const MachineConfig& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.provenance.date, b.provenance.date);
  EXPECT_EQ(a.provenance.source, b.provenance.source);
  EXPECT_EQ(a.provenance.input_digest, b.provenance.input_digest);
  EXPECT_EQ(a.provenance.residual_rms_m, b.provenance.residual_rms_m);
  EXPECT_EQ(a.arm.l1_m, b.arm.l1_m);
  EXPECT_EQ(a.arm.l2_m, b.arm.l2_m);
  EXPECT_EQ(a.arm.alpha1_rad, b.arm.alpha1_rad);
  EXPECT_EQ(a.arm.alpha2_rad, b.arm.alpha2_rad);
  EXPECT_EQ(a.arm.alpha3_rad, b.arm.alpha3_rad);
  EXPECT_EQ(a.arm.bucket_tip_m, b.arm.bucket_tip_m);
  EXPECT_EQ(a.arm.bucket_bottom_rad, b.arm.bucket_bottom_rad);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(a.sensors.sensor[i].source_address, b.sensors.sensor[i].source_address) << i;
    EXPECT_EQ(a.sensors.sensor[i].pgn, b.sensors.sensor[i].pgn) << i;
    EXPECT_EQ(a.sensors.sensor[i].axis, b.sensors.sensor[i].axis) << i;
    EXPECT_EQ(a.sensors.sensor[i].sign, b.sensors.sensor[i].sign) << i;
    EXPECT_EQ(a.sensors.sensor[i].period_s, b.sensors.sensor[i].period_s) << i;
  }
  for (Eigen::Index j = 0; j < 3; ++j) {
    EXPECT_EQ(a.limits.joints.lower[j], b.limits.joints.lower[j]) << j;
    EXPECT_EQ(a.limits.joints.upper[j], b.limits.joints.upper[j]) << j;
    EXPECT_EQ(a.limits.max_speed_rad_s[j], b.limits.max_speed_rad_s[j]) << j;
  }
  EXPECT_EQ(a.limits.workspace.z_min_m, b.limits.workspace.z_min_m);
  EXPECT_EQ(a.limits.workspace.z_max_m, b.limits.workspace.z_max_m);
  EXPECT_EQ(a.limits.workspace.x_min_m, b.limits.workspace.x_min_m);
  EXPECT_EQ(a.limits.workspace.x_max_m, b.limits.workspace.x_max_m);
  for (std::size_t j = 0; j < 3; ++j) {
    const JointModel& ma = a.joint_model[j];
    const JointModel& mb = b.joint_model[j];
    EXPECT_EQ(ma.p_ref, mb.p_ref);
    EXPECT_EQ(ma.theta_min_rad, mb.theta_min_rad);
    EXPECT_EQ(ma.theta_max_rad, mb.theta_max_rad);
    for (const auto& [da, db] :
         {std::pair{&ma.positive, &mb.positive}, std::pair{&ma.negative, &mb.negative}}) {
      EXPECT_EQ(da->deadzone, db->deadzone);
      for (const auto& [pa, pb] : {std::pair{&da->omega_m, &db->omega_m}, std::pair{&da->v_n, &db->v_n}}) {
        ASSERT_EQ(pa->degree, pb->degree);
        for (int k = 0; k <= pa->degree; ++k)
          EXPECT_EQ(pa->c[static_cast<std::size_t>(k)], pb->c[static_cast<std::size_t>(k)]);
      }
    }
  }
  auto same_pid = [](const PidGains& x, const PidGains& y) {
    EXPECT_EQ(x.kp, y.kp);
    EXPECT_EQ(x.ki, y.ki);
    EXPECT_EQ(x.kd, y.kd);
    EXPECT_EQ(x.output_min, y.output_min);
    EXPECT_EQ(x.output_max, y.output_max);
    EXPECT_EQ(x.anti_windup, y.anti_windup);
    EXPECT_EQ(x.tracking_gain, y.tracking_gain);
  };
  for (std::size_t j = 0; j < 3; ++j) {
    same_pid(a.gains.velocity[j], b.gains.velocity[j]);
    same_pid(a.gains.velocity_pid[j], b.gains.velocity_pid[j]);
    EXPECT_EQ(a.gains.velocity_lead[j].enabled, b.gains.velocity_lead[j].enabled);
    EXPECT_EQ(a.gains.velocity_lead[j].lag_s, b.gains.velocity_lead[j].lag_s);
    EXPECT_EQ(a.gains.velocity_lead[j].target_s, b.gains.velocity_lead[j].target_s);
    EXPECT_EQ(a.gains.velocity_lead[j].release, b.gains.velocity_lead[j].release);
    EXPECT_EQ(a.gains.velocity_edge[j].gain_per_s, b.gains.velocity_edge[j].gain_per_s);
    EXPECT_EQ(a.gains.velocity_edge[j].band, b.gains.velocity_edge[j].band);
    EXPECT_EQ(a.gains.velocity_edge[j].max_fraction, b.gains.velocity_edge[j].max_fraction);
    EXPECT_EQ(a.gains.velocity_edge[j].settle_s, b.gains.velocity_edge[j].settle_s);
    EXPECT_EQ(a.gains.velocity_edge[j].hysteresis, b.gains.velocity_edge[j].hysteresis);
    same_pid(a.gains.trajectory[j], b.gains.trajectory[j]);
  }
  same_pid(a.gains.bucket_lock, b.gains.bucket_lock);
  EXPECT_EQ(a.safety.sensor_stale_periods, b.safety.sensor_stale_periods);
  EXPECT_EQ(a.safety.max_sensor_rate_rad_s, b.safety.max_sensor_rate_rad_s);
  EXPECT_EQ(a.safety.max_jump_rad, b.safety.max_jump_rad);
  EXPECT_EQ(a.safety.frozen_time_s, b.safety.frozen_time_s);
  EXPECT_EQ(a.safety.teleop_timeout_s, b.safety.teleop_timeout_s);
  EXPECT_EQ(a.safety.consecutive_overruns_fault, b.safety.consecutive_overruns_fault);
  EXPECT_EQ(a.plc.source_address, b.plc.source_address);
  EXPECT_EQ(a.plc.daemon_address, b.plc.daemon_address);
  EXPECT_EQ(a.plc.command_period_s, b.plc.command_period_s);
  EXPECT_EQ(a.plc.status_timeout_s, b.plc.status_timeout_s);
}

/// A configuration where every field differs from the defaults, with values no short decimal
/// represents (as a calibration writes them).
MachineConfig calibrated_looking() {
  std::mt19937_64 rng(20240519);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto r = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  MachineConfig c;
  c.name = "ze205e-#7 \"test\"";
  c.description = "calibrated: tab\there, backslash \\ and ünïcode";
  c.provenance = {
      "2024-05-19T10:11:12Z", "exc-calibrate-arm", "sha256:0123abcd", r(0.001, 0.02), {}, {}, {}, {}};
  // The per-section records round-trip too.
  c.provenance.arm = {"2024-05-18", "exc-calibrate-arm", "sha256:aa11", r(0.001, 0.02), {}, "forced: \"x\""};
  c.provenance.joint_model = {
      "2024-05-19",       "exc-fit-joints", "sha256:bb22", r(0.001, 0.02), {r(10, 90), r(10, 90), r(10, 90)},
      "goal missed: boom"};
  c.arm = {r(5.6, 5.8), r(2.8, 3.0), r(-0.1, 0.1), r(-0.1, 0.1), r(-0.1, 0.1), r(1.4, 1.5), r(-0.5, 0.5)};
  const std::array<std::uint8_t, 4> addr{0x10, 0x11, 0x12, 0x13};
  for (std::size_t i = 0; i < 4; ++i) {
    c.sensors.sensor[i] = {addr[i], i % 2 ? SlopePgn::kSsi : SlopePgn::kSsi2,
                           i % 2 ? SlopeAxis::kPitch : SlopeAxis::kRoll, i == 3 ? 1 : -1, r(0.005, 0.05)};
  }
  c.limits.joints.lower = {r(-0.8, -0.7), r(0.5, 0.6), r(-0.7, -0.5)};
  c.limits.joints.upper = {r(1.0, 1.1), r(2.4, 2.6), r(2.3, 2.5)};
  c.limits.max_speed_rad_s = {r(0.5, 1), r(0.5, 1), r(1, 2)};
  c.limits.workspace = {r(-7, -5), r(6, 8), r(1, 2), r(9, 11)};
  for (std::size_t j = 0; j < 3; ++j) {
    JointModel& m = c.joint_model[j];
    m.p_ref = r(0.55, 0.65);
    m.theta_min_rad = c.limits.joints.lower[static_cast<Eigen::Index>(j)];
    m.theta_max_rad = c.limits.joints.upper[static_cast<Eigen::Index>(j)];
    for (JointDirectionModel* d : {&m.positive, &m.negative}) {
      const double s = d == &m.positive ? 1.0 : -1.0;
      d->deadzone = r(0.15, 0.25);
      d->omega_m.degree = 3;
      d->omega_m.c = {s * r(0.5, 0.6), s * r(0, 0.01), s * r(0, 0.01), s * r(0, 0.001)};
      d->v_n.degree = 1;
      d->v_n.c[1] = 1.0 / (m.p_ref - d->deadzone);
      d->v_n.c[0] = -d->deadzone * d->v_n.c[1];
    }
  }
  for (std::size_t j = 0; j < 3; ++j) {
    c.gains.velocity[j] = {
        r(0.1, 1), r(0.1, 1), r(0, 0.1), r(-1, -0.3), r(0.3, 1), AntiWindup::kBackCalculation, r(0, 5)};
    c.gains.trajectory[j] = {r(1, 3), r(0, 0.5), r(0, 0.1), r(-1, -0.3), r(0.3, 1), AntiWindup::kNone, 0.0};
  }
  c.gains.bucket_lock = {
      r(1, 5), r(0, 1), r(0, 0.1), r(-2, -0.5), r(0.5, 2), AntiWindup::kConditionalIntegration, r(0, 1)};
  c.safety = {r(2, 3), r(2, 3), r(0.1, 0.2), r(0.3, 1), r(0.1, 0.3), 3};
  c.plc = {0x30, 0x31, r(0.009, 0.011), r(0.05, 0.2)};
  return c;
}

TEST_F(MachineConfigFiles, SaveThenLoadGivesBackEveryFieldExactly) {
  const MachineConfig original = calibrated_looking();
  ASSERT_NO_THROW(validate_machine_config(original));
  const fs::path file = dir_ / "calibrated.yaml";
  save_machine_config(original, file);
  const MachineConfig back = load_machine_config(file);
  expect_identical(original, back);
  EXPECT_EQ(first_difference(original, back), "");
  EXPECT_TRUE(original == back);
  // And the text is stable: saving what was loaded writes the same bytes.
  EXPECT_EQ(to_yaml_string(back), read_text(file));
}

TEST_F(MachineConfigFiles, SavingAShippedFileKeepsItsHeaderNumbersAndUnitComments) {
  // What a calibration does to the shipped file's text besides the numbers it changes: nothing.
  // Every line of the original (header comment, `max_deg: 58`, each key's comment and unit) is in
  // the saved file as it was.
  for (const char* name : {"ze205e.yaml", "xe75d.yaml"}) {
    const fs::path file = dir_ / name;
    fs::copy_file(kMachines / name, file);
    save_machine_config(load_machine_config(file), file);
    const std::string saved = read_text(file);
    std::istringstream original(read_text(kMachines / name));
    std::string line;
    int lines = 0;
    while (std::getline(original, line)) {
      ++lines;
      EXPECT_NE(saved.find(line + "\n"), std::string::npos)
          << name << ": line " << lines << " lost: " << line;
    }
    EXPECT_EQ(saved.rfind(leading_comment_block(read_text(kMachines / name)), 0), 0u) << name;
    EXPECT_EQ(saved.find("e+"), std::string::npos) << name;
  }
}

TEST(MachineConfigText, ANewFileCarriesTheGainsTrueUnits) {
  // The comments a tool writes come from the schema. The velocity PID of Eq. (11) works on the
  // normalised error (unit normalised velocity, n.v.) and its output corrects the normalised
  // demand; the position loops turn rad into rad/s. A saved file once called these gains duties.
  const std::string text = to_yaml_string(MachineConfig{});
  auto comment_of = [&](const std::string& key_line_start) {
    const std::size_t at = text.find(key_line_start);
    if (at == std::string::npos) return std::string("(no line ") + key_line_start + ")";
    const std::size_t end = text.find('\n', at);
    const std::size_t hash = text.find("  # ", at);
    return hash < end ? text.substr(hash + 4, end - hash - 4) : std::string("(no comment)");
  };
  const std::size_t velocity = text.find("\n  velocity:");
  ASSERT_NE(velocity, std::string::npos) << text;
  const std::string after = text.substr(velocity);
  auto in_velocity = [&](const std::string& key) {
    const std::size_t at = after.find(key);
    if (at == std::string::npos) return std::string("(missing)");
    const std::size_t end = after.find('\n', at);
    const std::size_t hash = after.find("  # ", at);
    return hash < end ? after.substr(hash + 4, end - hash - 4) : std::string("(no comment)");
  };
  EXPECT_EQ(in_velocity("kp_per_normalised:"), "proportional gain [1/n.v.]");
  EXPECT_EQ(in_velocity("ki_per_normalised_s:"), "integral gain [1/(n.v. s)]");
  EXPECT_EQ(in_velocity("kd_s_per_normalised:"), "derivative gain [s/n.v.]");
  EXPECT_EQ(in_velocity("output_max:"), "upper output clamp [n.v.; duty for PID alone]");
  EXPECT_EQ(comment_of("      kp_duty_per_normalised:"), "proportional gain [duty/n.v.]");
  const std::size_t trajectory = text.find("\n  trajectory:");
  ASSERT_NE(trajectory, std::string::npos);
  const std::string traj = text.substr(trajectory);
  EXPECT_NE(traj.find("# proportional gain [1/s]\n"), std::string::npos) << traj.substr(0, 400);
  EXPECT_NE(traj.find("# integral gain [1/s^2]\n"), std::string::npos) << traj.substr(0, 400);
  EXPECT_NE(traj.find("# upper output clamp [rad/s]\n"), std::string::npos) << traj.substr(0, 400);
  // And the header no longer claims every key is required (optional keys exist: docs/CONFIG.md).
  EXPECT_EQ(text.find("Every key is required"), std::string::npos);
  EXPECT_NE(text.find("docs/CONFIG.md"), std::string::npos);
}

TEST(MachineConfigText, NumbersAreWrittenShortestWithIntegersAsIntegers) {
  MachineConfig c;
  c.limits.joints.upper[0] = 40.0 * kDeg;                      // a _deg key: scaled, it came out as 4e+01
  c.provenance.joint_model.seconds_of_motion_s[0] = 100000.0;  // plain: to_chars' shortest is 1e+05
  c.arm.alpha1_rad = 1.5e-5 * kDeg;
  const std::string text = to_yaml_string(c);
  EXPECT_NE(text.find("max_deg: 40  #"), std::string::npos) << text;
  EXPECT_NE(text.find("boom: 100000  #"), std::string::npos) << text;
  EXPECT_NE(text.find("alpha1_deg: 0.000015  #"), std::string::npos) << text;
  EXPECT_EQ(text.find("e+"), std::string::npos);
  const MachineConfig back = parse_machine_config(text, "memory");
  EXPECT_EQ(back.limits.joints.upper[0], c.limits.joints.upper[0]);
  EXPECT_EQ(back.provenance.joint_model.seconds_of_motion_s[0], 100000.0);
  EXPECT_EQ(back.arm.alpha1_rad, c.arm.alpha1_rad);
}

TEST_F(MachineConfigFiles, ANewFileGetsTheStandardHeaderAndAReplacedOneKeepsItsOwn) {
  const MachineConfig c = load_machine_config(kMachines / "ze205e.yaml");
  const fs::path fresh = dir_ / "fresh.yaml";
  save_machine_config(c, fresh);
  EXPECT_EQ(read_text(fresh).rfind("# excavatord machine configuration.", 0), 0u);
  const fs::path mine = dir_ / "mine.yaml";
  write_text(mine, "# my digger, measured by hand\n\n" +
                       to_yaml_string(c).substr(leading_comment_block(to_yaml_string(c)).size()));
  save_machine_config(c, mine);
  EXPECT_EQ(read_text(mine).rfind("# my digger, measured by hand\n\nschema_version: 1", 0), 0u)
      << read_text(mine);
}

TEST_F(MachineConfigFiles, ShippedFilesRoundTrip) {
  for (const char* name : {"ze205e.yaml", "xe75d.yaml"}) {
    const MachineConfig c = load_machine_config(kMachines / name);
    const MachineConfig back = parse_machine_config(to_yaml_string(c), name);
    expect_identical(c, back);
  }
}

TEST(MachineConfigText, AnyRadianValueSurvivesTheDegreeFile) {
  // Degrees in the file, radians in the struct: every double must come back bit-identical.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  MachineConfig c;
  for (int k = 0; k < 100; ++k) {
    c.arm.alpha1_rad = u(rng);
    c.arm.alpha2_rad = u(rng) * 1e-7;  // small angles take many digits
    c.arm.alpha3_rad = std::nextafter(u(rng), 10.0);
    c.arm.bucket_bottom_rad = u(rng) * 1e3 / std::numbers::pi * std::numbers::pi / 1e3;
    const MachineConfig back = parse_machine_config(to_yaml_string(c), "memory");
    ASSERT_EQ(back.arm.alpha1_rad, c.arm.alpha1_rad) << k;
    ASSERT_EQ(back.arm.alpha2_rad, c.arm.alpha2_rad) << k;
    ASSERT_EQ(back.arm.alpha3_rad, c.arm.alpha3_rad) << k;
    ASSERT_EQ(back.arm.bucket_bottom_rad, c.arm.bucket_bottom_rad) << k;
  }
}

TEST(MachineConfigText, FirstDifferenceNamesTheChangedField) {
  const MachineConfig a = calibrated_looking();
  MachineConfig b = a;
  EXPECT_EQ(first_difference(a, b), "");
  b.sensors.sensor[kCabSensor].sign = -b.sensors.sensor[kCabSensor].sign;
  EXPECT_EQ(first_difference(a, b), "sensors.cab.sign");
  b = a;
  b.joint_model[2].negative.omega_m.c[3] = std::nextafter(b.joint_model[2].negative.omega_m.c[3], 1.0);
  EXPECT_EQ(first_difference(a, b), "joint_model.bucket.negative.omega_m_rad_s");
  b = a;
  b.plc.status_timeout_s *= 2;
  EXPECT_FALSE(a == b);
}

TEST_F(MachineConfigFiles, SaveKeepsThePreviousFileAsBackup) {
  const fs::path file = dir_ / "machine.yaml";
  MachineConfig first = load_machine_config(kMachines / "ze205e.yaml");
  save_machine_config(first, file);
  EXPECT_FALSE(fs::exists(dir_ / "machine.yaml.bak"));  // nothing to keep the first time

  MachineConfig second = first;
  second.arm.l1_m = 5.746;
  second.provenance.source = "exc-calibrate-arm";
  save_machine_config(second, file);
  EXPECT_EQ(load_machine_config(file).arm.l1_m, 5.746);
  EXPECT_EQ(load_machine_config(dir_ / "machine.yaml.bak").arm.l1_m, 5.7);

  // Only the file and its backup remain: no temporary files left behind.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 2);
}

TEST_F(MachineConfigFiles, AnInvalidConfigurationIsNeverWritten) {
  const fs::path file = dir_ / "machine.yaml";
  const MachineConfig good = load_machine_config(kMachines / "ze205e.yaml");
  save_machine_config(good, file);
  const std::string before = read_text(file);
  MachineConfig bad = good;
  bad.arm.l2_m = -1.0;
  try {
    save_machine_config(bad, file);
    ADD_FAILURE() << "saved a negative stick length";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), "arm.l2_m");
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("(no position)"), std::string::npos);
  }
  EXPECT_EQ(read_text(file), before);
  EXPECT_FALSE(fs::exists(dir_ / "machine.yaml.bak"));
}

TEST_F(MachineConfigFiles, SaveIntoAMissingDirectoryFailsCleanly) {
  EXPECT_THROW(save_machine_config(MachineConfig{}, dir_ / "no" / "such" / "dir.yaml"), std::system_error);
}

// The atomic save renamed over whatever had the name: a FIFO (or, as root, /dev/full) was
// replaced by a plain file. Now refused, and the special file stays what it was.
TEST_F(MachineConfigFiles, SaveOverAFifoOrADeviceIsRefusedAndLeavesItAsItWas) {
  const MachineConfig good = load_machine_config(kMachines / "ze205e.yaml");
  const fs::path fifo = dir_ / "machine.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(save_machine_config(good, fifo), std::system_error);
  EXPECT_EQ(fs::status(fifo).type(), fs::file_type::fifo);
  EXPECT_FALSE(fs::exists(dir_ / "machine.yaml.bak"));
  int want = 1;
  // A device node of our own (the null device's numbers), never the system's: the old save,
  // run as root, replaced the device it was given by a plain file.
  if (::geteuid() == 0) {
    const fs::path dev = dir_ / "null";
    ASSERT_EQ(::mknod(dev.c_str(), S_IFCHR | 0600, ::makedev(1, 3)), 0);
    EXPECT_THROW(save_machine_config(good, dev), std::system_error);
    EXPECT_EQ(fs::symlink_status(dev).type(), fs::file_type::character);
    want = 2;
  }
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, want);  // the special files only: no temporary, no backup left behind
}

TEST(MachineConfigValidation, InMemoryRulesMatchTheFileRules) {
  MachineConfig c;
  c.arm.alpha3_rad = std::nan("");
  EXPECT_THROW(validate_machine_config(c), ConfigError);
  c = MachineConfig{};
  c.limits.joints.lower[1] = 2.6;  // above the upper stick limit
  try {
    validate_machine_config(c);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key_path(), "limits.joints.stick.max_deg");
  }
  c = MachineConfig{};
  c.plc.daemon_address = c.sensors.sensor[kBoomSensor].source_address;
  EXPECT_THROW(validate_machine_config(c), ConfigError);
  c = MachineConfig{};
  c.joint_model[0].positive.omega_m.degree = 9;
  EXPECT_THROW(validate_machine_config(c), ConfigError);
}

// A period the PLC link cannot carry is refused: 1e-12 s once rounded to 0 ns and divided the
// pacer by zero (SIGFPE); 1e-9 s hung the loop for ~1e11 cycles.
TEST(MachineConfigPeriod, PeriodsTheHardwareCannotCarryAreRefused) {
  const std::string text = read_text(fs::path(EXC_SOURCE_DIR) / "config/machines/ze205e.yaml");
  const std::string key = "command_period_s: 0.01";
  ASSERT_NE(text.find(key), std::string::npos);
  for (const std::string bad : {"1e-12", "1e-9", "0.001", "0.03"}) {
    std::string t = text;
    t.replace(t.find(key), key.size(), "command_period_s: " + bad);
    try {
      (void)parse_machine_config(t, "period.yaml");
      ADD_FAILURE() << "accepted command_period_s: " << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key_path(), "plc.command_period_s") << e.what();
      EXPECT_NE(e.rule().find("0.002"), std::string::npos) << e.what();
    }
  }
  std::string ok = text;
  ok.replace(ok.find(key), key.size(), "command_period_s: 0.002");
  EXPECT_NO_THROW((void)parse_machine_config(ok, "period.yaml"));
}

}  // namespace
}  // namespace exc::core
