// J1939 identifiers, slope-sensor (SSI, SSI2: one codec on their layouts), angular-rate and PLC
// frame codecs. Layouts: docs/OVERVIEW.md
// "Wire protocol" and config/excavator.dbc (keep the three in step).
#include "exc/can/j1939.hpp"

#include <cmath>
#include <numbers>

namespace exc::can {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// ARI (PGN 61482): 16 bit, 1/128 (deg/s)/bit, offset -250 deg/s. Valid raw 0..0xFAFF; the
// 0xFB00.. reserved, 0xFE00.. error and 0xFF00.. not-available ranges of any 2-byte J1939 value.
// Layout from public J1939 device code (bytes 0-5 pitch/roll/yaw rate, byte 6 FoM pairs, byte 7
// latency), see docs/SENSORS.md "Angular rate frame".
constexpr ValueCoding kAriCoding{.bytes = 2,
                                 .per_bit = 1.0 / 128.0,
                                 .offset = -250.0,
                                 .max_valid = 0xFAFFu,
                                 .error_min = 0xFE00u,
                                 .na_min = 0xFF00u,
                                 .na_raw = 0xFFFFu};

// Latency byte: 0.5 ms/bit, valid 0..0xFA.
constexpr double kLatencySPerBit = 0.0005;
constexpr std::uint8_t kLatencyMaxValid = 0xFA;

// Two-bit J1939 status fields.
constexpr std::uint8_t kBitsOk = 0b00, kBitsDegraded = 0b01, kBitsError = 0b10, kBitsNotAvailable = 0b11;

/// Status from a raw value's range (the value itself says error / n/a / reserved).
constexpr SensorStatus range_status(std::uint32_t raw, std::uint32_t max_valid, std::uint32_t error_min,
                                    std::uint32_t na_min) noexcept {
  if (raw >= na_min) return SensorStatus::kNotAvailable;
  if (raw >= error_min) return SensorStatus::kError;
  if (raw > max_valid) return SensorStatus::kError;  // reserved range: never an angle
  return SensorStatus::kOk;
}

/// Folds a figure-of-merit bit pair into the range status. A FoM of "not available" (11) only
/// means the sensor does not grade its value, so it leaves a valid value valid; "error" (10)
/// turns it into an error, "degraded" (01) into degraded.
constexpr SensorStatus with_merit(SensorStatus value, std::uint8_t fom_bits) noexcept {
  if (value != SensorStatus::kOk) return value;
  switch (fom_bits & 0b11) {
    case kBitsDegraded:
      return SensorStatus::kDegraded;
    case kBitsError:
      return SensorStatus::kError;
    default:
      return SensorStatus::kOk;
  }
}

constexpr std::uint8_t merit_bits_for(SensorStatus s) noexcept {
  switch (s) {
    case SensorStatus::kOk:
      return kBitsOk;
    case SensorStatus::kDegraded:
      return kBitsDegraded;
    case SensorStatus::kError:
      return kBitsError;
    case SensorStatus::kNotAvailable:
      break;
  }
  return kBitsNotAvailable;
}

constexpr bool usable(SensorStatus s) noexcept {
  return s == SensorStatus::kOk || s == SensorStatus::kDegraded;
}

/// Raw value for an angle (or rate) [deg or deg/s] and its status; out-of-range or non-finite
/// values are sent as the error indicator, never clamped into a plausible-looking angle.
std::uint32_t encode_value(double value, SensorStatus status, const ValueCoding& c) noexcept {
  if (status == SensorStatus::kNotAvailable) return c.na_raw;
  if (status == SensorStatus::kError || !std::isfinite(value)) return c.error_min;
  const double raw = std::round((value - c.offset) / c.per_bit);
  if (raw < 0.0 || raw > static_cast<double>(c.max_valid)) return c.error_min;
  return static_cast<std::uint32_t>(raw);
}

std::uint8_t encode_latency(double latency_s) noexcept {
  if (!std::isfinite(latency_s) || latency_s < 0.0) return 0xFF;
  const double raw = std::round(latency_s / kLatencySPerBit);
  return raw > kLatencyMaxValid ? kLatencyMaxValid : static_cast<std::uint8_t>(raw);
}

double decode_latency(std::uint8_t raw) noexcept {
  return raw <= kLatencyMaxValid ? raw * kLatencySPerBit : 0.0;
}

constexpr std::uint32_t get_u24(const std::array<std::uint8_t, 8>& d, std::size_t i) noexcept {
  return std::uint32_t{d[i]} | std::uint32_t{d[i + 1]} << 8 | std::uint32_t{d[i + 2]} << 16;
}
constexpr void put_u24(std::array<std::uint8_t, 8>& d, std::size_t i, std::uint32_t v) noexcept {
  d[i] = static_cast<std::uint8_t>(v);
  d[i + 1] = static_cast<std::uint8_t>(v >> 8);
  d[i + 2] = static_cast<std::uint8_t>(v >> 16);
}
constexpr std::uint32_t get_u16(const std::array<std::uint8_t, 8>& d, std::size_t i) noexcept {
  return std::uint32_t{d[i]} | std::uint32_t{d[i + 1]} << 8;
}
constexpr void put_u16(std::array<std::uint8_t, 8>& d, std::size_t i, std::uint32_t v) noexcept {
  d[i] = static_cast<std::uint8_t>(v);
  d[i + 1] = static_cast<std::uint8_t>(v >> 8);
}
constexpr std::int16_t get_i16(const std::array<std::uint8_t, 8>& d, std::size_t i) noexcept {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(get_u16(d, i)));
}
constexpr void put_i16(std::array<std::uint8_t, 8>& d, std::size_t i, std::int16_t v) noexcept {
  put_u16(d, i, static_cast<std::uint16_t>(v));
}

