// exc-teleop's text inputs: script parsing and playback, task args (keys and joysticks: test/teleop).
#include "teleop_input.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace exc::teleop {
namespace {

using exc::lcm::TeleopMode;

TEST(Script, ParsesLinesCommentsAndBlanks) {
  std::istringstream in(
      "# t mode a1 a2 a3 lock deadman\n"
      "0.0 joint 0 0 0 0 1\n"
      "\n"
      "0.5 j 0.5 -0.25 1 0 1   # boom up\n"
      "2.0 cartesian -1 0 0 1 1\n"
      "3.0 c 0 0 0 0 0\n");
  std::vector<ScriptStep> steps;
  std::string err;
  ASSERT_TRUE(parse_script(in, "demo.txt", steps, err)) << err;
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_DOUBLE_EQ(steps[1].t_s, 0.5);
  EXPECT_DOUBLE_EQ(steps[1].sample.axes[1], -0.25);
  EXPECT_EQ(steps[2].sample.mode, TeleopMode::kCartesian);
  EXPECT_TRUE(steps[2].sample.bucket_lock);
  EXPECT_FALSE(steps[3].sample.deadman);
}

TEST(Script, ErrorsNameFileLineAndField) {
  const auto fails = [](const std::string& text, const std::string& expect) {
    std::istringstream in(text);
    std::vector<ScriptStep> steps;
    std::string err;
    EXPECT_FALSE(parse_script(in, "s.txt", steps, err));
    EXPECT_NE(err.find(expect), std::string::npos) << "error was: " << err;
  };
  fails("0 joint 0 0 0 0 1\n1 joint 0 0 0 0\n", "s.txt:2: expected 7 fields");
  fails("0 walk 0 0 0 0 1\n", "s.txt:1: mode 'walk'");
  fails("0 joint 0 1.5 0 0 1\n", "axis a2 '1.5'");
  fails("0 joint 0 0 0 2 1\n", "lock '2'");
  fails("0 joint 0 0 0 0 yes\n", "deadman 'yes'");
  fails("1 joint 0 0 0 0 1\n0.5 joint 0 0 0 0 1\n", "s.txt:2: t_s 0.5 is before");
  // Longer than a day: refused (fuzz_teleop_script's 6.7e43 s did not change by a second).
  fails("0 joint 0 0 0 0 1\n86401 joint 0 0 0 0 1\n", "s.txt:2: t_s '86401' is not a time in [0, 86400]");
  fails("-1 joint 0 0 0 0 1\n", "t_s '-1'");
  fails("# nothing\n", "no script lines");
}

TEST(Script, SampleAtHoldsEachStepUntilTheNextAndEnds) {
  std::vector<ScriptStep> steps(3);
  steps[0].t_s = 1.0;
  steps[0].sample.axes[0] = 0.1;
  steps[0].sample.deadman = true;
  steps[1].t_s = 2.0;
  steps[1].sample.axes[0] = 0.2;
  steps[2].t_s = 3.0;
  EXPECT_FALSE(sample_at(steps, 0.5)->deadman);  // before the first step: neutral
  EXPECT_DOUBLE_EQ(sample_at(steps, 0.5)->axes[0], 0.0);
  EXPECT_DOUBLE_EQ(sample_at(steps, 1.0)->axes[0], 0.1);
  EXPECT_DOUBLE_EQ(sample_at(steps, 1.99)->axes[0], 0.1);
  EXPECT_DOUBLE_EQ(sample_at(steps, 2.5)->axes[0], 0.2);
  EXPECT_TRUE(sample_at(steps, 3.0).has_value());
  EXPECT_FALSE(sample_at(steps, 3.01).has_value());
}

TEST(TaskArgs, ParsesEveryKind) {
  exc::task_cmd_t m{};
  std::string err;
  ASSERT_TRUE(parse_task({"enable"}, m, err)) << err;
  EXPECT_EQ(m.kind, +exc::task_cmd_t::KIND_ENABLE);
  EXPECT_EQ(m.num_params, 0);
  ASSERT_TRUE(parse_task({"dig", "6.5", "-1.0", "0.8"}, m, err)) << err;
  EXPECT_EQ(m.kind, +exc::task_cmd_t::KIND_DIG);
  ASSERT_EQ(m.num_params, 3);
  EXPECT_DOUBLE_EQ(m.params[1], -1.0);
  ASSERT_TRUE(parse_task({"grade", "7", "-0.5", "0.1", "3"}, m, err)) << err;
  EXPECT_EQ(m.num_params, 4);
  ASSERT_TRUE(parse_task({"trajectory", "0", "0.1", "-1", "1", "2", "0.2", "-1.1", "1.2"}, m, err)) << err;
  EXPECT_EQ(m.kind, +exc::task_cmd_t::KIND_TRAJECTORY);
  EXPECT_EQ(m.num_params, 8);
}

TEST(TaskArgs, RejectsWithUsefulMessages) {
  exc::task_cmd_t m{};
  std::string err;
  EXPECT_FALSE(parse_task({"dig", "1", "2"}, m, err));
  EXPECT_NE(err.find("dig X_M Z_M DEPTH_M"), std::string::npos) << err;
  EXPECT_FALSE(parse_task({"dig", "1", "2", "abc"}, m, err));
  EXPECT_NE(err.find("'abc'"), std::string::npos) << err;
  EXPECT_FALSE(parse_task({"dig", "1", "2", "-0.5"}, m, err));
  EXPECT_NE(err.find("depth_m must be > 0"), std::string::npos) << err;
  EXPECT_FALSE(parse_task({"trajectory", "0", "1", "2"}, m, err));
  EXPECT_FALSE(parse_task({"fly"}, m, err));
  EXPECT_NE(err.find("'fly'"), std::string::npos) << err;
  EXPECT_FALSE(parse_task({"enable", "1"}, m, err));
}

}  // namespace
}  // namespace exc::teleop
