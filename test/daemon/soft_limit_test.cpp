// The soft joint limits (limits.joints, exc/control/limits.hpp step 2) through the daemon on the
// simulated plant (closed loop through CAN frames), judged by the plant's truth at every 1 ms
// physics step: each joint driven into its soft limits at full lever in joint teleop, and at full
// speed through the FF-PID velocity stage, on the joint model exc-bench commission fitted (whose
// boom runs far faster than its model says near the dead zone: it ran into its limit when the
// limits trusted the demand) and on xe75d. No joint may pass a soft limit by any amount; each test
// also checks that the limits were approached (the check is not vacuous) and prints how close.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <initializer_list>
#include <utility>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

inline constexpr const char* kCommissionedFile = EXC_SOURCE_DIR "/test/daemon/data/ze205e.commissioned.yaml";
inline constexpr const char* kXe75dMachine = EXC_SOURCE_DIR "/config/machines/xe75d.yaml";
inline constexpr const char* kXe75dPlant = EXC_SOURCE_DIR "/sim/plants/xe75d.yaml";

// The plant's true arm (the limits are judged on control, not on the nominal file's calibration
// error), the commissioned joint model where asked.
core::MachineConfig machine_for(const sim::SimBus& bus, const char* file, bool commissioned) {
  core::MachineConfig m = load_machine(file, 0);
  m.arm = bus.true_arm_parameters();
  if (commissioned) m.joint_model = core::load_machine_config(kCommissionedFile).joint_model;
  return m;
}

// Per joint and side (0 lower, 1 upper): the closest the truth came to the soft limit [rad]
// (negative: beyond it), and the true speed towards it when it first came within 0.1 rad.
struct LimitWatch {
  core::JointLimits limits;
  std::array<std::array<double, 2>, 3> closest{{{1e9, 1e9}, {1e9, 1e9}, {1e9, 1e9}}};
  std::array<std::array<double, 2>, 3> speed_at_0_1{};

  void see(const sim::Truth& t) {
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const std::array<double, 2> d{t.theta_rad[k] - limits.lower[j], limits.upper[j] - t.theta_rad[k]};
      const std::array<double, 2> v{-t.omega_rad_s[k], t.omega_rad_s[k]};
      for (std::size_t side = 0; side < 2; ++side) {
        if (speed_at_0_1[k][side] == 0.0 && d[side] <= 0.1 && closest[k][side] > 0.1)
          speed_at_0_1[k][side] = v[side];
        closest[k][side] = std::min(closest[k][side], d[side]);
      }
    }
  }
  [[nodiscard]] double worst() const {
    double w = -1e9;
    for (const auto& j : closest) w = std::max({w, -j[0], -j[1]});
    return w;
  }
  void print(const char* what) const {
    static constexpr std::array<const char*, 3> kName{"boom", "stick", "bucket"};
    std::printf("%s: worst crossing %.4f rad (negative: inside)\n", what, worst());
    for (std::size_t j = 0; j < 3; ++j) {
      std::printf("  %-6s closest to lower %.4f upper %.4f rad; speed at 0.1 rad: %.2f / %.2f rad/s\n",
                  kName[j], closest[j][0], closest[j][1], speed_at_0_1[j][0], speed_at_0_1[j][1]);
    }
  }
};

struct Watched {
  explicit Watched(Harness& harness) : h(harness) {
    watch.limits = h.machine.limits.joints;
    h.sim.set_truth_callback([this](const sim::Truth& t) { watch.see(t); }, 1'000'000);
  }
  ~Watched() { h.sim.set_truth_callback(nullptr); }
  Watched(const Watched&) = delete;
  Watched& operator=(const Watched&) = delete;
  Harness& h;
  LimitWatch watch;
};

// Raises the arm off the ground and opens the stick out a little: every stick and bucket limit
// and the boom's upper one can then be reached without the tip meeting the soil.
void raise(Harness& h) {
  h.engage();
  h.commands.teleop({0.7, 0.0, 0.0}, true);
  h.run_s(1.2);
  h.commands.teleop({0, 0, 0}, true);
  h.run_s(0.5);
}

