// exc-teleop input sources: script parsing and playback, keyboard and joystick mapping, task args.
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

TEST(Keyboard, StepsAxesAndClamps) {
  KeyboardMapper k;
  for (int i = 0; i < 6; ++i) k.key('w', 0);
  k.key('d', 0);
  k.key('r', 0);
  const auto s = k.sample(0);
  EXPECT_DOUBLE_EQ(s.axes[0], 1.0);
  EXPECT_DOUBLE_EQ(s.axes[1], -KeyboardMapper::kStep);
  EXPECT_DOUBLE_EQ(s.axes[2], KeyboardMapper::kStep);
  k.key('x', 0);
  EXPECT_EQ(k.sample(0).axes, (std::array<double, 3>{}));
}

TEST(Keyboard, ModeToggleZeroesAxesAndLockToggles) {
  KeyboardMapper k;
  k.key('w', 0);
  k.key('m', 0);
  EXPECT_EQ(k.sample(0).mode, TeleopMode::kCartesian);
  EXPECT_DOUBLE_EQ(k.sample(0).axes[0], 0.0);
  k.key('b', 0);
  EXPECT_TRUE(k.sample(0).bucket_lock);
  k.key('b', 0);
  EXPECT_FALSE(k.sample(0).bucket_lock);
}

TEST(Keyboard, ToggleDeadmanReleaseZeroesAxes) {
  KeyboardMapper k;
  k.key(' ', 0);
  k.key('w', 0);
  EXPECT_TRUE(k.sample(0).deadman);
  k.key(' ', 0);
  EXPECT_FALSE(k.sample(0).deadman);
  EXPECT_DOUBLE_EQ(k.sample(0).axes[0], 0.0);
}

TEST(Keyboard, HoldDeadmanExpiresWithoutRepeats) {
  const std::int64_t hold = 600'000'000;
  KeyboardMapper k(hold);
  k.key(' ', 0);
  k.key('w', 0);
  EXPECT_TRUE(k.sample(hold - 1).deadman);
  k.key(' ', 500'000'000);  // auto-repeat keeps it alive
  EXPECT_TRUE(k.sample(1'000'000'000).deadman);
  EXPECT_FALSE(k.sample(1'100'000'000).deadman);
  EXPECT_DOUBLE_EQ(k.sample(1'100'000'000).axes[0], 0.0);
}

TEST(Keyboard, QuitKeys) {
  KeyboardMapper k;
  EXPECT_TRUE(k.key('w', 0));
  EXPECT_FALSE(k.key('q', 0));
  EXPECT_FALSE(k.key(3, 0));
}

js_event axis(std::uint8_t n, std::int16_t v) {
  return js_event{0, v, JS_EVENT_AXIS, n};
}
js_event button(std::uint8_t n, bool pressed, bool init = false) {
  return js_event{0, static_cast<std::int16_t>(pressed ? 1 : 0),
                  static_cast<std::uint8_t>(JS_EVENT_BUTTON | (init ? JS_EVENT_INIT : 0)), n};
}

TEST(Joystick, AxesMapInvertDeadzoneAndNeedDeadman) {
  JoystickMapper j;  // a1 = -axis1, a2 = -axis4, a3 = axis3
  j.event(axis(1, -32767));
  j.event(axis(4, 1000));  // inside the dead zone
  j.event(axis(3, 16384));
  EXPECT_EQ(j.sample().axes, (std::array<double, 3>{}));  // deadman not held
  j.event(button(0, true));
  const auto s = j.sample();
  EXPECT_TRUE(s.deadman);
  EXPECT_NEAR(s.axes[0], 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.axes[1], 0.0);
  EXPECT_NEAR(s.axes[2], (16384.0 / 32767.0 - 0.08) / 0.92, 1e-9);
  j.event(button(0, false));
  EXPECT_FALSE(j.sample().deadman);
}

TEST(Joystick, ButtonsToggleOnRealPressesOnly) {
  JoystickMapper j;
  j.event(button(1, true, /*init=*/true));  // device reports initial state: no toggle
  EXPECT_EQ(j.sample().mode, TeleopMode::kJoint);
  j.event(button(1, true));
  EXPECT_EQ(j.sample().mode, TeleopMode::kCartesian);
  j.event(button(1, false));
  j.event(button(2, true));
  EXPECT_TRUE(j.sample().bucket_lock);
}

TEST(Joystick, AxisMapParsing) {
  JoystickMap m;
  std::string err;
  ASSERT_TRUE(parse_axis_map("0,-2,5", m, err)) << err;
  EXPECT_EQ(m.axis, (std::array<int, 3>{0, 2, 5}));
  EXPECT_EQ(m.invert, (std::array<bool, 3>{false, true, false}));
  EXPECT_FALSE(parse_axis_map("0,1", m, err));
  EXPECT_FALSE(parse_axis_map("0,1,x", m, err));
  EXPECT_NE(err.find("'x'"), std::string::npos);
  EXPECT_FALSE(parse_axis_map("0,1,2,3", m, err));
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
