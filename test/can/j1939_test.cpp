// J1939 identifier, slope-sensor and PLC codec tests: known vectors from the J1939 notes and the
// AUTOSAR CRC specification, round trips, and every rejection path.
#include "exc/can/j1939.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace exc::can {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

CanFrame frame_with(std::uint32_t id, std::array<std::uint8_t, 8> data) {
  CanFrame f;
  f.id = id;
  f.extended = true;
  f.len = 8;
  f.data = data;
  return f;
}

// ---- identifiers ----------------------------------------------------------------------------
TEST(J1939Id, ComposesTheSsiExampleFromTheNotes) {
  EXPECT_EQ(compose_id({.priority = 3, .pgn = kPgnSsi, .destination = 0xFF, .source = 0xE2}), 0x0CF013E2u);
  EXPECT_EQ(compose_id({.priority = 3, .pgn = kPgnSsi2, .destination = 0xFF, .source = 0xE2}), 0x0CF029E2u);
  EXPECT_EQ(ssi2_id(0xE2), 0x0CF029E2u);
  EXPECT_EQ(ssi_id(0xE5, 6), 0x18F013E5u);
  EXPECT_EQ(kPlcCommandId, 0x0CFF1027u);
  EXPECT_EQ(kPlcStatusId, 0x0CFF1121u);
}

TEST(J1939Id, ParsesPdu2WithPsInThePgn) {
  const J1939Id id = parse_id(0x0CF029E3u);
  EXPECT_EQ(id.priority, 3);
  EXPECT_EQ(id.pgn, kPgnSsi2);
  EXPECT_EQ(id.destination, 0xFF);
  EXPECT_EQ(id.source, 0xE3);
}

TEST(J1939Id, Pdu1CarriesTheDestinationInPs) {
  // PGN 0xEA00 (request), PF 0xEA < 240: PS is the destination address.
  const std::uint32_t raw = compose_id({.priority = 6, .pgn = 0xEA00, .destination = 0x21, .source = 0x27});
  EXPECT_EQ(raw, 0x18EA2127u);
  const J1939Id id = parse_id(raw);
  EXPECT_EQ(id.pgn, 0xEA00u);
  EXPECT_EQ(id.destination, 0x21);
  EXPECT_EQ(id.source, 0x27);
  // A PDU1 PGN given with a non-zero PS: the PS is replaced by the destination.
  EXPECT_EQ(compose_id({.priority = 6, .pgn = 0xEAFF, .destination = 0x05, .source = 0x27}), 0x18EA0527u);
}

TEST(J1939Id, RoundTripsEveryFieldIncludingDataPage) {
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const std::uint32_t raw = rng() & kExtendedIdMask & ~(1u << 25);  // reserved bit 25 kept 0
    const J1939Id id = parse_id(raw);
    EXPECT_EQ(compose_id(id), raw) << std::hex << raw;
  }
}

// ---- SSI2 -----------------------------------------------------------------------------------
TEST(Ssi2, KnownVectorsFromTheNotes) {
  SlopeReading r{.pitch_rad = 0.0,
                 .roll_rad = 1.0 * kDeg,
                 .pitch_status = SensorStatus::kOk,
                 .roll_status = SensorStatus::kOk,
                 .latency_s = 0.005};
  const CanFrame f = encode_ssi2(r, 0xE2);
  EXPECT_EQ(f.id, 0x0CF029E2u);
  EXPECT_TRUE(f.extended);
  ASSERT_EQ(f.len, 8);
  EXPECT_EQ(f.data[0], 0x00);  // 0 deg = 00 00 7D
  EXPECT_EQ(f.data[1], 0x00);
  EXPECT_EQ(f.data[2], 0x7D);
  EXPECT_EQ(f.data[3], 0x00);  // +1 deg = 00 80 7D
  EXPECT_EQ(f.data[4], 0x80);
  EXPECT_EQ(f.data[5], 0x7D);
  EXPECT_EQ(f.data[6], 0b00110011);  // both FoM 00 (ok), compensation 11 (n/a)
  EXPECT_EQ(f.data[7], 10);          // 5 ms at 0.5 ms/bit
}

