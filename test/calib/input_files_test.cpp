// The calibration tools' inputs read as every outside input is: an LCM log that is a FIFO or an
// endless device is refused at once (it blocked for ever, or ended in a bare std::bad_alloc), a
// CSV with Excel's UTF-8 byte-order mark loads, and every number takes the one grammar
// (exc/core/decimal.hpp): no hex, no subnormals, one optional sign.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include "exc/calib/arm_data.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/data_file.hpp"
#include "exc/calib/joint_data.hpp"

namespace exc::calib {
namespace {

namespace fs = std::filesystem;

class CalibInputFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exc_calib_inputs_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  /// What reading `path` as a --from-log LCM log says, with a deadline (a blocked reader fails).
  static std::string log_error(const std::string& path) {
    auto f = std::async(std::launch::async, [path]() -> std::string {
      try {
        (void)read_state_log(path, nullptr);
      } catch (const DataError& e) {
        return e.what();
      } catch (const std::exception& e) {
        return std::string("unexpected ") + e.what();
      }
      return "(read)";
    });
    if (f.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
      ADD_FAILURE() << path << ": the log reader blocked";
      std::quick_exit(1);
    }
    return f.get();
  }
  fs::path dir_;
};

TEST_F(CalibInputFiles, ALogThatIsAFifoOrAnEndlessDeviceIsRefusedAtOnce) {
  const std::string fifo = (dir_ / "log.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(log_error(fifo),
            fifo + ": is a FIFO (named pipe), expected a lcm-logger log file (a regular file)");
  EXPECT_EQ(log_error("/dev/zero"),
            "/dev/zero: is a character device, expected a lcm-logger log file (a regular file)");
}

TEST_F(CalibInputFiles, AnOverSizeLogIsRefusedBeforeItIsRead) {
  const std::string p = (dir_ / "huge.lcmlog").string();
  { std::ofstream(p) << "x"; }
  fs::resize_file(p, (std::uint64_t{1} << 30) + 1);  // sparse: no disk used, nothing read
  EXPECT_EQ(log_error(p), p + ": is 1073741825 bytes, more than the 1024 MiB a lcm-logger log file may have");
}

TEST_F(CalibInputFiles, ACsvWithAByteOrderMarkLoads) {
  const std::string p = (dir_ / "d.csv").string();
  std::ofstream(p, std::ios::binary) << "\xEF\xBB\xBF"
                                     << "format,exc-arm-calibration,1\npose,A,stick_end,30,-60,-100,0\n"
                                        "pose,B,stick_end,20,-50,-100,0.5\npair,A,B,0.1,-0.2\n";
  const ArmData d = load_arm_data(p);
  EXPECT_EQ(d.poses.size(), 2u);
  EXPECT_EQ(d.pairs.size(), 1u);
}

std::string arm_error(const std::string& body) {
  try {
    (void)parse_arm_data(parse_csv("format,exc-arm-calibration,1\n" + body, "d.csv"));
  } catch (const DataError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CalibNumbers, OneGrammarInTheDataFilesAndTheTypedDisplacements) {
  EXPECT_EQ(arm_error("pose,A,stick_end,0x1e,-60,-100,0\n"), "d.csv:2:18: phi1_deg: '0x1e' is not a number");
  EXPECT_EQ(arm_error("pose,A,stick_end,30,-60,-100,1e-310\n"),
            "d.csv:2:30: phi4_deg: '1e-310' is too small (nonzero and below 2.2e-308)");
  EXPECT_EQ(
      arm_error("pose,A,stick_end,+30,-60,-100,0\npose,B,stick_end,20,-50,-100,0.5\npair,A,B,+0.1,-0.2\n"),
      "accepted");
  std::string error;
  const auto plus = parse_displacement("+1 2", "stdin:4", error);
  ASSERT_TRUE(plus.has_value()) << error;
  EXPECT_EQ(plus->x(), 1.0);
  EXPECT_FALSE(parse_displacement("0x1 2", "stdin:4", error));
  EXPECT_EQ(error, "stdin:4:2: DX: unexpected character after the number, got '0x1 2'");
  EXPECT_FALSE(parse_displacement("0.5 1e-310", "stdin:4", error));
  EXPECT_EQ(error, "stdin:4:5: DZ: too small (nonzero and below 2.2e-308), got '0.5 1e-310'");
}

}  // namespace
}  // namespace exc::calib
