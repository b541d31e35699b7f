// candump -l line parser / formatter, the replay bus and the writer.
#include "exc/can/candump.hpp"

#include <linux/can/error.h>
#include <time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <string>

#include "exc/can/j1939.hpp"

namespace exc::can {
namespace {

std::string temp_path(const std::string& name) {
  return std::string(EXC_BINARY_DIR) + "/test/can/" + name + "." + std::to_string(getpid());
}

std::string format(const CanFrame& f, std::int64_t t, std::string_view iface = "can0") {
  std::array<char, kCandumpMaxLine> buf{};
  const std::size_t n = format_candump_line(f, t, iface, buf);
  return std::string(buf.data(), n);
}

TEST(CandumpLine, FormatsLikeCandump) {
  const CanFrame f = encode_ssi2(
      {.pitch_status = SensorStatus::kOk, .roll_status = SensorStatus::kOk, .latency_s = 0.0}, 0xE2);
  EXPECT_EQ(format(f, 1'700'000'000'123'456'789LL), "(1700000000.123456) can0 0CF029E2#00007D00007D3300");
  CanFrame s;
  s.id = 0x7B;
  s.len = 2;
  s.data[0] = 0xAB;
  EXPECT_EQ(format(s, 5'000'001'000LL, "vcan1"), "(5.000001) vcan1 07B#AB00");
  CanFrame r;
  r.id = 0x123;
  r.remote = true;
  EXPECT_EQ(format(r, 0), "(0.000000) can0 123#R");
  r.len = 3;
  EXPECT_EQ(format(r, -5), "(0.000000) can0 123#R3");
  CanFrame e;
  e.error = true;
  e.id = CAN_ERR_BUSOFF;
  e.len = 8;
  EXPECT_EQ(format(e, 0), "(0.000000) can0 20000040#0000000000000000");
  CanFrame empty;
  empty.id = 0x1;
  empty.extended = true;
  EXPECT_EQ(format(empty, 0), "(0.000000) can0 00000001#");
  std::array<char, 10> tiny{};
  EXPECT_EQ(format_candump_line(f, 0, "can0", tiny), 0u);
  EXPECT_EQ(format_candump_line(f, 0, "", std::span<char>(tiny)), 0u);
}

TEST(CandumpLine, ParsesWhatItFormats) {
  for (std::uint8_t len = 0; len <= 8; ++len) {
    CanFrame f;
    f.id = 0x18FEF100u + len;
    f.extended = true;
    f.len = len;
    for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(0x11 * i + 3);
    const std::string line = format(f, 1'600'000'000'000'001'000LL + len);
    CandumpRecord rec;
    const CandumpParse p = parse_candump_line(line + "\n", rec);
    ASSERT_EQ(p.kind, CandumpLineKind::kFrame) << line << ": " << (p.error ? p.error : "");
    EXPECT_EQ(rec.frame.id, f.id);
    EXPECT_TRUE(rec.frame.extended);
    EXPECT_EQ(rec.frame.len, len);
    EXPECT_EQ(rec.frame.data, f.data);
    EXPECT_EQ(rec.frame.timestamp_ns, 1'600'000'000'000'001'000LL);  // microseconds kept
    EXPECT_STREQ(rec.iface.data(), "can0");
  }
}

TEST(CandumpLine, AcceptsPythonCanAndCanUtilsVariants) {
  CandumpRecord rec;
  ASSERT_EQ(parse_candump_line("(1.5) vcan0 123#R5 T", rec).kind, CandumpLineKind::kFrame);
  EXPECT_TRUE(rec.frame.remote);
  EXPECT_EQ(rec.frame.len, 5);
  EXPECT_EQ(rec.frame.timestamp_ns, 1'500'000'000);
  ASSERT_EQ(parse_candump_line("(0.000001) can0 0cff1121#aabb R\r\n", rec).kind, CandumpLineKind::kFrame);
  EXPECT_EQ(rec.frame.id, 0x0CFF1121u);
  EXPECT_EQ(rec.frame.data[1], 0xBB);
  ASSERT_EQ(parse_candump_line("(0.0) can0 20000004#0010000000000000", rec).kind, CandumpLineKind::kFrame);
  EXPECT_TRUE(rec.frame.error);
  EXPECT_EQ(rec.frame.id, CAN_ERR_CRTL);
  EXPECT_EQ(parse_candump_line("", rec).kind, CandumpLineKind::kSkipped);
  EXPECT_EQ(parse_candump_line("# a comment", rec).kind, CandumpLineKind::kSkipped);
  EXPECT_EQ(parse_candump_line("   ", rec).kind, CandumpLineKind::kSkipped);
}

TEST(CandumpLine, MalformedLinesSayWhatAndWhere) {
  struct Case {
    const char* line;
    const char* error_part;
    std::size_t column;
  };
  const Case cases[] = {
      {"(abc) can0 123#00", "seconds", 1},
      {"(1) can0 123#00", "'.'", 2},
      {"(1.) can0 123#00", "fraction", 3},
      {"(1.0 can0 123#00", "')'", 4},
      {"(1.0)can0 123#00", "space", 5},
      {"(1.0) can0", "frame", 10},
      {"(1.0) can0 12G#00", "hex digit in the identifier", 13},
      {"(1.0) can0 1234#00", "3 (standard) or 8", 11},
      {"(1.0) can0 800#00", "above 0x7FF", 11},
      {"(1.0) can0 123#0", "odd number", 15},
      {"(1.0) can0 123#0Z", "hex digit in the data", 16},
      {"(1.0) can0 123#000102030405060708", "more than 8", 31},
      {"(1.0) can0 123##1AABB", "CAN FD", 15},
      {"(1.0) can0 123#R9", "one digit", 16},
      {"(1.0) can0 123#00 extra", "after the frame", 18},
      {"(1.0) can0 123", "'#'", 14},
      {"(1.0) a_very_long_iface_name 123#00", "15 characters", 6},
      {"(1.0) ca\x01n0 123#00", "printable", 8},
      {"(99999999999.0) can0 123#00", "too long", 11},
      {"(9999999999.0) can0 123#00", "out of range", 11},
  };
  for (const Case& c : cases) {
    CandumpRecord rec;
    rec.frame.id = 0x55;
    const CandumpParse p = parse_candump_line(c.line, rec);
    ASSERT_EQ(p.kind, CandumpLineKind::kMalformed) << c.line;
    EXPECT_NE(std::string(p.error).find(c.error_part), std::string::npos) << c.line << " -> " << p.error;
    EXPECT_EQ(p.column, c.column) << c.line << " -> " << p.error;
    EXPECT_EQ(rec.frame.id, 0x55u) << "output touched for " << c.line;
  }
}

TEST(ReplayBus, ReplaysSkipsMalformedLinesWithLineNumbersAndFilters) {
  const std::string path = temp_path("replay.log");
  {
    std::ofstream out(path);
    out << "(100.000000) can0 0CF029E2#00007D00007D3300\n"
        << "garbage line ignored like canplayer does\n"
        << "(100.010000) can0 0CF029E3#00007D00007D3300\n"
        << "(100.020000) can0 0CF029E2#00007D\n"  // 3 bytes: the decoder's business, not the log's
        << "(100.030000) can0 0CF029XX#00\n"      // malformed, line 4
        << "(100.040000) can0 20000040#0000000000000000\n"
        << "(100.050000) can0 0CF029E2#00807D00007D3300\n";
  }
  const std::array<std::uint32_t, 1> ids{ssi2_id(0xE2)};
  ReplayBus bus(path, ids, /*paced=*/false);
  ASSERT_EQ(bus.diagnostics().size(), 1u);
  EXPECT_EQ(bus.diagnostics()[0], path + ":5: bad hex digit in the identifier (column 25)");
  EXPECT_EQ(bus.stats().rx_errors, 1u);
  EXPECT_EQ(bus.frame_count(), 4u);  // E3 filtered out
  CanFrame f;
  ASSERT_EQ(bus.receive(f, 0), IoStatus::kOk);
  EXPECT_EQ(f.timestamp_ns, 100'000'000'000LL);  // unpaced keeps the log's clock
  ASSERT_EQ(bus.receive(f, 0), IoStatus::kOk);
  EXPECT_EQ(f.len, 3);
  ASSERT_EQ(bus.receive(f, 0), IoStatus::kOk);
  EXPECT_TRUE(f.error);
  EXPECT_EQ(bus.state(), BusState::kBusOff);
  ASSERT_EQ(bus.receive(f, 0), IoStatus::kOk);
  SlopeReading r;
  ASSERT_EQ(decode_ssi2(f, r), DecodeStatus::kOk);
  EXPECT_NEAR(r.pitch_rad, 0.0174533, 1e-6);
  EXPECT_EQ(bus.receive(f, 0), IoStatus::kClosed);
  EXPECT_EQ(bus.send(f), IoStatus::kOk);
  EXPECT_EQ(bus.stats().rx_frames, 3u);
  EXPECT_EQ(bus.stats().error_frames, 1u);
  std::remove(path.c_str());
}

TEST(ReplayBus, PacedReplayFollowsTheLogTiming) {
  const std::string path = temp_path("paced.log");
  {
    std::ofstream out(path);
    out << "(50.000000) can0 100#01\n(50.030000) can0 100#02\n";
  }
  ReplayBus bus(path, {}, /*paced=*/true);
  CanFrame a, b;
  ASSERT_EQ(bus.receive(a, 0), IoStatus::kOk);
  EXPECT_EQ(bus.receive(b, 0), IoStatus::kTimeout);  // not due for 30 ms
  ASSERT_EQ(bus.receive(b, 200'000'000), IoStatus::kOk);
  EXPECT_EQ(b.timestamp_ns - a.timestamp_ns, 30'000'000);
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  EXPECT_LE(b.timestamp_ns, now.tv_sec * 1'000'000'000LL + now.tv_nsec);  // monotonic time base
  EXPECT_EQ(bus.receive(b, 0), IoStatus::kClosed);
  std::remove(path.c_str());
}

TEST(ReplayBus, MissingFileNamesTheFile) {
  try {
    (void)open_bus("replay:/nonexistent/x.log");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.log"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

TEST(CandumpWriter, WritesALogTheReplayBusReadsBack) {
  const std::string path = temp_path("written.log");
  {
    CandumpWriter w(path, "can0");
    for (std::uint8_t i = 0; i < 16; ++i) {
      EXPECT_TRUE(w.write(encode_plc_command({.duty = {i, -1, 2}, .counter = i}), 1'000'000'000LL * i));
    }
    CanFrame bad;
    bad.len = 9;
    EXPECT_FALSE(w.write(bad, 0));
    EXPECT_TRUE(w.flush());
  }
  ReplayBus bus(path, {}, false);
  EXPECT_TRUE(bus.diagnostics().empty());
  ASSERT_EQ(bus.frame_count(), 16u);
  CanFrame f;
  for (int i = 0; i < 16; ++i) {
    ASSERT_EQ(bus.receive(f, 0), IoStatus::kOk);
    PlcCommand c;
    ASSERT_EQ(decode_plc_command(f, c), DecodeStatus::kOk);
    EXPECT_EQ(c.duty[0], i);
    EXPECT_EQ(f.timestamp_ns, 1'000'000'000LL * i);
  }
  std::remove(path.c_str());
  EXPECT_THROW(CandumpWriter("/nonexistent/dir/x.log"), std::runtime_error);
  EXPECT_THROW(CandumpWriter(path, ""), std::runtime_error);
}

}  // namespace
}  // namespace exc::can
