// J1939 identifiers and the frames excavatord speaks: inclinometer slope frames (SSI2 PGN 61481,
// SSI PGN 61459), the gyro's angular rate frame (ARI PGN 61482) and the PLC command / status frames
// (proprietary B, PGN 0xFF10 / 0xFF11).
// Wire layouts: docs/OVERVIEW.md "Wire protocol" and config/excavator.dbc.
//
// Pure functions, no allocation, no exceptions: safe in the 100 Hz loop. Decoders never turn an
// error or not-available range into an angle; they return a status instead.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "exc/can/can_frame.hpp"

namespace exc::can {

// ---- identifiers ----------------------------------------------------------------------------
struct J1939Id {
  std::uint8_t priority = 6;        ///< 0..7
  std::uint32_t pgn = 0;            ///< 18-bit parameter group number (PS zeroed for PDU1)
  std::uint8_t destination = 0xFF;  ///< PDU1 only (PF < 240); 0xFF for PDU2
  std::uint8_t source = 0xFE;       ///< source address
};

[[nodiscard]] std::uint32_t compose_id(const J1939Id& id) noexcept;  ///< 29-bit id
[[nodiscard]] J1939Id parse_id(std::uint32_t id29) noexcept;

inline constexpr std::uint32_t kPgnSsi = 61459;   ///< 0xF013 slope sensor information
inline constexpr std::uint32_t kPgnSsi2 = 61481;  ///< 0xF029 slope sensor information 2
inline constexpr std::uint32_t kPgnAri = 61482;   ///< 0xF02A angular rate information
inline constexpr std::uint32_t kPgnPlcCommand = 0xFF10;
inline constexpr std::uint32_t kPgnPlcStatus = 0xFF11;
inline constexpr std::uint8_t kDaemonAddress = 0x27;  ///< the cab PC's source address
inline constexpr std::uint8_t kPlcAddress = 0x21;     ///< the PLC's source address
inline constexpr std::uint8_t kPriorityControl = 3;

/// Ready-made 29-bit identifiers (what the daemon passes to open_bus() as rx_ids).
[[nodiscard]] constexpr std::uint32_t ssi2_id(std::uint8_t source, std::uint8_t priority = 3) noexcept {
  return (std::uint32_t{priority} & 7u) << 26 | kPgnSsi2 << 8 | source;
}
[[nodiscard]] constexpr std::uint32_t ssi_id(std::uint8_t source, std::uint8_t priority = 3) noexcept {
  return (std::uint32_t{priority} & 7u) << 26 | kPgnSsi << 8 | source;
}
[[nodiscard]] constexpr std::uint32_t ari_id(std::uint8_t source, std::uint8_t priority = 3) noexcept {
  return (std::uint32_t{priority} & 7u) << 26 | kPgnAri << 8 | source;
}
inline constexpr std::uint32_t kPlcCommandId =
    std::uint32_t{kPriorityControl} << 26 | kPgnPlcCommand << 8 | kDaemonAddress;
inline constexpr std::uint32_t kPlcStatusId =
    std::uint32_t{kPriorityControl} << 26 | kPgnPlcStatus << 8 | kPlcAddress;

enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kWrongId,      ///< not the PGN (or source) this decoder is for
  kWrongLength,  ///< data length is not 8
  kBadCrc,
  kStaleCounter,  ///< alive counter did not advance (repeated or old frame)
  kOutOfRange,    ///< a field outside its defined range
};

[[nodiscard]] const char* to_string(DecodeStatus s) noexcept;

// ---- inclinometers ----------------------------------------------------------------------------
/// Status of one measured value (figure of merit bit pair / error range of the value).
enum class SensorStatus : std::uint8_t { kOk = 0, kDegraded, kError, kNotAvailable };

[[nodiscard]] const char* to_string(SensorStatus s) noexcept;

