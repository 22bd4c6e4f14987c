#include "daemon/persistence/checkpoint_store.hpp"
#include "daemon/persistence/utc_stamp.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <utility>

namespace refmap::persistence {
namespace {

namespace fs = std::filesystem;

std::string errno_text(int e) { return std::strerror(e); }

CheckpointError io_error(const fs::path& file, const std::string& what, int e) {
  return CheckpointError{CheckpointErrorKind::IoError, 0, "file",
                         what + " " + file.string() + ": " + errno_text(e)};
}

// Closes a descriptor on every path out.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

bool write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

bool fsync_directory(const fs::path& dir) {
  const Fd fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  return fd.get() >= 0 && ::fsync(fd.get()) == 0;
}

// The whole file, or the errno that stopped reading (ENOENT: no file).
std::optional<std::string> read_file(const fs::path& file, int& error) {
  const Fd fd(::open(file.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    error = errno;
    return std::nullopt;
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    error = errno;
    return std::nullopt;
  }
  std::string bytes;
  bytes.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::read(fd.get(), bytes.data() + got, bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      error = errno;
      return std::nullopt;
    }
    if (n == 0) break;  // shrank while reading: what is there is decoded (and will fail)
    got += static_cast<std::size_t>(n);
  }
  bytes.resize(got);
  return bytes;
}

}  // namespace

std::string_view to_string(LoadStatus status) {
  switch (status) {
    case LoadStatus::Loaded:
      return "loaded";
    case LoadStatus::None:
      return "none";
    case LoadStatus::Damaged:
      return "damaged";
    case LoadStatus::Incompatible:
      return "incompatible";
    case LoadStatus::Unreadable:
      return "unreadable";
  }
  return "unknown";
}

CheckpointStore::CheckpointStore(std::filesystem::path directory, bool keep_previous)
    : directory_(std::move(directory)), keep_previous_(keep_previous) {}

Expected<WriteReport> CheckpointStore::write(const pipeline::SlamState& state,
                                             const nlohmann::json& objects,
                                             const nlohmann::json& metadata) {
  return write(encode_checkpoint(state, objects, metadata));
}

Expected<WriteReport> CheckpointStore::write(std::string_view bytes) {
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(directory_, ec);
  if (ec) {
    return CheckpointError{CheckpointErrorKind::IoError, 0, "file",
                           "cannot create " + directory_.string() + ": " + ec.message()};
  }
  const fs::path tmp = temporary_path();
  {
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (fd.get() < 0) return io_error(tmp, "cannot create", errno);
    if (!write_all(fd.get(), bytes)) {
      const int e = errno;
      ::unlink(tmp.c_str());
      return io_error(tmp, "cannot write", e);
    }
    // The data must be on the device before the rename makes it the checkpoint.
    if (::fsync(fd.get()) != 0) {
      const int e = errno;
      ::unlink(tmp.c_str());
      return io_error(tmp, "cannot fsync", e);
    }
    if (::close(fd.release()) != 0) {
      const int e = errno;
      ::unlink(tmp.c_str());
      return io_error(tmp, "cannot close", e);
    }
  }
  const fs::path current = path();
  if (keep_previous_) {
    // A hard link, then a rename: checkpoint.rfmc itself is never missing, even for an instant.
    const fs::path prev = previous_path();
    const fs::path prev_tmp = prev.string() + ".tmp";
    ::unlink(prev_tmp.c_str());
    if (::link(current.c_str(), prev_tmp.c_str()) == 0) {
      if (::rename(prev_tmp.c_str(), prev.c_str()) != 0) ::unlink(prev_tmp.c_str());
    } else if (errno != ENOENT) {
      spdlog::warn("checkpoint: cannot keep the previous generation ({}): {}", prev.string(),
                   errno_text(errno));
    }
  }
  if (::rename(tmp.c_str(), current.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return io_error(current, "cannot rename the temp file over", e);
  }
  // The rename itself must survive a power loss.
  if (!fsync_directory(directory_)) return io_error(directory_, "cannot fsync the directory", errno);
  return WriteReport{bytes.size(),
                     std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count()};
}

std::vector<std::filesystem::path> CheckpointStore::remove_temporaries() {
  std::vector<fs::path> removed;
  for (const fs::path& p : {temporary_path(), fs::path(previous_path().string() + ".tmp")}) {
    std::error_code ec;
    if (fs::remove(p, ec)) {
      spdlog::info("checkpoint: removed {} (left by an interrupted write)", p.string());
      removed.push_back(p);
    }
  }
  return removed;
}

std::filesystem::path CheckpointStore::set_aside(const std::filesystem::path& file,
                                                 std::string_view why) {
  const std::string base = file.string() + "." + std::string(why) + "-" + utc_stamp();
  fs::path target = base;
  for (int k = 2; fs::exists(target); ++k) target = base + "-" + std::to_string(k);
  std::error_code ec;
  fs::rename(file, target, ec);
  if (ec) {
    spdlog::error("checkpoint: cannot set {} aside: {}", file.string(), ec.message());
    return {};
  }
  fsync_directory(directory_);
  return target;
}

LoadResult CheckpointStore::load(const slam::TsdGridOptions& expected) {
  LoadResult r;
  r.removed_temporaries = remove_temporaries();

  // One file: Loaded, or why not (with the file set aside unless it could not be read).
  const auto try_file = [&](const fs::path& file, bool previous) -> std::optional<LoadStatus> {
    int error = 0;
    std::optional<std::string> bytes = read_file(file, error);
    if (!bytes) {
      if (error == ENOENT) return std::nullopt;
      const CheckpointError e = io_error(file, "cannot read", error);
      spdlog::error("checkpoint: {}", e.message);
      if (!previous) r.error = e;
      return LoadStatus::Unreadable;
    }
    Expected<Checkpoint> decoded = decode_checkpoint(*bytes, expected);
    if (decoded) {
      r.checkpoint = std::move(*decoded);
      r.from_previous = previous;
      return LoadStatus::Loaded;
    }
    const bool mismatch = decoded.error().kind == CheckpointErrorKind::GeometryMismatch;
    const fs::path aside = set_aside(file, mismatch ? "incompatible" : "damaged");
    spdlog::warn("checkpoint: {} not used ({}); set aside as {}", file.string(),
                 decoded.error().message, aside.string());
    if (!aside.empty()) r.set_aside.push_back(aside);
    if (!previous) r.error = decoded.error();
    return mismatch ? LoadStatus::Incompatible : LoadStatus::Damaged;
  };

  // No current file means none, even if a previous generation exists: deleting
  // checkpoint.rfmc is how an operator starts afresh.
  const std::optional<LoadStatus> current = try_file(path(), false);
  if (!current) {
    r.status = LoadStatus::None;
    return r;
  }
  r.status = *current;
  if (r.status == LoadStatus::Damaged && keep_previous_) {
    if (try_file(previous_path(), true) == LoadStatus::Loaded) {
      r.status = LoadStatus::Loaded;
      spdlog::warn("checkpoint: resuming from the previous generation {} ({} scans)",
                   previous_path().string(), r.checkpoint->state.scans);
    }
  }
  if (r.status == LoadStatus::Loaded && !r.from_previous) {
    spdlog::info("checkpoint: loaded {} ({} scans, {} tiles)", path().string(),
                 r.checkpoint->state.scans, r.checkpoint->state.grid.allocated_tiles());
  }
  return r;
}

}  // namespace refmap::persistence
