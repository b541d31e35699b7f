// Mode and fault names: every value has its own human reason.
#include "exc/control/modes.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace exc::control {
namespace {

TEST(Fault, EveryCodeHasADistinctReason) {
  std::set<std::string> seen;
  for (int i = 0; i < static_cast<int>(Fault::kCount); ++i) {
    const std::string s = to_string(static_cast<Fault>(i));
    EXPECT_NE(s, "unknown fault") << "code " << i;
    EXPECT_TRUE(seen.insert(s).second) << "duplicate reason: " << s;
  }
  EXPECT_STREQ(to_string(static_cast<Fault>(999)), "unknown fault");
}

TEST(Fault, BitsAreDistinct) {
  EXPECT_EQ(fault_bit(Fault::kNone), 1u);
  EXPECT_EQ(fault_bit(Fault::kSensorStale), 4u);
  EXPECT_NE(fault_bit(Fault::kBusOff), fault_bit(Fault::kOverrun));
}

TEST(Mode, NamesAndKinds) {
  std::set<std::string> seen;
  for (int i = 0; i < static_cast<int>(Mode::kCount); ++i) {
    const auto m = static_cast<Mode>(i);
    EXPECT_TRUE(seen.insert(to_string(m)).second);
    EXPECT_FALSE(is_teleop_mode(m) && is_automation_mode(m));
  }
  EXPECT_TRUE(is_teleop_mode(Mode::kJointTeleop));
  EXPECT_TRUE(is_teleop_mode(Mode::kCartesianTeleop));
  EXPECT_TRUE(is_automation_mode(Mode::kDig));
  EXPECT_TRUE(is_automation_mode(Mode::kCalibrationSweep));
  EXPECT_FALSE(is_teleop_mode(Mode::kNeutral));
  EXPECT_FALSE(is_automation_mode(Mode::kNeutral));
}

TEST(JointName, NamesSensorsAndNone) {
  EXPECT_STREQ(joint_name(0), "boom");
  EXPECT_STREQ(joint_name(2), "bucket");
  EXPECT_STREQ(joint_name(3), "cab");
  EXPECT_STREQ(joint_name(kNoJoint), "none");
}

}  // namespace
}  // namespace exc::control
