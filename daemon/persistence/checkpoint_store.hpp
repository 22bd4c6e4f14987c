// The checkpoint file in the state directory, written so that a crash or kill -9 at any moment
// leaves either the previous or the new checkpoint intact, and read so that a damaged one is
// reported and set aside, never used.
//
// write(): temp file in the same directory, write all, fsync it, keep the current file as the
// previous generation (hard link), rename the temp file over checkpoint.rfmc, fsync the
// directory. load(): the current file if intact; if it is damaged it is renamed aside and the
// previous generation is tried (it was intact when it was replaced, and only damage after the
// fact, bit rot or a device that lied about fsync, can have spoilt the current one).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/persistence/checkpoint_codec.hpp"

namespace refmap::persistence {

inline constexpr std::string_view kCheckpointFile = "checkpoint.rfmc";

struct WriteReport {
  std::uint64_t bytes = 0;   // size of the checkpoint written
  double duration_ms = 0.0;  // open of the temp file .. fsync of the directory
};

enum class LoadStatus : std::uint8_t {
  Loaded,        // `checkpoint` holds it (from_previous: the previous generation)
  None,          // no checkpoint file: start afresh
  Damaged,       // the file (and the previous generation) failed to decode; set aside
  Incompatible,  // intact, but the map's geometry differs from the configuration; set aside
  Unreadable,    // the file exists but cannot be read (permissions, I/O): left in place
};
std::string_view to_string(LoadStatus status);

struct LoadResult {
  LoadStatus status = LoadStatus::None;
  std::optional<Checkpoint> checkpoint;
  bool from_previous = false;
  // Why the current file was not used (Damaged, Incompatible, Unreadable; or Loaded with
  // from_previous).
  std::optional<CheckpointError> error;
  std::vector<std::filesystem::path> set_aside;             // where unusable files went
  std::vector<std::filesystem::path> removed_temporaries;  // leftovers of an interrupted write
};

class CheckpointStore {
 public:
  // The directory is created on the first write if it is missing. keep_previous: keep the
  // replaced checkpoint as checkpoint.rfmc.prev (costs one more file of the same size).
  explicit CheckpointStore(std::filesystem::path directory, bool keep_previous = true);

  // Atomic replacement of the checkpoint; on error the old file is untouched.
  Expected<WriteReport> write(std::string_view bytes);
  Expected<WriteReport> write(const pipeline::SlamState& state, const nlohmann::json& objects,
                              const nlohmann::json& metadata);

  // Removes temporaries, then reads the checkpoint; unusable files are renamed to
  // checkpoint.rfmc.damaged-<UTC> (or .incompatible-<UTC>, .prev.damaged-<UTC>) and logged.
  LoadResult load(const slam::TsdGridOptions& expected);

  // Leftovers of a write that was interrupted (never a checkpoint: they were not renamed).
  std::vector<std::filesystem::path> remove_temporaries();

  const std::filesystem::path& directory() const { return directory_; }
  std::filesystem::path path() const { return directory_ / kCheckpointFile; }
  std::filesystem::path previous_path() const { return directory_ / (std::string(kCheckpointFile) + ".prev"); }
  std::filesystem::path temporary_path() const { return directory_ / (std::string(kCheckpointFile) + ".tmp"); }

 private:
  std::filesystem::path set_aside(const std::filesystem::path& file, std::string_view why);

  std::filesystem::path directory_;
  bool keep_previous_;
};

}  // namespace refmap::persistence
