// The progress line on real pseudo-terminals (issue 17): TerminalProgress itself, then the real
// refmapd --replay and refmap-eval carmen with stderr on a pty (a self-overwriting line with a
// rate and the time left, closed by a newline) and on a pipe (no carriage return at all).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "daemon/progress/terminal_progress.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::daemon::progress {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kBin = REFMAP_BIN_DIR;

// A pty pair (master, slave) or a pipe (read end, write end).
struct Channel {
  int read_fd = -1, write_fd = -1;
  explicit Channel(bool pty) {
    if (pty) {
      if (::openpty(&read_fd, &write_fd, nullptr, nullptr, nullptr) != 0) read_fd = write_fd = -1;
    } else {
      int fds[2];
      if (::pipe(fds) == 0) {
        read_fd = fds[0];
        write_fd = fds[1];
      }
    }
  }
  ~Channel() {
    if (read_fd >= 0) ::close(read_fd);
    if (write_fd >= 0) ::close(write_fd);
  }
  Channel(const Channel&) = delete;
  Channel& operator=(const Channel&) = delete;
};

// Everything readable now (the writer keeps its end open: no end of file to wait for).
std::string drain(int fd) {
  std::string out;
  char buffer[4096];
  while (true) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0 || (p.revents & POLLIN) == 0) break;
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
  }
  return out;
}

struct ChildRun {
  int status = -1;
  std::string stderr_text;
};

// Runs `argv` with stderr on a new pty or a pipe and stdout to /dev/null, reading stderr until
// the child exits (killed after `timeout`).
ChildRun run_with_stderr_on(bool pty, std::vector<std::string> argv, std::chrono::seconds timeout) {
  ChildRun run;
  Channel channel(pty);
  if (channel.read_fd < 0) return run;
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(channel.write_fd, STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, STDOUT_FILENO);
    ::close(channel.read_fd);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(
      channel.write_fd);  // the child's copy is the only writer: EOF (pipe) or EIO (pty) at exit
  channel.write_fd = -1;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  char buffer[4096];
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{channel.read_fd, POLLIN, 0};
    if (::poll(&p, 1, 200) < 0) break;
    if ((p.revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
    const ssize_t n = ::read(channel.read_fd, buffer, sizeof buffer);
    if (n <= 0) break;
    run.stderr_text.append(buffer, static_cast<std::size_t>(n));
  }
  if (std::chrono::steady_clock::now() >= deadline) ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// A progress line as drawn: carriage return, the text, erase to the end of the line.
const std::regex kRunningLine(
    "\r(\\S+): [0-9.]+/[0-9.]+ (kB|MB|GB|scans) [0-9]+% [0-9.]+ scans/s ETA "
    "[0-9]+:[0-9]{2}\x1b\\[K");
// The closing line, then the newline (the pty's output processing makes it "\r\n").
const std::regex kFinalLine(
    "\r(\\S+): [0-9.]+/[0-9.]+ (kB|MB|GB|scans) 100% [0-9.]+ scans/s in "
    "[0-9]+:[0-9]{2}\x1b\\[K\r?\n");

TEST(TerminalProgress, DrawsOnATerminalAndClosesWithANewline) {
  Channel pty(true);
  ASSERT_GE(pty.read_fd, 0);
  TerminalProgress line("carmen", ProgressUnit::Scans, 10, pty.write_fd);
  EXPECT_TRUE(line.active());
  line.update({3, 3});  // younger than the interval: nothing yet
  line.finish({10, 10});
  line.finish({10, 10});  // once only
  const std::string out = drain(pty.read_fd);
  EXPECT_TRUE(std::regex_match(out, kFinalLine)) << out;
  EXPECT_EQ(out.find("carmen: 3/10"), std::string::npos) << out;
}

TEST(TerminalProgress, WritesNothingToAPipe) {
  Channel pipe(false);
  ASSERT_GE(pipe.read_fd, 0);
  {
    TerminalProgress line("carmen", ProgressUnit::Scans, 10, pipe.write_fd);
    EXPECT_FALSE(line.active());
    line.update({3, 3});
    line.finish({10, 10});
  }
  EXPECT_EQ(drain(pipe.read_fd), "");
}

void expect_progress_on_pty_only(const std::vector<std::string>& argv, const std::string& label) {
  const ChildRun on_pty = run_with_stderr_on(true, argv, 120s);
  ASSERT_EQ(on_pty.status, 0) << on_pty.stderr_text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(on_pty.stderr_text, m, kRunningLine))
      << "no running progress line with a rate and ETA:\n"
      << on_pty.stderr_text;
  EXPECT_EQ(m[1].str(), label);
  ASSERT_TRUE(std::regex_search(on_pty.stderr_text, m, kFinalLine))
      << "no closing line ended by a newline:\n"
      << on_pty.stderr_text;
  EXPECT_EQ(m[1].str(), label);

  const ChildRun on_pipe = run_with_stderr_on(false, argv, 120s);
  ASSERT_EQ(on_pipe.status, 0) << on_pipe.stderr_text;
  EXPECT_EQ(on_pipe.stderr_text.find('\r'), std::string::npos) << on_pipe.stderr_text;
  EXPECT_EQ(on_pipe.stderr_text.find("scans/s"), std::string::npos) << on_pipe.stderr_text;
}

TEST(ProgressOnATerminal, RefmapdReplayOfARealCapture) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-ew-me-52scans.ubh");
  const fs::path dir =
      fs::temp_directory_path() / ("refmap-progress-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path capture = dir / "52scans.refcap";
  const ChildRun convert =
      run_with_stderr_on(false,
                         {kBin + "/refmap-capture", "--from-ubh",
                          testing::shared_path("captures/utm-30lx-ew-me-52scans.ubh").string(),
                          "-o", capture.string()},
                         60s);
  ASSERT_EQ(convert.status, 0) << convert.stderr_text;
  // Paced at twice the recorded speed: about 2.6 s, several lines at two a second.
  expect_progress_on_pty_only(
      {kBin + "/refmapd", "--replay", capture.string(), "--paced", "--speed", "2", "--http", "off"},
      "replay");
  fs::remove_all(dir);
}

TEST(ProgressOnATerminal, RefmapEvalCarmenOfARealLog) {
  REFMAP_REQUIRE_SHARED("datasets/intel-corrected.log.gz");
  // 80 scans of the Intel log map in a few seconds.
  expect_progress_on_pty_only(
      {kBin + "/refmap-eval", "carmen",
       testing::shared_path("datasets/intel-corrected.log.gz").string(), "--max-scans", "80"},
      "carmen");
}

}  // namespace
}  // namespace refmap::daemon::progress
