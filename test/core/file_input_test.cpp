// The one way outside input files are opened (exc/core/file_input.hpp) and helper programs are
// run (exc/core/run_program.hpp): every hostile kind of "file" is refused with its name and
// kind, nothing blocks, memory stays bounded, and no argument reaches a shell.
#include "exc/core/file_input.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include "exc/core/run_program.hpp"

namespace exc::core {
namespace {

namespace fs = std::filesystem;

class FileInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exc_file_input_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  /// The rule of the FileInputError that opening `path` throws ("" if it opens).
  static std::string refusal(const std::string& path, std::uint64_t max = 1 << 20) {
    try {
      (void)read_input_file(path, max, "test file");
    } catch (const FileInputError& e) {
      EXPECT_EQ(std::string(e.what()), e.path() + ": " + e.rule());
      return e.rule();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(FileInput, ReadsARegularFileWhole) {
  const std::string p = write("a.txt", "one\ntwo\n");
  EXPECT_EQ(read_input_file(p, 8, "test file"), "one\ntwo\n");  // exactly at the bound is fine
}

TEST_F(FileInput, RefusesAFifoWithoutBlocking) {
  const std::string p = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  // Run on another thread: a blocking open (no writer ever comes) fails the test by timeout
  // instead of hanging it.
  auto f = std::async(std::launch::async, [&] { return refusal(p); });
  ASSERT_EQ(f.wait_for(std::chrono::seconds(20)), std::future_status::ready) << "open blocked on a FIFO";
  EXPECT_EQ(f.get(), "is a FIFO (named pipe), expected a test file (a regular file)");
}

TEST_F(FileInput, RefusesADirectoryNamingTheExpectedKind) {
  EXPECT_EQ(refusal(dir_.string()), "is a directory, expected a test file");
}

TEST_F(FileInput, RefusesCharacterDevicesSoDevZeroIsNeverRead) {
  EXPECT_EQ(refusal("/dev/zero"), "is a character device, expected a test file (a regular file)");
  EXPECT_EQ(refusal("/dev/null"), "is a character device, expected a test file (a regular file)");
}

TEST_F(FileInput, RefusesASocketNamingIt) {
  const std::string p = (dir_ / "sock").string();
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(s, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  ASSERT_LT(p.size(), sizeof a.sun_path);
  std::copy(p.begin(), p.end(), a.sun_path);
  ASSERT_EQ(::bind(s, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  EXPECT_EQ(refusal(p), "is a socket, expected a test file");
  ::close(s);
}

TEST_F(FileInput, RefusesAFileAboveItsBound) {
  const std::string p = write("big.txt", std::string(1025, 'x'));
  EXPECT_EQ(refusal(p, 1024), "is 1025 bytes, more than the 1 KiB a test file may have");
}

TEST_F(FileInput, MissingUnreadableAndEmptyNamesAreErrors) {
  EXPECT_EQ(refusal((dir_ / "none").string()), "cannot be read: No such file or directory");
  try {
    (void)read_input_file("", 10, "plant file");
    FAIL();
  } catch (const FileInputError& e) {
    EXPECT_EQ(std::string(e.what()), "(no file name): an empty name was given for the plant file");
  }
  if (::geteuid() != 0) {  // root reads a mode-000 file anyway
    const std::string p = write("secret.txt", "x");
    fs::permissions(p, fs::perms::none);
    EXPECT_EQ(refusal(p), "cannot be read: Permission denied");
  }
}

TEST_F(FileInput, FollowsASymlinkAndChecksWhatItPointsTo) {
  const std::string target = write("real.txt", "content");
  fs::create_symlink(target, dir_ / "link.txt");
  EXPECT_EQ(read_input_file((dir_ / "link.txt").string(), 100, "test file"), "content");
  fs::create_symlink("/dev/zero", dir_ / "zero.txt");
  EXPECT_EQ(refusal((dir_ / "zero.txt").string()),
            "is a character device, expected a test file (a regular file)");
  fs::create_symlink(dir_ / "loop2", dir_ / "loop1");
  fs::create_symlink(dir_ / "loop1", dir_ / "loop2");
  EXPECT_EQ(refusal((dir_ / "loop1").string()), "cannot be read: Too many levels of symbolic links");
}

TEST_F(FileInput, AFileThatGrowsBeyondItsBoundWhileReadIsRefused) {
  const std::string p = write("grows.txt", "0123456789");
  InputFile f(p, 16, "test file");
  std::ofstream(p, std::ios::app) << "0123456789";  // now 20 bytes, opened at 10
  EXPECT_THROW((void)f.read_all(), FileInputError);
}

TEST_F(FileInput, LineReaderSplitsLinesAndSkipsOverLongOnesWithoutKeepingThem) {
  const std::string p = write("lines.txt", "a\r\n\nbb\n" + std::string(100, 'x') + "\nlast");
  InputFile f(p, 1 << 20, "test file");
  LineReader r(f, 10);
  std::string_view line;
  ASSERT_EQ(r.next(line), LineReader::Status::kLine);
  EXPECT_EQ(line, "a");  // '\r' dropped
  ASSERT_EQ(r.next(line), LineReader::Status::kLine);
  EXPECT_EQ(line, "");
  ASSERT_EQ(r.next(line), LineReader::Status::kLine);
  EXPECT_EQ(line, "bb");
  ASSERT_EQ(r.next(line), LineReader::Status::kTooLong);
  EXPECT_EQ(r.line_number(), 4u);
  ASSERT_EQ(r.next(line), LineReader::Status::kLine);
  EXPECT_EQ(line, "last");  // no final newline
  EXPECT_EQ(r.next(line), LineReader::Status::kEnd);
  EXPECT_EQ(r.next(line), LineReader::Status::kEnd);
}

TEST_F(FileInput, LineReaderOnALongFileWithoutNewlinesReportsOneTooLongLine) {
  // /dev/zero as a replay log grew one std::getline line to 2 GB; here 3 MB with no '\n' is one
  // over-long line, skipped in 64 KiB pieces.
  const std::string p = write("nonl.txt", std::string(3 << 20, '\0'));
  InputFile f(p, 4 << 20, "test file");
  LineReader r(f, 4096);
  std::string_view line;
  EXPECT_EQ(r.next(line), LineReader::Status::kTooLong);
  EXPECT_EQ(r.next(line), LineReader::Status::kEnd);
}

// ---- run_program -----------------------------------------------------------------------------

TEST_F(FileInput, RunProgramPassesAHostileNameAsOneArgumentAndRunsNoShell) {
  const fs::path marker = dir_ / "INJECTED";
  const std::string hostile = "x'$(touch " + marker.string() + ")'.png; touch " + marker.string();
  std::string out;
  const ProgramResult r = run_program_capture({"/bin/echo", hostile}, out);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(out, hostile + "\n");
  EXPECT_FALSE(fs::exists(marker)) << "the argument went through a shell";
}

TEST_F(FileInput, RunProgramReportsExitCodesAndProgramsThatCannotRun) {
  EXPECT_EQ(run_program({"/bin/sh", "-c", "exit 3"}).exit_code, 3);
  EXPECT_TRUE(run_program({"true"}).ok());  // searched on PATH
  const ProgramResult missing = run_program({(dir_ / "no-such-program").string()});
  EXPECT_FALSE(missing.started);
  EXPECT_NE(missing.error.find("No such file"), std::string::npos) << missing.error;
  EXPECT_FALSE(run_program({}).started);
  EXPECT_EQ(describe_command({"python3", "a b.py", "it's"}), "python3 'a b.py' 'it'\\''s'");
}

}  // namespace
}  // namespace exc::core
