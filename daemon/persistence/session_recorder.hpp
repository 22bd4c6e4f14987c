// Records the live session as capture files (docs/capture-format.md) beside the checkpoints,
// rotated by size, each file a complete capture that replays on its own.
//
// A WireTap of the Ethernet client. A file is started at the first byte of a session (no empty
// files from a daemon waiting for an absent scanner) and replaced by the next one once it is
// past max_file_bytes, at the end of a SCIP reply (an empty line), so no scan is split between
// two files. The next file starts with its header and repeats the session's SessionStart and
// DeviceInfo records, and its QT while the scans in flight after it are read, which is all a
// reader needs to decode the rest as the live client did. At most max_files are
// kept: the oldest are deleted. Write errors never reach the client's I/O loop: recording
// stops and stats().error says why.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/client.hpp"

namespace refmap::persistence {

struct RecordOptions {
  bool enabled = false;
  std::uint64_t max_file_bytes = 256ull << 20;  // bytes; rotate past this: 16 KiB .. 1 TiB
  int max_files = 8;                            // files kept, the current one included: 1 .. 100000
  // Empty when valid; else one line naming the field, the value and the allowed range.
  std::string validate() const;
};

// <state directory>/recordings
std::filesystem::path recordings_directory(const std::filesystem::path& state_directory);

struct RecorderStats {
  std::uint64_t files_started = 0;
  std::uint64_t files_deleted = 0;   // the oldest, past max_files
  std::uint64_t bytes_written = 0;   // all files
  std::uint64_t forced_splits = 0;   // rotations inside a reply (no reply end for 1 MiB)
  std::filesystem::path current;     // empty before the first byte and after close()
  std::string error;                 // empty while recording works
};

class SessionRecorder : public scip::WireTap {
 public:
  // Past max_file_bytes + this without a reply end (not SCIP): the file is cut anyway.
  static constexpr std::uint64_t kForcedSplitSlack = 1u << 20;

  // Creates `directory` if missing (throws std::runtime_error if it cannot).
  SessionRecorder(std::filesystem::path directory, RecordOptions options);
  ~SessionRecorder() override;
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  void on_connected(std::int64_t host_time_ns) override;
  void on_bytes(scip::Direction dir, std::int64_t host_time_ns, std::string_view bytes) override;
  void on_device(const scip::DeviceInfo& device) override;

  void close();
  RecorderStats stats() const;
  // The recordings in the directory, oldest first (this recorder's and earlier runs').
  std::vector<std::filesystem::path> files() const;

 private:
  void write_locked(scip::RecordType type, std::int64_t host_time_ns, std::string_view payload);
  bool ensure_file_locked();
  void rotate_locked();
  void prune_locked();
  // Follows the stream state a new file must repeat: quit (QT) or streaming (a request).
  void note_request_locked(std::string_view request, std::int64_t host_time_ns);

  std::filesystem::path directory_;
  RecordOptions options_;
  std::string stamp_;      // UTC of the recorder's start, in every file name
  std::uint64_t next_index_ = 0;

  mutable std::mutex mutex_;  // only the client's thread writes; stats() readers wait
  std::unique_ptr<scip::CaptureWriter> writer_;
  std::uint64_t closed_bytes_ = 0;  // bytes of the files already finished
  RecorderStats stats_;
  bool closed_ = false;
  // What a new file repeats so that it replays on its own.
  std::optional<std::int64_t> session_time_ns_;
  std::optional<std::string> device_payload_;
  std::int64_t device_time_ns_ = 0;
  std::optional<std::int64_t> quit_time_ns_;  // the session's QT, if no request followed it
  std::int64_t last_time_ns_ = 0;
  char last_sensor_byte_ = 0;  // the reply end (LF LF) may straddle two chunks
};

}  // namespace refmap::persistence
