// Mode and fault names: every value has its own human reason.
#include "exc/control/modes.hpp"

#include <gtest/gtest.h>

#include <cmath>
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

// Every sensor fault's text names the sensor, its age or value, and the limit, and fits the
// wire's 63 characters (arm_state_t.fault_text) in the worst case of each.
TEST(DescribeFault, SensorFaultsNameTheSensorTheirNumberAndTheLimit) {
  char buf[64];
  auto text = [&](Fault f, int j, double v, double lim) {
    return std::string(describe_fault(f, j, v, lim, buf, sizeof buf));
  };
  EXPECT_EQ(text(Fault::kSensorStale, 0, 0.041, 0.025),
            "boom inclinometer stale: last sample 41 ms ago (limit 25 ms)");
  EXPECT_EQ(text(Fault::kSensorStale, 2, 0.999, 0.025),
            "bucket inclinometer stale: last sample 999 ms ago (limit 25 ms)");
  EXPECT_EQ(text(Fault::kSensorStale, 3, 12.34, 0.025),
            "cab inclinometer stale: last sample 12.3 s ago (limit 25 ms)");
  EXPECT_EQ(text(Fault::kSensorMissing, 1, NAN, NAN),
            "stick inclinometer missing: never heard since start-up");
  EXPECT_EQ(text(Fault::kSensorFrozen, 1, -0.4123, 0.5),
            "stick inclinometer frozen: -0.41 rad unchanged for 0.5 s");
  EXPECT_EQ(text(Fault::kSensorJump, 2, 1.234, 0.1),
            "bucket inclinometer jump to 1.23 rad (limit 0.1 rad per frame)");
  EXPECT_EQ(text(Fault::kSensorError, 0, 0.012, NAN), "boom inclinometer error: last valid sample 12 ms ago");
  EXPECT_EQ(text(Fault::kSensorError, 0, NAN, NAN), "boom inclinometer error: no valid sample yet");
  EXPECT_EQ(text(Fault::kAngleImplausible, 1, 3.2, 3.11),
            "stick angle 3.200 rad implausible: beyond 3.110 rad");
  EXPECT_EQ(text(Fault::kRateImplausible, 0, -9.0, 2.0),
            "boom rate -9.00 rad/s implausible: above 2.00 rad/s");
  // Worst cases stay whole within the wire's 63 characters.
  for (const std::string& t :
       {text(Fault::kSensorStale, 2, 999.0, 0.025), text(Fault::kSensorFrozen, 2, -3.14159, 0.5),
        text(Fault::kSensorJump, 2, -3.14159, 0.1), text(Fault::kAngleImplausible, 2, -3.14159, -1.2345),
        text(Fault::kRateImplausible, 2, -12.34, 1.23), text(Fault::kSensorError, 2, 999.0, NAN)}) {
    EXPECT_LE(t.size(), 63u) << t;
    EXPECT_EQ(t.rfind("bucket ", 0), 0u) << t;
  }
  // Other faults, and a sensor fault without a sensor, read as to_string.
  EXPECT_EQ(text(Fault::kPlcEStop, kNoJoint, NAN, NAN), to_string(Fault::kPlcEStop));
  EXPECT_EQ(text(Fault::kSensorStale, kNoJoint, 0.03, 0.025), to_string(Fault::kSensorStale));
  // A small buffer truncates, NUL-terminated.
  char small[8];
  EXPECT_STREQ(describe_fault(Fault::kSensorStale, 0, 0.041, 0.025, small, sizeof small), "boom in");
}

}  // namespace
}  // namespace exc::control
