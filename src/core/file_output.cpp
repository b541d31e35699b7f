// One atomic save for every writer, and the output-over-input check (file_output.hpp).
#include "exc/core/file_output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

namespace exc::core {
namespace {

namespace fs = std::filesystem;

/// What a non-regular file is, for the message.
std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a regular file";
}

[[noreturn]] void fail_errno(int err, const fs::path& p, const std::string& what) {
  throw FileOutputError(std::error_code(err, std::generic_category()), p.string(),
                        what + ": " + std::strerror(err));
}

[[noreturn]] void refuse(const fs::path& p, const std::string& rule) {
  throw FileOutputError(std::make_error_code(std::errc::operation_not_permitted), p.string(), rule);
}

/// Refuses `p` if it exists and is not a regular file (lstat: a link here is no longer expected,
/// the caller has resolved it). Returns whether it exists, and its mode.
bool existing_regular(const fs::path& p, const fs::path& named, mode_t& mode) {
  struct stat st {};
  if (::lstat(p.c_str(), &st) != 0) {
    if (errno == ENOENT) return false;
    fail_errno(errno, named, "cannot be checked");
  }
  if (!S_ISREG(st.st_mode)) {
    const std::string via = p == named ? "" : " (the link's target " + p.string() + ")";
    refuse(named, "is " + kind_of(st.st_mode) + via + ", expected a regular file to replace; not written");
  }
  mode = st.st_mode & 07777;
  return true;
}

void write_all(int fd, std::string_view data, const std::string& tmp) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno(errno, tmp, "cannot write the temporary file");
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

FileOutputError::FileOutputError(std::error_code code, const std::string& path, const std::string& rule)
    : std::system_error(code, path + ": " + rule), path_(path), rule_(rule), what_(path + ": " + rule) {}

fs::path checked_output_target(const fs::path& target) {
  if (target.empty()) refuse("(no file name)", "an empty name was given for an output file");
  struct stat st {};
  if (::lstat(target.c_str(), &st) != 0) {
    if (errno != ENOENT) fail_errno(errno, target, "cannot be checked");
    return target;  // a new file; its directory is checked by creating the temporary
  }
  fs::path resolved = target;
  if (S_ISLNK(st.st_mode)) {
    // Written through: the link stays, its target is replaced. realpath() resolves every level
    // of links; a dangling link has no target to write.
    char buf[PATH_MAX];
    if (::realpath(target.c_str(), buf) == nullptr) {
      if (errno == ENOENT) {
        std::error_code ec;
        const fs::path to = fs::read_symlink(target, ec);
        refuse(target, "is a symbolic link to " + (ec ? std::string("a missing file") : to.string()) +
                           ", which does not exist; not written (create the file or remove the link)");
      }
      fail_errno(errno, target, "cannot resolve the symbolic link");
    }
    resolved = buf;
  }
  mode_t mode = 0;
  existing_regular(resolved, target, mode);
  return resolved;
}

AtomicOutputFile::AtomicOutputFile(const fs::path& target, SaveOptions options)
    : target_(target), resolved_(checked_output_target(target)), options_(options) {
  // In the directory of the file that is replaced, so that the rename stays on one file system.
  tmp_ = resolved_.string() + ".tmp.XXXXXX";
  fd_ = ::mkostemp(tmp_.data(), O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    tmp_.clear();
    fail_errno(err, target_, "cannot create a temporary file beside it");
  }
  struct stat old {};
  const mode_t mode = ::stat(resolved_.c_str(), &old) == 0 ? (old.st_mode & 07777) : 0644;
  if (::fchmod(fd_, mode) != 0) {
    const int err = errno;
    discard();
    fail_errno(err, tmp_, "cannot set the mode of the temporary file");
  }
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_) discard();
}

void AtomicOutputFile::discard() noexcept {
  if (stream_ != nullptr) {
    std::fclose(stream_);  // closes fd_ too
    stream_ = nullptr;
    fd_ = -1;
  }
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
}

