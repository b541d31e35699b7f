// The outputs of a calibration command, checked against its inputs and prepared before anything is
// replaced. A command (solve, fit, plan, collect) names its inputs (the machine file, the data file,
// a plan) and its outputs (the machine file again, its FILE.bak, a report, a plan, a data file); it
//   1. refuses an output that is one of its inputs, or two outputs that are one file (OutputError:
//      the CLIs exit 2 and write nothing). "The same file": the same device and inode after
//      resolving symlinks when the output exists, else the same absolute, normalised path with
//      its directory's symlinks resolved (an output that does not exist yet cannot be an input's
//      inode, but it can still be its path spelled another way);
//   2. prepares each plain output as a unique temporary in the target's directory (mkstemp,
//      O_EXCL), writes and fsyncs it: an unwritable directory, a full disk or a non-regular
//      target fails here, while every old file is still intact;
//   3. commits them (rename over the target) only once all are prepared and the machine file (if
//      any, through core::save_machine_config) has been saved.
// A PreparedFile never committed removes its temporary. Offline code (CLIs): allocates, throws.
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace exc::core {
class AtomicOutputFile;
}

namespace exc::calib {

/// An output that would overwrite an input (or another output): what() names both and the option.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A named file of a command: `role` is how the message names it ("--data", "the machine file").
struct NamedFile {
  std::string role;
  std::filesystem::path path;
};

/// True when a and b are the same file (see the header comment).
[[nodiscard]] bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

/// Throws OutputError when an output is one of the inputs or two outputs are the same file, or an
/// existing output is not a regular file (a directory, a device, a FIFO): e.g.
/// "--report R.json is the data file (--data R.json): refusing to overwrite an input".
void refuse_outputs_over_inputs(const std::vector<NamedFile>& inputs, const std::vector<NamedFile>& outputs);

/// A file's new contents, written to a unique temporary beside it and renamed over it by commit().
class PreparedFile {
 public:
  /// Creates, writes and fsyncs the temporary. Throws std::system_error naming the file.
  PreparedFile(std::filesystem::path target, const std::string& text);
  PreparedFile(PreparedFile&& other) noexcept;
  PreparedFile& operator=(PreparedFile&&) = delete;
  PreparedFile(const PreparedFile&) = delete;
  PreparedFile& operator=(const PreparedFile&) = delete;
  ~PreparedFile();  ///< removes the temporary unless committed
  /// Renames the temporary over the target. Throws std::system_error.
  void commit();
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }

 private:
  std::filesystem::path target_;
  std::unique_ptr<core::AtomicOutputFile> file_;  ///< null once committed
};

/// Checks that a file can be created in `file`'s directory (a unique temporary, created and
/// removed), for outputs written by another function (core::save_machine_config). Throws
/// std::system_error naming the file.
void check_writable(const std::filesystem::path& file);

}  // namespace exc::calib
