#include "daemon/persistence/session_recorder.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <tuple>

#include "daemon/persistence/utc_stamp.hpp"
#include "drivers/scip/command.hpp"

namespace refmap::persistence {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kPrefix = "session-";
constexpr std::string_view kExtension = ".refcap";
constexpr std::size_t kStampLength = 16;  // YYYYMMDDTHHMMSSZ

// session-<stamp>-<index>.refcap -> (stamp, index); anything else is not ours.
struct Named {
  std::string stamp;
  std::uint64_t index = 0;
  fs::path path;
};
std::optional<Named> parse_name(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name.size() < kPrefix.size() + kStampLength + 2 + kExtension.size() ||
      !name.starts_with(kPrefix) || !name.ends_with(kExtension) ||
      name[kPrefix.size() + kStampLength] != '-') {
    return std::nullopt;
  }
  const std::size_t digits_at = kPrefix.size() + kStampLength + 1;
  const std::size_t digits_end = name.size() - kExtension.size();
  Named n{name.substr(kPrefix.size(), kStampLength), 0, p};
  const auto [end, ec] = std::from_chars(name.data() + digits_at, name.data() + digits_end, n.index);
  if (ec != std::errc() || end != name.data() + digits_end) return std::nullopt;
  return n;
}

std::vector<Named> list(const fs::path& dir) {
  std::vector<Named> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    if (auto n = parse_name(entry.path())) out.push_back(std::move(*n));
  }
  std::sort(out.begin(), out.end(), [](const Named& a, const Named& b) {
    return std::tie(a.stamp, a.index) < std::tie(b.stamp, b.index);
  });
  return out;
}

}  // namespace

std::string RecordOptions::validate() const {
  if (max_file_bytes < (16u << 10) || max_file_bytes > (1ull << 40)) {
    return "record.max_file_bytes: " + std::to_string(max_file_bytes) +
           " is outside 16384 .. 1099511627776 bytes";
  }
  if (max_files < 1 || max_files > 100000) {
    return "record.max_files: " + std::to_string(max_files) + " is outside 1 .. 100000";
  }
  return {};
}

std::filesystem::path recordings_directory(const std::filesystem::path& state_directory) {
  return state_directory / "recordings";
}

SessionRecorder::SessionRecorder(std::filesystem::path directory, RecordOptions options)
    : directory_(std::move(directory)), options_(options), stamp_(utc_stamp()) {
  std::error_code ec;
  fs::create_directories(directory_, ec);
  if (ec) throw std::runtime_error("cannot create " + directory_.string() + ": " + ec.message());
  // A restart within the same second continues the numbering instead of overwriting.
  for (const Named& n : list(directory_)) {
    if (n.stamp == stamp_) next_index_ = std::max(next_index_, n.index + 1);
  }
}

SessionRecorder::~SessionRecorder() { close(); }

void SessionRecorder::write_locked(scip::RecordType type, std::int64_t host_time_ns,
                                   std::string_view payload) {
  if (!writer_) return;
  writer_->write_record(type, host_time_ns, payload);
  if (!writer_->good()) {
    stats_.error = writer_->error();
    spdlog::error("recording stopped: {}", stats_.error);
    closed_bytes_ += writer_->bytes_written();
    writer_.reset();
    stats_.current.clear();
  }
}

bool SessionRecorder::ensure_file_locked() {
  if (writer_) return true;
  if (closed_ || !stats_.error.empty()) return false;
  std::array<char, 16> index{};
  std::snprintf(index.data(), index.size(), "%04llu", static_cast<unsigned long long>(next_index_++));
  const fs::path path =
      directory_ / (std::string(kPrefix) + stamp_ + "-" + index.data() + std::string(kExtension));
  try {
    writer_ = std::make_unique<scip::CaptureWriter>(path);
  } catch (const std::exception& e) {
    stats_.error = e.what();
    spdlog::error("recording stopped: {}", stats_.error);
    return false;
  }
  ++stats_.files_started;
  stats_.current = path;
  prune_locked();
  // What a reader needs before the rest of the session: where it starts, what device it is.
  if (session_time_ns_) write_locked(scip::RecordType::SessionStart, *session_time_ns_, {});
  if (device_payload_) write_locked(scip::RecordType::DeviceInfo, device_time_ns_, *device_payload_);
  // A file started while the client reads the scans still in flight after its QT repeats the
  // QT: those scans are dropped on replay, as the live client dropped them.
  if (quit_time_ns_) write_locked(scip::RecordType::HostRequest, *quit_time_ns_, "QT\n");
  return writer_ != nullptr;
}

