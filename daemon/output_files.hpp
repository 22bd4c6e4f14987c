// A run's output files, written so that a failure loses nothing (docs/refmapd.md, "Outputs").
// Each file goes to a temporary file beside its final name (written, flushed, fsync'd); only
// when every one is whole are they renamed over the previous ones and the directory fsync'd.
// On any error the temporary files are removed and the previous outputs stay as they were.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace refmap::daemon {

class OutputSet {
 public:
  explicit OutputSet(std::filesystem::path dir);
  ~OutputSet();  // removes what was staged and not committed
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Stages `name` with `bytes`. False when it cannot be written whole; error() names the file.
  // After a failure every further add() and commit() fails too.
  bool add(const std::string& name, std::string_view bytes);
  // Renames every staged file into place. False on the first failure (error() names the file).
  bool commit();
  const std::string& error() const { return error_; }
  const std::filesystem::path& directory() const { return dir_; }

 private:
  struct Staged {
    std::filesystem::path temp, target;
  };
  void discard();

  std::filesystem::path dir_;
  std::vector<Staged> staged_;
  std::string error_;
};

// At start, before any mapping: `dir` is created if missing, a probe file can be created,
// written, fsync'd and removed, and at least `need_bytes` are free there. One line saying what
// is wrong (naming the directory), or empty.
std::string check_output_directory(const std::filesystem::path& dir, std::uint64_t need_bytes);

}  // namespace refmap::daemon