TEST(Ssi2, DecodesKnownBytes) {
  const CanFrame f = frame_with(0x0CF029E4u, {0x00, 0x80, 0x7D, 0x00, 0x00, 0x7D, 0x00, 0x04});
  SlopeReading r;
  ASSERT_EQ(decode_ssi2(f, r), DecodeStatus::kOk);
  EXPECT_NEAR(r.pitch_rad, 1.0 * kDeg, 1e-12);
  EXPECT_NEAR(r.roll_rad, 0.0, 1e-12);
  EXPECT_EQ(r.pitch_status, SensorStatus::kOk);
  EXPECT_EQ(r.roll_status, SensorStatus::kOk);
  EXPECT_DOUBLE_EQ(r.latency_s, 0.002);
  EXPECT_EQ(r.source, 0xE4);
  EXPECT_EQ(r.merit_bits, 0x00);
}

TEST(Ssi2, RoundTripsAnglesWithinHalfAnLsb) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-180.0 * kDeg, 180.0 * kDeg);
  for (int i = 0; i < 5000; ++i) {
    SlopeReading in{.pitch_rad = angle(rng),
                    .roll_rad = angle(rng),
                    .pitch_status = SensorStatus::kOk,
                    .roll_status = SensorStatus::kDegraded,
                    .latency_s = 0.0105};
    SlopeReading out;
    ASSERT_EQ(decode_ssi2(encode_ssi2(in, 0xE3), out), DecodeStatus::kOk);
    EXPECT_NEAR(out.pitch_rad, in.pitch_rad, 0.5 / 32768.0 * kDeg + 1e-15);
    EXPECT_NEAR(out.roll_rad, in.roll_rad, 0.5 / 32768.0 * kDeg + 1e-15);
    EXPECT_EQ(out.pitch_status, SensorStatus::kOk);
    EXPECT_EQ(out.roll_status, SensorStatus::kDegraded);
    EXPECT_DOUBLE_EQ(out.latency_s, 0.0105);
  }
}

TEST(Ssi2, ErrorAndNotAvailableRangesNeverBecomeAngles) {
  struct Case {
    std::uint32_t raw;
    SensorStatus expected;
  };
  for (const Case c : {Case{0xFAFFFF, SensorStatus::kOk}, Case{0xFB0000, SensorStatus::kError},
                       Case{0xFDFFFF, SensorStatus::kError}, Case{0xFE0000, SensorStatus::kError},
                       Case{0xFEFFFF, SensorStatus::kError}, Case{0xFF0000, SensorStatus::kNotAvailable},
                       Case{0xFFFFFF, SensorStatus::kNotAvailable}}) {
    const auto b0 = static_cast<std::uint8_t>(c.raw), b1 = static_cast<std::uint8_t>(c.raw >> 8),
               b2 = static_cast<std::uint8_t>(c.raw >> 16);
    const CanFrame f = frame_with(ssi2_id(0xE2), {b0, b1, b2, b0, b1, b2, 0x00, 0xFF});
    SlopeReading r;
    r.pitch_rad = 123.0;
    ASSERT_EQ(decode_ssi2(f, r), DecodeStatus::kOk);
    EXPECT_EQ(r.pitch_status, c.expected) << std::hex << c.raw;
    EXPECT_EQ(r.roll_status, c.expected) << std::hex << c.raw;
    if (c.expected == SensorStatus::kOk) {
      EXPECT_NEAR(r.pitch_rad, 252.0 * kDeg, 1e-4);
    } else {
      EXPECT_EQ(r.pitch_rad, 0.0);  // never an angle
      EXPECT_EQ(r.roll_rad, 0.0);
    }
    EXPECT_EQ(r.latency_s, 0.0);  // 0xFF latency = not available
  }
}

TEST(Ssi2, FigureOfMeritPairsSetTheStatus) {
  // Valid 0 deg on both axes; vary pitch FoM (bits 2-3) and roll FoM (bits 6-7).
  const std::array<SensorStatus, 4> expected = {SensorStatus::kOk, SensorStatus::kDegraded,
                                                SensorStatus::kError,
                                                SensorStatus::kOk /* 11: sensor does not grade */};
  for (std::uint8_t fom = 0; fom < 4; ++fom) {
    const auto merit = static_cast<std::uint8_t>(fom << 2 | (3 - fom) << 6 | 0b00010001);
    const CanFrame f = frame_with(ssi2_id(0xE2), {0x00, 0x00, 0x7D, 0x00, 0x00, 0x7D, merit, 0});
    SlopeReading r;
    ASSERT_EQ(decode_ssi2(f, r), DecodeStatus::kOk);
    EXPECT_EQ(r.pitch_status, expected[fom]) << int(fom);
    EXPECT_EQ(r.roll_status, expected[3 - fom]) << int(fom);
    EXPECT_EQ(r.merit_bits, merit);
  }
}

