// exc-teleop's file and number inputs: scripts and trajectories are read as every outside input
// is (a FIFO or /dev/zero refused at once, bounded size and line length, a UTF-8 byte-order mark
// skipped), task words, scripts, trajectories and the command line take the one number grammar
// (no hex, hex floats or subnormals), and the map gives each button and axis one function.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <string>

#include "exc/core/config_schema.hpp"
#include "station.hpp"
#include "teleop_input.hpp"
#include "teleop_map.hpp"

namespace exc::teleop {
namespace {

namespace fs = std::filesystem;

class TeleopFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exc_teleop_files_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  /// load_script_file's error, run with a deadline: a reader that blocks fails the test instead
  /// of hanging it.
  static std::string script_error(const std::string& path) {
    auto f = std::async(std::launch::async, [path] {
      std::vector<ScriptStep> steps;
      std::string error;
      return load_script_file(path, steps, error) ? std::string("(loaded)") : error;
    });
    if (f.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
      ADD_FAILURE() << path << ": the script reader blocked";
      std::quick_exit(1);  // the reader thread cannot be joined
    }
    return f.get();
  }
  static std::string trajectory_error(const std::string& path) {
    auto f = std::async(std::launch::async, [path] {
      exc::task_cmd_t msg{};
      std::string error;
      return load_trajectory_file(path, msg, error) ? std::string("(loaded)") : error;
    });
    if (f.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
      ADD_FAILURE() << path << ": the trajectory reader blocked";
      std::quick_exit(1);
    }
    return f.get();
  }
  fs::path dir_;
};

TEST_F(TeleopFiles, AFifoIsRefusedAtOnceNotWaitedOn) {
  const std::string fifo = (dir_ / "in.fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(script_error(fifo), fifo + ": is a FIFO (named pipe), expected a teleop script (a regular file)");
  EXPECT_EQ(trajectory_error(fifo),
            fifo + ": is a FIFO (named pipe), expected a trajectory file (a regular file)");
}

TEST_F(TeleopFiles, AnEndlessDeviceIsRefusedNotReadUntilMemoryRunsOut) {
  EXPECT_EQ(script_error("/dev/zero"),
            "/dev/zero: is a character device, expected a teleop script (a regular file)");
  EXPECT_EQ(trajectory_error("/dev/zero"),
            "/dev/zero: is a character device, expected a trajectory file (a regular file)");
}

TEST_F(TeleopFiles, AnOverLongLineIsRefusedNamingItsLine) {
  const std::string p =
      write("long.txt", "0 joint 0 0 0 0 0\n# " + std::string(5000, 'x') + "\n1 joint 0 0 0 0 0\n");
  EXPECT_EQ(script_error(p), p + ": line 2 is longer than 4 KiB, the longest line a teleop script may have");
  const std::string t = write("long.csv", std::string(5000, '0') + ",0.5,1.8,0.4\n");
  EXPECT_EQ(trajectory_error(t),
            t + ": line 1 is longer than 4 KiB, the longest line a trajectory file may have");
}

TEST_F(TeleopFiles, AnOverSizeFileIsRefusedBeforeItIsRead) {
  const std::string p = (dir_ / "huge.txt").string();
  { std::ofstream(p) << "0 joint 0 0 0 0 0\n"; }
  fs::resize_file(p, kMaxScriptBytes + 1);  // sparse: no disk used
  EXPECT_EQ(script_error(p), p + ": is " + std::to_string(kMaxScriptBytes + 1) +
                                 " bytes, more than the 16 MiB a teleop script may have");
  const std::string t = (dir_ / "huge.csv").string();
  { std::ofstream(t) << "0,0.5,1.8,0.4\n"; }
  fs::resize_file(t, kMaxTrajectoryBytes + 1);
  EXPECT_NE(trajectory_error(t).find("more than the 1 MiB a trajectory file may have"), std::string::npos);
}

TEST_F(TeleopFiles, AByteOrderMarkIsSkippedAsInTheYamlFiles) {
  const std::string bom = "\xEF\xBB\xBF";
  const std::string p = write("bom.txt", bom + "0 joint 0.5 0 0 0 1\n1 joint 0 0 0 0 0\n");
  std::vector<ScriptStep> steps;
  std::string error;
  ASSERT_TRUE(load_script_file(p, steps, error)) << error;
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_DOUBLE_EQ(steps[0].sample.axes[0], 0.5);
  const std::string t =
      write("bom.csv", bom + "t_s,theta_boom_rad,theta_stick_rad,theta_bucket_rad\r\n0,0.5,1.8,0.4\r\n");
  exc::task_cmd_t msg{};
  ASSERT_TRUE(load_trajectory_file(t, msg, error)) << error;
  EXPECT_EQ(msg.num_params, 4);
  // Only one, and only at the start: a second one is text.
  const std::string two = write("two.txt", bom + bom + "0 joint 0 0 0 0 0\n");
  EXPECT_FALSE(load_script_file(two, steps, error));
}

// ---- the one number grammar --------------------------------------------------------------------

TEST(TeleopNumbers, HexHexFloatsAndSubnormalsAreRefusedEverywhere) {
  // Task words: `dig 0x6 ...` sent x = 6.0.
  exc::task_cmd_t msg{};
  std::string err;
  EXPECT_TRUE(parse_task({"dig", "6", "-1", "0.5"}, msg, err)) << err;
  for (const char* bad : {"0x6", "0x1.8p2", "6e", "1e-310", "six", " 6", "6_0", "--6", "inf"}) {
    EXPECT_FALSE(parse_task({"dig", bad, "-1", "0.5"}, msg, err)) << bad;
    EXPECT_NE(err.find(std::string("argument 1 '") + bad + "' is not a number"), std::string::npos) << err;
  }
  EXPECT_TRUE(parse_task({"dig", "+6", "-1", ".5"}, msg, err)) << err;  // one sign, a bare fraction
  // Script axes: `0x1` was full speed.
  std::vector<ScriptStep> steps;
  for (const char* bad : {"0x1", "0x1p-1", "4.9e-324"}) {
    std::istringstream in(std::string("0 joint ") + bad + " 0 0 0 1\n");
    EXPECT_FALSE(parse_script(in, "s.txt", steps, err)) << bad;
    EXPECT_NE(err.find("s.txt:1: axis a1"), std::string::npos) << err;
  }
  std::istringstream hex_time("0x10 joint 0 0 0 0 1\n");
  EXPECT_FALSE(parse_script(hex_time, "s.txt", steps, err));
  EXPECT_NE(err.find("t_s '0x10'"), std::string::npos) << err;
  // Trajectory fields.
  std::istringstream traj("0,0x1p-1,1.8,0.4\n");
  EXPECT_FALSE(parse_trajectory_csv(traj, "t.csv", msg, err));
  EXPECT_NE(err.find("t.csv:1: theta_boom_rad '0x1p-1' is not a finite number"), std::string::npos) << err;
  // The command line's speed.
  Station st(TeleopMap{}, TaskPresets{});
  const double before = st.speed();
  st.command("speed 0x1");
  EXPECT_DOUBLE_EQ(st.speed(), before);
  EXPECT_EQ(st.message(), "speed: expected a number in (0, 1]");
}

// ---- the map: one function per button and axis -------------------------------------------------

std::string map_error(const std::string& text) {
  try {
    (void)parse_teleop_map(text, "pad.yaml");
  } catch (const exc::core::ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(TeleopMapFunctions, TheDeadmanSharedWithAnotherButtonIsRefused) {
  // The deadman on the enable button: one press took control and armed motion.
  EXPECT_EQ(map_error("js:\n  buttons:\n    deadman: 7\n"),
            "pad.yaml:3:14: js.buttons.deadman: button 7 is also js.buttons.enable: the deadman must be a "
            "button of its own, held for motion and for nothing else");
  EXPECT_NE(map_error("evdev:\n  buttons:\n    speed_down: 310\n")
                .find("pad.yaml:3:17: evdev.buttons.speed_down: button 310 is also the deadman"),
            std::string::npos);
}

TEST(TeleopMapFunctions, TwoFunctionsOnOneButtonAreRefused) {
  EXPECT_EQ(map_error("js:\n  buttons:\n    cancel: 0\n"),
            "pad.yaml:3:13: js.buttons.cancel: button 0 is also js.buttons.pause: one function per button");
  // -1 (none) may repeat.
  EXPECT_EQ(map_error("js:\n  buttons:\n    cancel: -1\n    lock: -1\n"), "(accepted)");
}

TEST(TeleopMapFunctions, TwoLeversOnOneAxisAreRefused) {
  EXPECT_EQ(map_error("js:\n  right_y: 1\n"),
            "pad.yaml:2:12: js.right_y: axis 1 is also js.left_y: one lever per axis (one stick would move "
            "two joints)");
  EXPECT_NE(
      map_error("evdev:\n  left_x: 3\n").find("pad.yaml:2:11: evdev.left_x: axis 3 is also evdev.right_x"),
      std::string::npos);
  // Swapped in one file: each axis still has one lever.
  EXPECT_EQ(map_error("js:\n  right_x: 4\n  right_y: 3\n"), "(accepted)");
}

}  // namespace
}  // namespace exc::teleop
