// Writing the files a program produces (machine and plant files, calibration data, plans and
// reports, `.partial` files, exc-sim's CSVs): one atomic save, for every writer.
//
//   - the new content goes to a unique temporary in the target's directory (mkostemp: O_CREAT |
//     O_EXCL, so an existing name, a symbolic link planted there included, is never opened), is
//     fsync'ed, then renamed onto the target, and the directory fsync'ed: a reader sees the old
//     file or the new one, never a half-written one, and a crash leaves one of the two;
//   - a target that exists and is not a regular file is refused, naming what it is (a character or
//     block device, FIFO, socket or directory): a rename over /dev/full would replace the device,
//     over a FIFO would cut the reader off. The check is made up front and again just before the
//     rename;
//   - a symbolic link as target is written THROUGH: its resolved target (which must be a regular
//     file or not exist yet, in an existing directory) is replaced, the link stays (installed
//     configuration is often a link into /etc, and replacing the link by a plain file would
//     silently fork the configuration). A dangling link is refused: where it should point is not
//     the writer's guess;
//   - with keep_backup, the previous file stays as TARGET.bak (a hard link, or a copy where links
//     are not possible); an existing TARGET.bak that is not a regular file is refused;
//   - on any failure the temporary is removed and the target is untouched.
//
// Errors are FileOutputError, a std::system_error (callers that report "cannot write" catch
// that) whose what() is "PATH: what is wrong".
//
// refuse_output_over_inputs: the check a command makes before it writes anything, that none of
// its outputs is one of its inputs (same device and inode, so hard links and symbolic links are
// seen through; or the same resolved path): an output over an input would destroy the
// measurement or machine file the command has just read.
//
// Tools and start-up only: allocates, does I/O and throws; never on a real-time path.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace exc::core {

/// A file that cannot be written as asked. what() = "PATH: RULE".
class FileOutputError : public std::system_error {
 public:
  FileOutputError(std::error_code code, const std::string& path, const std::string& rule);
  [[nodiscard]] const char* what() const noexcept override { return what_.c_str(); }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// What is wrong, without the path ("is a character device, expected a regular file").
  [[nodiscard]] const std::string& rule() const noexcept { return rule_; }

 private:
  std::string path_;
  std::string rule_;
  std::string what_;
};

struct SaveOptions {
  bool keep_backup = false;  ///< keep the previous file as TARGET.bak
};

/// Throws FileOutputError unless `target` may be saved to as described above: absent, a regular
/// file, or a symbolic link to one (or to an absent name in an existing directory). Returns the
/// path that will be replaced (the link's resolved target, or `target` itself).
std::filesystem::path checked_output_target(const std::filesystem::path& target);

/// Writes `text` to `target` atomically (see above). Throws FileOutputError.
void atomic_save(const std::filesystem::path& target, std::string_view text, const SaveOptions& options = {});

/// The same save for a writer that streams (exc-sim's CSVs): the content goes to the temporary
/// as it is produced and replaces the target only at commit(); destroyed without commit() (an
/// exception, an early return), the temporary is removed and the target untouched.
class AtomicOutputFile {
 public:
  /// Checks the target and creates the temporary. Throws FileOutputError.
  explicit AtomicOutputFile(const std::filesystem::path& target, SaveOptions options = {});
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;
  AtomicOutputFile(AtomicOutputFile&&) = delete;
  AtomicOutputFile& operator=(AtomicOutputFile&&) = delete;

  /// A stdio stream on the temporary (owned: closed by commit() or the destructor).
  [[nodiscard]] std::FILE* stream();
  /// Appends bytes to the temporary. Throws FileOutputError.
  void write(std::string_view bytes);
  /// Flushes, fsyncs and renames the temporary onto the target (checked again). Throws
  /// FileOutputError (the temporary is then removed).
  void commit();
  /// The name given, and the file that commit() replaces (a symbolic link's resolved target).
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }
  [[nodiscard]] const std::filesystem::path& resolved() const noexcept { return resolved_; }
  /// The temporary's name (for tests: it must be gone after a failure).
  [[nodiscard]] const std::string& temporary() const noexcept { return tmp_; }

 private:
  void discard() noexcept;

  std::filesystem::path target_;
  std::filesystem::path resolved_;
  SaveOptions options_;
  std::string tmp_;
  int fd_ = -1;
  std::FILE* stream_ = nullptr;
  bool committed_ = false;
};

/// One input of a command, for refuse_output_over_inputs: its path and what it is ("data file").
struct NamedInput {
  std::string path;
  std::string what;
};

/// True (and `error` = "OUTPUT: is the same file as the WHAT INPUT; ...") when `output` names
/// the same file as one of `inputs` (same device and inode, or the same resolved path). Empty
/// paths and "-" (standard input or output) are ignored on either side.
[[nodiscard]] bool refuse_output_over_inputs(const std::string& output, const std::vector<NamedInput>& inputs,
                                             std::string& error);

}  // namespace exc::core
