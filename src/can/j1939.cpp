// J1939 identifiers, slope-sensor (SSI, SSI2) and PLC frame codecs. Layouts: docs/OVERVIEW.md
// "Wire protocol" and config/excavator.dbc (keep the three in step).
#include "exc/can/j1939.hpp"

#include <cmath>
#include <numbers>

namespace exc::can {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// SSI2 (SPN 4976/4977): 24 bit, 1/32768 deg/bit, offset -250 deg. Valid raw 0..0xFAFFFF
// (-250 .. +252 deg); 0xFB0000..0xFDFFFF reserved, 0xFExxxx error, 0xFFxxxx not available.
constexpr double kSsi2DegPerBit = 1.0 / 32768.0;
constexpr double kSsi2OffsetDeg = -250.0;
constexpr std::uint32_t kSsi2MaxValid = 0xFAFFFFu;
constexpr std::uint32_t kSsi2Error = 0xFE0000u;
constexpr std::uint32_t kSsi2NotAvailable = 0xFFFFFFu;

// SSI (SPN 3318/3319/3322): 16 bit, 0.002 deg/bit (deg/s), offset -64. Valid raw 0..0xFAFF.
constexpr double kSsiDegPerBit = 0.002;
constexpr double kSsiOffsetDeg = -64.0;
constexpr std::uint32_t kSsiMaxValid = 0xFAFFu;
constexpr std::uint32_t kSsiError = 0xFE00u;
constexpr std::uint32_t kSsiNotAvailable = 0xFFFFu;

// ARI (PGN 61482): 16 bit, 1/128 (deg/s)/bit, offset -250 deg/s. Valid raw 0..0xFAFF; the
// 0xFB00.. reserved, 0xFE00.. error and 0xFF00.. not-available ranges of any 2-byte J1939 value.
// Layout from public J1939 device code (bytes 0-5 pitch/roll/yaw rate, byte 6 FoM pairs, byte 7
// latency), see docs/SENSORS.md "Angular rate frame".
constexpr double kAriDegSPerBit = 1.0 / 128.0;
constexpr double kAriOffsetDegS = -250.0;
constexpr std::uint32_t kAriMaxValid = 0xFAFFu;
constexpr std::uint32_t kAriError = 0xFE00u;
constexpr std::uint32_t kAriNotAvailable = 0xFFFFu;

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

/// Raw value for an angle (or rate) [deg] and its status; out-of-range or non-finite values are
/// sent as the error indicator, never clamped into a plausible-looking angle.
std::uint32_t encode_value(double value_deg, SensorStatus status, double deg_per_bit, double offset_deg,
                           std::uint32_t max_valid, std::uint32_t error_raw, std::uint32_t na_raw) noexcept {
  if (status == SensorStatus::kNotAvailable) return na_raw;
  if (status == SensorStatus::kError || !std::isfinite(value_deg)) return error_raw;
  const double raw = std::round((value_deg - offset_deg) / deg_per_bit);
  if (raw < 0.0 || raw > static_cast<double>(max_valid)) return error_raw;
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
DecodeStatus decode_ssi2(const CanFrame& f, SlopeReading& out) noexcept {
  if (const DecodeStatus st = check_frame(f, kPgnSsi2); st != DecodeStatus::kOk) return st;
  const std::uint32_t pitch_raw = get_u24(f.data, 0);
  const std::uint32_t roll_raw = get_u24(f.data, 3);
  const std::uint8_t merit = f.data[6];
  SlopeReading r;
  // Byte 6 pairs from bit 0: pitch compensation, pitch FoM, roll compensation, roll FoM. The
  // compensation pairs are vendor-specific and deliberately ignored.
  r.pitch_status =
      with_merit(range_status(pitch_raw, kSsi2MaxValid, kSsi2Error, 0xFF0000u), (merit >> 2) & 3u);
  r.roll_status = with_merit(range_status(roll_raw, kSsi2MaxValid, kSsi2Error, 0xFF0000u), (merit >> 6) & 3u);
  if (usable(r.pitch_status)) r.pitch_rad = (pitch_raw * kSsi2DegPerBit + kSsi2OffsetDeg) * kDegToRad;
  if (usable(r.roll_status)) r.roll_rad = (roll_raw * kSsi2DegPerBit + kSsi2OffsetDeg) * kDegToRad;
  r.latency_s = decode_latency(f.data[7]);
  r.source = parse_id(f.id).source;
  r.merit_bits = merit;
  out = r;
  return DecodeStatus::kOk;
}

CanFrame encode_ssi2(const SlopeReading& r, std::uint8_t source, std::uint8_t priority) noexcept {
  CanFrame f = make_frame(priority, kPgnSsi2, source);
  put_u24(f.data, 0,
          encode_value(r.pitch_rad * kRadToDeg, r.pitch_status, kSsi2DegPerBit, kSsi2OffsetDeg, kSsi2MaxValid,
                       kSsi2Error, kSsi2NotAvailable));
  put_u24(f.data, 3,
          encode_value(r.roll_rad * kRadToDeg, r.roll_status, kSsi2DegPerBit, kSsi2OffsetDeg, kSsi2MaxValid,
                       kSsi2Error, kSsi2NotAvailable));
  // Compensation pairs sent as "not available" (we claim nothing about them).
  f.data[6] = static_cast<std::uint8_t>(kBitsNotAvailable | merit_bits_for(r.pitch_status) << 2 |
                                        kBitsNotAvailable << 4 | merit_bits_for(r.roll_status) << 6);
  f.data[7] = encode_latency(r.latency_s);
  return f;
}

DecodeStatus decode_ssi(const CanFrame& f, SlopeReading& out) noexcept {
  if (const DecodeStatus st = check_frame(f, kPgnSsi); st != DecodeStatus::kOk) return st;
  const std::uint32_t pitch_raw = get_u16(f.data, 0);
  const std::uint32_t roll_raw = get_u16(f.data, 2);
  const std::uint32_t rate_raw = get_u16(f.data, 4);
  const std::uint8_t merit = f.data[6];
  SlopeReading r;
  // Byte 6 pairs from bit 0: pitch FoM, roll FoM, pitch-rate FoM, compensation (ignored).
  r.pitch_status = with_merit(range_status(pitch_raw, kSsiMaxValid, kSsiError, 0xFF00u), merit & 3u);
  r.roll_status = with_merit(range_status(roll_raw, kSsiMaxValid, kSsiError, 0xFF00u), (merit >> 2) & 3u);
  r.pitch_rate_status =
      with_merit(range_status(rate_raw, kSsiMaxValid, kSsiError, 0xFF00u), (merit >> 4) & 3u);
  if (usable(r.pitch_status)) r.pitch_rad = (pitch_raw * kSsiDegPerBit + kSsiOffsetDeg) * kDegToRad;
  if (usable(r.roll_status)) r.roll_rad = (roll_raw * kSsiDegPerBit + kSsiOffsetDeg) * kDegToRad;
  if (usable(r.pitch_rate_status))
    r.pitch_rate_rad_s = (rate_raw * kSsiDegPerBit + kSsiOffsetDeg) * kDegToRad;
  r.latency_s = decode_latency(f.data[7]);
  r.source = parse_id(f.id).source;
  r.merit_bits = merit;
  out = r;
  return DecodeStatus::kOk;
}

CanFrame encode_ssi(const SlopeReading& r, std::uint8_t source, std::uint8_t priority) noexcept {
  CanFrame f = make_frame(priority, kPgnSsi, source);
  put_u16(f.data, 0,
          encode_value(r.pitch_rad * kRadToDeg, r.pitch_status, kSsiDegPerBit, kSsiOffsetDeg, kSsiMaxValid,
                       kSsiError, kSsiNotAvailable));
  put_u16(f.data, 2,
          encode_value(r.roll_rad * kRadToDeg, r.roll_status, kSsiDegPerBit, kSsiOffsetDeg, kSsiMaxValid,
                       kSsiError, kSsiNotAvailable));
  put_u16(f.data, 4,
          encode_value(r.pitch_rate_rad_s * kRadToDeg, r.pitch_rate_status, kSsiDegPerBit, kSsiOffsetDeg,
                       kSsiMaxValid, kSsiError, kSsiNotAvailable));
  f.data[6] = static_cast<std::uint8_t>(merit_bits_for(r.pitch_status) | merit_bits_for(r.roll_status) << 2 |
                                        merit_bits_for(r.pitch_rate_status) << 4 | kBitsNotAvailable << 6);
  f.data[7] = encode_latency(r.latency_s);
  return f;
}

DecodeStatus decode_ari(const CanFrame& f, AngularRate& out) noexcept {
  if (const DecodeStatus st = check_frame(f, kPgnAri); st != DecodeStatus::kOk) return st;
  const std::array<std::uint32_t, 3> raw{get_u16(f.data, 0), get_u16(f.data, 2), get_u16(f.data, 4)};
  const std::uint8_t merit = f.data[6];
  AngularRate r;
  std::array<SensorStatus, 3> st{};
  std::array<double, 3> v{};
  for (std::size_t k = 0; k < 3; ++k) {
    st[k] = with_merit(range_status(raw[k], kAriMaxValid, kAriError, 0xFF00u), (merit >> (2 * k)) & 3u);
    if (usable(st[k])) v[k] = (raw[k] * kAriDegSPerBit + kAriOffsetDegS) * kDegToRad;
  }
  r.pitch_status = st[0];
  r.roll_status = st[1];
  r.yaw_status = st[2];
  r.pitch_rate_rad_s = v[0];
  r.roll_rate_rad_s = v[1];
  r.yaw_rate_rad_s = v[2];
  r.latency_s = decode_latency(f.data[7]);
  r.source = parse_id(f.id).source;
  r.merit_bits = merit;
  out = r;
  return DecodeStatus::kOk;
}

CanFrame encode_ari(const AngularRate& r, std::uint8_t source, std::uint8_t priority) noexcept {
  CanFrame f = make_frame(priority, kPgnAri, source);
  const auto value = [](double rad_s, SensorStatus s) {
    return encode_value(rad_s * kRadToDeg, s, kAriDegSPerBit, kAriOffsetDegS, kAriMaxValid, kAriError,
                        kAriNotAvailable);
  };
  put_u16(f.data, 0, value(r.pitch_rate_rad_s, r.pitch_status));
  put_u16(f.data, 2, value(r.roll_rate_rad_s, r.roll_status));
  put_u16(f.data, 4, value(r.yaw_rate_rad_s, r.yaw_status));
  f.data[6] = static_cast<std::uint8_t>(merit_bits_for(r.pitch_status) | merit_bits_for(r.roll_status) << 2 |
                                        merit_bits_for(r.yaw_status) << 4 | kBitsNotAvailable << 6);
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