using Axes = std::array<double, 3>;
// Full lever towards each limit but the boom's lower one (the tip would reach the ground first, and
// the soil would push the stick and bucket, with their valves closed, past theirs), the bucket's
// upper one twice (the second time from the far end, at full speed).
const std::initializer_list<Axes> kLimitDrives{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0},  {0.0, -1.0, 0.0},
                                               {0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, {0.0, 0.0, 1.0}};

void drive(Harness& h, const std::initializer_list<Axes>& drives, double seconds_each) {
  for (const Axes& a : drives) {
    h.commands.teleop(a, true);
    h.run_s(seconds_each);
    h.commands.teleop({0, 0, 0}, true);
    h.run_s(0.5);
  }
}

// The limits driven (joint, side) must have been approached within `near` [rad]: a joint the limit
// stops at full speed stops its stopping distance short (0.05-0.1 rad), and stays there while the
// lever is held.
void expect_inside_and_approached(const Harness& h, const LimitWatch& w,
                                  std::initializer_list<std::pair<int, int>> driven, double near,
                                  const char* what) {
  w.print(what);
  EXPECT_LT(w.worst(), 0.0) << what << ": a soft limit was passed by " << w.worst() << " rad (truth, 1 ms)";
  for (const auto& [j, side] : driven) {
    EXPECT_LT(w.closest[static_cast<std::size_t>(j)][static_cast<std::size_t>(side)], near)
        << what << ": joint " << j << (side == 0 ? " lower" : " upper") << " limit never approached";
  }
  EXPECT_EQ(h.loop.supervision().fault, control::Fault::kNone);
}

TEST(SoftLimits, FullLeverJointTeleopOnTheCommissionedModelStopsInsideEveryLimit) {
  Harness h(42, [](const sim::SimBus& b) { return machine_for(b, kDefaultMachineFile, true); });
  raise(h);
  Watched w(h);
  drive(h, kLimitDrives, 5.0);
  expect_inside_and_approached(h, w.watch, {{0, 1}, {1, 0}, {1, 1}, {2, 0}, {2, 1}}, 0.1,
                               "joint teleop, commissioned ze205e");
}

TEST(SoftLimits, FullSpeedThroughTheVelocityStageStopsInsideEveryLimit) {
  Harness h(42, [](const sim::SimBus& b) { return machine_for(b, kDefaultMachineFile, true); });
  raise(h);
  Watched w(h);
  h.commands.teleop({0, 0, 0}, true);  // joint teleop's rules (deadman, 200 ms) hold the bench demands
  for (const Eigen::Vector3d& omega :
       {Eigen::Vector3d(0.8, 0, 0), Eigen::Vector3d(0, 1.0, 0), Eigen::Vector3d(0, -1.0, 0),
        Eigen::Vector3d(0, 0, 2.0), Eigen::Vector3d(0, 0, -2.0)}) {
    h.loop.command_joint_velocity(omega);
    h.run_s(5.0);
    h.loop.command_joint_velocity(Eigen::Vector3d::Zero());
    h.run_s(0.5);
  }
  h.loop.clear_joint_velocity();
  expect_inside_and_approached(h, w.watch, {{0, 1}, {1, 0}, {1, 1}, {2, 0}, {2, 1}}, 0.1,
                               "FF-PID velocity demands, commissioned ze205e");
}

TEST(SoftLimits, FullLeverJointTeleopOnXe75dStopsInsideEveryLimit) {
  Harness h(sim::load_plant(kXe75dPlant), 42,
            [](const sim::SimBus& b) { return machine_for(b, kXe75dMachine, false); });
  raise(h);
  Watched w(h);
  drive(h, kLimitDrives, 5.0);
  // xe75d's bucket cylinder ends before its lower soft limit (it stops 0.19 rad short on its stroke).
  expect_inside_and_approached(h, w.watch, {{0, 1}, {1, 0}, {1, 1}, {2, 1}}, 0.1, "joint teleop, xe75d");
}

}  // namespace
}  // namespace exc::daemon::testing