TEST(Ssi2, EncodesStatusesAndBadValuesAsIndicators) {
  SlopeReading r{.pitch_rad = 0.1,
                 .roll_rad = 0.2,
                 .pitch_status = SensorStatus::kError,
                 .roll_status = SensorStatus::kNotAvailable};
  CanFrame f = encode_ssi2(r, 0xE2);
  EXPECT_EQ(f.data[2], 0xFE);
  EXPECT_EQ(f.data[5], 0xFF);
  EXPECT_EQ((f.data[6] >> 2) & 3, 0b10);
  EXPECT_EQ((f.data[6] >> 6) & 3, 0b11);
  // An angle outside -250..252 deg or NaN is an error, not a clamped angle.
  r = {.pitch_rad = 300.0 * kDeg,
       .roll_rad = std::numeric_limits<double>::quiet_NaN(),
       .pitch_status = SensorStatus::kOk,
       .roll_status = SensorStatus::kOk,
       .latency_s = -1.0};
  f = encode_ssi2(r, 0xE2);
  SlopeReading out;
  ASSERT_EQ(decode_ssi2(f, out), DecodeStatus::kOk);
  EXPECT_EQ(out.pitch_status, SensorStatus::kError);
  EXPECT_EQ(out.roll_status, SensorStatus::kError);
  EXPECT_EQ(f.data[7], 0xFF);
  r.latency_s = 1.0;  // clamped to 125 ms
  EXPECT_EQ(encode_ssi2(r, 0xE2).data[7], 0xFA);
}

TEST(Ssi2, RejectsWrongIdAndLengthWithoutTouchingTheOutput) {
  SlopeReading r;
  r.pitch_rad = 42.0;
  CanFrame f = encode_ssi2(SlopeReading{.pitch_status = SensorStatus::kOk}, 0xE2);
  CanFrame g = f;
  g.extended = false;
  EXPECT_EQ(decode_ssi2(g, r), DecodeStatus::kWrongId);
  g = f;
  g.id = ssi_id(0xE2);
  EXPECT_EQ(decode_ssi2(g, r), DecodeStatus::kWrongId);
  g = f;
  g.remote = true;
  EXPECT_EQ(decode_ssi2(g, r), DecodeStatus::kWrongId);
  g = f;
  g.len = 7;
  EXPECT_EQ(decode_ssi2(g, r), DecodeStatus::kWrongLength);
  EXPECT_EQ(r.pitch_rad, 42.0);
  // Priority is not checked (J1939 receivers match PGN and source).
  g = f;
  g.id = ssi2_id(0xE2, 6);
  EXPECT_EQ(decode_ssi2(g, r), DecodeStatus::kOk);
}

