// StatePublisher: the thread that publishes EXC_STATE and EXC_TASK_STATUS for the 100 Hz loop.
//
// The loop hands snapshots over with try_publish(): a copy into a triple buffer
// (realtime_buffer.hpp) and a futex wake, never a wait: wait-free, lock-free, allocation-free,
// noexcept. The thread wakes on new data, converts, encodes and publishes, so EXC_STATE goes out
// at the loop's rate (100 Hz) and never holds the loop up. EXC_TASK_STATUS is published on every
// new snapshot and re-published at status_period_ns (5 Hz) with the latest content. EXC_GUIDANCE
// (guidance_t.lcm) goes out as EXC_STATE does, when the loop hands one over.
// If the thread falls behind, older snapshots are skipped (counted), never queued.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "exc/lcm/channels.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/lcm/realtime_buffer.hpp"
#include "exc/lcm/transport.hpp"

namespace exc::lcm {

struct PublisherConfig {
  std::string state_channel = kStateChannel;
  std::string task_status_channel = kTaskStatusChannel;
  std::string guidance_channel = kGuidanceChannel;
  std::int64_t status_period_ns = 200'000'000;  ///< re-publish of the task status (5 Hz) [ns]
};

struct PublisherCounts {
  std::uint64_t state_published = 0;
  std::uint64_t status_published = 0;
  std::uint64_t guidance_published = 0;
  std::uint64_t skipped = 0;           ///< snapshots overwritten before the thread took them
  std::uint64_t publish_failures = 0;  ///< transport refused
};

class StatePublisher {
 public:
  /// transport must outlive this object.
  explicit StatePublisher(Transport& transport, PublisherConfig config = {});
  ~StatePublisher();
  StatePublisher(const StatePublisher&) = delete;
  StatePublisher& operator=(const StatePublisher&) = delete;

  void start();
  /// Publishes what is pending, then stops and joins the thread. Idempotent.
  void stop();

  // ---- loop side: wait-free, no allocation, no exceptions ----
  /// Hands over a state snapshot. Returns false if the previous one had not been taken yet
  /// (it is then skipped and counted); the new one is always stored.
  bool try_publish(const ArmStateSnapshot& snapshot) noexcept;
  /// Hands over a task status snapshot (same contract).
  bool try_publish(const TaskStatusSnapshot& snapshot) noexcept;
  /// Hands over a guidance snapshot (same contract).
  bool try_publish(const GuidanceSnapshot& snapshot) noexcept;

  [[nodiscard]] PublisherCounts counts() const noexcept;

 private:
  void run();
  void wake() noexcept;
  bool drain(bool& have_status, TaskStatusSnapshot& status, std::int64_t& status_seq);

  Transport& transport_;
  PublisherConfig config_;
  LatestValue<ArmStateSnapshot> state_;
  LatestValue<TaskStatusSnapshot> status_;
  LatestValue<GuidanceSnapshot> guidance_;
  alignas(kCacheLine) std::atomic<std::uint32_t> generation_{0};  // futex word
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> state_published_{0}, status_published_{0}, guidance_published_{0}, skipped_{0},
      publish_failures_{0};
  std::thread thread_;
};

}  // namespace exc::lcm
