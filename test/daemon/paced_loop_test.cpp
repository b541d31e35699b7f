// The daemon's loop paced in real time against the plant on its own thread (PlantThreadBus), as
// `excavatord --bus sim` runs without --lockstep: one 30 ms stall is a late cycle, counted with its
// lateness, and no fault; a loop that really stops still ends in PLC neutral within the PLC's
// watchdog (the plant's own PLC, judged on the plant thread), and latches the command-deadline
// fault when it comes back. Real time on a shared host: the bounds leave the scheduler room.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>

#include "control_loop.hpp"
#include "exc/sim/sim_bus.hpp"
#include "harness.hpp"
#include "loop_runner.hpp"
#include "pacer.hpp"
#include "plant_thread_bus.hpp"

namespace exc::daemon {
namespace {

using testing::InjectedCommands;
using testing::RecordingSink;

struct PacedRig {
  explicit PacedRig(std::uint64_t seed = 9)
      : machine(core::load_machine_config(testing::kDefaultMachineFile)),
        bus(make_sim(seed, plc_state, tripped_at_ns), 1'000'000),
        loop(machine, bus, commands, sink),
        runner(loop, control_period_ns(machine), bus.world_time(), Pacing::kRealTime) {
    bus.start();
    runner.start();
  }
  ~PacedRig() { bus.stop(); }

  static std::unique_ptr<sim::SimBus> make_sim(std::uint64_t seed, std::atomic<int>& state,
                                               std::atomic<std::int64_t>& tripped) {
    auto sim = std::make_unique<sim::SimBus>(sim::default_plant_path(), seed);
    sim->set_truth_callback(
        [&state, &tripped](const sim::Truth& t) {
          state.store(t.plc_state);
          std::int64_t zero = 0;
          if (t.plc_state == static_cast<std::uint8_t>(can::PlcState::kWatchdogTripped))
            tripped.compare_exchange_strong(zero, monotonic_ns());
        },
        1'000'000);
    return sim;
  }

  void run_s(double s) { runner.run_s(s); }
  // Enabled under joint teleop with the deadman held, the boom raised slowly.
  void engage_and_move() {
    run_s(0.3);
    commands.teleop({0, 0, 0}, true);
    commands.task(lcm::TaskKind::kEnable);
    run_s(0.2);
    commands.teleop({0.2, 0.0, 0.0}, true);
    run_s(0.3);
  }

