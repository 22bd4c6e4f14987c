#include "daemon/output_files.hpp"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace refmap::daemon {

namespace fs = std::filesystem;

namespace {

std::string errno_text(int e) { return std::strerror(e); }

// Writes all of `bytes` to a new file and fsyncs it; the errno of the first failure, or 0.
int write_durably(const fs::path& path, std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  int error = 0;
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      error = errno;
      break;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  // Delayed allocation: a full disk may show only here.
  if (error == 0 && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  return error;
}

int fsync_directory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int error = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return error;
}

fs::path temp_name(const fs::path& target) {
  return target.parent_path() /
         ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()));
}

}  // namespace

OutputSet::OutputSet(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ignored;  // checked at start; if it went since, the first add() says so
  fs::create_directories(dir_, ignored);
}

OutputSet::~OutputSet() { discard(); }

void OutputSet::discard() {
  for (const Staged& s : staged_) ::unlink(s.temp.c_str());
  staged_.clear();
}

bool OutputSet::add(const std::string& name, std::string_view bytes) {
  if (!error_.empty()) return false;
  const fs::path target = dir_ / name;
  const fs::path temp = temp_name(target);
  if (const int e = write_durably(temp, bytes); e != 0) {
    ::unlink(temp.c_str());
    error_ = "cannot write " + target.string() + ": " + errno_text(e);
    discard();
    return false;
  }
  staged_.push_back({temp, target});
  return true;
}

bool OutputSet::commit() {
  if (!error_.empty()) return false;
  // Each rename replaces one whole file with another; none is ever partly written.
  for (std::size_t i = 0; i < staged_.size(); ++i) {
    if (::rename(staged_[i].temp.c_str(), staged_[i].target.c_str()) != 0) {
      error_ = "cannot rename " + staged_[i].temp.string() + " to " + staged_[i].target.string() +
               ": " + errno_text(errno);
      staged_.erase(staged_.begin(), staged_.begin() + static_cast<std::ptrdiff_t>(i));
      discard();
      return false;
    }
  }
  staged_.clear();
  if (const int e = fsync_directory(dir_); e != 0) {
    error_ = "cannot fsync the directory " + dir_.string() + ": " + errno_text(e);
    return false;
  }
  return true;
}

std::string check_output_directory(const fs::path& dir, std::uint64_t need_bytes) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return "--output-dir " + dir.string() + ": cannot create it: " + ec.message();
  if (!fs::is_directory(dir, ec)) return "--output-dir " + dir.string() + ": is not a directory";
  const fs::path probe = dir / (".refmapd-probe-" + std::to_string(::getpid()));
  const int e = write_durably(probe, "refmapd output directory probe\n");
  ::unlink(probe.c_str());
  if (e != 0) return "--output-dir " + dir.string() + ": cannot write there: " + errno_text(e);
  struct statvfs vfs {};
  if (::statvfs(dir.c_str(), &vfs) != 0) {
    return "--output-dir " + dir.string() + ": cannot read its free space: " + errno_text(errno);
  }
  const std::uint64_t free_bytes = static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize;
  if (free_bytes < need_bytes) {
    return "--output-dir " + dir.string() + ": " + std::to_string(free_bytes / 1024) +
           " KiB free, the outputs need up to " + std::to_string(need_bytes / 1024) + " KiB";
  }
  return {};
}

}  // namespace refmap::daemon
