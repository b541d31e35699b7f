// Session logs: `excavatord --log DIR` records what a post-mortem needs, in formats the usual
// tools read:
//   DIR/session-<UTC start>-can-NNNN.log      every CAN frame in and out, candump -l format
//                                             ("(epoch.us) can0 ID#DATA"; canplayer, python-can,
//                                             and excavatord's own replay:FILE bus read it)
//   DIR/session-<UTC start>-lcm-NNNN.lcmlog   an LCM event log (lcm-logplayer, lcm-spy, exc-log):
//                                             EXC_STATE and EXC_TASK_STATUS as the loop produced them
//                                             (every cycle, also those the publisher skipped), and
//                                             EXC_TELEOP, EXC_TASK, EXC_REPLY, EXC_SIM_TRUTH as they
//                                             were on the wire (signed, refused ones included)
//   DIR/session-<UTC start>-events-NNNN.txt   the daemon's events, one line each: mode and enable
//                                             changes, faults with their reason, sensor health,
//                                             task outcomes, the log's own drops and rotations
// Each stream is rotated when its file reaches max_file_bytes (NNNN counts up), and the oldest
// session files in DIR are deleted while all of them together exceed max_total_bytes.
//
// Time: CAN lines and LCM events carry the loop's time (the bus's: CLOCK_MONOTONIC on a machine,
// the simulator's in lock-step) plus the wall-clock offset taken when the log opened, so a
// lock-step session replays at the machine's pace, not at the speed it was computed.
//
// Real time: the loop never waits for the disk. record_*() (the loop thread: LoggingBus, the
// StateSink side) and the transport handlers (the LCM receiver thread) push into wait-free
// single-producer / single-consumer rings (exc::lcm::SpscQueue) and return; a writer thread of
// its own drains them every 10 ms, encodes, writes and rotates. A full ring drops the record and
// counts it (counts(), and a line in the events file), it never blocks.
//
// Threading: construct (start-up: creates DIR, opens the first files, subscribes to the LCM
// channels on `transport`, which must happen before the receiver thread starts handling), wrap()
// the bus and sink() the state sink, then start() the writer after the helper threads were
// demoted from a real-time policy; stop() after the loop's last frame. counts() from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <thread>

#include "control_loop.hpp"
#include "exc/can/can_bus.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/lcm/realtime_buffer.hpp"
#include "exc/lcm/transport.hpp"

namespace exc::daemon {

struct Options;  // options.hpp

struct SessionLogOptions {
  std::string dir;                                ///< "" = no log
  std::uint64_t max_file_bytes = 64ull << 20;     ///< rotate a stream's file at this size
  std::uint64_t max_total_bytes = 1024ull << 20;  ///< delete the oldest session files above this
};

/// What the log did (any thread).
struct SessionLogCounts {
  std::uint64_t can_frames = 0;     ///< CAN lines written
  std::uint64_t lcm_events = 0;     ///< LCM events written
  std::uint64_t event_lines = 0;    ///< lines of the events file
  std::uint64_t dropped = 0;        ///< records lost to a full ring (or too long a message)
  std::uint64_t write_errors = 0;   ///< failed writes or opens (the log goes on with the next)
  std::uint64_t files_opened = 0;   ///< including rotations
  std::uint64_t files_deleted = 0;  ///< by the total-size bound
  std::uint64_t bytes = 0;          ///< written in this session
};

class SessionLog final : public StateSink {
 public:
  static constexpr std::size_t kFrameRing = 4096;  // 4 s of a busy 500 kbit/s bus
  static constexpr std::size_t kStateRing = 256;   // 2.5 s of EXC_STATE at 100 Hz
  static constexpr std::size_t kStatusRing = 64;
  static constexpr std::size_t kRawRing = 256;
  static constexpr std::size_t kRawMaxBytes = 1024;  // longer LCM messages are counted as dropped

  /// Creates DIR (and parents), opens the first file of each stream, subscribes to the command,
  /// reply and truth channels on `transport`. Throws std::runtime_error naming the file and the
  /// errno text, or a bound that is zero.
  SessionLog(const SessionLogOptions& options, lcm::Transport& transport);
  ~SessionLog() override;  ///< stop()
  SessionLog(const SessionLog&) = delete;
  SessionLog& operator=(const SessionLog&) = delete;

