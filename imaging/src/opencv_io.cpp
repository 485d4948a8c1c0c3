// Loads the OpenCV I/O module (opencv_io.hpp) on first use.
#include "opencv_io.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <filesystem>
#include <mutex>
#include <vector>

#include "selfcharge/core/error.hpp"

namespace selfcharge::imaging::detail {

namespace {

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

const OpenCvIo& load() {
  const std::string name = SELFCHARGE_OPENCV_IO_NAME;
  std::vector<std::filesystem::path> tried;
  if (const auto dir = executable_dir(); !dir.empty())
    tried.push_back((dir / SELFCHARGE_OPENCV_IO_RELDIR / name).lexically_normal());
  tried.push_back(std::filesystem::path(SELFCHARGE_OPENCV_IO_BUILD_DIR) / name);
  tried.push_back(std::filesystem::path(SELFCHARGE_OPENCV_IO_INSTALL_DIR) / name);
  std::string why;
  for (const auto& p : tried) {
    std::error_code ec;
    if (!std::filesystem::exists(p, ec)) continue;
    // RTLD_LOCAL: the module's libraries serve it alone; RTLD_NOW: a module
    // whose libraries are missing fails here, with dlerror's reason, not later.
    void* h = dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* e = dlerror();
      why = p.string() + ": " + (e ? e : "dlopen failed");
      continue;
    }
    using Entry = const OpenCvIo* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(h, "selfcharge_opencv_io"));
    const OpenCvIo* io = entry ? entry() : nullptr;
    if (io && io->abi == kOpenCvIoAbi) return *io;  // kept loaded for the process's life
    why = p.string() + ": not a matching selfcharge_opencv_io module (rebuild or reinstall selfcharge)";
    dlclose(h);
  }
  std::string list;
  for (const auto& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  throw RuntimeError("cannot load OpenCV's image and video I/O module " + name +
                     (why.empty() ? " (looked in " + list + ")" : " (" + why + ")") +
                     "; it is needed for image sequences, the OpenCV video reader and synth: "
                     "rebuild or reinstall selfcharge");
}

}  // namespace

const OpenCvIo& opencv_io() {
  // A failure is not cached: each caller gets the error (and its message).
  static std::mutex m;
  static const OpenCvIo* io = nullptr;
  std::lock_guard<std::mutex> l(m);
  if (!io) io = &load();
  return *io;
}

}  // namespace selfcharge::imaging::detail
