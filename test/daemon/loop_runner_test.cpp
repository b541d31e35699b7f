// The loop runner on a fake bus that carries its own time: it owns the machine file's period,
// hands it to the bus's time and the pacer, sub-steps within a period, and the daemon's bus
// backends (the registry) give the simulator only to a build that has it.
#include "loop_runner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "bus_backends.hpp"
#include "exc/can/bus_registry.hpp"
#include "exc/can/j1939.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::daemon {
namespace {

// A silent bus in its own time: records when each command frame was sent.
class FakeTimedBus final : public can::CanBus, public can::TimeSource {
 public:
  can::IoStatus send(const can::CanFrame& f) noexcept override {
    if (f.id == can::kPlcCommandId && sends_ns.size() < sends_ns.capacity()) sends_ns.push_back(now_);
    return can::IoStatus::kOk;
  }
  can::IoStatus receive(can::CanFrame&, std::int64_t) noexcept override { return can::IoStatus::kTimeout; }
  [[nodiscard]] can::BusStats stats() const noexcept override { return {}; }
  [[nodiscard]] can::BusState state() const noexcept override { return can::BusState::kActive; }
  [[nodiscard]] can::TimeSource* own_time() noexcept override { return this; }
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void advance(std::int64_t dt_ns) noexcept override {
    now_ += dt_ns;
    ++advances;
  }

  std::vector<std::int64_t> sends_ns = std::vector<std::int64_t>();
  int advances = 0;

