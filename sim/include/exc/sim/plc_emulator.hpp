// The PLC between the cab PC and the pilot solenoids, as the simulator plays it
// (docs/OVERVIEW.md "Wire protocol"). The PLC, not the daemon, is the safety:
//   - Accepts command frames PGN 0xFF10 from kDaemonAddress with good length, CRC and duty
//     range whose alive counter advanced (exc::can::AliveCounter, modulo 16). Anything else is
//     ignored and counted, and does not feed the watchdog.
//   - Enable handshake: it goes kNeutral -> kEnabled on a rising edge of the enable bit in a
//     valid frame (the very first valid frame counts as an edge). A valid frame with the bit
//     clear returns it to kNeutral.
//   - Watchdog: when enabled and no valid frame came for watchdog_ms (50 ms), it drives the
//     valves neutral and latches kWatchdogTripped until a NEW rising edge of enable (send at
//     least one valid frame with enable clear, then set it again).
//   - E-stop input: kEStop while pressed; on release kNeutral (latched, needs a new edge).
//   - Publishes PGN 0xFF11 every status_period_ms (20 ms) at its own phase: state, flags
//     (operator lever, e-stop, key on), echo of applied boom/stick duty, alive counter 0..255.
// Duties apply only in kEnabled; in every other state the valves are commanded neutral.
//
// Real-time: no allocation, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "exc/can/can_frame.hpp"
#include "exc/can/j1939.hpp"

namespace exc::sim {

struct PlcCounters {
  std::uint64_t valid = 0;          ///< accepted command frames
  std::uint64_t bad_frame = 0;      ///< wrong length, CRC or range
  std::uint64_t stale_counter = 0;  ///< alive counter did not advance
  std::uint64_t other_id = 0;       ///< frames that are not commands to us
  std::uint64_t watchdog_trips = 0;
};

class PlcEmulator {
 public:
  PlcEmulator(std::int64_t watchdog_ns, std::int64_t status_period_ns, std::int64_t status_phase_ns) noexcept;

  /// A frame seen on the bus at now_ns.
  void on_frame(const exc::can::CanFrame& frame, std::int64_t now_ns) noexcept;
  /// Advances the watchdog to now_ns; returns true and fills `status` when a status frame is due.
  bool update(std::int64_t now_ns, exc::can::CanFrame& status) noexcept;

  /// Applied duty per valve as a fraction [-1, 1] (boom, stick, bucket); zero unless enabled.
  [[nodiscard]] std::array<double, 3> applied_duty() const noexcept;
  [[nodiscard]] exc::can::PlcState state() const noexcept { return state_; }
  [[nodiscard]] const PlcCounters& counters() const noexcept { return counters_; }
  /// Simulated time of the last valid command frame (-1 when none yet).
  [[nodiscard]] std::int64_t last_valid_ns() const noexcept { return last_valid_ns_; }

  void set_estop(bool pressed) noexcept;
  void set_operator_lever(bool moving) noexcept { lever_ = moving; }
  void set_key_on(bool on) noexcept { key_on_ = on; }

 private:
  void go_neutral(exc::can::PlcState s) noexcept;

  std::int64_t watchdog_ns_;
  std::int64_t period_ns_;
  std::int64_t next_status_ns_;
  exc::can::AliveCounter alive_{16};
  exc::can::PlcState state_ = exc::can::PlcState::kNeutral;
  std::array<std::int16_t, 3> duty_{};
  std::int64_t last_valid_ns_ = -1;
  bool last_enable_ = false;
  bool estop_ = false;
  bool lever_ = false;
  bool key_on_ = true;
  std::uint8_t status_counter_ = 0;
  PlcCounters counters_;
};

}  // namespace exc::sim
