#include "daemon/systemd/logging.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "tests/daemon/systemd/notify_socket.hpp"

namespace refmap::systemd {
namespace {

using testing::ScopedEnv;
namespace fs = std::filesystem;

std::string stderr_identity() {
  struct stat st {};
  EXPECT_EQ(fstat(STDERR_FILENO, &st), 0);
  return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
}

// Points stderr at a file while it lives.
class CapturedStderr {
 public:
  CapturedStderr() : path_(fs::temp_directory_path() / ("refmap-stderr-" + std::to_string(::getpid()))) {
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    ::dup2(fd, STDERR_FILENO);
    ::close(fd);
  }
  ~CapturedStderr() {
    restore();
    fs::remove(path_);
  }
  CapturedStderr(const CapturedStderr&) = delete;
  CapturedStderr& operator=(const CapturedStderr&) = delete;
  std::string text() {
    restore();
    std::ifstream in(path_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
    saved_ = -1;
  }
  fs::path path_;
  int saved_ = -1;
};

// Keeps the default logger of the other tests.
class Logging : public ::testing::Test {
 protected:
  void SetUp() override { saved_ = spdlog::default_logger(); }
  void TearDown() override { spdlog::set_default_logger(saved_); }
  std::shared_ptr<spdlog::logger> saved_;
};

TEST(LogNames, AreSpdlogsOwnAndNothingElse) {
  EXPECT_EQ(parse_log_level("trace"), spdlog::level::trace);
  EXPECT_EQ(parse_log_level("debug"), spdlog::level::debug);
  EXPECT_EQ(parse_log_level("info"), spdlog::level::info);
  EXPECT_EQ(parse_log_level("warn"), spdlog::level::warn);
  EXPECT_EQ(parse_log_level("error"), spdlog::level::err);
  EXPECT_EQ(parse_log_level("critical"), spdlog::level::critical);
  EXPECT_EQ(parse_log_level("off"), spdlog::level::off);
  // spdlog::level::from_str turns these into "off"; here they are errors.
  for (const char* bad : {"", "INFO", "warning", "err", "verbose", "info "})
    EXPECT_EQ(parse_log_level(bad), std::nullopt) << bad;
  EXPECT_EQ(parse_log_target("auto"), LogTarget::Auto);
  EXPECT_EQ(parse_log_target("journal"), LogTarget::Journal);
  EXPECT_EQ(parse_log_target("terminal"), LogTarget::Terminal);
  EXPECT_EQ(parse_log_target("syslog"), std::nullopt);
  EXPECT_EQ(parse_log_target("Journal"), std::nullopt);
}

TEST_F(Logging, UnknownLevelOrTargetIsAnErrorAndChangesNothing) {
  const auto before = spdlog::default_logger();
  EXPECT_EQ(configure_logging("verbose", "terminal"),
            "logging.level = 'verbose': must be one of trace, debug, info, warn, error, critical, off");
  EXPECT_EQ(configure_logging("info", "syslog"),
            "logging.target = 'syslog': must be one of auto, journal, terminal");
  EXPECT_EQ(spdlog::default_logger(), before);
  LoggingOptions options;
  EXPECT_EQ(options.validate(), "");
  options.level = "warning";
  EXPECT_EQ(options.validate(),
            "logging.level = 'warning': must be one of trace, debug, info, warn, error, critical, off");
  options.level = "debug";
  options.target = "file";
  EXPECT_EQ(options.validate(), "logging.target = 'file': must be one of auto, journal, terminal");
}

TEST(JournalStream, MatchesOnlyTheExactDeviceAndInode) {
  EXPECT_TRUE(journal_stream_matches("2049:131", 2049, 131));
  EXPECT_FALSE(journal_stream_matches("2049:131", 2049, 132));
  EXPECT_FALSE(journal_stream_matches("2049:131", 2048, 131));
  for (const char* bad : {"", "2049", "2049:", ":131", "a:b", "2049:131x", "-1:131", "2049 131"})
    EXPECT_FALSE(journal_stream_matches(bad, 2049, 131)) << bad;
}

TEST(JournalStream, AutoMeansTheJournalOnlyWhenStderrIsTheJournalStream) {
  ScopedEnv stream("JOURNAL_STREAM");
  stream.unset();
  EXPECT_FALSE(stderr_is_journal());
  EXPECT_EQ(resolve_log_target(LogTarget::Auto), LogTarget::Terminal);
  stream.set(stderr_identity());
  EXPECT_TRUE(stderr_is_journal());
  EXPECT_EQ(resolve_log_target(LogTarget::Auto), LogTarget::Journal);
  EXPECT_EQ(resolve_log_target(LogTarget::Terminal), LogTarget::Terminal);
  {
    // stderr redirected by a parent: JOURNAL_STREAM is inherited but no longer ours.
    CapturedStderr captured;
    EXPECT_FALSE(stderr_is_journal());
    EXPECT_EQ(resolve_log_target(LogTarget::Auto), LogTarget::Terminal);
  }
  EXPECT_EQ(resolve_log_target(LogTarget::Journal), LogTarget::Journal);
}

TEST_F(Logging, TerminalWritesToStderrFromTheLevelUp) {
  ScopedEnv stream("JOURNAL_STREAM");
  stream.unset();
  CapturedStderr captured;
  ASSERT_EQ(configure_logging("warn", "auto"), "");
  auto sinks = spdlog::default_logger()->sinks();
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_TRUE(std::dynamic_pointer_cast<spdlog::sinks::stderr_color_sink_mt>(sinks[0]));
  spdlog::info("hidden below the level");
  spdlog::warn("shown at warn {}", 7);
  spdlog::error("shown at error");
  spdlog::default_logger()->flush();
  const std::string text = captured.text();
  EXPECT_EQ(text.find("hidden"), std::string::npos) << text;
  EXPECT_NE(text.find("[warning] shown at warn 7"), std::string::npos) << text;
  EXPECT_NE(text.find("[error] shown at error"), std::string::npos) << text;
  EXPECT_EQ(text.find('\x1b'), std::string::npos) << "colour codes in a file";
}

// The journal socket path is one for the machine: tests that serve or miss it take turns, also
// across the processes ctest runs side by side.
class JournalTurn {
 public:
  JournalTurn() : fd_(::open("/tmp/refmap-journal-test.lock", O_RDWR | O_CREAT | O_CLOEXEC, 0666)) {
    if (fd_ >= 0) ::flock(fd_, LOCK_EX);
  }
  ~JournalTurn() {
    if (fd_ >= 0) ::close(fd_);  // releases the lock
  }
  JournalTurn(const JournalTurn&) = delete;
  JournalTurn& operator=(const JournalTurn&) = delete;

