// PlantThreadBus: a bus that carries its own time (the simulator: SimBus) run in real time on a
// thread of its own, so that the control loop meets the plant as it meets a machine: through the
// bus alone, never paying for a plant step.
//
//   the plant thread   sleeps to absolute 1-step deadlines (CLOCK_MONOTONIC), hands the loop's
//                      queued command frames to the inner bus at the plant's current instant,
//                      steps it (advance(step)), and pushes every frame it delivered into the
//                      receive ring stamped with the world time of that step (below), as a kernel
//                      stamps a SocketCAN frame on arrival. A thread more than kMaxCatchUpSteps
//                      behind lets the plant's time slip (counted in plant_stats()) rather than
//                      racing it to catch up.
//   the loop thread    send() pushes into the transmit ring; receive() / drain() pop from the
//                      receive ring; state() and stats() read atomics; world_time() is its clock.
//
// The world's time. On the machine the sensors and the PLC are hardware of their own: a host that
// deschedules the daemon delays nothing they do, and the loop lives in CLOCK_MONOTONIC. Here the
// whole machine (sensors, PLC, valves, soil) is this one thread: a host that deschedules it pauses
// the machine. Judged in CLOCK_MONOTONIC such a pause looked to the loop like every sensor
// dropping out at once (a 30 ms stall latched "inclinometer stale" on a healthy host). So the loop
// lives in the world's time (world_time()): CLOCK_MONOTONIC less the time the plant has given up
// (slips) and less the plant thread's current lateness beyond two steps, up to kMaxPauseNs. While
// the plant keeps up it is CLOCK_MONOTONIC shifted by the slips; while the plant stands still it
// stands still (nothing ages: the sensors' frames, the PLC's watchdog and the teleop timeout all
// pause with the machine), for kMaxPauseNs at most: a plant that stays stuck longer is a machine
// whose sensors went silent, and the stale-sensor rule then latches as on the machine. A stalled
// loop thread (the plant keeping time) is judged as before: its command gap grows in the world's
// time exactly as the plant's PLC sees it.
//
// The hand-off is two wait-free single-producer / single-consumer rings (exc::lcm::SpscQueue) and
// a few atomics: neither side ever waits for the other, locks or allocates. A full ring drops the
// newest frame and counts it (tx_dropped / rx_dropped), as a full socket would.
//
// Lock-step runs (tests, exc-bench, excavatord --lockstep) do not use this: there the loop runner
// steps the inner bus between cycles itself, deterministically.
//
// Threading: construct, set up the inner bus (truth callback, faults, pose), then start(); from
// then on only the plant thread touches the inner bus until stop() returns. send(), receive(),
// drain(), stats(), state() and world_time() are for one (loop) thread; plant_stats() for any.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <thread>

#include "exc/can/can_bus.hpp"
#include "exc/lcm/realtime_buffer.hpp"

namespace exc::daemon {

/// What the plant thread did (any thread may read it).
struct PlantThreadStats {
  std::int64_t steps = 0;            ///< plant steps taken
  std::int64_t late_wakeups = 0;     ///< wake-ups more than one step late
  std::int64_t slips = 0;            ///< times the plant's time was let slip (the thread fell behind)
  std::int64_t slipped_ns = 0;       ///< plant time given up in all [ns]
  std::int64_t max_lateness_ns = 0;  ///< the latest wake-up [ns]
};

class PlantThreadBus final : public can::CanBus {
 public:
  static constexpr std::size_t kRingFrames = 1024;
  static constexpr int kMaxCatchUpSteps = 20;
  /// The longest pause of the plant thread the world's time takes as the machine's own [ns]
  /// (docs/SAFETY.md): beyond it, time runs on and the sensors age.
  static constexpr std::int64_t kMaxPauseNs = 100'000'000;

