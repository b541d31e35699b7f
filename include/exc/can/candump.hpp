// candump -l logs: "(1700000000.123456) can0 0CF029E2#0000007D0000007D", one frame a line, the
// format can-utils (candump -l, canplayer) and python-can (.log) read and write.
//
//   id    3 hex digits = standard, 8 = extended; 8 digits with 0x20000000 set = error frame
//   data  0..8 bytes as hex pairs, or "R" / "R<len>" for a remote frame
//   python-can's trailing " R" / " T" (rx / tx) is accepted; lines not starting with '(' are
//   skipped like canplayer does; CAN FD lines ("##") are reported as unsupported.
//
// parse_candump_line() and format_candump_line() are pure (no allocation, no exceptions; fuzzed).
// ReplayBus (replay:FILE) reads a whole log at open; CandumpWriter writes one.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "exc/can/can_bus.hpp"

namespace exc::can {

/// Longest line format_candump_line() writes: "(" 20 "." 6 ") " iface(15) " " 8 "#" 16 + slack.
inline constexpr std::size_t kCandumpMaxLine = 96;

struct CandumpRecord {
  CanFrame frame;                ///< timestamp_ns = the line's time [ns] as written (epoch time)
  std::array<char, 16> iface{};  ///< NUL-terminated interface name (longer names are malformed)
};

enum class CandumpLineKind : std::uint8_t {
  kFrame = 0,  ///< `out` holds the frame
  kSkipped,    ///< blank, or not starting with '(' (comments, headers)
  kMalformed,  ///< `error` says why, `column` (0-based) where
};

struct CandumpParse {
  CandumpLineKind kind = CandumpLineKind::kSkipped;
  const char* error = nullptr;  ///< static string, set for kMalformed
  std::size_t column = 0;
};

/// Parses one line (a trailing '\n' / '\r' is ignored). `out` is written only for kFrame.
[[nodiscard]] CandumpParse parse_candump_line(std::string_view line, CandumpRecord& out) noexcept;

/// Writes the line for `f` at `time_ns` (negative clamps to 0) without newline into `out`;
/// returns its length, or 0 if `out` is too small, `iface` is empty/longer than 15 characters
/// or the frame is invalid (len > 8).
[[nodiscard]] std::size_t format_candump_line(const CanFrame& f, std::int64_t time_ns, std::string_view iface,
                                              std::span<char> out) noexcept;

/// Bounds of a log to replay: at most kReplayMaxBytes (about 3 h of one machine's bus at
/// 25 kB/s), lines of at most kReplayMaxLine characters, kReplayMaxFrames frames kept (32 bytes
/// each), and the first kReplayMaxDiagnostics malformed lines described (all are counted).
inline constexpr std::uint64_t kReplayMaxBytes = std::uint64_t{256} << 20;
inline constexpr std::size_t kReplayMaxLine = 4096;
inline constexpr std::size_t kReplayMaxFrames = std::size_t{8} << 20;
inline constexpr std::size_t kReplayMaxDiagnostics = 20;

/// replay:FILE — frames of a candump -l log. The whole file is parsed at construction (streamed
/// through a fixed buffer; the file is opened without blocking and must be a regular file within
/// the bounds above); malformed lines are skipped, counted in stats().rx_errors and the first
/// kReplayMaxDiagnostics listed in diagnostics() as "FILE:LINE: message (column N)". A log with
/// no valid frame at all is refused. receive() returns kClosed after the last frame.
///
/// Paced (the default, what open_bus uses): frame i becomes available at open time + (t_i - t_0)
/// on CLOCK_MONOTONIC, and carries that monotonic time, so the daemon sees the log's timing.
/// Unpaced: every frame is available at once and keeps the log's own time (a simulated clock).
/// send() discards the frame and counts it. rx_ids filter in software; error frames replayed
/// update state().
class ReplayBus final : public CanBus {
 public:
  /// Throws std::runtime_error "replay:FILE: rule" if it cannot be read, is not a regular file,
  /// is beyond a bound, or holds no valid frame.
  explicit ReplayBus(const std::string& path, std::span<const std::uint32_t> rx_ids = {}, bool paced = true);

  IoStatus send(const CanFrame& frame) noexcept override;
  IoStatus receive(CanFrame& frame, std::int64_t timeout_ns) noexcept override;
  [[nodiscard]] BusStats stats() const noexcept override { return stats_; }
  [[nodiscard]] BusState state() const noexcept override { return state_; }

  [[nodiscard]] const std::vector<std::string>& diagnostics() const noexcept { return diagnostics_; }
  [[nodiscard]] std::size_t frame_count() const noexcept { return frames_.size(); }
  /// Every malformed line (diagnostics() describes the first kReplayMaxDiagnostics).
  [[nodiscard]] std::uint64_t malformed_lines() const noexcept { return stats_.rx_errors; }

 private:
  std::vector<CanFrame> frames_;
  std::vector<std::string> diagnostics_;
  std::size_t next_ = 0;
  bool paced_;
  std::int64_t offset_ns_ = 0;  // monotonic - log time, for paced replay
  BusStats stats_{};
  BusState state_ = BusState::kActive;
};

/// open_bus() back end for "replay:" + path; prints diagnostics to stderr (start-up only).
std::unique_ptr<CanBus> open_replay(std::string_view path, std::span<const std::uint32_t> rx_ids);

/// Writes a candump -l log. write() formats on the stack and appends through a 64 KiB stdio
/// buffer: no allocation, but a full buffer means a blocking write(2), so the 100 Hz thread should
/// hand frames to a logging thread rather than call this directly.
class CandumpWriter {
 public:
  /// Creates / truncates `path`. Throws std::runtime_error naming the file and errno text, or on
  /// an interface name that is empty or longer than 15 characters.
  explicit CandumpWriter(const std::string& path, std::string iface = "can0");
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;

  /// Appends one line with `time_ns` [ns since the epoch]; false on an invalid frame or I/O error.
  bool write(const CanFrame& f, std::int64_t time_ns) noexcept;
  /// Flushes to the kernel; false on an I/O error.
  bool flush() noexcept;

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::string iface_;
  std::unique_ptr<char[]> buffer_;
};

}  // namespace exc::can