/// One value field of a frame: its status from range and FoM pair, its value [rad or rad/s] set
/// only when usable (else left as it was).
SensorStatus decode_field(const std::array<std::uint8_t, 8>& d, std::size_t byte, const ValueCoding& c,
                          std::uint8_t merit, std::uint8_t merit_shift, double& value) noexcept {
  const std::uint32_t raw = c.bytes == 3 ? get_u24(d, byte) : get_u16(d, byte);
  const SensorStatus st =
      with_merit(range_status(raw, c.max_valid, c.error_min, c.na_min), (merit >> merit_shift) & 3u);
  if (usable(st)) value = (raw * c.per_bit + c.offset) * kDegToRad;
  return st;
}

/// Writes one value field [rad or rad/s] and its FoM pair into `merit` at merit_shift.
void encode_field(std::array<std::uint8_t, 8>& d, std::size_t byte, const ValueCoding& c, double value,
                  SensorStatus status, std::uint8_t merit_shift, std::uint8_t& merit) noexcept {
  const std::uint32_t raw = encode_value(value * kRadToDeg, status, c);
  if (c.bytes == 3) {
    put_u24(d, byte, raw);
  } else {
    put_u16(d, byte, raw);
  }
  merit = static_cast<std::uint8_t>((merit & ~(3u << merit_shift)) | merit_bits_for(status) << merit_shift);
}

constexpr std::int16_t clamp_duty(std::int16_t d) noexcept {
  return d > kDutyMax ? std::int16_t{kDutyMax} : (d < -kDutyMax ? std::int16_t{-kDutyMax} : d);
}
constexpr bool duty_in_range(std::int16_t d) noexcept {
  return d >= -kDutyMax && d <= kDutyMax;
}

