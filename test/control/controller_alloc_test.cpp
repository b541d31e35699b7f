// Proves the controllers and the velocity estimate allocate nothing per cycle: malloc, calloc and
// realloc (operator new goes through malloc) are counted while the guard is armed, around
// ModeManager::update with every controller kind, switches, the bucket lock, a trajectory run,
// abort and cancel, calibration sweeps, and JointKalman's add_sample / command / update. The simulated arm's
// own stepping is outside the guard: it is not the loop.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>

#include "exc/control/mode_manager.hpp"
#include "exc/core/joint_kalman.hpp"
#include "sim_joint.hpp"

#include "../support/malloc_counter.hpp"

namespace exc::control {
namespace {

struct Guard {
  Guard() { g_armed = true; }
  ~Guard() { g_armed = false; }
};

TEST(ControllerNoAllocation, TheGuardSeesAnAllocation) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  const long before = g_allocations;
  {
    Guard g;
    void* p = std::malloc(16);  // NOLINT: this is the allocation the guard must see
    std::free(p);
  }
  EXPECT_EQ(g_allocations - before, 1);
}

TEST(ControllerNoAllocation, EveryControllerAndTheEstimatorAllocateNothingPerCycle) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  const core::ArmParameters arm;
  ModeManagerSettings s;
  s.velocity.joint[1].adapt.enabled = true;   // the adaptation path too
  s.velocity.joint[2].lead.lag_s = 0.08;      // and the spool-lag compensation's
  s.velocity.joint[0].edge.gain_per_s = 1.0;  // the learnt dead-zone edge and the hysteresis inverse
  s.velocity.joint[0].edge.hysteresis = 0.03;
  for (auto& j : s.velocity.joint) j.dither = {0.04, 0.08, 0.0};  // the low-speed dither on every joint
  ModeManager m(testing::test_models(), arm, s);
  // The same with an e-fence just around the arm (tip and stick end 0.2 m from the fences): the
  // e-fence's stop model on the estimate, its corrections and corner solves.
  ModeManagerSettings fenced = s;
  {
    const core::ArmPose p = core::forward_kinematics(arm, core::JointVector(0.2, 1.5, 0.9));
    core::EfenceConfig& e = fenced.limits.efence;
    e.enabled = true;
    e.depth_floor_m = std::min(p.bucket_tip_m.y(), p.stick_end_m.y()) - 0.2;
    e.height_ceiling_m = std::max(p.bucket_tip_m.y(), p.stick_end_m.y()) + 0.2;
    e.near_wall_m = std::min(p.bucket_tip_m.x(), p.stick_end_m.x()) - 0.2;
    e.far_wall_m = std::max(p.bucket_tip_m.x(), p.stick_end_m.x()) + 0.2;
  }
  ModeManager m_fenced(testing::test_models(), arm, fenced);
  ModeManager* mm = &m;
  core::JointKalmanConfig kc;
  kc.models = testing::test_models();
  core::JointKalman kf(kc);
  testing::SimArm sim(core::JointVector(0.2, 1.5, 0.9));

  JointTrajectory traj;
  for (int i = 1; i <= 4; ++i) {
    TrajectoryPoint p;
    p.time_s = i * 0.5;
    p.theta = core::JointVector(0.2 + 0.03 * i, 1.5 + 0.03 * i, 0.9 - 0.05 * i);
    traj.push(p);
  }
  long counted = 0;
  std::int64_t t = 0;
  std::array<double, 3> duty{};
  std::uint32_t limits_seen = 0;
  auto cycles = [&](ControllerKind kind, int n, const ControllerCommand& cmd, bool lock) {
    for (int i = 0; i < n; ++i) {
      const core::EstimatedState e = sim.estimate();
      const core::SensorAngles phi = core::sensors_from_joint_angles(arm, e.theta, 0.0);
      ModeManagerInput in;
      in.kind = kind;
      in.motion_allowed = true;
      in.bucket_lock = lock;
      in.control.estimate = &e;
      in.control.command = cmd;
      in.control.time_ns = t;
      in.control.dt_s = 0.01;
      const long before = g_allocations;
      {
        Guard g;
        for (int k = 0; k < 4; ++k) {
          core::SensorSample smp;
          smp.phi_rad = phi[k];
          smp.time_ns = t - 2'000'000 * k;
          kf.add_sample(static_cast<core::Sensor>(k), smp);
        }
        kf.add_rate_sample(core::kStickSensor, e.omega[0] + e.omega[1], t);
        (void)kf.update(t);
        const ModeManagerOutput o = mm->update(in);
        duty = o.duty;
        limits_seen |= o.limits;
        kf.command(duty, t);
      }
      counted += g_allocations - before;
      sim.step(duty, 0.01);
      t += 10'000'000;
    }
  };
  ControllerCommand teleop;
  teleop.axes = {0.4, -0.3, 0.2};
  cycles(ControllerKind::kJointTeleop, 100, teleop, false);
  cycles(ControllerKind::kJointTeleop, 100, teleop, true);  // bucket lock overlay
  ControllerCommand vel;
  vel.omega = {0.1, 0.2, -0.3};
  cycles(ControllerKind::kJointVelocity, 100, vel, false);
  ControllerCommand slow;  // slower than the on-levels: the dither's pulses
  slow.omega = {0.01, 0.02, -0.02};
  cycles(ControllerKind::kJointVelocity, 100, slow, false);
  cycles(ControllerKind::kCartesianTeleop, 200, teleop, true);
  ASSERT_EQ(m.load_trajectory(traj), nullptr);
  cycles(ControllerKind::kTrajectory, 150, ControllerCommand{}, false);
  ASSERT_EQ(m.load_trajectory(traj), nullptr);
  ControllerCommand cancel;
  cancel.cancel = true;
  cycles(ControllerKind::kTrajectory, 30, ControllerCommand{}, false);
  cycles(ControllerKind::kTrajectory, 100, cancel, false);
  // A calibration sweep to its theta_stop, one cancelled.
  ASSERT_EQ(m.load_sweep({1, 0.5, sim.estimate().theta[1] + 0.15}, sim.estimate().theta[1]), nullptr);
  cycles(ControllerKind::kCalibrationSweep, 150, ControllerCommand{}, true);
  ASSERT_EQ(m.load_sweep({2, -0.5, sim.estimate().theta[2] - 0.3}, sim.estimate().theta[2]), nullptr);
  cycles(ControllerKind::kCalibrationSweep, 20, ControllerCommand{}, false);
  cycles(ControllerKind::kCalibrationSweep, 10, cancel, false);
  cycles(ControllerKind::kNone, 20, teleop, false);
  mm = &m_fenced;
  limits_seen = 0;
  cycles(ControllerKind::kJointTeleop, 100, teleop, false);
  cycles(ControllerKind::kCartesianTeleop, 100, teleop, false);
  cycles(ControllerKind::kJointVelocity, 100, vel, false);
  EXPECT_NE(limits_seen & limit_bit::kEfence, 0u) << "the e-fence never acted";
  EXPECT_EQ(counted, 0);
  EXPECT_TRUE(kf.state().valid);
}

}  // namespace
}  // namespace exc::control