struct SlopeReading {
  double pitch_rad = 0.0;  ///< valid only when pitch_status is kOk or kDegraded
  double roll_rad = 0.0;   ///< valid only when roll_status is kOk or kDegraded
  SensorStatus pitch_status = SensorStatus::kNotAvailable;
  SensorStatus roll_status = SensorStatus::kNotAvailable;
  double latency_s = 0.0;   ///< byte 7, 0.5 ms/bit (0 when not available)
  std::uint8_t source = 0;  ///< J1939 source address
  /// Byte 6 as received (figure-of-merit / compensation bit pairs), for diagnostics. The decoders
  /// already fold the figures of merit into the statuses; encoders ignore this field.
  std::uint8_t merit_bits = 0xFF;
  double pitch_rate_rad_s = 0.0;  ///< SSI only (SPN 3322) [rad/s]; valid when status kOk/kDegraded
  SensorStatus pitch_rate_status = SensorStatus::kNotAvailable;  ///< SSI only
};

/// When the sensor measured the angles: receive time minus the latency the sensor reports [ns].
[[nodiscard]] constexpr std::int64_t measurement_time_ns(const CanFrame& f, const SlopeReading& r) noexcept {
  // latency_s is never negative (0.5 ms/bit of an unsigned byte): + 0.5 rounds, and keeps constexpr.
  return f.timestamp_ns -
         static_cast<std::int64_t>(r.latency_s * 1e9 + 0.5);  // NOLINT(bugprone-incorrect-roundings)
}

/// How one J1939 value field is coded: little-endian raw, value = raw * per_bit + offset; valid raw
/// 0..max_valid, max_valid+1..error_min-1 reserved (counts as error), error_min.. error (sent as
/// error_min), na_min.. not available (sent as na_raw).
struct ValueCoding {
  std::uint8_t bytes = 2;  ///< field width: 2 or 3 bytes
  double per_bit = 1.0;    ///< [deg/bit] or [(deg/s)/bit]
  double offset = 0.0;     ///< [deg] or [deg/s]
  std::uint32_t max_valid = 0;
  std::uint32_t error_min = 0;
  std::uint32_t na_min = 0;
  std::uint32_t na_raw = 0;
};

/// Where a slope frame puts its values: the one slope codec (decode_slope / encode_slope) reads and
/// writes SSI and SSI2 from this. Byte 6 carries 2-bit figure-of-merit pairs at the shifts given;
/// its other pairs (compensation, reserved) are ignored on decode and sent as 11. Byte 7: latency.
struct SlopeFrameLayout {
  std::uint32_t pgn = 0;
  ValueCoding coding;
  std::uint8_t pitch_byte = 0;         ///< first byte of the pitch field
  std::uint8_t roll_byte = 0;          ///< first byte of the roll field
  std::int8_t pitch_rate_byte = -1;    ///< first byte of the pitch-rate field; -1: none
  std::uint8_t pitch_merit_shift = 0;  ///< bit of byte 6 where the pitch FoM pair starts
  std::uint8_t roll_merit_shift = 0;
  std::uint8_t pitch_rate_merit_shift = 0;
};

/// SSI2 (PGN 61481, SPN 4976/4977): 24-bit LE, 1/32768 deg/bit, offset -250 deg (-250 .. +252 deg
/// valid); byte 6 pairs from bit 0: pitch compensation, pitch FoM, roll compensation, roll FoM
/// (compensation pairs are vendor-specific: ignored, sent as 11).
inline constexpr SlopeFrameLayout kSsi2Layout{.pgn = kPgnSsi2,
                                              .coding = {.bytes = 3,
                                                         .per_bit = 1.0 / 32768.0,
                                                         .offset = -250.0,
                                                         .max_valid = 0xFAFFFFu,
                                                         .error_min = 0xFE0000u,
                                                         .na_min = 0xFF0000u,
                                                         .na_raw = 0xFFFFFFu},
                                              .pitch_byte = 0,
                                              .roll_byte = 3,
                                              .pitch_rate_byte = -1,
                                              .pitch_merit_shift = 2,
                                              .roll_merit_shift = 6,
                                              .pitch_rate_merit_shift = 0};