TEST(Ssi2, MeasurementTimeSubtractsTheLatency) {
  CanFrame f = encode_ssi2({.pitch_status = SensorStatus::kOk, .latency_s = 0.0125}, 0xE2);
  f.timestamp_ns = 1'000'000'000;
  SlopeReading r;
  ASSERT_EQ(decode_ssi2(f, r), DecodeStatus::kOk);
  EXPECT_EQ(measurement_time_ns(f, r), 1'000'000'000 - 12'500'000);
}

// ---- SSI ------------------------------------------------------------------------------------
TEST(Ssi, ZeroDegreesIs00_7D) {
  SlopeReading r{.pitch_rad = 0.0,
                 .roll_rad = 0.0,
                 .pitch_status = SensorStatus::kOk,
                 .roll_status = SensorStatus::kOk,
                 .pitch_rate_rad_s = 0.0,
                 .pitch_rate_status = SensorStatus::kOk};
  const CanFrame f = encode_ssi(r, 0xE2);
  EXPECT_EQ(f.id, 0x0CF013E2u);
  EXPECT_EQ(f.data[0], 0x00);
  EXPECT_EQ(f.data[1], 0x7D);
  EXPECT_EQ(f.data[2], 0x00);
  EXPECT_EQ(f.data[3], 0x7D);
  EXPECT_EQ(f.data[4], 0x00);
  EXPECT_EQ(f.data[5], 0x7D);
  EXPECT_EQ(f.data[6], 0b11000000);
}

TEST(Ssi, RoundTripsAndReportsRangeAndMerit) {
  SlopeReading in{.pitch_rad = 12.345 * kDeg,
                  .roll_rad = -33.3 * kDeg,
                  .pitch_status = SensorStatus::kOk,
                  .roll_status = SensorStatus::kDegraded,
                  .latency_s = 0.001,
                  .pitch_rate_rad_s = -5.0 * kDeg,
                  .pitch_rate_status = SensorStatus::kOk};
  SlopeReading out;
  ASSERT_EQ(decode_ssi(encode_ssi(in, 0xE5), out), DecodeStatus::kOk);
  EXPECT_NEAR(out.pitch_rad, in.pitch_rad, 0.001 * kDeg + 1e-12);                // half an LSB
  EXPECT_NEAR(out.roll_rad, in.roll_rad, 0.001 * kDeg + 1e-12);                  // half an LSB
  EXPECT_NEAR(out.pitch_rate_rad_s, in.pitch_rate_rad_s, 0.001 * kDeg + 1e-12);  // half an LSB
  EXPECT_EQ(out.roll_status, SensorStatus::kDegraded);
  EXPECT_EQ(out.source, 0xE5);
  // +-64 deg is the SSI range: 70 deg goes out as an error.
  in.pitch_rad = 70.0 * kDeg;
  ASSERT_EQ(decode_ssi(encode_ssi(in, 0xE5), out), DecodeStatus::kOk);
  EXPECT_EQ(out.pitch_status, SensorStatus::kError);
  EXPECT_EQ(out.pitch_rad, 0.0);
  // Raw 0xFB00 (reserved), 0xFE12 (error), 0xFF00 (n/a).
  const CanFrame f = frame_with(ssi_id(0xE2), {0x00, 0xFB, 0x12, 0xFE, 0x00, 0xFF, 0x00, 0x00});
  ASSERT_EQ(decode_ssi(f, out), DecodeStatus::kOk);
  EXPECT_EQ(out.pitch_status, SensorStatus::kError);
  EXPECT_EQ(out.roll_status, SensorStatus::kError);
  EXPECT_EQ(out.pitch_rate_status, SensorStatus::kNotAvailable);
  EXPECT_EQ(decode_ssi(encode_ssi2(in, 0xE2), out), DecodeStatus::kWrongId);
}

// ---- angular rate (ARI, PGN 61482) ----------------------------------------------------------
// ---- the slope codec on a layout ------------------------------------------------------------
// SSI and SSI2 are one codec on two layouts; a third layout (SSI's coding, fields moved, no pitch
// rate) shows the codec reads everything from the layout and writes the pairs no value claims as 11.
TEST(SlopeCodec, ReadsAndWritesWhatTheLayoutSays) {
  constexpr SlopeFrameLayout kMoved{.pgn = kPgnSsi,
                                    .coding = kSsiLayout.coding,
                                    .pitch_byte = 2,
                                    .roll_byte = 4,
                                    .pitch_rate_byte = -1,
                                    .pitch_merit_shift = 4,
                                    .roll_merit_shift = 0,
                                    .pitch_rate_merit_shift = 0};
  SlopeReading in;
  in.pitch_rad = 10.0 * kDeg;
  in.roll_rad = -5.0 * kDeg;
  in.pitch_status = SensorStatus::kDegraded;
  in.roll_status = SensorStatus::kOk;
  in.pitch_rate_rad_s = 1.0;  // not in this layout: not sent
  in.pitch_rate_status = SensorStatus::kOk;
  in.latency_s = 0.004;
  const CanFrame f = encode_slope(in, kMoved, 0xE4);
  // 10 deg = (10 + 64) / 0.002 = 37000 = 0x9088 at bytes 2-3; -5 deg = 29500 = 0x733C at 4-5.
  EXPECT_EQ(f.data[2], 0x88);
  EXPECT_EQ(f.data[3], 0x90);
  EXPECT_EQ(f.data[4], 0x3C);
  EXPECT_EQ(f.data[5], 0x73);
  // Pairs from bit 0: roll ok (00), unused (11), pitch degraded (01), unused (11).
  EXPECT_EQ(f.data[6], 0b11'01'11'00);
  EXPECT_EQ(f.data[7], 8);  // 4 ms at 0.5 ms/bit
  SlopeReading out;
  ASSERT_EQ(decode_slope(f, kMoved, out), DecodeStatus::kOk);
  EXPECT_NEAR(out.pitch_rad, in.pitch_rad, 0.001 * kDeg);
  EXPECT_NEAR(out.roll_rad, in.roll_rad, 0.001 * kDeg);
  EXPECT_EQ(out.pitch_status, SensorStatus::kDegraded);
  EXPECT_EQ(out.roll_status, SensorStatus::kOk);
  EXPECT_EQ(out.pitch_rate_status, SensorStatus::kNotAvailable);  // the layout has none
  EXPECT_EQ(out.pitch_rate_rad_s, 0.0);
  // The named codecs are this codec on their layouts, byte for byte.
  EXPECT_EQ(encode_ssi(in, 0xE4).data, encode_slope(in, kSsiLayout, 0xE4).data);
  EXPECT_EQ(encode_ssi2(in, 0xE4).data, encode_slope(in, kSsi2Layout, 0xE4).data);
}

TEST(Ari, IdentifierIsPdu2WithThePgnInPs) {
  EXPECT_EQ(kPgnAri, 0xF02Au);
  EXPECT_EQ(ari_id(0xE2), 0x0CF02AE2u);
  EXPECT_EQ(compose_id({.priority = 3, .pgn = kPgnAri, .destination = 0xFF, .source = 0xE2}), ari_id(0xE2));
  EXPECT_EQ(parse_id(ari_id(0xE5, 6)).pgn, kPgnAri);
}

TEST(Ari, KnownVectors) {
  // 0 deg/s = raw 250 * 128 = 0x7D00; +1 deg/s = 0x7D80; -10 deg/s = 240 * 128 = 0x7800.
  const AngularRate in{.pitch_rate_rad_s = 1.0 * kDeg,
                       .roll_rate_rad_s = 0.0,
                       .yaw_rate_rad_s = -10.0 * kDeg,
                       .pitch_status = SensorStatus::kOk,
                       .roll_status = SensorStatus::kDegraded,
                       .yaw_status = SensorStatus::kOk,
                       .latency_s = 0.008};
  const CanFrame f = encode_ari(in, 0xE3);
  EXPECT_EQ(f.id, 0x0CF02AE3u);
  EXPECT_TRUE(f.extended);
  ASSERT_EQ(f.len, 8);
  const std::array<std::uint8_t, 8> want{0x80, 0x7D, 0x00, 0x7D, 0x00, 0x78, 0b11000100, 16};
  EXPECT_EQ(f.data, want);
  const CanFrame g = frame_with(0x0CF02AE4u, {0x00, 0x7D, 0x80, 0x7D, 0x00, 0x78, 0xFF, 0x04});
  AngularRate r;
  ASSERT_EQ(decode_ari(g, r), DecodeStatus::kOk);
  EXPECT_NEAR(r.pitch_rate_rad_s, 0.0, 1e-12);
  EXPECT_NEAR(r.roll_rate_rad_s, 1.0 * kDeg, 1e-12);
  EXPECT_NEAR(r.yaw_rate_rad_s, -10.0 * kDeg, 1e-12);
  EXPECT_EQ(r.pitch_status, SensorStatus::kOk);  // FoM 11: the sensor does not grade
  EXPECT_EQ(r.yaw_status, SensorStatus::kOk);
  EXPECT_DOUBLE_EQ(r.latency_s, 0.002);
  EXPECT_EQ(r.source, 0xE4);
  EXPECT_EQ(r.merit_bits, 0xFF);
}

TEST(Ari, RoundTripsRatesWithinHalfAnLsb) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> rate(-250.0 * kDeg, 251.9 * kDeg);
  constexpr double kHalfLsb = 0.5 / 128.0 * kDeg + 1e-15;
  for (int i = 0; i < 5000; ++i) {
    const AngularRate in{.pitch_rate_rad_s = rate(rng),
                         .roll_rate_rad_s = rate(rng),
                         .yaw_rate_rad_s = rate(rng),
                         .pitch_status = SensorStatus::kOk,
                         .roll_status = SensorStatus::kOk,
                         .yaw_status = SensorStatus::kDegraded,
                         .latency_s = 0.0035};
    AngularRate out;
    ASSERT_EQ(decode_ari(encode_ari(in, 0xE2), out), DecodeStatus::kOk);
    EXPECT_NEAR(out.pitch_rate_rad_s, in.pitch_rate_rad_s, kHalfLsb);
    EXPECT_NEAR(out.roll_rate_rad_s, in.roll_rate_rad_s, kHalfLsb);
    EXPECT_NEAR(out.yaw_rate_rad_s, in.yaw_rate_rad_s, kHalfLsb);
    EXPECT_EQ(out.yaw_status, SensorStatus::kDegraded);
    EXPECT_DOUBLE_EQ(out.latency_s, 0.0035);
  }
}

TEST(Ari, ErrorReservedAndNotAvailableRangesNeverBecomeRates) {
  struct Case {
    std::uint16_t raw;
    SensorStatus expected;
  };
  for (const Case c :
       {Case{0x0000, SensorStatus::kOk}, Case{0xFAFF, SensorStatus::kOk}, Case{0xFB00, SensorStatus::kError},
        Case{0xFDFF, SensorStatus::kError}, Case{0xFE00, SensorStatus::kError},
        Case{0xFEFF, SensorStatus::kError}, Case{0xFF00, SensorStatus::kNotAvailable},
        Case{0xFFFF, SensorStatus::kNotAvailable}}) {
    const auto lo = static_cast<std::uint8_t>(c.raw), hi = static_cast<std::uint8_t>(c.raw >> 8);
    const CanFrame f = frame_with(ari_id(0xE2), {lo, hi, lo, hi, lo, hi, 0xC0, 0xFB});
    AngularRate r;
    r.pitch_rate_rad_s = 123.0;
    ASSERT_EQ(decode_ari(f, r), DecodeStatus::kOk);
    EXPECT_EQ(r.pitch_status, c.expected) << std::hex << c.raw;
    EXPECT_EQ(r.roll_status, c.expected) << std::hex << c.raw;
    EXPECT_EQ(r.yaw_status, c.expected) << std::hex << c.raw;
    if (c.expected == SensorStatus::kOk) {
      EXPECT_NEAR(r.pitch_rate_rad_s, (c.raw / 128.0 - 250.0) * kDeg, 1e-12);
    } else {
      EXPECT_EQ(r.pitch_rate_rad_s, 0.0);  // never a rate
      EXPECT_EQ(r.roll_rate_rad_s, 0.0);
      EXPECT_EQ(r.yaw_rate_rad_s, 0.0);
    }
    EXPECT_EQ(r.latency_s, 0.0);  // 0xFB: outside the latency's valid range
  }
}

TEST(Ari, FigureOfMeritPairsSetTheStatus) {
  const std::array<SensorStatus, 4> expected = {SensorStatus::kOk, SensorStatus::kDegraded,
                                                SensorStatus::kError, SensorStatus::kOk};
  for (std::uint8_t fom = 0; fom < 4; ++fom) {
    const auto merit = static_cast<std::uint8_t>(fom | (3 - fom) << 2 | fom << 4 | 0xC0);
    const CanFrame f = frame_with(ari_id(0xE2), {0x00, 0x7D, 0x00, 0x7D, 0x00, 0x7D, merit, 0});
    AngularRate r;
    ASSERT_EQ(decode_ari(f, r), DecodeStatus::kOk);
    EXPECT_EQ(r.pitch_status, expected[fom]) << int(fom);
    EXPECT_EQ(r.roll_status, expected[3 - fom]) << int(fom);
    EXPECT_EQ(r.yaw_status, expected[fom]) << int(fom);
  }
}

TEST(Ari, EncodesStatusesAndBadValuesAsIndicators) {
  AngularRate r{.pitch_rate_rad_s = 0.1,
                .roll_rate_rad_s = 300.0 * kDeg,  // beyond +251.99 deg/s: an error, not clamped
                .yaw_rate_rad_s = std::numeric_limits<double>::infinity(),
                .pitch_status = SensorStatus::kNotAvailable,
                .roll_status = SensorStatus::kOk,
                .yaw_status = SensorStatus::kOk,
                .latency_s = std::numeric_limits<double>::quiet_NaN()};
  const CanFrame f = encode_ari(r, 0xE2);
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_EQ(f.data[1], 0xFF);
  EXPECT_EQ(f.data[3], 0xFE);
  EXPECT_EQ(f.data[5], 0xFE);
  EXPECT_EQ(f.data[6] & 3, 0b11);
  EXPECT_EQ(f.data[6] >> 6, 0b11);  // reserved pair
  EXPECT_EQ(f.data[7], 0xFF);
  AngularRate out;
  ASSERT_EQ(decode_ari(f, out), DecodeStatus::kOk);
  EXPECT_EQ(out.pitch_status, SensorStatus::kNotAvailable);
  EXPECT_EQ(out.roll_status, SensorStatus::kError);
  EXPECT_EQ(out.yaw_status, SensorStatus::kError);
  r.pitch_rate_rad_s = -250.01 * kDeg;  // just below the range
  r.pitch_status = SensorStatus::kOk;
  EXPECT_EQ(encode_ari(r, 0xE2).data[1], 0xFE);
}

TEST(Ari, RejectsWrongIdAndLengthWithoutTouchingTheOutput) {
  AngularRate r;
  r.pitch_rate_rad_s = 42.0;
  const CanFrame f = encode_ari(AngularRate{.pitch_status = SensorStatus::kOk}, 0xE2);
  CanFrame g = f;
  g.id = ssi2_id(0xE2);  // the neighbouring PGN
  EXPECT_EQ(decode_ari(g, r), DecodeStatus::kWrongId);
  g = f;
  g.extended = false;
  EXPECT_EQ(decode_ari(g, r), DecodeStatus::kWrongId);
  g = f;
  g.len = 6;
  EXPECT_EQ(decode_ari(g, r), DecodeStatus::kWrongLength);
  EXPECT_EQ(r.pitch_rate_rad_s, 42.0);
  SlopeReading s;  // and the slope decoders do not take it for theirs
  EXPECT_EQ(decode_ssi2(f, s), DecodeStatus::kWrongId);
  EXPECT_EQ(decode_ssi(f, s), DecodeStatus::kWrongId);
}

// ---- CRC and PLC ----------------------------------------------------------------------------
TEST(Crc8J1850, MatchesPublishedCheckValues) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8_j1850(check, sizeof check), 0x4B);
  // AUTOSAR "Specification of CRC Routines", SAE J1850 table.
  const std::uint8_t a[] = {0x00, 0x00, 0x00, 0x00};
  const std::uint8_t b[] = {0xF2, 0x01, 0x83};
  const std::uint8_t c[] = {0x0F, 0xAA, 0x00, 0x55};
  const std::uint8_t d[] = {0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF};
  const std::uint8_t e[] = {0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(crc8_j1850(a, sizeof a), 0x59);
  EXPECT_EQ(crc8_j1850(b, sizeof b), 0x37);
  EXPECT_EQ(crc8_j1850(c, sizeof c), 0x79);
  EXPECT_EQ(crc8_j1850(d, sizeof d), 0xCB);
  EXPECT_EQ(crc8_j1850(e, sizeof e), 0x74);
}

