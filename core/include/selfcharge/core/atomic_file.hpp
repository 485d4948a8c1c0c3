#pragma once
// Outputs never appear half-written under their final name (docs/contract.md):
// writers write to a hidden temporary beside the target and commit() renames
// it into place; a destroyed, uncommitted AtomicFile removes its temporary.
#include <filesystem>
#include <string>
#include <string_view>

namespace selfcharge {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);
  // A temporary with a fixed name, for outputs that grow over a long run and
  // are continued after an interruption (the DEM's streamed dem.h5). With
  // keep_on_failure the temporary survives an uncommitted destruction, so a
  // resumed run can pick it up.
  AtomicFile(std::filesystem::path final_path, std::filesystem::path tmp_path,
             bool keep_on_failure);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&&) noexcept;

  // Where the writer should write (the temporary).
  const std::filesystem::path& tmp_path() const { return tmp_; }
  const std::filesystem::path& final_path() const { return final_; }
  // Renames the temporary onto the final name. Throws RuntimeError on failure.
  void commit();

 private:
  std::filesystem::path final_, tmp_;
  bool committed_ = false;
  bool keep_on_failure_ = false;
};

// Writes `content` to `path` atomically; throws RuntimeError (with the path)
// when the write or the rename fails (disk full, permissions).
void write_text_atomic(const std::filesystem::path& path, std::string_view content);

// Removes the temporaries AtomicFile left in `dir` (not below it) when their
// writer died without unwinding (SIGKILL, power loss): hidden
// ".NAME.tmp-PID-HEX" entries whose PID is no running process. Temporaries
// of live processes (another shard writing beside us) are kept.
void remove_stale_temporaries(const std::filesystem::path& dir);

// The whole of an input file, or an InputError that says why not: "<what>
// PATH does not exist", "... is a directory, not a file", "... cannot be
// read: <reason>". `what` names the input (it may be an {option} mark).
// (std::ifstream "opens" a directory and then never reads from it.)
std::string read_input_file(const std::filesystem::path& path, const std::string& what);

// An output directory for one `--out DIR` run.
//  - refuses (InputError) when DIR already holds `marker` (summary.json) and !force,
//  - refuses (InputError) when DIR cannot be created or written,
//  - removes DIR again on destruction when it created DIR and commit() was not called,
//    so a failed run leaves nothing behind;
//  - removes the stale temporaries of an earlier, killed run in an existing DIR.
class OutputDir {
 public:
  OutputDir(std::filesystem::path dir, bool force, std::string marker = "summary.json");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  std::filesystem::path file(std::string_view name) const { return dir_ / name; }
  const std::filesystem::path& path() const { return dir_; }
  void commit() { committed_ = true; }

 private:
  std::filesystem::path dir_;
  bool created_ = false, committed_ = false;
};

}  // namespace selfcharge
