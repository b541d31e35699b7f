// The one atomic save (exc/core/file_output.hpp): a target that is not a regular file (device,
// FIFO, socket, directory) is refused and stays what it was, a symbolic link is written through
// to its regular target and stays a link, a planted FILE.tmp link is never followed, the
// temporary never stays behind; and the output-over-input check sees through links.
#include "exc/core/file_output.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace exc::core {
namespace {

namespace fs = std::filesystem;

class FileOutput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exc_file_output_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = path(name);
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  /// The rule of the FileOutputError that saving "new" to `target` throws ("" if it saves).
  static std::string refusal(const std::string& target, SaveOptions o = {}) {
    try {
      atomic_save(target, "new\n", o);
    } catch (const FileOutputError& e) {
      EXPECT_EQ(std::string(e.what()), e.path() + ": " + e.rule());
      return e.rule();
    }
    return "";
  }
  /// Names in the test directory other than `keep` (a temporary left behind shows here).
  std::vector<std::string> leftovers(const std::vector<std::string>& keep) const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string n = e.path().filename().string();
      if (std::find(keep.begin(), keep.end(), n) == keep.end()) out.push_back(n);
    }
    return out;
  }
  fs::path dir_;
};

TEST_F(FileOutput, SavesANewFileAndReplacesAnOldOneKeepingTheBackupWhenAsked) {
  const std::string f = path("a.csv");
  atomic_save(f, "one\n");
  EXPECT_EQ(slurp(f), "one\n");
  atomic_save(f, "two\n");
  EXPECT_EQ(slurp(f), "two\n");
  EXPECT_FALSE(fs::exists(f + ".bak"));  // not asked for
  atomic_save(f, "three\n", SaveOptions{.keep_backup = true});
  EXPECT_EQ(slurp(f), "three\n");
  EXPECT_EQ(slurp(f + ".bak"), "two\n");
  EXPECT_TRUE(leftovers({"a.csv", "a.csv.bak"}).empty());
}