TEST(PlcCommand, LayoutMatchesTheDesign) {
  const PlcCommand c{.duty = {1000, -1000, 1}, .counter = 0x0A, .enable = true};
  const CanFrame f = encode_plc_command(c);
  EXPECT_EQ(f.id, 0x0CFF1027u);
  EXPECT_TRUE(f.extended);
  const std::array<std::uint8_t, 8> expected_head = {0xE8, 0x03, 0x18, 0xFC, 0x01, 0x00, 0x1A, 0};
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(f.data[i], expected_head[i]) << i;
  EXPECT_EQ(f.data[7], crc8_j1850(f.data.data(), 7));
}

TEST(PlcCommand, RoundTripsAndClampsOnEncode) {
  for (int counter = 0; counter < 20; ++counter) {
    const PlcCommand c{.duty = {static_cast<std::int16_t>(counter * 37 - 300), -7, 999},
                       .counter = static_cast<std::uint8_t>(counter),
                       .enable = counter % 2 == 0};
    PlcCommand out;
    ASSERT_EQ(decode_plc_command(encode_plc_command(c), out), DecodeStatus::kOk);
    EXPECT_EQ(out.duty, c.duty);
    EXPECT_EQ(out.counter, counter & 0x0F);
    EXPECT_EQ(out.enable, c.enable);
  }
  PlcCommand out;
  ASSERT_EQ(decode_plc_command(encode_plc_command({.duty = {2000, -32768, 0}}), out), DecodeStatus::kOk);
  EXPECT_EQ(out.duty[0], 1000);
  EXPECT_EQ(out.duty[1], -1000);
}

