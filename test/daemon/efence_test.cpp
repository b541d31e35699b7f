// The site e-fence (limits.efence, exc/control/limits.hpp) in every mode, through the daemon on the
// simulated plant (closed loop through CAN frames), judged by the plant's truth at every 1 ms physics
// step: joint teleop on the commissioned and on the shipped joint model, Cartesian teleop, a joint
// trajectory, a dig and a grade, and joint teleop on another plant (xe75d). No fence may be crossed
// by the tip or the stick end, by any amount. Each test also checks that its fences were approached
// (the check is not vacuous) and prints the approach speed profile (docs/SAFETY.md quotes it).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <utility>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

// The joint model exc-bench commission fitted on the ze205e plant (test/daemon/task_test.cpp uses
// the same file; its provenance is in it).
inline constexpr const char* kCommissionedFile = EXC_SOURCE_DIR "/test/daemon/data/ze205e.commissioned.yaml";
inline constexpr const char* kXe75dMachine = EXC_SOURCE_DIR "/config/machines/xe75d.yaml";
inline constexpr const char* kXe75dPlant = EXC_SOURCE_DIR "/sim/plants/xe75d.yaml";
enum class JointModel { kShipped, kCommissioned };

// A machine file with the plant's true arm (the fence is judged on control, not on the nominal
// file's calibration error) and the shipped or the commissioned joint model.
core::MachineConfig machine_for(const sim::SimBus& bus, const char* file, JointModel jm) {
  core::MachineConfig m = load_machine(file, 0);
  m.arm = bus.true_arm_parameters();
  if (jm == JointModel::kCommissioned)
    m.joint_model = core::load_machine_config(kCommissionedFile).joint_model;
  return m;
}

// Distances d at which the approach speed is recorded (first time the point comes that close) [m].
constexpr std::array<double, 6> kProfileAt{0.5, 0.4, 0.3, 0.2, 0.1, 0.05};

// The truth of every physics step against the fence: the largest crossing of any fence by the tip
// or the stick end [m] (negative: the closest it came, inside), and for each fence the approach
// speed of the nearer point when it first came within each kProfileAt distance.
struct FenceWatch {
  core::EfenceConfig e;
  double worst = -1e9;
  std::array<double, 4> closest{1e9, 1e9, 1e9, 1e9};  // floor, ceiling, near, far
  std::array<std::array<double, kProfileAt.size()>, 4> speed_at{};
  std::array<double, 4> prev_d{};
  bool have_prev = false;
  double dt_s = 0.001;

  void see(const sim::Truth& t) {
    std::array<double, 4> nearest{1e9, 1e9, 1e9, 1e9};
    for (const auto& p : {t.tip_m, t.stick_end_m}) {
      const std::array<double, 4> d{p[1] - e.depth_floor_m, e.height_ceiling_m - p[1], p[0] - e.near_wall_m,
                                    e.far_wall_m - p[0]};
      for (std::size_t k = 0; k < 4; ++k) {
        worst = std::max(worst, -d[k]);
        nearest[k] = std::min(nearest[k], d[k]);
      }
    }
    for (std::size_t k = 0; k < 4; ++k) {
      if (have_prev) {
        const double v = (prev_d[k] - nearest[k]) / dt_s;  // approach speed, > 0 towards the fence
        for (std::size_t i = 0; i < kProfileAt.size(); ++i) {
          if (speed_at[k][i] == 0.0 && nearest[k] <= kProfileAt[i] && prev_d[k] > kProfileAt[i])
            speed_at[k][i] = v;
        }
      }
      closest[k] = std::min(closest[k], nearest[k]);
      prev_d[k] = nearest[k];
    }
    have_prev = true;
  }
  void print(const char* what) const {
    static constexpr std::array<const char*, 4> kName{"floor", "ceiling", "near wall", "far wall"};
    std::printf("%s: worst crossing %.3f m (negative: inside); closest %.3f %.3f %.3f %.3f m\n", what, worst,
                closest[0], closest[1], closest[2], closest[3]);
    for (std::size_t k = 0; k < 4; ++k) {
      std::printf("  %-9s approach speed [m/s] at d =", kName[k]);
      for (std::size_t i = 0; i < kProfileAt.size(); ++i)
        std::printf(" %.2f: %.2f", kProfileAt[i], speed_at[k][i]);
      std::printf("\n");
    }
  }
};