/// SSI (PGN 61459, SPN 3318/3319/3322): 16-bit LE, 0.002 deg/bit (deg/s for the pitch rate, bytes
/// 4-5), offset -64 (-64 .. +64.51 valid); byte 6 pairs from bit 0: pitch, roll, rate FoM, then
/// compensation (ignored, sent as 11).
inline constexpr SlopeFrameLayout kSsiLayout{.pgn = kPgnSsi,
                                             .coding = {.bytes = 2,
                                                        .per_bit = 0.002,
                                                        .offset = -64.0,
                                                        .max_valid = 0xFAFFu,
                                                        .error_min = 0xFE00u,
                                                        .na_min = 0xFF00u,
                                                        .na_raw = 0xFFFFu},
                                             .pitch_byte = 0,
                                             .roll_byte = 2,
                                             .pitch_rate_byte = 4,
                                             .pitch_merit_shift = 0,
                                             .roll_merit_shift = 2,
                                             .pitch_rate_merit_shift = 4};

/// The slope codec. Value status = its range folded with its figure-of-merit pair: 01 ->
/// kDegraded, 10 -> kError, 00 and 11 (sensor does not grade) leave it. Decoders leave `out`
/// untouched unless they return kOk; they check PGN, not priority or source (out.source tells
/// which sensor); a layout without a pitch rate leaves pitch_rate_* at their defaults. Encoders
/// send out-of-range or non-finite angles as the error indicator (never clamped into a plausible
/// angle), kNotAvailable as 0xFF.., unused pairs as 11, and latency clamped to 0..125 ms (0xFF
/// when negative or non-finite).
[[nodiscard]] DecodeStatus decode_slope(const CanFrame& f, const SlopeFrameLayout& layout,
                                        SlopeReading& out) noexcept;
[[nodiscard]] CanFrame encode_slope(const SlopeReading& r, const SlopeFrameLayout& layout,
                                    std::uint8_t source, std::uint8_t priority = 3) noexcept;

/// SSI2 (PGN 61481): the slope codec on kSsi2Layout.
[[nodiscard]] inline DecodeStatus decode_ssi2(const CanFrame& f, SlopeReading& out) noexcept {
  return decode_slope(f, kSsi2Layout, out);
}
[[nodiscard]] inline CanFrame encode_ssi2(const SlopeReading& r, std::uint8_t source,
                                          std::uint8_t priority = 3) noexcept {
  return encode_slope(r, kSsi2Layout, source, priority);
}
/// SSI (PGN 61459): the slope codec on kSsiLayout.
[[nodiscard]] inline DecodeStatus decode_ssi(const CanFrame& f, SlopeReading& out) noexcept {
  return decode_slope(f, kSsiLayout, out);
}
[[nodiscard]] inline CanFrame encode_ssi(const SlopeReading& r, std::uint8_t source,
                                         std::uint8_t priority = 3) noexcept {
  return encode_slope(r, kSsiLayout, source, priority);
}

/// Angular rate of a gyro-aided inclinometer (ARI, PGN 61482), in the sensor's own axes: pitch
/// rate about its pitch axis, roll rate about its roll axis, yaw rate about its normal [rad/s].
struct AngularRate {
  double pitch_rate_rad_s = 0.0;  ///< valid only when pitch_status is kOk or kDegraded
  double roll_rate_rad_s = 0.0;   ///< valid only when roll_status is kOk or kDegraded
  double yaw_rate_rad_s = 0.0;    ///< valid only when yaw_status is kOk or kDegraded
  SensorStatus pitch_status = SensorStatus::kNotAvailable;
  SensorStatus roll_status = SensorStatus::kNotAvailable;
  SensorStatus yaw_status = SensorStatus::kNotAvailable;
  double latency_s = 0.0;          ///< byte 7, 0.5 ms/bit (0 when not available)
  std::uint8_t source = 0;         ///< J1939 source address
  std::uint8_t merit_bits = 0xFF;  ///< byte 6 as received (decoders fold it into the statuses)
};

/// When the sensor measured the rates: receive time minus its latency, as for the angles.
[[nodiscard]] constexpr std::int64_t measurement_time_ns(const CanFrame& f, const AngularRate& r) noexcept {
  return f.timestamp_ns -
         static_cast<std::int64_t>(r.latency_s * 1e9 + 0.5);  // NOLINT(bugprone-incorrect-roundings)
}