TEST(PlcCommand, RejectsBadCrcLengthIdRangeAndReservedBits) {
  const CanFrame good = encode_plc_command({.duty = {100, 200, 300}, .counter = 3, .enable = true});
  PlcCommand out;
  out.duty = {5, 5, 5};
  for (std::size_t byte = 0; byte < 8; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {  // every single-bit flip is caught by the CRC
      CanFrame f = good;
      f.data[byte] = static_cast<std::uint8_t>(f.data[byte] ^ (1u << bit));
      EXPECT_EQ(decode_plc_command(f, out), DecodeStatus::kBadCrc) << byte << ":" << bit;
    }
  }
  CanFrame f = good;
  f.len = 6;
  EXPECT_EQ(decode_plc_command(f, out), DecodeStatus::kWrongLength);
  f = good;
  f.id = compose_id({.priority = 3, .pgn = kPgnPlcCommand, .source = 0x30});  // masquerading source
  EXPECT_EQ(decode_plc_command(f, out), DecodeStatus::kWrongId);
  f = good;
  f.id = kPlcStatusId;
  EXPECT_EQ(decode_plc_command(f, out), DecodeStatus::kWrongId);
  f = good;
  f.data[0] = 0xE9;  // 1001 = 100.1 %
  f.data[1] = 0x03;
  f.data[7] = crc8_j1850(f.data.data(), 7);
  EXPECT_EQ(decode_plc_command(f, out), DecodeStatus::kOutOfRange);
  f = good;
  f.data[6] |= 0x20;
  f.data[7] = crc8_j1850(f.data.data(), 7);
  EXPECT_EQ(decode_plc_command(f, out), DecodeStatus::kOutOfRange);
  EXPECT_EQ(out.duty[0], 5);  // untouched by every failed decode
}