/// Common header check for the frames we decode: a 29-bit data frame of this PGN, 8 bytes.
DecodeStatus check_frame(const CanFrame& f, std::uint32_t pgn) noexcept {
  if (!f.extended || f.remote || f.error) return DecodeStatus::kWrongId;
  if (parse_id(f.id).pgn != pgn) return DecodeStatus::kWrongId;
  if (f.len != 8) return DecodeStatus::kWrongLength;
  return DecodeStatus::kOk;
}

CanFrame make_frame(std::uint8_t priority, std::uint32_t pgn, std::uint8_t source) noexcept {
  CanFrame f;
  f.id = compose_id(J1939Id{.priority = priority, .pgn = pgn, .destination = 0xFF, .source = source});
  f.extended = true;
  f.len = 8;
  return f;
}

}  // namespace

// ---- identifiers ----------------------------------------------------------------------------
std::uint32_t compose_id(const J1939Id& id) noexcept {
  const std::uint32_t pgn = id.pgn & 0x3FFFFu;
  const std::uint32_t pf = (pgn >> 8) & 0xFFu;
  // PDU1: the PS byte carries the destination; PDU2: it is part of the PGN.
  const std::uint32_t ps = pf < 240 ? id.destination : (pgn & 0xFFu);
  return (std::uint32_t{id.priority} & 7u) << 26 | (pgn & 0x3FF00u) << 8 | ps << 8 | id.source;
}

J1939Id parse_id(std::uint32_t id29) noexcept {
  J1939Id out;
  out.priority = static_cast<std::uint8_t>((id29 >> 26) & 7u);
  std::uint32_t pgn = (id29 >> 8) & 0x3FFFFu;
  const std::uint32_t pf = (pgn >> 8) & 0xFFu;
  if (pf < 240) {
    out.destination = static_cast<std::uint8_t>(pgn & 0xFFu);
    pgn &= ~0xFFu;
  } else {
    out.destination = 0xFF;
  }
  out.pgn = pgn;
  out.source = static_cast<std::uint8_t>(id29 & 0xFFu);
  return out;
}

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kWrongId:
      return "wrong id";
    case DecodeStatus::kWrongLength:
      return "wrong length";
    case DecodeStatus::kBadCrc:
      return "bad crc";
    case DecodeStatus::kStaleCounter:
      return "stale counter";
    case DecodeStatus::kOutOfRange:
      return "out of range";
  }
  return "unknown decode status";
}

const char* to_string(SensorStatus s) noexcept {
  switch (s) {
    case SensorStatus::kOk:
      return "ok";
    case SensorStatus::kDegraded:
      return "degraded";
    case SensorStatus::kError:
      return "error";
    case SensorStatus::kNotAvailable:
      return "not available";
  }
  return "unknown sensor status";
}

const char* to_string(PlcState s) noexcept {
  switch (s) {
    case PlcState::kNeutral:
      return "neutral";
    case PlcState::kEnabled:
      return "enabled";
    case PlcState::kWatchdogTripped:
      return "watchdog tripped";
    case PlcState::kEStop:
      return "e-stop";
  }
  return "unknown plc state";
}

// ---- inclinometers ----------------------------------------------------------------------------
DecodeStatus decode_slope(const CanFrame& f, const SlopeFrameLayout& layout, SlopeReading& out) noexcept {
  if (const DecodeStatus st = check_frame(f, layout.pgn); st != DecodeStatus::kOk) return st;
  const std::uint8_t merit = f.data[6];
  SlopeReading r;
  r.pitch_status =
      decode_field(f.data, layout.pitch_byte, layout.coding, merit, layout.pitch_merit_shift, r.pitch_rad);
  r.roll_status =
      decode_field(f.data, layout.roll_byte, layout.coding, merit, layout.roll_merit_shift, r.roll_rad);
  if (layout.pitch_rate_byte >= 0) {
    r.pitch_rate_status =
        decode_field(f.data, static_cast<std::size_t>(layout.pitch_rate_byte), layout.coding, merit,
                     layout.pitch_rate_merit_shift, r.pitch_rate_rad_s);
  }
  r.latency_s = decode_latency(f.data[7]);
  r.source = parse_id(f.id).source;
  r.merit_bits = merit;
  out = r;
  return DecodeStatus::kOk;
}

