// PlantThreadBus: a bus that carries its own time (the simulator: SimBus) run in real time on a
// thread of its own, so that the control loop meets the plant as it meets a machine: through the
// bus alone, in CLOCK_MONOTONIC (own_time() is nullptr), never paying for a plant step.
//
//   the plant thread   sleeps to absolute 1-step deadlines (CLOCK_MONOTONIC), hands the loop's
//                      queued command frames to the inner bus at the plant's current instant,
//                      steps it (advance(step)), and pushes every frame it delivered into the
//                      receive ring stamped with the CLOCK_MONOTONIC time of that hand-off (the
//                      frame's arrival at the daemon, as a kernel stamps a SocketCAN frame). A
//                      thread more than kMaxCatchUpSteps behind lets the plant's time slip
//                      (counted in plant_stats()) rather than racing it to catch up.
//   the loop thread    send() pushes into the transmit ring; receive() / drain() pop from the
//                      receive ring; state() and stats() read atomics.
// The hand-off is two wait-free single-producer / single-consumer rings (exc::lcm::SpscQueue) and
// a few atomics: neither side ever waits for the other, locks or allocates. A full ring drops the
// newest frame and counts it (tx_dropped / rx_dropped), as a full socket would.
//
// Lock-step runs (tests, exc-bench, excavatord --lockstep) do not use this: there the loop runner
// steps the inner bus between cycles itself, deterministically.
//
// Threading: construct, set up the inner bus (truth callback, faults, pose), then start(); from
// then on only the plant thread touches the inner bus until stop() returns. send(), receive(),
// drain(), stats() and state() are for one (loop) thread; plant_stats() for any.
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

  /// The bus inside (set-up before start() and inspection after stop() only).
  [[nodiscard]] can::CanBus& inner() noexcept { return *inner_; }
  [[nodiscard]] PlantThreadStats plant_stats() const noexcept;

  /// Tests only: the plant thread stands still for `ns` once, at its next wake-up, as a host that
  /// deschedules it would make it (any thread may call it).
  void stall_once(std::int64_t ns) noexcept { stall_once_ns_.store(ns, std::memory_order_release); }

 private:
  void run() noexcept;
  void apply_commands() noexcept;
  void hand_over_frames() noexcept;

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
};

}  // namespace exc::daemon