  /// `inner` must carry its own time (own_time() != nullptr; else std::invalid_argument);
  /// `step_ns` is the plant step the thread paces (> 0). Does not start the thread.
  PlantThreadBus(std::unique_ptr<can::CanBus> inner, std::int64_t step_ns);
  ~PlantThreadBus() override;  ///< stop()
  PlantThreadBus(const PlantThreadBus&) = delete;
  PlantThreadBus& operator=(const PlantThreadBus&) = delete;

  /// Starts the plant thread; its time is locked to CLOCK_MONOTONIC from now. Start-up only.
  void start();
  /// Hands the frames still queued to the inner bus, stops and joins the plant thread. Idempotent.
  void stop() noexcept;
  /// SCHED_FIFO at `priority` for the plant thread (after start(); the machine runs whatever the
  /// loop does, so on a real-time host it gets a priority too). Returns whether it took.
  bool set_realtime_priority(int priority) noexcept;

  can::IoStatus send(const can::CanFrame& frame) noexcept override;
  /// Waits up to timeout_ns for a frame (polling every 100 us); 0 = poll.
  can::IoStatus receive(can::CanFrame& frame, std::int64_t timeout_ns) noexcept override;
  std::size_t drain(std::span<can::CanFrame> out) noexcept override;
  [[nodiscard]] can::BusStats stats() const noexcept override;
  [[nodiscard]] can::BusState state() const noexcept override {
    return static_cast<can::BusState>(state_.load(std::memory_order_acquire));
  }

  /// The loop's clock (see the file comment): stamps of the frames receive() and drain() give are
  /// in it. Non-decreasing; advance() does nothing. For the loop thread.
  [[nodiscard]] can::TimeSource& world_time() noexcept { return world_; }

  /// The bus inside (set-up before start() and inspection after stop() only).
  [[nodiscard]] can::CanBus& inner() noexcept { return *inner_; }
  [[nodiscard]] PlantThreadStats plant_stats() const noexcept;

  /// Tests only: the plant thread stands still for `ns` once, at its next wake-up, as a host that
  /// deschedules it would make it (any thread may call it).
  void stall_once(std::int64_t ns) noexcept { stall_once_ns_.store(ns, std::memory_order_release); }

 private:
  class WorldTime final : public can::TimeSource {
   public:
    explicit WorldTime(const PlantThreadBus& bus) noexcept : bus_(bus) {}
    [[nodiscard]] std::int64_t now_ns() const noexcept override;
    void advance(std::int64_t) noexcept override {}

   private:
    const PlantThreadBus& bus_;
    mutable std::int64_t last_ns_ = 0;  // the loop thread's: the clock never goes back
  };

  void run(std::int64_t base_ns) noexcept;
  void apply_commands() noexcept;
  void hand_over_frames(std::int64_t arrival_ns) noexcept;

  std::unique_ptr<can::CanBus> inner_;
  can::TimeSource& inner_time_;
  std::int64_t step_ns_;
  lcm::SpscQueue<can::CanFrame, kRingFrames> to_plant_;
  lcm::SpscQueue<can::CanFrame, kRingFrames> to_loop_;
  std::atomic<std::uint8_t> state_{0};
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> stall_once_ns_{0};
  std::thread thread_;
  // Written by the loop thread (send / receive), read by any.
  std::atomic<std::uint64_t> rx_frames_{0}, tx_frames_{0}, tx_dropped_{0};
  // Written by the plant thread, read by any.
  std::atomic<std::uint64_t> rx_dropped_{0}, inner_tx_errors_{0}, inner_rx_dropped_{0}, error_frames_{0};
  std::atomic<std::int64_t> steps_{0}, late_wakeups_{0}, slips_{0}, slipped_ns_{0}, max_lateness_ns_{0};
  // The world time of the plant's latest step [ns] (plant thread, read by world_time()); slipped_ns_
  // is stored after it, so a reader that sees a slip sees the steps before it.
  std::atomic<std::int64_t> world_reached_ns_{0};
  WorldTime world_{*this};
};

}  // namespace exc::daemon
