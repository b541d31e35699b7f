// Angular-rate frames end to end on the simulated excavator: the plant's fused inclinometers send
// ARI (PGN 61482) behind every angle frame (`inclinometer.rate_frame: true`), the machine file says
// so (`sensors.*.rate_frame: true`), and the daemon's velocity estimate, judged by the plant's truth
// during joint-teleop moves, is better than the same run's without them. Through CAN frames only.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "harness.hpp"

namespace exc::daemon::testing {
namespace {

inline constexpr const char* kCommissionedFile = EXC_SOURCE_DIR "/test/daemon/data/ze205e.commissioned.yaml";

struct EstimateRun {
  std::array<double, 3> rms{};  // omega error while moving [rad/s]
  std::array<std::uint64_t, 4> rate_frames{}, rate_unexpected{};
  std::int64_t faults = 0;
  bool engaged = false;
};

/// Sinusoidal joint-teleop moves (the schedule of `exc-bench estimator`, shortened): 4 s per
/// joint alone, then 4 s of all three.
EstimateRun run_teleop(bool plant_rates, bool file_rates) {
  sim::PlantConfig plant = sim::load_plant(sim::default_plant_path());
  plant.inclinometer.rate_frame = plant_rates;
  Harness h(std::move(plant), 42, [file_rates](const sim::SimBus&) {
    core::MachineConfig m = core::load_machine_config(kCommissionedFile);
    for (core::SensorMapping& s : m.sensors.sensor) s.rate_frame = file_rates;
    return m;
  });
  h.engage();
  EstimateRun r;
  std::array<double, 3> sq{};
  int n = 0;
  const int cycles = static_cast<int>(std::lround(16.0 / h.period_s()));
  for (int i = 0; i < cycles; ++i) {
    const double t = i * h.period_s();
    const int seg = std::min(3, static_cast<int>(t / 4.0));
    const double s = t - seg * 4.0;
    const std::array<double, 3> amp{0.5, 0.5, 0.6}, period{3.0, 2.0, 1.5};
    std::array<double, 3> axes{};
    for (int j = 0; j < 3; ++j) {
      if (seg == j || seg == 3)
        axes[static_cast<std::size_t>(j)] = amp[j] * std::sin(2.0 * std::numbers::pi * s / period[j]);
    }
    h.commands.teleop(axes, true);
    h.runner.step();
    if (t < 0.5) continue;
    const sim::Truth tr = h.sim.truth();
    const Eigen::Vector3d w = h.loop.control_estimate().omega;
    for (std::size_t j = 0; j < 3; ++j) {
      const double e = w[static_cast<Eigen::Index>(j)] - tr.omega_rad_s[j];
      sq[j] += e * e;
    }
    ++n;
  }
  for (std::size_t j = 0; j < 3; ++j) r.rms[j] = std::sqrt(sq[j] / n);
  r.rate_frames = h.loop.sensors().counts().rate_frames;
  r.rate_unexpected = h.loop.sensors().counts().rate_unexpected;
  r.faults = h.loop.counts().faults;
  r.engaged = h.sink.last_state.enabled;
  return r;
}

TEST(RateFramesClosedLoop, TheGyroRatesMakeTheVelocityEstimateBetter) {
  const EstimateRun without = run_teleop(false, false);
  const EstimateRun with = run_teleop(true, true);
  std::printf(
      "omega RMS while moving [rad/s], angles only / with rate frames: boom %.4f / %.4f, stick %.4f / "
      "%.4f, bucket %.4f / %.4f\n",
      without.rms[0], with.rms[0], without.rms[1], with.rms[1], without.rms[2], with.rms[2]);
  EXPECT_TRUE(with.engaged);
  EXPECT_EQ(with.faults, 0);
  for (std::size_t s = 0; s < 3; ++s) EXPECT_GT(with.rate_frames[s], 1000u) << "sensor " << s;
  // Boom and stick, whose errors outside soil strikes are the estimate's own: clearly better.
  EXPECT_LT(with.rms[0], 0.85 * without.rms[0]);
  EXPECT_LT(with.rms[1], 0.95 * without.rms[1]);
  // The bucket's error is mostly the strikes' latency floor, which the gyro (as late as the angle)
  // cannot lower: not worse.
  EXPECT_LT(with.rms[2], without.rms[2]);
}

TEST(RateFramesClosedLoop, RateFramesTheFileDoesNotExpectAreCountedAndChangeNothing) {
  const EstimateRun without = run_teleop(false, false);
  const EstimateRun ignored = run_teleop(true, false);
  EXPECT_TRUE(ignored.engaged);
  EXPECT_EQ(ignored.faults, 0);
  for (std::size_t s = 0; s < 4; ++s) {
    EXPECT_EQ(ignored.rate_frames[s], 0u);
    EXPECT_GT(ignored.rate_unexpected[s], 1000u);
  }
  // The plant's readings are the same (the rate frame uses no randomness), so is the estimate.
  for (std::size_t j = 0; j < 3; ++j) EXPECT_DOUBLE_EQ(ignored.rms[j], without.rms[j]) << "joint " << j;
}

}  // namespace
}  // namespace exc::daemon::testing
