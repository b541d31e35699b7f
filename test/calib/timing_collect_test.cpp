// exc-fit-joints collect-timing through the in-process lock-step daemon (exc_rig's LockstepRig and
// RigLink) on the ze205e plant, with the commissioned machine file (its fitted dead zones place the
// staircases): the schedule runs as calibration sweep tasks with a timed profile; a stop request
// ends it neutral with the data so far; --resume (through the CSV, as the CLI reads it) runs only
// what is missing; the fit of the joined data is judged by the plant's truth. And a refusal: a
// machine file whose dead zone is far below the valve's places a staircase that never moves the
// joint, and the fit says so.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>

#include "exc/calib/collect.hpp"
#include "exc/calib/valve_timing.hpp"
#include "exc/rig/lockstep_rig.hpp"
#include "exc/rig/plant_source.hpp"

namespace exc::calib {
namespace {

const std::string kPlant = std::string(EXC_SOURCE_DIR) + "/sim/plants/ze205e.yaml";
const std::string kMachine = std::string(EXC_SOURCE_DIR) + "/test/daemon/data/ze205e.commissioned.yaml";

struct Machine {
  explicit Machine(const core::MachineConfig& m, std::uint64_t seed)
      : machine(m),
        plant(rig::without_soil(rig::load_plant_source(kPlant))),
        rig(plant, machine, seed),
        link(rig) {}
  core::MachineConfig machine;
  sim::PlantConfig plant;
  rig::LockstepRig rig;
  rig::RigLink link;
};

TEST(TimingCollectThroughTheDaemon, StopsNeutralResumesWhatIsMissingAndTheFitMatchesTheTruth) {
  const core::MachineConfig m = core::load_machine_config(kMachine);
  TimingCollectOptions o;
  o.joints = {false, true, false};  // the stick: the procedure is the same for every joint
  const std::vector<TimingRun> schedule = timing_schedule(m, o);
  ASSERT_EQ(schedule.size(), 8u);  // 2 x 2 steps, then a staircase each way at each of 2 postures
  TimingData partial;
  {
    Machine a(m, 31);
    std::atomic<bool> stop{false};
    int started = 0;
    const TimingCollectResult r = collect_timing(a.link, m, o, &stop, [&](const std::string& line) {
      if (line.find("running") != std::string::npos && ++started == 6) stop = true;  // mid staircase
    });
    ASSERT_FALSE(r.complete);
    EXPECT_FALSE(r.reason.empty());
    EXPECT_TRUE(a.rig.neutral());
    // Through the file, as --resume reads it: the run the stop interrupted is not in it.
    partial = parse_timing_data(parse_csv(to_csv(r.data), "partial"));
    const std::vector<int> done = timing_runs_in(partial);
    EXPECT_EQ(done, (std::vector<int>{1, 2, 3, 4, 5})) << r.reason;
  }
  Machine b(m, 32);
  TimingCollectOptions again = o;
  again.done_runs = timing_runs_in(partial);
  const TimingCollectResult rest = collect_timing(b.link, m, again);
  ASSERT_TRUE(rest.complete) << rest.reason;
  EXPECT_EQ(rest.runs, 3);
  const TimingData all = append_timing(partial, rest.data);
  EXPECT_EQ(timing_runs_in(all).size(), 8u);
  const ValveTimingFit f = fit_valve_timing(all, m);
  std::printf("%s", format_timing_report(f).c_str());
  const sim::ValveConfig& v = b.plant.valves[1];
  for (int d = 0; d < 2; ++d) {
    const DirectionTimingFit& x = f.joints[1][static_cast<std::size_t>(d)];
    ASSERT_TRUE(x.fitted);
    EXPECT_NEAR(x.timing.hysteresis, v.hysteresis, 0.015) << d;
    EXPECT_NEAR(x.timing.deadzone, d == 0 ? v.deadzone_pos : v.deadzone_neg, 0.02) << d;
    // The observable: the valve's dead time plus the loop's transport and sensing (~30 ms), which
    // the first-order lag trades against (docs/CALIBRATION.md: the lag comes out short, the dead
    // time long by as much; their sum holds).
    EXPECT_NEAR(x.timing.lag_s, v.spool_tau_s, 0.06) << d;
    EXPECT_GT(x.timing.dead_time_s, v.dead_time_s - 0.005) << d;
    EXPECT_LT(x.timing.dead_time_s, v.dead_time_s + 0.08) << d;
    EXPECT_NEAR(x.timing.dead_time_s + x.timing.lag_s, v.dead_time_s + v.spool_tau_s + 0.03, 0.03) << d;
  }
}

TEST(TimingCollectThroughTheDaemon, AStaircaseBelowTheValvesDeadZoneIsRefusedWithTheReason) {
  core::MachineConfig m = core::load_machine_config(kMachine);
  m.joint_model[1].positive.deadzone = m.joint_model[1].negative.deadzone = 0.1;  // the valve: ~0.25
  core::validate_machine_config(m);
  TimingCollectOptions o;
  o.joints = {false, true, false};
  o.postures = {0.3};
  Machine a(m, 33);
  const TimingCollectResult r = collect_timing(a.link, m, o);
  ASSERT_TRUE(r.complete) << r.reason;
  try {
    (void)fit_valve_timing(r.data, m);
    FAIL() << "fitted staircases that never moved the joint";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("stick positive: no motion in the staircase"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace exc::calib