// The daemon of h's machine with a fence `margin_m` around the pose the arm is at now (tip and
// stick end), on h's plant and command source, watched by the truth at 1 ms.
struct Fenced {
  Fenced(Harness& harness, double margin_m)
      : h(harness),
        m(with_fence(harness, margin_m)),
        loop(m, harness.sim, harness.commands, harness.sink),
        runner(loop, control_period_ns(m), harness.sim, Pacing::kLockstep) {
    watch.e = m.limits.efence;
    h.sim.set_truth_callback([this](const sim::Truth& t) { watch.see(t); }, 1'000'000);
    watch.dt_s = 0.001;
    runner.run(30);
    h.commands.teleop({0, 0, 0}, true);
    h.commands.task(lcm::TaskKind::kEnable);
    runner.run(10);
  }
  ~Fenced() { h.sim.set_truth_callback(nullptr); }
  Fenced(const Fenced&) = delete;
  Fenced& operator=(const Fenced&) = delete;

  static core::MachineConfig with_fence(Harness& harness, double margin_m) {
    const sim::Truth t0 = harness.sim.truth();
    core::MachineConfig fenced = harness.machine;
    core::EfenceConfig& e = fenced.limits.efence;
    e.enabled = true;
    e.depth_floor_m = std::min(t0.tip_m[1], t0.stick_end_m[1]) - margin_m;
    e.height_ceiling_m = std::max(t0.tip_m[1], t0.stick_end_m[1]) + margin_m;
    e.near_wall_m = std::min(t0.tip_m[0], t0.stick_end_m[0]) - margin_m;
    e.far_wall_m = std::max(t0.tip_m[0], t0.stick_end_m[0]) + margin_m;
    return fenced;
  }

  Harness& h;
  core::MachineConfig m;
  ControlLoop loop;
  LoopRunner runner;
  FenceWatch watch;
};

using Drive = std::pair<std::array<double, 3>, lcm::TeleopMode>;
constexpr lcm::TeleopMode kJoint = lcm::TeleopMode::kJoint;
constexpr lcm::TeleopMode kCart = lcm::TeleopMode::kCartesian;

// Full-lever joint drives at every fence: the boom carries the tip to the floor and the stick end to
// the ceiling, the stick to the near and far walls, the bucket curls and dumps.
const std::initializer_list<Drive> kJointDrives{{{-0.8, 0.0, 0.0}, kJoint}, {{0.8, 0.0, 0.0}, kJoint},
                                                {{0.0, -0.8, 0.0}, kJoint}, {{0.0, 0.8, 0.0}, kJoint},
                                                {{0.0, 0.0, 0.8}, kJoint},  {{0.0, 0.0, -0.8}, kJoint},
                                                {{-0.8, 0.8, 0.0}, kJoint}, {{0.8, -0.8, 0.0}, kJoint}};
// Cartesian drives of the tip: down (floor), towards the cab (near wall), up (ceiling), away (far wall).
const std::initializer_list<Drive> kCartesianDrives{
    {{0.0, -0.8, 0.0}, kCart}, {{-0.8, 0.0, 0.0}, kCart}, {{0.0, 0.8, 0.0}, kCart}, {{0.8, 0.0, 0.0}, kCart}};

// Raises the arm off the ground (the fence is placed around that pose).
void raise(Harness& h) {
  h.engage();
  h.commands.teleop({0.6, 0.0, 0.0}, true);
  h.run_s(2.0);
  h.commands.teleop({0, 0, 0}, true);
  h.run_s(0.5);
}

void drive(Fenced& f, const std::initializer_list<Drive>& drives, double seconds_each) {
  for (const auto& [axes, mode] : drives) {
    f.h.commands.teleop(axes, true, true, mode);
    f.runner.run_s(seconds_each);
    f.h.commands.teleop({0, 0, 0}, true, true, mode);
    f.runner.run_s(0.5);
  }
}

void expect_no_crossing_and_fences_reached(const Fenced& f, int fences_reached, const char* what) {
  f.watch.print(what);
  EXPECT_LT(f.watch.worst, 0.0) << what << ": a fence was crossed by " << f.watch.worst << " m (truth, 1 ms)";
  // "Reached" only proves the drive went to the fences (the fence, not the workspace, stopped it):
  // 0.3 m, since the plant's pump builds its pressure from standby (the boom reopening near the
  // ceiling starts slower, the stop model's margin keeps 0.26 m there); the crossing check above
  // is the safety assertion and is unchanged.
  constexpr double kReachedM = 0.3;
  const int reached = static_cast<int>(
      std::count_if(f.watch.closest.begin(), f.watch.closest.end(), [](double d) { return d < kReachedM; }));
  EXPECT_GE(reached, fences_reached) << what << ": fences came within " << kReachedM << " m";
  EXPECT_EQ(f.loop.supervision().fault, control::Fault::kNone);
}

