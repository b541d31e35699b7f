// The simulator on a thread of its own behind the bus (PlantThreadBus): frames cross the two
// wait-free rings both ways, stamped in the world's time at the hand-off, in real time; the world's
// time pauses with the plant thread (for PlantThreadBus::kMaxPauseNs at most); the PLC
// emulator on the plant thread hears the loop's command frames (it enables) and its watchdog trips
// when they stop. Also built with ThreadSanitizer (exc_daemon_plant_thread_tsan_test): the bus,
// the pacer and this file instrumented, so a race in the hand-off fails the run.
#include "plant_thread_bus.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>

#include "exc/core/machine_config.hpp"
#include "exc/sim/sim_bus.hpp"
#include "pacer.hpp"
#include "plc_link.hpp"

namespace exc::daemon {
namespace {

// What the plant thread saw, written from its truth hook (1 ms), read by the test thread.
struct PlcWitness {
  std::atomic<int> state{0};
  std::atomic<std::int64_t> enabled_at_ns{0};  // CLOCK_MONOTONIC of the first step seen enabled
  std::atomic<std::int64_t> tripped_at_ns{0};  // ... and of the first seen watchdog-tripped
};

std::unique_ptr<PlantThreadBus> make_bus(PlcWitness& w) {
  auto sim = std::make_unique<sim::SimBus>(sim::default_plant_path(), 5);
  sim->set_truth_callback(
      [&w](const sim::Truth& t) {
        w.state.store(t.plc_state);
        const std::int64_t now = monotonic_ns();
        std::int64_t zero = 0;
        if (t.plc_state == static_cast<std::uint8_t>(can::PlcState::kEnabled))
          w.enabled_at_ns.compare_exchange_strong(zero, now);
        zero = 0;
        if (t.plc_state == static_cast<std::uint8_t>(can::PlcState::kWatchdogTripped))
          w.tripped_at_ns.compare_exchange_strong(zero, now);
      },
      1'000'000);
  return std::make_unique<PlantThreadBus>(std::move(sim), 1'000'000);
}

TEST(PlantThreadBus, RefusesABusWithoutATimeOfItsOwn) {
  EXPECT_THROW(PlantThreadBus(nullptr, 1'000'000), std::invalid_argument);
}

TEST(PlantThreadBus, FramesCrossBothWaysInRealTimeAndThePlcWatchdogTripsWhenCommandsStop) {
  const core::MachineConfig machine =
      core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  PlcWitness w;
  std::unique_ptr<PlantThreadBus> bus = make_bus(w);
  EXPECT_EQ(bus->own_time(), nullptr);  // the loop lives in real time (world_time()), not the plant's
  PlcLink plc(machine.plc);
  const std::int64_t t0 = monotonic_ns();
  bus->start();
  std::array<can::CanFrame, 128> rx{};
  std::int64_t frames = 0, last_stamp = t0, last_command_ns = 0;
  bool stamps_ok = true;
  // 0.4 s of a loop: drain, then an enabling neutral command every 10 ms.
  std::int64_t next = t0;
  for (int cycle = 0; cycle < 40; ++cycle) {
    next += 10'000'000;
    sleep_until_ns(next);
    const std::size_t n = bus->drain(rx);
    const std::int64_t now = monotonic_ns();
    for (std::size_t i = 0; i < n; ++i) {
      // Stamped at the hand-off in the world's time (never ahead of CLOCK_MONOTONIC): after the
      // start, never ahead of the drain, in order.
      if (rx[i].timestamp_ns < last_stamp || rx[i].timestamp_ns > now) stamps_ok = false;
      last_stamp = rx[i].timestamp_ns;
    }
    frames += static_cast<std::int64_t>(n);
    ASSERT_EQ(bus->send(plc.command_frame({0.0, 0.0, 0.0}, true)), can::IoStatus::kOk);
    last_command_ns = monotonic_ns();
  }
  EXPECT_TRUE(stamps_ok);
  // Four inclinometers at 100 Hz and the PLC status at 50 Hz for 0.4 s: 180 frames on an idle
  // host; at least half of them on a loaded one (the plant's time slips when its thread is late).
  EXPECT_GE(frames, 90);
  EXPECT_EQ(bus->stats().rx_frames, static_cast<std::uint64_t>(frames));
  EXPECT_EQ(bus->stats().tx_frames, 40u);
  EXPECT_EQ(w.state.load(), static_cast<int>(can::PlcState::kEnabled));
  EXPECT_GT(w.enabled_at_ns.load(), t0);
  // The commands stop: the PLC's 50 ms watchdog trips on the plant thread.
  sleep_until_ns(last_command_ns + 200'000'000);
  EXPECT_EQ(w.state.load(), static_cast<int>(can::PlcState::kWatchdogTripped));
  const double trip_s = static_cast<double>(w.tripped_at_ns.load() - last_command_ns) * 1e-9;
  EXPECT_GT(trip_s, 0.045);
  EXPECT_LT(trip_s, 0.09) << "the plant thread's watchdog tripped late";
  bus->stop();
  EXPECT_GT(bus->plant_stats().steps, 400);
}

TEST(PlantThreadBus, StopHandsTheLastCommandsToThePlant) {
  const core::MachineConfig machine =
      core::load_machine_config(EXC_SOURCE_DIR "/config/machines/ze205e.yaml");
  PlcWitness w;
  std::unique_ptr<PlantThreadBus> bus = make_bus(w);
  PlcLink plc(machine.plc);
  bus->start();
  ASSERT_EQ(bus->send(plc.command_frame({0.0, 0.0, 0.0}, true)), can::IoStatus::kOk);
  bus->stop();  // at once: the frame may still be in the ring
  auto& sim = dynamic_cast<sim::SimBus&>(bus->inner());
  EXPECT_EQ(sim.plc().state(), can::PlcState::kEnabled);
}

// The loop's clock pauses while the plant thread is held up (the simulated machine pauses with it)
// and runs on with CLOCK_MONOTONIC once it is back; a plant held up for good pauses it no longer
// than kMaxPauseNs. Bounds leave a loaded host a few milliseconds.
TEST(PlantThreadBus, TheWorldsTimePausesWithThePlantThreadForItsLongestPauseAtMost) {
  PlcWitness w;
  std::unique_ptr<PlantThreadBus> bus = make_bus(w);
  can::TimeSource& world = bus->world_time();
  bus->start();
  sleep_until_ns(monotonic_ns() + 20'000'000);
  auto gap = [&](std::int64_t w0, std::int64_t m0) {  // how far the world fell behind since (w0, m0)
    return static_cast<double>((monotonic_ns() - m0) - (world.now_ns() - w0)) * 1e-9;
  };
  // Keeping up: the world runs with CLOCK_MONOTONIC. (A host that holds the plant thread up more
  // than a step meanwhile pauses the world by design: such a window is no verdict.)
  auto expect_keeping_up = [&](std::int64_t w0, std::int64_t m0, std::int64_t late_before) {
    const double g = gap(w0, m0);
    if (bus->plant_stats().late_wakeups == late_before) {
      EXPECT_LT(g, 0.004);
    }
  };
  std::int64_t late = bus->plant_stats().late_wakeups;
  std::int64_t w0 = world.now_ns(), m0 = monotonic_ns();
  sleep_until_ns(m0 + 20'000'000);
  expect_keeping_up(w0, m0, late);
  // A 60 ms stall: 30 ms into it (or later, if this thread woke late) the world has stood still
  // for all but the first step and the two steps' grace, and never for longer than has passed.
  w0 = world.now_ns();
  m0 = monotonic_ns();
  bus->stall_once(60'000'000);
  sleep_until_ns(m0 + 30'000'000);
  const double elapsed = static_cast<double>(monotonic_ns() - m0) * 1e-9;
  const double paused = gap(w0, m0);
  ASSERT_LT(elapsed, 0.055) << "this thread woke after the stall: no verdict";
  EXPECT_GT(paused, elapsed - 0.005);
  EXPECT_LE(paused, elapsed + 0.001);
  // Back (the plant catches up kMaxCatchUpSteps and gives the rest up): the world runs with
  // CLOCK_MONOTONIC again, never having gone back.
  sleep_until_ns(m0 + 100'000'000);
  late = bus->plant_stats().late_wakeups;
  std::int64_t w1 = world.now_ns(), m1 = monotonic_ns();
  EXPECT_GE(w1, w0);
  sleep_until_ns(m1 + 20'000'000);
  expect_keeping_up(w1, m1, late);
  // Held up for 400 ms: the world pauses for kMaxPauseNs, then runs on.
  w1 = world.now_ns();
  m1 = monotonic_ns();
  bus->stall_once(400'000'000);
  sleep_until_ns(m1 + 300'000'000);
  const double held = gap(w1, m1);
  EXPECT_GT(held, 0.090);
  EXPECT_LT(held, static_cast<double>(PlantThreadBus::kMaxPauseNs) * 1e-9 + 0.003);
  // The frames the plant delivers are never ahead of the loop's clock.
  sleep_until_ns(m1 + 500'000'000);
  std::array<can::CanFrame, 128> rx{};
  const std::size_t n = bus->drain(rx);
  const std::int64_t now = world.now_ns();
  for (std::size_t i = 0; i < n; ++i) EXPECT_LE(rx[i].timestamp_ns, now);
  bus->stop();
}

}  // namespace
}  // namespace exc::daemon
