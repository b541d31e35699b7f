// The PLC link: command frames out (duty per valve, alive counter, enable request, CRC) and
// status frames in (PLC state, cab-lever and e-stop flags, CRC and counter checked).
// The PLC is the safety: it goes neutral by itself 50 ms after the last valid command.
// Real-time safe: no allocation, lock or exception.
#pragma once

#include <array>
#include <cstdint>

#include "exc/can/can_frame.hpp"
#include "exc/can/j1939.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::daemon {

struct PlcLinkCounts {
  std::uint64_t status_frames = 0;  ///< accepted status frames
  std::uint64_t bad_crc = 0;
  std::uint64_t bad_length = 0;
  std::uint64_t stale_counter = 0;  ///< repeated or old alive counter
  std::uint64_t out_of_range = 0;
};

class PlcLink {
 public:
  explicit PlcLink(const core::PlcConfig& config) noexcept;

  /// The next command frame: duties are fractions in [-1, 1] (clamped; NaN -> 0), converted to
  /// the frame's 0.1 % units; the alive counter advances on every call.
  [[nodiscard]] can::CanFrame command_frame(const std::array<double, 3>& duty, bool enable) noexcept;

  /// True when f is a status frame from our PLC (accepted or counted as rejected).
  bool handle(const can::CanFrame& f) noexcept;

  [[nodiscard]] bool have_status() const noexcept { return have_status_; }
  [[nodiscard]] const can::PlcStatus& status() const noexcept { return status_; }
  /// Receive time of the newest accepted status frame [ns].
  [[nodiscard]] std::int64_t status_time_ns() const noexcept { return status_time_ns_; }
  [[nodiscard]] const PlcLinkCounts& counts() const noexcept { return counts_; }
  /// The last duties sent, in the frame's units [0.1 %].
  [[nodiscard]] const std::array<std::int16_t, 3>& sent_duty() const noexcept { return sent_.duty; }

 private:
  core::PlcConfig config_;
  can::PlcCommand sent_;
  can::AliveCounter status_counter_{256};
  can::PlcStatus status_;
  std::int64_t status_time_ns_ = 0;
  bool have_status_ = false;
  PlcLinkCounts counts_;
};

}  // namespace exc::daemon