TEST(Efence, JointTeleopOnTheCommissionedJointModelCrossesNoFence) {
  // The drive that crossed the floor by 0.10 m when the fence trusted the demand.
  Harness h(42, [](const sim::SimBus& b) {
    return machine_for(b, kDefaultMachineFile, JointModel::kCommissioned);
  });
  raise(h);
  Fenced f(h, 0.6);
  drive(f, kJointDrives, 4.0);
  expect_no_crossing_and_fences_reached(f, 3, "joint teleop, commissioned ze205e");
}

TEST(Efence, JointTeleopOnTheShippedJointModelCrossesNoFence) {
  Harness h(42,
            [](const sim::SimBus& b) { return machine_for(b, kDefaultMachineFile, JointModel::kShipped); });
  raise(h);
  Fenced f(h, 0.6);
  drive(f, kJointDrives, 4.0);
  expect_no_crossing_and_fences_reached(f, 3, "joint teleop, shipped ze205e");
}

// The tightest mode (the Cartesian loop keeps pushing at the fence while the boom rings), on six
// seeds of the plant's noise.
TEST(Efence, CartesianTeleopCrossesNoFence) {
  for (const std::uint64_t seed : {42, 1, 2, 3, 4, 5}) {
    Harness h(seed, [](const sim::SimBus& b) {
      return machine_for(b, kDefaultMachineFile, JointModel::kCommissioned);
    });
    raise(h);
    Fenced f(h, 0.6);
    drive(f, kCartesianDrives, 4.0);
    const std::string what = "cartesian teleop, commissioned ze205e, seed " + std::to_string(seed);
    expect_no_crossing_and_fences_reached(f, 3, what.c_str());
  }
}

TEST(Efence, JointTeleopOnXe75dCrossesNoFence) {
  Harness h(sim::load_plant(kXe75dPlant), 42,
            [](const sim::SimBus& b) { return machine_for(b, kXe75dMachine, JointModel::kShipped); });
  raise(h);
  Fenced f(h, 0.4);
  drive(f, kJointDrives, 4.0);
  drive(f, kCartesianDrives, 4.0);
  expect_no_crossing_and_fences_reached(f, 3, "joint + cartesian teleop, xe75d");
}