 private:
  int fd_;
};

// The journal's native socket, served by the test when no journald runs here (containers, CI):
// sd_journal_send() writes one datagram of KEY=VALUE lines per entry to it.
class JournalReceiver {
 public:
  JournalReceiver() {
    const fs::path socket_path(kJournalSocket);
    std::error_code error;
    if (fs::exists(socket_path, error)) {
      if (live(socket_path)) {
        problem_ = "a journald is running here";
        return;
      }
      fs::remove(socket_path, error);  // left behind by an earlier, killed run
    }
    for (fs::path d = socket_path.parent_path(); !fs::exists(d); d = d.parent_path())
      created_.push_back(d);  // innermost first
    if (!created_.empty()) {
      fs::create_directories(socket_path.parent_path(), error);
      if (error) {
        problem_ = "cannot create " + socket_path.parent_path().string() + ": " + error.message();
        return;
      }
    }
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address = to_address(socket_path);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
      problem_ = std::string("cannot bind ") + socket_path.c_str() + ": " + std::strerror(errno);
      ::close(fd_);
      fd_ = -1;
      return;
    }
    bound_ = true;
  }
  ~JournalReceiver() {
    if (fd_ >= 0) ::close(fd_);
    std::error_code ignored;
    if (bound_) fs::remove(fs::path(kJournalSocket), ignored);
    for (const auto& d : created_) fs::remove(d, ignored);  // only if empty
  }
  JournalReceiver(const JournalReceiver&) = delete;
  JournalReceiver& operator=(const JournalReceiver&) = delete;

  const std::string& problem() const { return problem_; }