TEST(PlcStatus, RoundTripsAndChecksFields) {
  const PlcStatus s{.state = PlcState::kWatchdogTripped,
                    .operator_lever = true,
                    .estop_input = false,
                    .key_on = true,
                    .boom_duty_echo = -250,
                    .stick_duty_echo = 750,
                    .counter = 200};
  const CanFrame f = encode_plc_status(s);
  EXPECT_EQ(f.id, 0x0CFF1121u);
  EXPECT_EQ(f.data[0], 2);
  EXPECT_EQ(f.data[1], 0x05);
  EXPECT_EQ(f.data[6], 200);
  PlcStatus out;
  ASSERT_EQ(decode_plc_status(f, out), DecodeStatus::kOk);
  EXPECT_EQ(out.state, PlcState::kWatchdogTripped);
  EXPECT_TRUE(out.operator_lever);
  EXPECT_FALSE(out.estop_input);
  EXPECT_TRUE(out.key_on);
  EXPECT_EQ(out.boom_duty_echo, -250);
  EXPECT_EQ(out.stick_duty_echo, 750);
  EXPECT_EQ(out.counter, 200);

  CanFrame g = f;
  g.data[0] = 4;
  g.data[7] = crc8_j1850(g.data.data(), 7);
  EXPECT_EQ(decode_plc_status(g, out), DecodeStatus::kOutOfRange);
  g = f;
  g.data[1] = 0x08;
  g.data[7] = crc8_j1850(g.data.data(), 7);
  EXPECT_EQ(decode_plc_status(g, out), DecodeStatus::kOutOfRange);
  g = f;
  g.data[5] = 0x7F;  // stick echo 0x7FEE
  g.data[7] = crc8_j1850(g.data.data(), 7);
  EXPECT_EQ(decode_plc_status(g, out), DecodeStatus::kOutOfRange);
  g = f;
  g.data[7] ^= 0x01;
  EXPECT_EQ(decode_plc_status(g, out), DecodeStatus::kBadCrc);
  EXPECT_EQ(decode_plc_status(encode_plc_command({}), out), DecodeStatus::kWrongId);
}

