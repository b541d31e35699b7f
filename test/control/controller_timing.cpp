// Hand-run compute figures of the controllers and the velocity estimate (not a test: speed
// figures belong to exc-bench; this is a quick chrono loop).
//   build/test/control/exc_controller_timing [cycles]
// Prints the median, mean, 99th percentile and maximum of ns per update for each controller kind through the
// ModeManager (limits and the FF-PID stage included) and for JointKalman (4 angle samples and an
// update per cycle).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "exc/control/mode_manager.hpp"
#include "exc/core/joint_kalman.hpp"
#include "sim_joint.hpp"

namespace {

using Clock = std::chrono::steady_clock;

void report(const char* name, std::vector<double>& ns) {
  std::sort(ns.begin(), ns.end());
  double sum = 0.0;
  for (double v : ns) sum += v;
  std::printf("%-34s median %6.0f ns   mean %7.0f ns   p99 %7.0f ns   max %9.0f ns\n", name,
              ns[ns.size() / 2], sum / static_cast<double>(ns.size()), ns[ns.size() * 99 / 100], ns.back());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace exc;
  const int n = argc > 1 ? std::atoi(argv[1]) : 20000;
  const core::ArmParameters arm;
  const core::JointModels models = control::testing::test_models();
  struct Case {
    const char* name;
    control::ControllerKind kind;
    bool lock;
  };
  const Case cases[] = {{"joint teleop (open loop)", control::ControllerKind::kJointTeleop, false},
                        {"joint teleop + bucket lock", control::ControllerKind::kJointTeleop, true},
                        {"joint velocity (FF-PID)", control::ControllerKind::kJointVelocity, false},
                        {"cartesian teleop", control::ControllerKind::kCartesianTeleop, false},
                        {"cartesian teleop + bucket lock", control::ControllerKind::kCartesianTeleop, true},
                        {"trajectory", control::ControllerKind::kTrajectory, false}};
  for (const Case& c : cases) {
    control::ModeManager m(models, arm, control::ModeManagerSettings{});
    control::JointTrajectory traj;
    for (int i = 1; i <= 100; ++i) {
      control::TrajectoryPoint p;
      p.time_s = i * (n * 0.01 / 100.0 + 0.1);  // still running at the last cycle
      p.theta = core::JointVector(0.2 + 0.001 * i, 1.5 + 0.001 * i, 0.9);
      traj.push(p);
    }
    (void)m.load_trajectory(traj);
    std::vector<double> ns;
    ns.reserve(static_cast<std::size_t>(n));
    core::EstimatedState e;
    e.valid = true;
    for (int i = 0; i < n; ++i) {
      e.theta = core::JointVector(0.2 + 1e-4 * (i % 100), 1.5, 0.9);
      e.omega = Eigen::Vector3d(0.1, 0.2, -0.1);
      control::ModeManagerInput in;
      in.kind = c.kind;
      in.motion_allowed = true;
      in.bucket_lock = c.lock;
      in.control.estimate = &e;
      in.control.command.axes = {0.4, -0.3, 0.2};
      in.control.command.omega = {0.1, 0.2, -0.3};
      in.control.time_ns = static_cast<std::int64_t>(i) * 10'000'000;
      in.control.dt_s = 0.01;
      const auto t0 = Clock::now();
      const control::ModeManagerOutput o = m.update(in);
      const auto t1 = Clock::now();
      if (o.duty[0] > 2.0) std::printf("?");  // keep the result alive
      ns.push_back(
          static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count()));
    }
    report(c.name, ns);
  }
  {
    core::JointKalmanConfig kc;
    kc.models = models;
    core::JointKalman kf(kc);
    std::vector<double> ns;
    ns.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const std::int64_t t = static_cast<std::int64_t>(i) * 10'000'000;
      const core::SensorAngles phi =
          core::sensors_from_joint_angles(arm, core::JointVector(0.2 + 1e-3 * (i % 100), 1.5, 0.9), 0.0);
      const auto t0 = Clock::now();
      for (int k = 0; k < 4; ++k) {
        core::SensorSample s;
        s.phi_rad = phi[k];
        s.time_ns = t - 9'000'000 + 3'000'000 * k;
        kf.add_sample(static_cast<core::Sensor>(k), s);
      }
      kf.command({0.4, -0.3, 0.2}, t);
      (void)kf.update(t);
      const auto t1 = Clock::now();
      ns.push_back(
          static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count()));
    }
    report("joint kalman (4 samples + update)", ns);
  }
  {
    core::EstimatorConfig ec;
    core::Estimator est(ec);
    std::vector<double> ns;
    ns.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const std::int64_t t = static_cast<std::int64_t>(i) * 10'000'000;
      const core::SensorAngles phi =
          core::sensors_from_joint_angles(arm, core::JointVector(0.2 + 1e-3 * (i % 100), 1.5, 0.9), 0.0);
      const auto t0 = Clock::now();
      for (int k = 0; k < 4; ++k) {
        core::SensorSample s;
        s.phi_rad = phi[k];
        s.time_ns = t - 9'000'000 + 3'000'000 * k;
        est.add_sample(static_cast<core::Sensor>(k), s);
      }
      (void)est.update(t, {true, true, true});
      const auto t1 = Clock::now();
      ns.push_back(
          static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count()));
    }
    report("slope estimator (for reference)", ns);
  }
  return 0;
}