  // The next entry's fields.
  std::map<std::string, std::string> receive() {
    std::map<std::string, std::string> fields;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 10'000) <= 0) return fields;
    std::string buffer(65536, '\0');
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), 0);
    if (n <= 0) return fields;
    std::istringstream lines(buffer.substr(0, static_cast<std::size_t>(n)));
    for (std::string line; std::getline(lines, line);) {
      const auto eq = line.find('=');
      if (eq != std::string::npos) fields[line.substr(0, eq)] = line.substr(eq + 1);
    }
    return fields;
  }

 private:
  static sockaddr_un to_address(const fs::path& path) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    return address;
  }
  static bool live(const fs::path& path) {
    const int probe = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address = to_address(path);
    const bool ok = ::connect(probe, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
    ::close(probe);
    return ok;
  }
  JournalTurn turn_;
  std::string problem_;
  std::vector<fs::path> created_;
  int fd_ = -1;
  bool bound_ = false;
};

TEST_F(Logging, JournalEntriesCarryPriorityAndIdentifier) {
  JournalReceiver journal;
  if (!journal.problem().empty()) GTEST_SKIP() << "journal protocol not testable: " << journal.problem();
  ASSERT_EQ(configure_logging("debug", "journal"), "");
  auto sinks = spdlog::default_logger()->sinks();
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_TRUE(std::dynamic_pointer_cast<spdlog::sinks::systemd_sink_mt>(sinks[0]));

  spdlog::trace("below the level");
  spdlog::debug("scan {} registered", 12);
  auto entry = journal.receive();
  EXPECT_EQ(entry["MESSAGE"], "scan 12 registered");  // no timestamp of ours
  EXPECT_EQ(entry["PRIORITY"], "7");                   // LOG_DEBUG
  EXPECT_EQ(entry["SYSLOG_IDENTIFIER"], "refmapd");
  const std::pair<void (*)(const std::string&), const char*> levels[] = {
      {[](const std::string& m) { spdlog::info(m); }, "6"},      // LOG_INFO
      {[](const std::string& m) { spdlog::warn(m); }, "4"},      // LOG_WARNING
      {[](const std::string& m) { spdlog::error(m); }, "3"},     // LOG_ERR
      {[](const std::string& m) { spdlog::critical(m); }, "2"},  // LOG_CRIT
  };
  for (const auto& [log, priority] : levels) {
    log(std::string("at priority ") + priority);
    entry = journal.receive();
    EXPECT_EQ(entry["MESSAGE"], std::string("at priority ") + priority);
    EXPECT_EQ(entry["PRIORITY"], priority);
    EXPECT_EQ(entry["SYSLOG_IDENTIFIER"], "refmapd");
  }
}

TEST_F(Logging, AutoPicksTheJournalUnderSystemd) {
  JournalReceiver journal;
  if (!journal.problem().empty()) GTEST_SKIP() << "journal protocol not testable: " << journal.problem();
  ScopedEnv stream("JOURNAL_STREAM", stderr_identity());
  ASSERT_EQ(configure_logging("info", "auto"), "");
  auto sinks = spdlog::default_logger()->sinks();
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_TRUE(std::dynamic_pointer_cast<spdlog::sinks::systemd_sink_mt>(sinks[0]));
  spdlog::info("hello journal");
  EXPECT_EQ(journal.receive()["MESSAGE"], "hello journal");
}

TEST_F(Logging, NoJournalSocketMeansAnErrorForJournalAndTheTerminalForAuto) {
  const JournalTurn turn;
  if (fs::exists(fs::path(kJournalSocket))) GTEST_SKIP() << kJournalSocket << " exists here";
  ScopedEnv stream("JOURNAL_STREAM", stderr_identity());
  const auto before = spdlog::default_logger();
  EXPECT_EQ(configure_logging("info", "journal"),
            "logging.target = 'journal': no systemd journal here (/run/systemd/journal/socket is "
            "missing)");
  EXPECT_EQ(spdlog::default_logger(), before);
  ASSERT_EQ(configure_logging("info", "auto"), "");
  auto sinks = spdlog::default_logger()->sinks();
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_TRUE(std::dynamic_pointer_cast<spdlog::sinks::stderr_color_sink_mt>(sinks[0]));
}

}  // namespace
}  // namespace refmap::systemd