void SessionRecorder::rotate_locked() {
  if (writer_) {
    writer_->close();
    if (!writer_->good()) stats_.error = writer_->error();
    closed_bytes_ += writer_->bytes_written();
    writer_.reset();
    stats_.current.clear();
  }
  ensure_file_locked();
}

void SessionRecorder::prune_locked() {
  std::vector<Named> files = list(directory_);
  std::size_t excess = files.size() > static_cast<std::size_t>(options_.max_files)
                           ? files.size() - static_cast<std::size_t>(options_.max_files)
                           : 0;
  for (const Named& n : files) {
    if (excess == 0) break;
    if (n.path == stats_.current) continue;
    std::error_code ec;
    if (fs::remove(n.path, ec)) {
      ++stats_.files_deleted;
      --excess;
    } else if (ec) {
      spdlog::warn("recording: cannot delete {}: {}", n.path.string(), ec.message());
      --excess;
    }
  }
}

void SessionRecorder::on_connected(std::int64_t host_time_ns) {
  std::lock_guard lock(mutex_);
  last_time_ns_ = host_time_ns;
  last_sensor_byte_ = 0;
  // A new session is a natural place to start the next file; the old session's identity
  // is not repeated in it.
  session_time_ns_.reset();
  device_payload_.reset();
  quit_time_ns_.reset();
  if (writer_ && writer_->bytes_written() >= options_.max_file_bytes) rotate_locked();
  if (!ensure_file_locked()) return;
  write_locked(scip::RecordType::SessionStart, host_time_ns, {});
  session_time_ns_ = host_time_ns;
}

void SessionRecorder::on_bytes(scip::Direction dir, std::int64_t host_time_ns,
                               std::string_view bytes) {
  if (bytes.empty()) return;
  std::lock_guard lock(mutex_);
  if (!ensure_file_locked()) return;
  last_time_ns_ = host_time_ns;
  if (dir == scip::Direction::ToSensor) {
    write_locked(scip::RecordType::HostRequest, host_time_ns, bytes);
    note_request_locked(bytes, host_time_ns);
    return;
  }
  std::string_view rest = bytes;
  const std::uint64_t size = writer_->bytes_written();
  if (size >= options_.max_file_bytes) {
    // The end of a reply (an empty line) is where the next file starts.
    std::size_t cut = std::string_view::npos;
    char previous = last_sensor_byte_;
    for (std::size_t i = 0; i < rest.size(); ++i) {
      if (rest[i] == '\n' && previous == '\n') {
        cut = i + 1;
        break;
      }
      previous = rest[i];
    }
    if (cut != std::string_view::npos) {
      write_locked(scip::RecordType::SensorBytes, host_time_ns, rest.substr(0, cut));
      rest.remove_prefix(cut);
      rotate_locked();
    } else if (size + rest.size() >= options_.max_file_bytes + kForcedSplitSlack) {
      ++stats_.forced_splits;
      rotate_locked();
    }
  }
  if (!rest.empty()) write_locked(scip::RecordType::SensorBytes, host_time_ns, rest);
  last_sensor_byte_ = bytes.back();
}

void SessionRecorder::note_request_locked(std::string_view request, std::int64_t host_time_ns) {
  if (request.starts_with("QT")) {
    quit_time_ns_ = host_time_ns;
  } else if (scip::parse_measurement_request(request.substr(0, request.find('\n')))) {
    quit_time_ns_.reset();  // streaming again
  }
}

void SessionRecorder::on_device(const scip::DeviceInfo& device) {
  std::string payload = scip::encode_device_payload(device.vv_reply, device.pp_reply, device.ii_reply);
  std::lock_guard lock(mutex_);
  if (!ensure_file_locked()) return;  // before remembering it: a new file would repeat it
  device_payload_ = std::move(payload);
  device_time_ns_ = last_time_ns_;  // as CaptureWriter: the time of the latest record
  write_locked(scip::RecordType::DeviceInfo, device_time_ns_, *device_payload_);
}

void SessionRecorder::close() {
  std::lock_guard lock(mutex_);
  if (writer_) {
    writer_->close();
    if (!writer_->good() && stats_.error.empty()) stats_.error = writer_->error();
    closed_bytes_ += writer_->bytes_written();
    writer_.reset();
  }
  stats_.current.clear();
  closed_ = true;
}

RecorderStats SessionRecorder::stats() const {
  std::lock_guard lock(mutex_);
  RecorderStats s = stats_;
  s.bytes_written = closed_bytes_ + (writer_ ? writer_->bytes_written() : 0);
  return s;
}

std::vector<std::filesystem::path> SessionRecorder::files() const {
  std::vector<fs::path> out;
  for (Named& n : list(directory_)) out.push_back(std::move(n.path));
  return out;
}

}  // namespace refmap::persistence