 private:
  std::int64_t now_ = 0;
};

class NoCommands final : public CommandSource {
 public:
  bool read_teleop(lcm::TeleopCommand&) noexcept override { return false; }
  bool read_task(lcm::TaskCommand&) noexcept override { return false; }
  [[nodiscard]] std::uint64_t dropped() const noexcept override { return 0; }
};

class NoSink final : public StateSink {
 public:
  void publish_state(const lcm::ArmStateSnapshot&) noexcept override {}
  void publish_task_status(const lcm::TaskStatusSnapshot&) noexcept override {}
};

struct RunnerTest : ::testing::Test {
  explicit RunnerTest(double period_s = 0.02) : machine(load(period_s)), loop(machine, bus, commands, sink) {
    bus.sends_ns.reserve(1000);
  }
  static core::MachineConfig load(double period_s) {
    core::MachineConfig m = core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
    m.plc.command_period_s = period_s;
    return m;
  }
  core::MachineConfig machine;
  FakeTimedBus bus;
  NoCommands commands;
  NoSink sink;
  ControlLoop loop;
};

TEST_F(RunnerTest, ThePeriodComesFromTheMachineFileAndReachesTheBusTime) {
  ASSERT_NE(bus.own_time(), nullptr);
  LoopRunner runner(loop, control_period_ns(machine), *bus.own_time(), Pacing::kLockstep);
  EXPECT_EQ(runner.period_ns(), 20'000'000);
  EXPECT_EQ(runner.cycles_in(1.0), 50);
  runner.run_s(1.0);
  EXPECT_EQ(runner.cycles(), 50);
  EXPECT_EQ(loop.counts().cycles, 50);
  EXPECT_EQ(bus.now_ns(), 1'000'000'000);
  EXPECT_EQ(runner.pacer().cycles, 50);
  EXPECT_EQ(runner.pacer().late_cycles, 0);
  // One command frame per cycle, stamped at the cycle's time: 0, 20 ms, 40 ms, ...
  ASSERT_EQ(bus.sends_ns.size(), 50u);
  for (std::size_t i = 0; i < bus.sends_ns.size(); ++i)
    EXPECT_EQ(bus.sends_ns[i], static_cast<std::int64_t>(i) * 20'000'000) << i;
}

TEST_F(RunnerTest, SubStepsEndThePeriodExactlyOnce) {
  LoopRunner runner(loop, control_period_ns(machine), bus, Pacing::kLockstep);
  runner.cycle();
  for (int i = 0; i < 5; ++i) runner.advance_within(1'000'000);
  EXPECT_EQ(bus.now_ns(), 5'000'000);
  EXPECT_EQ(runner.pacer().cycles, 0);  // the period is not over yet
  runner.finish_period();               // the remaining 15 ms in one go
  EXPECT_EQ(bus.now_ns(), 20'000'000);
  EXPECT_EQ(runner.pacer().cycles, 1);
  // Twenty 1 ms sub-steps: the last one ends the period; more are clipped to it.
  runner.cycle();
  for (int i = 0; i < 20; ++i) runner.advance_within(1'000'000);
  EXPECT_EQ(bus.now_ns(), 40'000'000);
  EXPECT_EQ(runner.pacer().cycles, 2);
  runner.cycle();
  runner.advance_within(50'000'000);
  EXPECT_EQ(bus.now_ns(), 60'000'000);
  EXPECT_EQ(runner.pacer().cycles, 3);
  EXPECT_EQ(runner.cycles(), 3);
}

TEST_F(RunnerTest, RealTimePacingSleepsOnTheWallClockWhileTheBusTimeAdvancesByThePeriod) {
  LoopRunner runner(loop, control_period_ns(machine), bus, Pacing::kRealTime);
  const std::int64_t t0 = monotonic_ns();
  runner.run(3);
  // Three deadlines, 20 ms apart from the start: at least 60 ms of wall time went by (a lower
  // bound only; how late the wake-ups were is the pacer's jitter, not a test figure).
  EXPECT_GE(monotonic_ns() - t0, 60'000'000);
  EXPECT_EQ(bus.now_ns(), 60'000'000);
  EXPECT_EQ(runner.pacer().cycles, 3);
}

TEST_F(RunnerTest, AForcedStallReachesTheLoopAsTheCommandDeadlineRule) {
  LoopRunner runner(loop, control_period_ns(machine), bus, Pacing::kLockstep);
  runner.run(2);
  EXPECT_TRUE(loop.healthy());
  // Within the PLC's deadline (the command gap is the stall plus one period): healthy.
  runner.force_stall(static_cast<std::int64_t>(machine.plc.watchdog_s * 1e9) - control_period_ns(machine));
  runner.run(1);
  EXPECT_TRUE(loop.healthy());
  runner.force_stall(static_cast<std::int64_t>(machine.plc.watchdog_s * 1e9));
  runner.run(1);
  EXPECT_FALSE(loop.healthy());  // the systemd watchdog would stop being fed
  runner.run(1);                 // one cycle only: the next gap is a period again
  EXPECT_TRUE(loop.healthy());
}

TEST(BusBackends, MonotonicTimeIsTheMachinesClockAndAdvanceDoesNotMoveIt) {
  can::TimeSource& t = can::monotonic_time();
  const std::int64_t a = t.now_ns();
  t.advance(1'000'000'000);  // returns at once: real time passes on its own
  const std::int64_t b = t.now_ns();
  EXPECT_GE(b, a);
  EXPECT_LT(b - a, 1'000'000'000);
}

TEST(BusBackends, TheSimulatorIsABackendOnlyWhenTheBuildHasIt) {
  register_bus_backends();
  register_bus_backends();  // idempotent
  const std::vector<std::string> known = can::known_buses();
  const bool listed = std::find(known.begin(), known.end(), "sim[:PLANT.yaml]") != known.end();
  EXPECT_EQ(listed, can::built_with_sim());
  if (can::built_with_sim()) {
    can::BusOptions o;
    o.seed = 3;
    const auto bus = can::open_bus("sim", {}, o);
    ASSERT_NE(bus, nullptr);
    ASSERT_NE(bus->own_time(), nullptr);  // the simulator carries its own time
    const std::int64_t t0 = bus->own_time()->now_ns();
    bus->own_time()->advance(10'000'000);
    EXPECT_EQ(bus->own_time()->now_ns() - t0, 10'000'000);
    EXPECT_THROW((void)can::open_bus("sim:/nonexistent/plant.yaml"), std::exception);
  } else {
    try {
      (void)can::open_bus("sim");
      FAIL() << "a build without the simulator opened a sim bus";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("this build has no simulator (built with -DEXC_WITH_SIM=OFF)"),
                std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace exc::daemon
