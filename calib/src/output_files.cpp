// Outputs against inputs, and outputs prepared before any is replaced (exc/calib/output_files.hpp).
#include "exc/calib/output_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace exc::calib {
namespace {

namespace fs = std::filesystem;

// The absolute path with its directory's symlinks resolved (the name itself may not exist yet).
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  const fs::path abs = fs::absolute(p, ec);
  if (ec) return p.lexically_normal();
  const fs::path w = fs::weakly_canonical(abs, ec);
  return ec ? abs.lexically_normal() : w;
}

std::system_error io_error(int err, const fs::path& file, const std::string& what) {
  return {err, std::generic_category(), what + " " + file.string()};
}

}  // namespace

bool same_file(const fs::path& a, const fs::path& b) {
  struct stat sa {
  }, sb{};
  // stat() follows symlinks: a link to the data file is the data file.
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  return resolved(a) == resolved(b);
}

void refuse_outputs_over_inputs(const std::vector<NamedFile>& inputs, const std::vector<NamedFile>& outputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const NamedFile& o = outputs[i];
    for (const NamedFile& in : inputs) {
      if (same_file(o.path, in.path))
        throw OutputError(o.role + " " + o.path.string() + " is " + in.role + " (" + in.path.string() +
                          "): refusing to overwrite an input");
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (same_file(o.path, outputs[k].path))
        throw OutputError(o.role + " " + o.path.string() + " is also " + outputs[k].role + " (" +
                          outputs[k].path.string() + "): two outputs cannot be one file");
    }
    struct stat st {};
    if (::stat(o.path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
      throw OutputError(o.role + " " + o.path.string() +
                        " exists and is not a regular file: refusing to replace it");
  }
}

PreparedFile::PreparedFile(fs::path target, const std::string& text) : target_(std::move(target)) {
  fs::path dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  std::string pattern = (dir / ("." + target_.filename().string() + ".XXXXXX")).string();
  const int fd = ::mkstemp(pattern.data());  // O_CREAT | O_EXCL, mode 0600
  if (fd < 0) throw io_error(errno, target_, "cannot write (no temporary file beside it)");
  tmp_ = pattern;
  std::size_t off = 0;
  int err = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    off += static_cast<std::size_t>(n);
  }
  if (err == 0 && ::fchmod(fd, 0644) != 0) err = errno;
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(tmp_.c_str());
    throw io_error(err, target_, "cannot write");
  }
}

PreparedFile::PreparedFile(PreparedFile&& other) noexcept
    : target_(std::move(other.target_)), tmp_(std::move(other.tmp_)), done_(other.done_) {
  other.done_ = true;
}

PreparedFile::~PreparedFile() {
  if (!done_ && !tmp_.empty()) ::unlink(tmp_.c_str());
}

void PreparedFile::commit() {
  if (::rename(tmp_.c_str(), target_.c_str()) != 0) throw io_error(errno, target_, "cannot replace");
  done_ = true;
}

void check_writable(const fs::path& file) {
  const PreparedFile probe(file, "");  // created, then removed by its destructor
}

}  // namespace exc::calib
