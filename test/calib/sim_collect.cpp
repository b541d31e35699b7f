#include "sim_collect.hpp"

#include <cmath>
#include <random>

#include "exc/can/j1939.hpp"
#include "exc/core/estimator.hpp"

namespace exc::calib::testing {
namespace {

constexpr std::int64_t kCycleNs = 10'000'000;

// One decoded, mapped sensor sample per frame of a known inclinometer.
template <typename F>
void for_each_sample(sim::SimBus& bus, const core::MachineConfig& m, F&& f) {
  std::array<can::CanFrame, 256> rx{};
  std::size_t n = 0;
  while ((n = bus.drain(rx)) > 0) {
    for (std::size_t i = 0; i < n; ++i) {
      for (int s = 0; s < 4; ++s) {
        const core::SensorMapping& map = m.sensors.sensor[static_cast<std::size_t>(s)];
        if (can::parse_id(rx[i].id).source != map.source_address) continue;
        can::SlopeReading r;
        const can::DecodeStatus st =
            map.pgn == core::SlopePgn::kSsi2 ? can::decode_ssi2(rx[i], r) : can::decode_ssi(rx[i], r);
        if (st != can::DecodeStatus::kOk) continue;
        const bool pitch = map.axis == core::SlopeAxis::kPitch;
        const double phi = map.sign * (pitch ? r.pitch_rad : r.roll_rad);
        f(s, phi, can::measurement_time_ns(rx[i], r), rx[i].timestamp_ns);
      }
    }
    if (n < rx.size()) break;
  }
}

std::array<double, 3> mid_pose(const core::MachineConfig& m) {
  const core::JointLimits& l = m.limits.joints;
  return {0.5 * (l.lower[0] + l.upper[0]), 0.5 * (l.lower[1] + l.upper[1]), 0.5 * (l.lower[2] + l.upper[2])};
}

}  // namespace

core::SensorAngles average_phi(sim::SimBus& bus, const core::MachineConfig& m, double seconds) {
  core::SensorAngles sum = core::SensorAngles::Zero();
  std::array<int, 4> count{};
  const auto cycles = static_cast<int>(std::lround(seconds / 0.01));
  for (int c = 0; c < cycles; ++c) {
    bus.advance(kCycleNs);
    for_each_sample(bus, m, [&](int s, double phi, std::int64_t, std::int64_t) {
      sum[s] += phi;
      ++count[static_cast<std::size_t>(s)];
    });
  }
  for (int s = 0; s < 4; ++s) sum[s] /= std::max(1, count[static_cast<std::size_t>(s)]);
  return sum;
}

ArmData collect_arm_data(sim::SimBus& bus, const core::MachineConfig& m, const Plan& plan, double noise_m,
                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  ArmData d;
  d.label = "sim:" + bus.plant().config().name;
  std::array<int, 2> first{-1, -1};
  std::array<Eigen::Vector2d, 2> first_pos{};
  for (const PlannedPose& p : plan.poses) {
    bus.set_pose({p.theta_rad[0], p.theta_rad[1], p.theta_rad[2]});
    (void)average_phi(bus, m, 0.5);  // settle, and the sensors' filters
    CalibPose cp;
    cp.id = p.id;
    cp.point = p.point;
    cp.phi_rad = average_phi(bus, m, 1.0);
    cp.line = static_cast<int>(d.poses.size()) + 2;
    const sim::Truth t = bus.truth();
    const Eigen::Vector2d pos = p.point == MeasuredPoint::kTip
                                    ? Eigen::Vector2d(t.tip_m[0], t.tip_m[1])
                                    : Eigen::Vector2d(t.stick_end_m[0], t.stick_end_m[1]);
    const auto k = static_cast<std::size_t>(p.point);
    const int idx = static_cast<int>(d.poses.size());
    d.poses.push_back(cp);
    if (first[k] < 0) {
      first[k] = idx;
      first_pos[k] = pos;
      continue;
    }
    Displacement disp;
    disp.a = idx;
    disp.b = first[k];
    disp.delta_m = pos - first_pos[k] + Eigen::Vector2d(noise(rng), noise(rng));
    disp.line = cp.line;
    d.pairs.push_back(disp);
  }
  return d;
}

SweepData collect_sweeps(sim::SimBus& bus, const core::MachineConfig& m, double p_ref,
                         const std::vector<double>& levels, double run_s) {
  SweepData d;
  d.label = "sim:" + bus.plant().config().name;
  core::Estimator est(core::estimator_config(m));
  std::uint8_t counter = 0;
  std::array<double, 3> duty{};
  bool moving_cmd = false;
  // One 10 ms cycle: command, advance, feed the estimator, record a sample.
  auto cycle = [&](bool record) {
    rig::send_plc_command(bus, duty, true, counter);
    bus.advance(kCycleNs);
    for_each_sample(bus, m, [&](int s, double phi, std::int64_t t_meas, std::int64_t t_rx) {
      core::SensorSample smp;
      smp.phi_rad = phi;
      smp.time_ns = t_meas;
      smp.receive_time_ns = t_rx;
      est.add_sample(static_cast<core::Sensor>(s), smp);
    });
    const core::EstimatedState& st = est.update(bus.now_ns(), {moving_cmd, moving_cmd, moving_cmd});
    if (record && st.valid) {
      SweepSample smp;
      smp.t_s = static_cast<double>(bus.now_ns()) * 1e-9;
      for (std::size_t j = 0; j < 3; ++j) {
        smp.theta_rad[j] = st.theta[static_cast<Eigen::Index>(j)];
        smp.omega_rad_s[j] = st.omega[static_cast<Eigen::Index>(j)];
        smp.duty[j] = duty[j];
      }
      d.samples.push_back(smp);
      d.lines.push_back(static_cast<int>(d.samples.size()) + 2);
    }
    return st;
  };
  // PLC enable: a rising edge of the enable bit.
  rig::send_plc_command(bus, {0, 0, 0}, false, counter);
  bus.advance(kCycleNs);
  const core::JointLimits& lim = m.limits.joints;
  auto run = [&](std::size_t j, double p, double max_s) {
    duty = {0, 0, 0};
    duty[j] = p;
    moving_cmd = true;
    const auto n = static_cast<int>(std::lround(max_s / 0.01));
    for (int c = 0; c < n; ++c) {
      const core::EstimatedState& st = cycle(true);
      const double th = st.theta[static_cast<Eigen::Index>(j)];
      // Reverse (stop) before the soft limits, as the daemon's calibration task does.
      if (st.valid && ((p > 0 && th > lim.upper[static_cast<Eigen::Index>(j)] - 0.03) ||
                       (p < 0 && th < lim.lower[static_cast<Eigen::Index>(j)] + 0.03))) {
        break;
      }
    }
    duty = {0, 0, 0};
    moving_cmd = false;
    for (int c = 0; c < 30; ++c) (void)cycle(true);  // stop: the transient is in the data
  };
  for (std::size_t j = 0; j < 3; ++j) {
    std::array<double, 3> pose = mid_pose(m);
    const auto jj = static_cast<Eigen::Index>(j);
    pose[j] = lim.lower[jj] + 0.05;
    bus.set_pose(pose);
    est.reset();
    for (int c = 0; c < 50; ++c) (void)cycle(false);
    run(j, p_ref, 60.0);   // up through the range at p_ref
    run(j, -p_ref, 60.0);  // and down
    for (double p : levels) {
      if (std::abs(p - p_ref) < 1e-9) continue;
      for (double sign : {1.0, -1.0}) {
        pose = mid_pose(m);
        pose[j] = sign > 0 ? lim.lower[jj] + 0.05 : lim.upper[jj] - 0.05;
        bus.set_pose(pose);
        est.reset();
        for (int c = 0; c < 50; ++c) (void)cycle(false);
        run(j, sign * p, run_s);
      }
    }
  }
  return d;
}

double tip_error_mean(sim::SimBus& bus, const core::MachineConfig& m, const core::ArmParameters& arm, int n,
                      std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const core::JointLimits& l = m.limits.joints;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    std::array<double, 3> th{};
    for (std::size_t j = 0; j < 3; ++j) {
      std::uniform_real_distribution<double> u(l.lower[static_cast<Eigen::Index>(j)],
                                               l.upper[static_cast<Eigen::Index>(j)]);
      th[j] = u(rng);
    }
    bus.set_pose(th);
    (void)average_phi(bus, m, 0.3);
    const core::SensorAngles phi = average_phi(bus, m, 0.5);
    const core::ArmPose pose = core::forward_kinematics(arm, core::joint_angles_from_sensors(arm, phi));
    const sim::Truth t = bus.truth();
    sum += (pose.bucket_tip_m - Eigen::Vector2d(t.tip_m[0], t.tip_m[1])).norm();
  }
  return sum / n;
}

}  // namespace exc::calib::testing