CanFrame encode_slope(const SlopeReading& r, const SlopeFrameLayout& layout, std::uint8_t source,
                      std::uint8_t priority) noexcept {
  CanFrame f = make_frame(priority, layout.pgn, source);
  std::uint8_t merit = 0xFF;  // pairs no value claims: "not available"
  encode_field(f.data, layout.pitch_byte, layout.coding, r.pitch_rad, r.pitch_status,
               layout.pitch_merit_shift, merit);
  encode_field(f.data, layout.roll_byte, layout.coding, r.roll_rad, r.roll_status, layout.roll_merit_shift,
               merit);
  if (layout.pitch_rate_byte >= 0) {
    encode_field(f.data, static_cast<std::size_t>(layout.pitch_rate_byte), layout.coding, r.pitch_rate_rad_s,
                 r.pitch_rate_status, layout.pitch_rate_merit_shift, merit);
  }
  f.data[6] = merit;
  f.data[7] = encode_latency(r.latency_s);
  return f;
}

DecodeStatus decode_ari(const CanFrame& f, AngularRate& out) noexcept {
  if (const DecodeStatus st = check_frame(f, kPgnAri); st != DecodeStatus::kOk) return st;
  const std::uint8_t merit = f.data[6];
  AngularRate r;
  // Bytes 0-5 pitch, roll, yaw rate; byte 6 their FoM pairs from bit 0.
  r.pitch_status = decode_field(f.data, 0, kAriCoding, merit, 0, r.pitch_rate_rad_s);
  r.roll_status = decode_field(f.data, 2, kAriCoding, merit, 2, r.roll_rate_rad_s);
  r.yaw_status = decode_field(f.data, 4, kAriCoding, merit, 4, r.yaw_rate_rad_s);
  r.latency_s = decode_latency(f.data[7]);
  r.source = parse_id(f.id).source;
  r.merit_bits = merit;
  out = r;
  return DecodeStatus::kOk;
}

CanFrame encode_ari(const AngularRate& r, std::uint8_t source, std::uint8_t priority) noexcept {
  CanFrame f = make_frame(priority, kPgnAri, source);
  std::uint8_t merit = 0xFF;  // bits 6-7 reserved, sent as 11
  encode_field(f.data, 0, kAriCoding, r.pitch_rate_rad_s, r.pitch_status, 0, merit);
  encode_field(f.data, 2, kAriCoding, r.roll_rate_rad_s, r.roll_status, 2, merit);
  encode_field(f.data, 4, kAriCoding, r.yaw_rate_rad_s, r.yaw_status, 4, merit);
  f.data[6] = merit;
  f.data[7] = encode_latency(r.latency_s);
  return f;
}

// ---- PLC ----------------------------------------------------------------------------------
std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t n) noexcept {
  // Bitwise MSB-first CRC: 8 frames x 7 bytes per cycle do not justify a table.
  std::uint8_t crc = 0xFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint8_t>(crc ^ data[i]);
    for (int b = 0; b < 8; ++b) {
      crc = static_cast<std::uint8_t>((crc & 0x80u) != 0 ? (crc << 1) ^ 0x1Du : crc << 1);
    }
  }
  return static_cast<std::uint8_t>(crc ^ 0xFFu);
}

CanFrame encode_plc_command(const PlcCommand& c) noexcept {
  CanFrame f = make_frame(kPriorityControl, kPgnPlcCommand, kDaemonAddress);
  for (std::size_t i = 0; i < 3; ++i) put_i16(f.data, 2 * i, clamp_duty(c.duty[i]));
  f.data[6] = static_cast<std::uint8_t>((c.counter & 0x0Fu) | (c.enable ? 0x10u : 0u));
  f.data[7] = crc8_j1850(f.data.data(), 7);
  return f;
}

