// Outputs against inputs, and outputs prepared before any is replaced (exc/calib/output_files.hpp).
#include "exc/calib/output_files.hpp"

#include "exc/core/file_output.hpp"

#include <sys/stat.h>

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

// The temporary, its fsync and the rename are core's one atomic save (exc/core/file_output.hpp):
// a non-regular target is refused there and a symbolic link written through to its target.
PreparedFile::PreparedFile(fs::path target, const std::string& text)
    : target_(std::move(target)), file_(std::make_unique<core::AtomicOutputFile>(target_)) {
  file_->write(text);
}

PreparedFile::PreparedFile(PreparedFile&& other) noexcept = default;
PreparedFile::~PreparedFile() = default;  // an uncommitted AtomicOutputFile removes its temporary

void PreparedFile::commit() {
  file_->commit();
  file_.reset();
}

void check_writable(const fs::path& file) {
  const PreparedFile probe(file, "");  // created, then removed by its destructor
}

}  // namespace exc::calib