TEST(AliveCounter, AcceptsAdvancesRejectsRepeatsAndJumps) {
  AliveCounter ac(16, 3);
  EXPECT_TRUE(ac.accept(14));   // first frame
  EXPECT_FALSE(ac.accept(14));  // repeated
  EXPECT_TRUE(ac.accept(15));
  EXPECT_TRUE(ac.accept(1));    // wraps, step 2
  EXPECT_TRUE(ac.accept(4));    // step 3 = max_step
  EXPECT_FALSE(ac.accept(16));  // outside the modulo
  ac.reset();
  EXPECT_TRUE(ac.accept(9));
  AliveCounter status(256, 1);
  EXPECT_TRUE(status.accept(255));
  EXPECT_TRUE(status.accept(0));
  EXPECT_FALSE(status.accept(2));
}

TEST(AliveCounter, AGapIsRefusedOnceThenTheCounterResynchronises) {
  AliveCounter ac(16, 3);
  EXPECT_TRUE(ac.accept(1));
  EXPECT_FALSE(ac.accept(9));   // 8 frames lost (bus-off): not fresh
  EXPECT_TRUE(ac.accept(10));   // consecutive again: fresh
  EXPECT_FALSE(ac.accept(10));  // and a repeat is still a repeat
  EXPECT_FALSE(ac.accept(9));   // an old frame (step 15) is refused
  EXPECT_TRUE(ac.accept(10));   // ... and only a consecutive one brings it back
}

TEST(ToString, NamesEveryValue) {
  EXPECT_STREQ(to_string(DecodeStatus::kBadCrc), "bad crc");
  EXPECT_STREQ(to_string(DecodeStatus::kStaleCounter), "stale counter");
  EXPECT_STREQ(to_string(SensorStatus::kNotAvailable), "not available");
  EXPECT_STREQ(to_string(PlcState::kEStop), "e-stop");
  EXPECT_STREQ(to_string(static_cast<DecodeStatus>(99)), "unknown decode status");
}

}  // namespace
}  // namespace exc::can
