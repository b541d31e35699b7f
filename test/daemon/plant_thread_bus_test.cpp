// The simulator on a thread of its own behind the bus (PlantThreadBus): frames cross the two
// wait-free rings both ways, stamped on CLOCK_MONOTONIC at the hand-off, in real time; the PLC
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
  EXPECT_EQ(bus->own_time(), nullptr);  // the loop lives in CLOCK_MONOTONIC, as on the machine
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
      // Stamped at the hand-off: after the start, never ahead of the drain, in order.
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

}  // namespace
}  // namespace exc::daemon