/// ARI (PGN 61482, 0xF02A): three 16-bit LE rates (bytes 0-1 pitch, 2-3 roll, 4-5 yaw), 1/128
/// (deg/s)/bit, offset -250 deg/s; valid raw 0..0xFAFF (-250 .. +251.99 deg/s), 0xFB00..0xFDFF
/// reserved (counts as error), 0xFE00.. error, 0xFF00.. not available. Byte 6: figure-of-merit
/// pairs from bit 0 (pitch, roll, yaw; bits 6-7 reserved, sent as 11), folded into the statuses as
/// for SSI2. Byte 7: measurement latency, 0.5 ms/bit. Same decoder/encoder rules as SSI2: `out`
/// untouched unless kOk; out-of-range or non-finite rates are sent as the error indicator.
[[nodiscard]] DecodeStatus decode_ari(const CanFrame& f, AngularRate& out) noexcept;
[[nodiscard]] CanFrame encode_ari(const AngularRate& r, std::uint8_t source,
                                  std::uint8_t priority = 3) noexcept;

// ---- PLC ----------------------------------------------------------------------------------
inline constexpr int kDutyMax = 1000;  ///< duty unit is 0.1 %: -1000..1000, sign = direction

struct PlcCommand {
  std::array<std::int16_t, 3> duty{};  ///< boom, stick, bucket [0.1 %]
  std::uint8_t counter = 0;            ///< alive counter, 0..15
  bool enable = false;                 ///< enable request
};

enum class PlcState : std::uint8_t { kNeutral = 0, kEnabled = 1, kWatchdogTripped = 2, kEStop = 3 };

[[nodiscard]] const char* to_string(PlcState s) noexcept;

struct PlcStatus {
  PlcState state = PlcState::kNeutral;
  bool operator_lever = false;  ///< the operator in the cab is moving a lever
  bool estop_input = false;
  bool key_on = false;
  std::int16_t boom_duty_echo = 0;   ///< [0.1 %]
  std::int16_t stick_duty_echo = 0;  ///< [0.1 %]
  std::uint8_t counter = 0;          ///< 0..255
};

/// CRC-8 SAE J1850: poly 0x1D, init 0xFF, final xor 0xFF.
[[nodiscard]] std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t n) noexcept;

/// PLC frames are priority 3, PDU2. Encoders clamp duties to +-kDutyMax and the command counter
/// to 4 bits, and compute the CRC over bytes 0-6 into byte 7.
[[nodiscard]] CanFrame encode_plc_command(const PlcCommand& c) noexcept;
/// Checks id (PGN and source kDaemonAddress), length, CRC, duty range and reserved bits 5-7 of
/// byte 6 clear (not the counter: see AliveCounter(16)).
[[nodiscard]] DecodeStatus decode_plc_command(const CanFrame& f, PlcCommand& out) noexcept;
[[nodiscard]] CanFrame encode_plc_status(const PlcStatus& s) noexcept;
/// Checks id (PGN and source kPlcAddress), length, CRC, state 0..3, reserved flag bits clear and
/// echo duty range (not the counter: see AliveCounter(256)).
[[nodiscard]] DecodeStatus decode_plc_status(const CanFrame& f, PlcStatus& out) noexcept;

/// Judges an alive counter of `modulo` values: a frame is fresh when its counter advanced by
/// 1..max_step (mod modulo) since the last one; the first frame is always accepted. A repeated
/// counter is refused; a larger jump is refused but re-synchronises, so after a gap the second
/// consecutive frame is fresh again.
class AliveCounter {
 public:
  explicit AliveCounter(std::uint16_t modulo, std::uint16_t max_step = 3) noexcept
      : modulo_(modulo), max_step_(max_step) {}
  [[nodiscard]] bool accept(std::uint16_t counter) noexcept;
  void reset() noexcept { have_last_ = false; }

 private:
  std::uint16_t modulo_;
  std::uint16_t max_step_;
  std::uint16_t last_ = 0;
  bool have_last_ = false;
};

}  // namespace exc::can