TEST(Efence, ATrajectoryThroughTheFloorIsStoppedAtItNotCarriedAcross) {
  Harness h(42, [](const sim::SimBus& b) {
    return machine_for(b, kDefaultMachineFile, JointModel::kCommissioned);
  });
  raise(h);
  // The floor 0.4 m below (was 0.5): the trajectory is given up by its path tolerance once the
  // limiter holds the boom back 0.08 rad, and since the velocity stage's low-speed dither makes
  // the boom obey the limiter's slow caps instead of overrunning them at its dead-zone edge, that
  // came at 0.27 m from a floor 0.5 m below, outside the approach this test checks (0.25 m). The
  // floor 0.35 m below (was 0.4): with the shipped file's derived gains (trajectory kp 3.31, no
  // integral, against the template's 4 and 0.1) the tolerance gave up 0.251 m from a floor 0.4 m
  // below, 1 mm outside that approach; the fence is not crossed either way.
  Fenced f(h, 0.35);
  // Boom down 0.5 rad and stick out 0.4 rad in 2.5 s: the tip's path goes ~2 m down, through the floor.
  control::JointTrajectory t;
  const core::JointVector th0 = f.loop.estimate().theta;
  t.derive_velocities = true;
  ASSERT_TRUE(t.push({0.0, th0, {}, {}}));
  ASSERT_TRUE(t.push({2.5, th0 + core::JointVector(-0.5, 0.4, 0.0), {}, {}}));
  ASSERT_EQ(f.loop.start_trajectory(t), nullptr);
  f.runner.run_s(5.0);
  expect_no_crossing_and_fences_reached(f, 1, "trajectory, commissioned ze205e");
  EXPECT_LT(f.watch.closest[0], 0.25) << "the floor was not approached";
  // The limits stopped the arm at the floor: the trajectory could not be tracked and was not
  // reported as done.
  EXPECT_NE(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
      << h.sink.last_status.message.data();
  std::printf("trajectory: %s\n", h.sink.last_status.message.data());
}

// A dig and a grade with the floor 0.2 m below their planned paths (the planner accepts them; the
// limiter's band reaches them): the fence must hold the truth above it, and the tasks still finish.
// Then 0.1 m below: inside the limiter's stop margin (0.12 m), the task may not follow
// its path (it stops with its reason); the truth stays above the floor all the same.
TEST(Efence, ADigAndAGradeWithTheFloorBelowTheirPathsCrossNothing) {
  for (const auto& [grade, gap] :
       std::initializer_list<std::pair<bool, double>>{{false, 0.2}, {true, 0.2}, {false, 0.1}, {true, 0.1}}) {
    Harness h(42, [](const sim::SimBus& b) {
      return machine_for(b, kDefaultMachineFile, JointModel::kCommissioned);
    });
    h.engage();
    const double surface = h.sim.truth().soil_surface_z_m;
    core::MachineConfig m = h.machine;
    core::EfenceConfig& e = m.limits.efence;
    e.enabled = true;
    const double design_z = grade ? surface - 0.05 : surface - 0.3;  // the grade's line, the dig's depth
    e.depth_floor_m = design_z - gap;
    ControlLoop loop(m, h.sim, h.commands, h.sink);
    LoopRunner runner(loop, control_period_ns(m), h.sim, Pacing::kLockstep);
    FenceWatch w;
    w.e = e;
    h.sim.set_truth_callback([&w](const sim::Truth& t) { w.see(t); }, 1'000'000);
    runner.run(30);
    h.commands.teleop({0, 0, 0}, true);
    h.commands.task(lcm::TaskKind::kEnable);
    runner.run(10);
    if (grade) {
      h.commands.task(lcm::TaskKind::kGrade, {7.0, design_z, 0.0, 3.0});
    } else {
      h.commands.task(lcm::TaskKind::kDig, {6.5, surface, 0.3});
    }
    runner.run(1);
    ASSERT_TRUE(loop.task_running()) << h.sink.last_status.message.data();
    int cycles = 0;
    for (; cycles < 4000 && loop.task_running(); ++cycles) runner.run(1);
    h.sim.set_truth_callback(nullptr);
    char what[64];
    std::snprintf(what, sizeof what, "%s, floor %.2f m below its %s", grade ? "grade" : "dig", gap,
                  grade ? "line" : "depth");
    w.print(what);
    std::printf("%s: %s after %.2f s\n", what, h.sink.last_status.message.data(), cycles * 0.01);
    if (gap >= 0.2) {
      EXPECT_EQ(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_SUCCEEDED})
          << what << ": " << h.sink.last_status.message.data();
    } else {
      EXPECT_NE(int{h.sink.last_status.state}, int{exc::task_status_t::STATE_RUNNING}) << what;
    }
    EXPECT_LT(w.worst, 0.0) << what << ": the floor was crossed by " << w.worst << " m";
    EXPECT_LT(w.closest[0], 0.25) << what << ": the floor was never approached";
    EXPECT_EQ(loop.supervision().fault, control::Fault::kNone);
  }
}

TEST(Efence, ADigBelowTheFloorIsRefusedWithTheReason) {
  Harness h0(42, [](const sim::SimBus& b) {
    return machine_for(b, kDefaultMachineFile, JointModel::kCommissioned);
  });
  core::MachineConfig m = h0.machine;
  m.limits.efence.enabled = true;
  m.limits.efence.depth_floor_m = -2.2;
  ControlLoop loop(m, h0.sim, h0.commands, h0.sink);
  LoopRunner runner(loop, control_period_ns(m), h0.sim, Pacing::kLockstep);
  runner.run(30);
  h0.commands.teleop({0, 0, 0}, true);
  h0.commands.task(lcm::TaskKind::kEnable);
  runner.run(10);
  h0.commands.task(lcm::TaskKind::kDig, {6.5, -2.0, 0.4});
  runner.run(1);
  EXPECT_FALSE(loop.task_running());
  EXPECT_EQ(int{h0.sink.last_status.state}, int{exc::task_status_t::STATE_REJECTED});
  EXPECT_NE(std::string(h0.sink.last_status.message.data()).find("e-fence depth floor"), std::string::npos)
      << h0.sink.last_status.message.data();
}

}  // namespace
}  // namespace exc::daemon::testing