TEST_F(FileOutput, KeepsTheModeOfTheFileItReplaces) {
  const std::string f = write("m.yaml", "old");
  ASSERT_EQ(::chmod(f.c_str(), 0600), 0);
  atomic_save(f, "new");
  struct stat st {};
  ASSERT_EQ(::stat(f.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600U);
}

TEST_F(FileOutput, RefusesAFifoAndLeavesItAFifo) {
  const std::string f = path("fifo");
  ASSERT_EQ(::mkfifo(f.c_str(), 0600), 0);
  EXPECT_EQ(refusal(f), "is a FIFO (named pipe), expected a regular file to replace; not written");
  struct stat st {};
  ASSERT_EQ(::lstat(f.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_TRUE(leftovers({"fifo"}).empty());
}

TEST_F(FileOutput, RefusesACharacterDeviceAndLeavesItADevice) {
  // Never the system's /dev/null as root: a regression would replace it. As root a node of our
  // own (the numbers of /dev/full, the device a save replaced); otherwise /dev/null, which a
  // non-root user cannot replace whatever the code does.
  std::string dev = "/dev/null";
  if (::geteuid() == 0) {
    dev = path("full");
    ASSERT_EQ(::mknod(dev.c_str(), S_IFCHR | 0600, ::makedev(1, 7)), 0);
  }
  for (const SaveOptions o : {SaveOptions{}, SaveOptions{.keep_backup = true}})
    EXPECT_EQ(refusal(dev, o), "is a character device, expected a regular file to replace; not written");
  struct stat st {};
  ASSERT_EQ(::lstat(dev.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_TRUE(leftovers({"full"}).empty());
}

TEST_F(FileOutput, RefusesASocketAndADirectory) {
  const std::string sock = path("s");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::snprintf(a.sun_path, sizeof a.sun_path, "%s", sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  EXPECT_EQ(refusal(sock), "is a socket, expected a regular file to replace; not written");
  ::close(fd);
  fs::create_directory(path("d"));
  EXPECT_EQ(refusal(path("d")), "is a directory, expected a regular file to replace; not written");
  EXPECT_TRUE(fs::is_directory(path("d")));
  EXPECT_TRUE(leftovers({"s", "d"}).empty());
}

TEST_F(FileOutput, WritesThroughASymlinkToItsRegularTargetAndKeepsTheLink) {
  fs::create_directory(path("real"));
  const std::string real = write("real/machine.yaml", "old\n");
  const std::string link = path("machine.yaml");
  fs::create_symlink(real, link);
  atomic_save(link, "new\n", SaveOptions{.keep_backup = true});
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(fs::read_symlink(link), real);
  EXPECT_EQ(slurp(real), "new\n");
  EXPECT_EQ(slurp(real + ".bak"), "old\n");  // beside the file that was replaced
  EXPECT_TRUE(leftovers({"real", "machine.yaml"}).empty());
}

TEST_F(FileOutput, RefusesASymlinkToAFifoOrToNothing) {
  const std::string to_dev = path("to-fifo");
  ASSERT_EQ(::mkfifo(path("fifo").c_str(), 0600), 0);
  fs::create_symlink(path("fifo"), to_dev);
  EXPECT_EQ(refusal(to_dev), "is a FIFO (named pipe) (the link's target " + path("fifo") +
                                 "), expected a regular file to replace; not written");
  EXPECT_EQ(fs::symlink_status(path("fifo")).type(), fs::file_type::fifo);
  EXPECT_TRUE(fs::is_symlink(to_dev));
  const std::string dangling = path("dangling");
  fs::create_symlink(path("nowhere/x"), dangling);
  EXPECT_NE(refusal(dangling).find("is a symbolic link to " + path("nowhere/x") + ", which does not exist"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(path("nowhere")));
}

TEST_F(FileOutput, APlantedTmpSymlinkIsNeverFollowed) {
  // The old writers used a fixed FILE.tmp: a link planted there sent the data to its target.
  const std::string victim = write("victim", "precious\n");
  const std::string f = path("report.json");
  fs::create_symlink(victim, f + ".tmp");
  atomic_save(f, "{}\n");
  EXPECT_EQ(slurp(victim), "precious\n");
  EXPECT_EQ(slurp(f), "{}\n");
  EXPECT_TRUE(fs::is_symlink(f + ".tmp"));  // not ours: left as it was
}

TEST_F(FileOutput, AFailedSaveLeavesNoTemporaryAndTheOldFile) {
  EXPECT_NE(refusal(path("no/such/dir/f.csv")).find("cannot create a temporary file beside it"),
            std::string::npos);
  const std::string f = write("keep.csv", "old\n");
  std::string tmp;
  {
    AtomicOutputFile out(f);
    tmp = out.temporary();
    EXPECT_TRUE(fs::exists(tmp));
    std::fputs("half", out.stream());
    // no commit: an exception or an early return in the writer
  }
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_EQ(slurp(f), "old\n");
  // The target replaced by a FIFO between the start and the commit: refused at the commit.
  {
    AtomicOutputFile out(f);
    tmp = out.temporary();
    out.write("new\n");
    fs::remove(f);
    ASSERT_EQ(::mkfifo(f.c_str(), 0600), 0);
    EXPECT_THROW(out.commit(), FileOutputError);
  }
  EXPECT_FALSE(fs::exists(tmp));
  struct stat st {};
  ASSERT_EQ(::lstat(f.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST_F(FileOutput, ABackupNameThatIsNotARegularFileIsRefused) {
  const std::string f = write("m.yaml", "old\n");
  ASSERT_EQ(::mkfifo((f + ".bak").c_str(), 0600), 0);
  EXPECT_EQ(refusal(f, SaveOptions{.keep_backup = true}),
            "is a FIFO (named pipe), expected a regular file to replace; not written");
  EXPECT_EQ(slurp(f), "old\n");
  EXPECT_TRUE(leftovers({"m.yaml", "m.yaml.bak"}).empty());
}

TEST_F(FileOutput, IsAStdSystemErrorForCallersThatCatchThat) {
  fs::create_directory(path("d"));
  try {
    atomic_save(path("d"), "x");
    FAIL() << "saved over a directory";
  } catch (const std::system_error& e) {
    EXPECT_EQ(std::string(e.what()),
              path("d") + ": is a directory, expected a regular file to replace; not written");
  }
}

// ---- output over input -------------------------------------------------------------------------

TEST_F(FileOutput, AnOutputThatIsAnInputIsRefusedThroughLinksAndOtherSpellings) {
  const std::string data = write("d.csv", "x\n");
  const std::string machine = write("m.yaml", "y\n");
  std::string err;
  const std::vector<NamedInput> inputs{{machine, "machine file"}, {data, "data file"}};
  EXPECT_FALSE(refuse_output_over_inputs(path("report.json"), inputs, err)) << err;
  EXPECT_FALSE(refuse_output_over_inputs("", inputs, err));
  EXPECT_FALSE(refuse_output_over_inputs("-", inputs, err));
  ASSERT_TRUE(refuse_output_over_inputs(data, inputs, err));
  EXPECT_EQ(err, data + ": is the same file as the data file " + data +
                     "; refusing to write an output over an input (choose another output file)");
  // Another spelling, a symbolic link, a hard link: the same file.
  EXPECT_TRUE(refuse_output_over_inputs((dir_ / "." / "m.yaml").string(), inputs, err));
  EXPECT_NE(err.find("the machine file"), std::string::npos) << err;
  fs::create_symlink(data, path("link.csv"));
  EXPECT_TRUE(refuse_output_over_inputs(path("link.csv"), inputs, err));
  fs::create_hard_link(machine, path("hard.yaml"));
  EXPECT_TRUE(refuse_output_over_inputs(path("hard.yaml"), inputs, err));
  // Relative against absolute.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  EXPECT_TRUE(refuse_output_over_inputs("d.csv", inputs, err));
  EXPECT_TRUE(refuse_output_over_inputs(data, {{"m.yaml", "machine file"}, {"d.csv", "data file"}}, err));
  fs::current_path(cwd);
}

}  // namespace
}  // namespace exc::core