  std::atomic<int> plc_state{0};
  std::atomic<std::int64_t> tripped_at_ns{0};
  core::MachineConfig machine;
  InjectedCommands commands;
  RecordingSink sink;
  PlantThreadBus bus;
  ControlLoop loop;
  LoopRunner runner;
};

// This VM's host can stall a SCHED_FIFO thread for ~100 ms under load (a bare FIFO sleeper beside
// two busy processes saw 100 ms). An attempt in which the host stalled the loop or the plant
// beyond what the test injects is no verdict on the daemon and is run again, at most three times.
constexpr int kAttempts = 3;

TEST(PacedLoop, AThirtyMillisecondStallIsALateCycleAndNoFault) {
  for (int attempt = 1;; ++attempt) {
    PacedRig r;
    r.engage_and_move();
    const std::int64_t late_before = r.runner.pacer().late_cycles;
    const std::int64_t max_before = r.runner.pacer().max_lateness_ns;
    // One cycle stalls for 30 ms after its command left (a scheduler hiccup, a page fault).
    r.runner.cycle();
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    r.runner.finish_period();
    r.run_s(0.5);
    const bool host_stalled = max_before > 10'000'000 || r.runner.pacer().max_lateness_ns > 45'000'000 ||
                              r.bus.plant_stats().max_lateness_ns > 20'000'000;
    if (host_stalled && attempt < kAttempts) continue;
    ASSERT_FALSE(host_stalled) << "the host stalled every attempt";
    EXPECT_EQ(r.loop.counts().faults, 0) << r.sink.last_state.fault_text.data();
    EXPECT_EQ(r.loop.supervision().fault, control::Fault::kNone) << r.sink.last_state.fault_text.data();
    EXPECT_TRUE(r.loop.supervision().motion_allowed) << control::to_string(r.loop.supervision().inhibit);
    EXPECT_FALSE(r.sink.last_state.duty[0] == 0.0);  // still driving the boom
    // Counted and published: at least the stalled one late, by about the stall.
    EXPECT_GE(r.runner.pacer().late_cycles, late_before + 1);
    EXPECT_GE(r.runner.pacer().max_lateness_ns, 25'000'000);
    EXPECT_GE(r.sink.last_state.overrun_count, late_before + 1);
    EXPECT_GE(r.sink.last_state.lateness_max_s, 0.025);
    EXPECT_GE(r.sink.last_state.lateness_histogram[5], 1);  // the >= 10 ms class
    EXPECT_EQ(r.loop.realtime().lateness.count(), r.loop.counts().cycles);
    EXPECT_EQ(r.plc_state.load(), static_cast<int>(can::PlcState::kEnabled));
    return;
  }
}

TEST(PacedLoop, AStuckLoopEndsInPlcNeutralWithinTheWatchdogAndLatchesTheDeadlineFault) {
  for (int attempt = 1;; ++attempt) {
    PacedRig r;
    r.engage_and_move();
    ASSERT_TRUE(r.loop.supervision().motion_allowed) << control::to_string(r.loop.supervision().inhibit);
    ASSERT_FALSE(r.sink.last_state.duty[0] == 0.0);
    // The loop stops dead after a moving command: no frame for 300 ms.
    r.runner.cycle();
    const std::int64_t last_command = monotonic_ns();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    if (r.bus.plant_stats().max_lateness_ns > 20'000'000 && attempt < kAttempts) continue;
    // The machine went neutral on its own, the PLC's 50 ms after the last command (and the step
    // and hand-off on top), not later.
    EXPECT_EQ(r.plc_state.load(), static_cast<int>(can::PlcState::kWatchdogTripped));
    const double trip_s = static_cast<double>(r.tripped_at_ns.load() - last_command) * 1e-9;
    EXPECT_GT(trip_s, 0.045);
    EXPECT_LT(trip_s, r.machine.plc.watchdog_s + 0.03) << "neutral came late";
    // Back: the loop itself latches the command deadline it missed, neutral in that cycle.
    r.runner.finish_period();
    r.runner.step();
    EXPECT_EQ(r.loop.supervision().fault, control::Fault::kOverrun) << r.sink.last_state.fault_text.data();
    EXPECT_EQ(r.sink.last_state.duty[0], 0.0);
    EXPECT_FALSE(r.loop.healthy());
    return;
  }
}

// The host deschedules the plant thread alone for 30 ms while the arm moves: on the machine that is
// no event at all (the sensors are hardware of their own); here the simulated machine pauses, and
// a pause of the world is no sensor dropout. The loop must neither fault nor stop driving.
TEST(PacedLoop, APlantThreadStalledThirtyMillisecondsIsNoSensorFault) {
  for (int attempt = 1;; ++attempt) {
    PacedRig r;
    r.engage_and_move();
    ASSERT_TRUE(r.loop.supervision().motion_allowed) << control::to_string(r.loop.supervision().inhibit);
    const std::int64_t loop_late_before = r.runner.pacer().max_lateness_ns;
    r.bus.stall_once(30'000'000);
    r.run_s(0.5);
    // Proof the stall happened on the plant thread: its latest wake-up about 30 ms late.
    ASSERT_GE(r.bus.plant_stats().max_lateness_ns, 29'000'000);
    // An attempt in which the host also stalled the loop, or the plant beyond the injection, is
    // no verdict on the daemon.
    const bool host_stalled = loop_late_before > 10'000'000 ||
                              r.runner.pacer().max_lateness_ns > 10'000'000 ||
                              r.bus.plant_stats().max_lateness_ns > 45'000'000;
    if (host_stalled && attempt < kAttempts) continue;
    ASSERT_FALSE(host_stalled) << "the host stalled every attempt";
    EXPECT_EQ(r.loop.counts().faults, 0) << r.sink.last_state.fault_text.data();
    EXPECT_EQ(r.loop.supervision().fault, control::Fault::kNone) << r.sink.last_state.fault_text.data();
    EXPECT_TRUE(r.loop.supervision().motion_allowed) << control::to_string(r.loop.supervision().inhibit);
    EXPECT_FALSE(r.sink.last_state.duty[0] == 0.0);  // still driving the boom
    EXPECT_EQ(r.plc_state.load(), static_cast<int>(can::PlcState::kEnabled));
    return;
  }
}

// A plant thread that stays stalled is a machine whose sensors went silent, and the stale-sensor
// rule keeps its bound: latched within the longest pause the loop takes for the world's
// (PlantThreadBus::kMaxPauseNs) plus the stale limit and a cycle, neutral in that cycle.
TEST(PacedLoop, APlantThreadStalledForGoodStillFaultsTheSensorsStaleWithinTheirBound) {
  PacedRig r;
  r.engage_and_move();
  ASSERT_TRUE(r.loop.supervision().motion_allowed) << control::to_string(r.loop.supervision().inhibit);
  r.bus.stall_once(600'000'000);
  const std::int64_t stall_start = monotonic_ns();
  std::int64_t latched_at = 0;
  for (int i = 0; i < 60 && latched_at == 0; ++i) {
    r.runner.step();
    if (r.loop.supervision().fault != control::Fault::kNone) latched_at = monotonic_ns();
  }
  ASSERT_NE(latched_at, 0) << "no fault while the plant stood still";
  EXPECT_EQ(r.loop.supervision().fault, control::Fault::kSensorStale) << r.sink.last_state.fault_text.data();
  EXPECT_EQ(r.sink.last_state.duty[0], 0.0);
  const double stale_limit_s = r.machine.safety.sensor_stale_periods * r.machine.sensors.sensor[0].period_s;
  const double bound_s = static_cast<double>(PlantThreadBus::kMaxPauseNs) * 1e-9 + stale_limit_s +
                         r.machine.plc.command_period_s + 0.005;  // and a scheduler's few ms
  EXPECT_LT(static_cast<double>(latched_at - stall_start) * 1e-9, bound_s);
}

}  // namespace
}  // namespace exc::daemon
