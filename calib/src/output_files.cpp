// Outputs against inputs, and outputs prepared before any is replaced (exc/calib/output_files.hpp).
#include "exc/calib/output_files.hpp"

#include "exc/core/file_output.hpp"

#include <sys/stat.h>

#include <system_error>

namespace exc::calib {

namespace fs = std::filesystem;

// core's rule (same device and inode, else the same resolved path), so that every program
// judges "this output is that input" alike.
bool same_file(const fs::path& a, const fs::path& b) {
  std::string unused;
  return core::refuse_output_over_inputs(a.string(), {{b.string(), "input"}}, unused);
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