DecodeStatus decode_plc_command(const CanFrame& f, PlcCommand& out) noexcept {
  if (const DecodeStatus st = check_frame(f, kPgnPlcCommand); st != DecodeStatus::kOk) return st;
  if (parse_id(f.id).source != kDaemonAddress) return DecodeStatus::kWrongId;
  if (crc8_j1850(f.data.data(), 7) != f.data[7]) return DecodeStatus::kBadCrc;
  PlcCommand c;
  for (std::size_t i = 0; i < 3; ++i) {
    c.duty[i] = get_i16(f.data, 2 * i);
    if (!duty_in_range(c.duty[i])) return DecodeStatus::kOutOfRange;
  }
  if ((f.data[6] & 0xE0u) != 0) return DecodeStatus::kOutOfRange;  // reserved bits must be 0
  c.counter = f.data[6] & 0x0Fu;
  c.enable = (f.data[6] & 0x10u) != 0;
  out = c;
  return DecodeStatus::kOk;
}

CanFrame encode_plc_status(const PlcStatus& s) noexcept {
  CanFrame f = make_frame(kPriorityControl, kPgnPlcStatus, kPlcAddress);
  f.data[0] = static_cast<std::uint8_t>(s.state);
  f.data[1] = static_cast<std::uint8_t>((s.operator_lever ? 0x01u : 0u) | (s.estop_input ? 0x02u : 0u) |
                                        (s.key_on ? 0x04u : 0u));
  put_i16(f.data, 2, clamp_duty(s.boom_duty_echo));
  put_i16(f.data, 4, clamp_duty(s.stick_duty_echo));
  f.data[6] = s.counter;
  f.data[7] = crc8_j1850(f.data.data(), 7);
  return f;
}

DecodeStatus decode_plc_status(const CanFrame& f, PlcStatus& out) noexcept {
  if (const DecodeStatus st = check_frame(f, kPgnPlcStatus); st != DecodeStatus::kOk) return st;
  if (parse_id(f.id).source != kPlcAddress) return DecodeStatus::kWrongId;
  if (crc8_j1850(f.data.data(), 7) != f.data[7]) return DecodeStatus::kBadCrc;
  if (f.data[0] > static_cast<std::uint8_t>(PlcState::kEStop)) return DecodeStatus::kOutOfRange;
  if ((f.data[1] & 0xF8u) != 0) return DecodeStatus::kOutOfRange;  // reserved flag bits must be 0
  PlcStatus s;
  s.state = static_cast<PlcState>(f.data[0]);
  s.operator_lever = (f.data[1] & 0x01u) != 0;
  s.estop_input = (f.data[1] & 0x02u) != 0;
  s.key_on = (f.data[1] & 0x04u) != 0;
  s.boom_duty_echo = get_i16(f.data, 2);
  s.stick_duty_echo = get_i16(f.data, 4);
  if (!duty_in_range(s.boom_duty_echo) || !duty_in_range(s.stick_duty_echo)) return DecodeStatus::kOutOfRange;
  s.counter = f.data[6];
  out = s;
  return DecodeStatus::kOk;
}

bool AliveCounter::accept(std::uint16_t counter) noexcept {
  if (modulo_ == 0 || counter >= modulo_) return false;
  if (have_last_) {
    const auto step = static_cast<std::uint16_t>((counter + modulo_ - last_) % modulo_);
    // 0 = repeated frame: rejected. Beyond max_step = too many lost, or an old frame replayed:
    // rejected too, but the counter re-synchronises on it, so after a gap (bus-off, unplugged
    // cable) the next consecutive frame is fresh again instead of every later one being refused.
    if (step == 0) return false;
    if (step > max_step_) {
      last_ = counter;
      return false;
    }
  }
  last_ = counter;
  have_last_ = true;
  return true;
}

}  // namespace exc::can
