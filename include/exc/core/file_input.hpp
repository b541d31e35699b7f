// Opening the files a program reads from outside (machine, plant and daemon config files,
// calibration data, candump logs to replay, teleop scripts): one way, for every reader.
//
//   - the open never blocks: O_NONBLOCK, so a FIFO or a device named as a file does not hang
//     start-up before any check has run (O_NOCTTY: a terminal is never acquired either);
//   - the checks are made on the open descriptor (fstat), not on the name, so the file checked is
//     the file read: it must be a regular file (a directory, FIFO, character or block device, or
//     socket is refused, naming what it is) of at most `max_bytes`;
//   - symbolic links are followed (installed configuration is often a link into /etc); what they
//     point to is checked like any other name. (Key files are stricter: exc/lcm/auth.hpp.)
//   - reading stops at `max_bytes`: a file that grows past its bound while it is read (appended
//     to, or a special file behind a link swapped in) is refused, never read without end.
//
// Errors are FileInputError, whose what() is "PATH: rule" and whose rule() is the part after
// the path, for readers that put the path into their own FILE:LINE:COL format.
//
// Start-up and tools only: allocates and throws; never on a real-time path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace exc::core {

/// A file that cannot be read as asked. what() = "PATH: RULE".
class FileInputError : public std::runtime_error {
 public:
  FileInputError(const std::string& path, const std::string& rule);
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// What is wrong, without the path ("is a FIFO (named pipe), expected a regular file").
  [[nodiscard]] const std::string& rule() const noexcept { return rule_; }

 private:
  std::string path_;
  std::string rule_;
};

/// An open, checked, regular input file; owns its descriptor (closed by the destructor).
class InputFile {
 public:
  /// Opens `path` as described above. `what` names the kind of file in messages ("plant file").
  /// Throws FileInputError: missing, unreadable, not a regular file, larger than max_bytes.
  InputFile(const std::string& path, std::uint64_t max_bytes, std::string_view what);
  ~InputFile();
  InputFile(InputFile&& other) noexcept;
  InputFile& operator=(InputFile&&) = delete;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// Size when opened [bytes].
  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }
  [[nodiscard]] std::uint64_t max_bytes() const noexcept { return max_bytes_; }

  /// Reads up to n bytes into buf; returns 0 at the end of the file. Throws FileInputError on a
  /// read error, or once more than max_bytes have been read in all.
  std::size_t read(char* buf, std::size_t n);
  /// The rest of the file (all of it after opening), at most max_bytes.
  [[nodiscard]] std::string read_all();

 private:
  int fd_ = -1;
  std::string path_;
  std::string what_;
  std::uint64_t size_ = 0;
  std::uint64_t max_bytes_ = 0;
  std::uint64_t read_ = 0;
};

/// The whole of `path` (InputFile(path, max_bytes, what).read_all()).
[[nodiscard]] std::string read_input_file(const std::string& path, std::uint64_t max_bytes,
                                          std::string_view what);

/// The UTF-8 byte-order mark (EF BB BF).
inline constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";
/// `text` without one leading UTF-8 byte-order mark. Every text reader skips it (Excel's "CSV
/// UTF-8" writes one; yaml-cpp skips it in YAML files), so it never reaches a parser as text.
[[nodiscard]] std::string_view without_utf8_bom(std::string_view text) noexcept;

/// The text of a line-oriented file (scripts, trajectories): opened and bounded as InputFile
/// (max_bytes), streamed through LineReader, so every line is at most max_line bytes (a longer
/// one is refused: "line N is longer than ..."), one leading byte-order mark skipped, each line
/// returned with '\n' (a '\r' before it dropped). Throws FileInputError.
[[nodiscard]] std::string read_text_file(const std::string& path, std::uint64_t max_bytes,
                                         std::size_t max_line, std::string_view what);

/// The lines of an InputFile, streamed through one buffer: memory stays within max_line + 64 KiB
/// whatever the file holds (a file without a newline is not gathered into one huge line).
class LineReader {
 public:
  enum class Status : std::uint8_t {
    kLine,     ///< `line` holds the next line, without its '\n' (and without a trailing '\r';
               ///< the first line without a leading UTF-8 byte-order mark)
    kTooLong,  ///< the next line is longer than max_line: it was skipped, `line` is empty
    kEnd,      ///< no more lines
  };
  explicit LineReader(InputFile& file, std::size_t max_line = 4096);
  /// The next line; `line` stays valid until the next call. Throws what InputFile::read throws.
  Status next(std::string_view& line);
  /// 1-based number of the line last returned (0 before the first).
  [[nodiscard]] std::uint64_t line_number() const noexcept { return line_no_; }

 private:
  bool fill();

  InputFile& file_;
  std::size_t max_line_;
  std::vector<char> buf_;
  std::size_t head_ = 0;
  std::size_t tail_ = 0;
  bool eof_ = false;
  std::string line_;
  std::uint64_t line_no_ = 0;
};

}  // namespace exc::core
