// The machine file's stop-model keys of the limits: limits.joints.<joint>.stop_margin_deg
// and deceleration_rad_s2, limits.efence.stop_margin_m and deceleration_m_s2. Optional (older files
// keep core::LimitsConfig's and core::EfenceConfig's defaults), range-checked with file, line,
// column, key and rule, and shipped in config/machines/*.yaml.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include "exc/core/machine_config.hpp"

namespace exc::core {
namespace {

namespace fs = std::filesystem;
const fs::path kMachines = fs::path(EXC_SOURCE_DIR) / "config" / "machines";
constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class LimitsKeys : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "exc_limits_keys_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    base_ = read_text(kMachines / "ze205e.yaml");
    ASSERT_FALSE(base_.empty());
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The base text with the `n`th (0-based) occurrence of `from` replaced by `to`.
  std::string mutate(const std::string& from, const std::string& to, int n = 0) const {
    std::string t = base_;
    std::size_t at = t.find(from);
    for (int i = 0; i < n && at != std::string::npos; ++i) at = t.find(from, at + 1);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  }
  MachineConfig load_text(const std::string& text) {
    const fs::path file = dir_ / "machine.yaml";
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
    return load_machine_config(file);
  }
  // Expects a refusal naming FILE:LINE:COL: key: rule, the line being the one holding `needle`.
  void expect_refused(const std::string& text, const std::string& needle, const std::string& key,
                      const std::string& rule) {
    const fs::path file = dir_ / "machine.yaml";
    try {
      (void)load_text(text);
      ADD_FAILURE() << "accepted a file that breaks " << key;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      const std::size_t at = text.find(needle);
      ASSERT_NE(at, std::string::npos);
      const int line =
          1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
      EXPECT_EQ(what.rfind(file.string() + ":" + std::to_string(line) + ":", 0), 0U) << what;
      EXPECT_GT(e.column(), 0) << what;
      EXPECT_EQ(e.key_path(), key) << what;
      EXPECT_NE(what.find(rule), std::string::npos) << what;
    }
  }

  fs::path dir_;
  std::string base_;
};

TEST_F(LimitsKeys, TheShippedFilesCarryTheStopModel) {
  for (const char* name : {"ze205e.yaml", "xe75d.yaml"}) {
    const MachineConfig m = load_machine_config(kMachines / name);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(m.limits.joint_stop_margin_rad[j], 1.0 * kDeg, 1e-15) << name;
    // The joints' decelerations are the gain rule's (exc-fit-joints derive; GainDesign tests the
    // values): here only that the files carry them.
    EXPECT_TRUE((m.limits.joint_deceleration_rad_s2.array() > 0.0).all()) << name;
    EXPECT_NE(m.limits.joint_deceleration_rad_s2, LimitsConfig{}.joint_deceleration_rad_s2) << name;
    EXPECT_EQ(m.limits.efence.stop_margin_m, 0.12) << name;
    EXPECT_EQ(m.limits.efence.deceleration_m_s2, 6.0) << name;
  }
}

TEST_F(LimitsKeys, AFileWithoutThemKeepsTheDefaults) {
  // The shipped margins are the structs' defaults (the decelerations are derived); drop every
  // new key and load.
  std::string text;
  std::istringstream in(base_);
  for (std::string line; std::getline(in, line);) {
    if (line.find("stop_margin_deg:") != std::string::npos ||
        line.find("deceleration_rad_s2:") != std::string::npos ||
        line.find("stop_margin_m:") != std::string::npos ||
        line.find("deceleration_m_s2:") != std::string::npos)
      continue;
    text += line + "\n";
  }
  ASSERT_LT(text.size(), base_.size());
  const MachineConfig m = load_text(text);
  const LimitsConfig defaults;
  EXPECT_EQ(m.limits.joint_stop_margin_rad, defaults.joint_stop_margin_rad);
  EXPECT_EQ(m.limits.joint_deceleration_rad_s2, defaults.joint_deceleration_rad_s2);
  EXPECT_EQ(m.limits.efence.stop_margin_m, EfenceConfig{}.stop_margin_m);
  EXPECT_EQ(m.limits.efence.deceleration_m_s2, EfenceConfig{}.deceleration_m_s2);
  // And a file that sets them gets its values, field for field, through a save and a load.
  std::string set = mutate("stop_margin_deg: 1 ", "stop_margin_deg: 2.5 ", 1);
  const std::string d = "deceleration_rad_s2: ";  // the bucket's, the third
  const std::size_t at = set.find(d, set.find(d, set.find(d) + 1) + 1);
  ASSERT_NE(at, std::string::npos);
  set.replace(at, set.find(' ', at + d.size()) - at, "deceleration_rad_s2: 20");
  const std::string e = "stop_margin_m: 0.12 ";
  set.replace(set.find(e), e.size(), "stop_margin_m: 0.2 ");
  const MachineConfig s = load_text(set);
  EXPECT_NEAR(s.limits.joint_stop_margin_rad[1], 2.5 * kDeg, 1e-15);
  EXPECT_EQ(s.limits.joint_deceleration_rad_s2[2], 20.0);
  EXPECT_EQ(s.limits.efence.stop_margin_m, 0.2);
  const fs::path saved = dir_ / "saved.yaml";
  save_machine_config(s, saved);
  EXPECT_EQ(first_difference(s, load_machine_config(saved)), "");
}

TEST_F(LimitsKeys, OutOfRangeValuesAreRefusedWithTheirPosition) {
  expect_refused(mutate("stop_margin_deg: 1 ", "stop_margin_deg: -1 "), "stop_margin_deg: -1",
                 "limits.joints.boom.stop_margin_deg", "must be in [0, 10] deg (got -1)");
  expect_refused(mutate("deceleration_rad_s2: 8 ", "deceleration_rad_s2: 0 "), "deceleration_rad_s2: 0",
                 "limits.joints.stick.deceleration_rad_s2", "(got 0)");
  expect_refused(mutate("stop_margin_m: 0.12 ", "stop_margin_m: 3 "), "stop_margin_m: 3",
                 "limits.efence.stop_margin_m", "must be in [0, 2] m (got 3)");
  expect_refused(mutate("deceleration_m_s2: 6 ", "deceleration_m_s2: -6 "), "deceleration_m_s2: -6",
                 "limits.efence.deceleration_m_s2", "(got -6)");
}

TEST_F(LimitsKeys, AMarginThatLeavesNoRoomBetweenTheLimitsIsRefused) {
  // The bucket's soft range is 157 deg; a 10 deg margin fits, so narrow the range to 15 deg.
  std::string text = mutate("max_deg: 126 ", "max_deg: -16 ");
  const std::string m = "stop_margin_deg: 1 ";
  std::size_t at = text.find(m);
  for (int i = 0; i < 2; ++i) at = text.find(m, at + 1);  // the bucket's
  text.replace(at, m.size(), "stop_margin_deg: 8 ");
  expect_refused(text, "stop_margin_deg: 8", "limits.joints.bucket.stop_margin_deg",
                 "must be less than half of max_deg - min_deg (7.5 deg)");
}

}  // namespace
}  // namespace exc::core