  /// The bus with every frame sent and received recorded (the loop's thread calls it).
  [[nodiscard]] std::unique_ptr<can::CanBus> wrap(std::unique_ptr<can::CanBus> bus);
  /// This log as the loop's StateSink, forwarding to `inner` first (start-up).
  [[nodiscard]] StateSink& sink(StateSink& inner) noexcept {
    inner_ = &inner;
    return *this;
  }
  void start();          ///< the writer thread
  void stop() noexcept;  ///< drains what is queued, closes the files, joins. Idempotent.

  // The loop thread: wait-free, no allocation, no I/O.
  void record_frame(const can::CanFrame& frame, std::int64_t time_ns) noexcept;
  void publish_state(const lcm::ArmStateSnapshot& s) noexcept override;
  void publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept override;

  [[nodiscard]] SessionLogCounts counts() const noexcept;
  /// One line for the daemon's summary: files, sizes, drops.
  [[nodiscard]] std::string summary() const;

 private:
  struct Impl;
  struct FrameRecord {
    can::CanFrame frame;
    std::int64_t time_ns;
  };
  struct StateRecord {
    lcm::ArmStateSnapshot state;
    std::int64_t mono_ns;  // CLOCK_MONOTONIC at the push: places raw messages on the loop's time
  };
  struct StatusRecord {
    lcm::TaskStatusSnapshot status;
  };
  struct RawRecord {
    std::int64_t mono_ns;
    std::uint8_t channel;
    std::uint16_t len;
    std::array<std::uint8_t, kRawMaxBytes> data;
  };
  void run() noexcept;
  void drain(bool final) noexcept;
  void on_raw(std::uint8_t channel, std::span<const std::uint8_t> bytes) noexcept;

  StateSink* inner_ = nullptr;
  std::unique_ptr<Impl> impl_;
  lcm::SpscQueue<FrameRecord, kFrameRing> frames_;
  lcm::SpscQueue<StateRecord, kStateRing> states_;
  lcm::SpscQueue<StatusRecord, kStatusRing> statuses_;
  lcm::SpscQueue<RawRecord, kRawRing> raw_;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// The CAN side: every frame the loop sends or receives goes to the log with the bus's time.
class LoggingBus final : public can::CanBus {
 public:
  LoggingBus(std::unique_ptr<can::CanBus> inner, SessionLog& log) noexcept
      : inner_(std::move(inner)), log_(log) {}
  can::IoStatus send(const can::CanFrame& frame) noexcept override;
  can::IoStatus receive(can::CanFrame& frame, std::int64_t timeout_ns) noexcept override;
  std::size_t drain(std::span<can::CanFrame> out) noexcept override;
  [[nodiscard]] can::BusStats stats() const noexcept override { return inner_->stats(); }
  [[nodiscard]] can::BusState state() const noexcept override { return inner_->state(); }
  [[nodiscard]] can::TimeSource* own_time() noexcept override { return inner_->own_time(); }
  [[nodiscard]] can::CanBus& inner() noexcept { return *inner_; }

 private:
  [[nodiscard]] std::int64_t now_ns() const noexcept;
  std::unique_ptr<can::CanBus> inner_;
  SessionLog& log_;
};

/// The bus under a LoggingBus (or `bus` itself): what the simulator's truth hook needs to find.
[[nodiscard]] inline can::CanBus& unlogged(can::CanBus& bus) noexcept {
  auto* logged = dynamic_cast<LoggingBus*>(&bus);
  return logged != nullptr ? logged->inner() : bus;
}

/// excavatord's hook: the log of --log (options.hpp) subscribed on `transport`, with `bus`
/// replaced by its LoggingBus. Throws std::runtime_error as SessionLog does.
[[nodiscard]] std::unique_ptr<SessionLog> open_session_log(const Options& o, lcm::Transport& transport,
                                                           std::unique_ptr<can::CanBus>& bus);

}  // namespace exc::daemon
