// Opening outside input files without blocking, checked on the descriptor (file_input.hpp).
#include "exc/core/file_input.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

namespace exc::core {
namespace {

/// "1 MiB", "256 MiB", "4096 bytes": how a bound reads in a message.
std::string bytes_text(std::uint64_t n) {
  constexpr std::uint64_t kMiB = 1024 * 1024;
  constexpr std::uint64_t kKiB = 1024;
  if (n >= kMiB && n % kMiB == 0) return std::to_string(n / kMiB) + " MiB";
  if (n >= kKiB && n % kKiB == 0) return std::to_string(n / kKiB) + " KiB";
  return std::to_string(n) + " bytes";
}

/// What a non-regular file is, for the message ("" for a regular file).
std::string kind_of(mode_t mode) {
  if (S_ISREG(mode)) return "";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

}  // namespace

FileInputError::FileInputError(const std::string& path, const std::string& rule)
    : std::runtime_error(path + ": " + rule), path_(path), rule_(rule) {}

InputFile::InputFile(const std::string& path, std::uint64_t max_bytes, std::string_view what)
    : path_(path), what_(what), max_bytes_(max_bytes) {
  if (path.empty()) throw FileInputError("(no file name)", "an empty name was given for the " + what_);
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer, forever, before
  // the type check below could refuse it. It is cleared again once the file is known regular.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    struct stat st {};
    // open(2) on a Unix socket fails with ENXIO: say what it is rather than "no such device".
    if (err == ENXIO && ::stat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode))
      throw FileInputError(path, "is a socket, expected a " + what_);
    throw FileInputError(path, std::string("cannot be read: ") + std::strerror(err));
  }
  try {
    struct stat st {};
    if (::fstat(fd_, &st) != 0)
      throw FileInputError(path, std::string("cannot be read: ") + std::strerror(errno));
    const std::string kind = kind_of(st.st_mode);
    if (!kind.empty()) {
      if (S_ISDIR(st.st_mode)) throw FileInputError(path, "is a directory, expected a " + what_);
      throw FileInputError(path, "is " + kind + ", expected a " + what_ + " (a regular file)");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
    if (size_ > max_bytes_) {
      throw FileInputError(path, "is " + std::to_string(size_) + " bytes, more than the " +
                                     bytes_text(max_bytes_) + " a " + what_ + " may have");
    }
    const int flags = ::fcntl(fd_, F_GETFL);
    if (flags < 0 || ::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK) != 0)
      throw FileInputError(path, std::string("cannot be read: ") + std::strerror(errno));
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

InputFile::InputFile(InputFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      what_(std::move(other.what_)),
      size_(other.size_),
      max_bytes_(other.max_bytes_),
      read_(other.read_) {}

std::size_t InputFile::read(char* buf, std::size_t n) {
  // One byte beyond the bound is asked for, so that a file grown past it is seen, not cut.
  const std::uint64_t room = max_bytes_ - std::min(read_, max_bytes_) + 1;
  const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(n, room));
  for (;;) {
    const ssize_t got = ::read(fd_, buf, want);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw FileInputError(path_, std::string("cannot be read: ") + std::strerror(errno));
    }
    read_ += static_cast<std::uint64_t>(got);
    if (read_ > max_bytes_) {
      throw FileInputError(
          path_, "grew beyond the " + bytes_text(max_bytes_) + " a " + what_ + " may have while it was read");
    }
    return static_cast<std::size_t>(got);
  }
}

std::string InputFile::read_all() {
  std::string out;
  out.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(size_, max_bytes_)));
  char chunk[64 * 1024];
  while (const std::size_t n = read(chunk, sizeof chunk)) out.append(chunk, n);
  return out;
}

std::string read_input_file(const std::string& path, std::uint64_t max_bytes, std::string_view what) {
  InputFile f(path, max_bytes, what);
  return f.read_all();
}

LineReader::LineReader(InputFile& file, std::size_t max_line)
    : file_(file), max_line_(max_line), buf_(64 * 1024) {
  line_.reserve(max_line_);
}

bool LineReader::fill() {
  if (eof_) return false;
  head_ = 0;
  tail_ = file_.read(buf_.data(), buf_.size());
  if (tail_ == 0) eof_ = true;
  return tail_ > 0;
}

LineReader::Status LineReader::next(std::string_view& line) {
  line = {};
  line_.clear();
  bool too_long = false;
  bool any = false;
  for (;;) {
    if (head_ == tail_ && !fill()) break;
    any = true;
    const char* start = buf_.data() + head_;
    const std::size_t avail = tail_ - head_;
    const auto* nl = static_cast<const char*>(std::memchr(start, '\n', avail));
    const std::size_t take = nl != nullptr ? static_cast<std::size_t>(nl - start) : avail;
    // Past max_line the rest of the line is skipped, not kept: memory stays bounded.
    if (!too_long && line_.size() + take > max_line_) {
      too_long = true;
      line_.clear();
    }
    if (!too_long) line_.append(start, take);
    head_ += take + (nl != nullptr ? 1 : 0);
    if (nl != nullptr) break;
  }
  if (!any) return Status::kEnd;
  ++line_no_;
  if (too_long) return Status::kTooLong;
  if (!line_.empty() && line_.back() == '\r') line_.pop_back();
  line = line_;
  // One UTF-8 byte-order mark at the start of the file is an encoding mark (Excel's "CSV UTF-8"
  // writes it), not text: skipped, as yaml-cpp skips it in the YAML files.
  if (line_no_ == 1) line = without_utf8_bom(line);
  return Status::kLine;
}

std::string_view without_utf8_bom(std::string_view text) noexcept {
  if (text.size() >= 3 && text.compare(0, 3, kUtf8Bom) == 0) text.remove_prefix(3);
  return text;
}

std::string read_text_file(const std::string& path, std::uint64_t max_bytes, std::size_t max_line,
                           std::string_view what) {
  InputFile f(path, max_bytes, what);
  LineReader lines(f, max_line);
  std::string out;
  out.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(f.size(), max_bytes)));
  std::string_view line;
  for (LineReader::Status st; (st = lines.next(line)) != LineReader::Status::kEnd;) {
    if (st == LineReader::Status::kTooLong) {
      throw FileInputError(path, "line " + std::to_string(lines.line_number()) + " is longer than " +
                                     bytes_text(max_line) + ", the longest line a " + std::string(what) +
                                     " may have");
    }
    out.append(line);
    out += '\n';
  }
  return out;
}

}  // namespace exc::core
