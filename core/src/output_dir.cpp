#include <unistd.h>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"

namespace fs = std::filesystem;

namespace selfcharge {

OutputDir::OutputDir(fs::path dir, bool force, std::string marker) : dir_(std::move(dir)) {
  std::error_code ec;
  if (fs::exists(dir_, ec)) {
    if (!fs::is_directory(dir_, ec))
      throw InputError("{out_dir} " + dir_.string() + " exists and is not a directory");
    if (!marker.empty() && fs::exists(dir_ / marker, ec) && !force)
      throw InputError("{out_dir} " + dir_.string() + " already holds " + marker +
                       "; use {force} to overwrite or choose another directory");
  } else {
    if (!fs::create_directories(dir_, ec) || ec)
      throw InputError("cannot create {out_dir} " + dir_.string() + ": " +
                       (ec ? ec.message() : std::string("unknown error")));
    created_ = true;
  }
  if (access(dir_.c_str(), W_OK | X_OK) != 0)
    throw InputError("{out_dir} " + dir_.string() + " is not writable");
  if (!created_) remove_stale_temporaries(dir_);
}

OutputDir::~OutputDir() {
  if (created_ && !committed_) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
}

}  // namespace selfcharge