std::FILE* AtomicOutputFile::stream() {
  if (stream_ == nullptr) {
    if (fd_ < 0) refuse(target_, "written after commit");
    stream_ = ::fdopen(fd_, "w");
    if (stream_ == nullptr) fail_errno(errno, tmp_, "cannot open a stream on the temporary file");
  }
  return stream_;
}

void AtomicOutputFile::write(std::string_view bytes) {
  if (fd_ < 0) refuse(target_, "written after commit");
  if (stream_ != nullptr) {
    if (std::fwrite(bytes.data(), 1, bytes.size(), stream_) != bytes.size())
      fail_errno(errno, tmp_, "cannot write the temporary file");
    return;
  }
  write_all(fd_, bytes, tmp_);
}

void AtomicOutputFile::commit() {
  if (committed_ || fd_ < 0) refuse(target_, "committed twice");
  try {
    if (stream_ != nullptr) {
      if (std::fflush(stream_) != 0 || std::ferror(stream_) != 0)
        fail_errno(errno != 0 ? errno : EIO, tmp_, "cannot write the temporary file");
    }
    if (::fsync(fd_) != 0) fail_errno(errno, tmp_, "cannot fsync the temporary file");
    const int rc = stream_ != nullptr ? std::fclose(stream_) : ::close(fd_);
    stream_ = nullptr;
    fd_ = -1;
    if (rc != 0) fail_errno(errno, tmp_, "cannot close the temporary file");
    // Again, just before the rename: the name may have been replaced since the constructor.
    mode_t mode = 0;
    if (existing_regular(resolved_, target_, mode) && options_.keep_backup) {
      // Keep the previous file as FILE.bak. A hard link is atomic and costs no copy; the rename
      // below then only swaps the name FILE to the new inode.
      const fs::path bak = resolved_.string() + ".bak";
      mode_t bak_mode = 0;
      if (existing_regular(bak, bak, bak_mode) && ::unlink(bak.c_str()) != 0)
        fail_errno(errno, bak, "cannot remove the old backup");
      if (::link(resolved_.c_str(), bak.c_str()) != 0) {
        std::error_code ec;
        fs::copy_file(resolved_, bak, fs::copy_options::overwrite_existing, ec);
        if (ec) fail_errno(ec.value(), bak, "cannot keep the previous file here");
      }
    }
    if (::rename(tmp_.c_str(), resolved_.c_str()) != 0)
      fail_errno(errno, target_, "cannot rename the temporary file onto it");
  } catch (...) {
    discard();
    throw;
  }
  committed_ = true;
  // Make the rename itself durable.
  const fs::path dir = resolved_.has_parent_path() ? resolved_.parent_path() : fs::path(".");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void atomic_save(const fs::path& target, std::string_view text, const SaveOptions& options) {
  AtomicOutputFile out(target, options);
  out.write(text);
  out.commit();
}

bool refuse_output_over_inputs(const std::string& output, const std::vector<NamedInput>& inputs,
                               std::string& error) {
  if (output.empty() || output == "-") return false;
  struct stat out {};
  const bool out_exists = ::stat(output.c_str(), &out) == 0;
  std::error_code ec;
  const fs::path out_path = fs::weakly_canonical(fs::absolute(output, ec), ec);
  for (const NamedInput& in : inputs) {
    if (in.path.empty() || in.path == "-") continue;
    bool same = false;
    struct stat st {};
    if (out_exists && ::stat(in.path.c_str(), &st) == 0) {
      same = st.st_dev == out.st_dev && st.st_ino == out.st_ino;
    } else {
      std::error_code ec2;
      const fs::path in_path = fs::weakly_canonical(fs::absolute(in.path, ec2), ec2);
      same = !ec && !ec2 && in_path == out_path;
    }
    if (same) {
      error = output + ": is the same file as the " + in.what + " " + in.path +
              "; refusing to write an output over an input (choose another output file)";
      return true;
    }
  }
  return false;
}

}  // namespace exc::core
