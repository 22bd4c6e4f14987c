#include "daemon/sim_process.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "daemon/embedded_scene.hpp"

namespace refmap::daemon {
namespace fs = std::filesystem;

namespace {

fs::path own_directory() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

bool executable(const fs::path& p) {
  return !p.empty() && fs::is_regular_file(p) && ::access(p.c_str(), X_OK) == 0;
}

}  // namespace

std::vector<fs::path> scene_search_path() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("REFMAP_SCENES_DIR"); env && *env) return {fs::path(env)};
  if (const fs::path own = own_directory(); !own.empty()) {
    dirs.push_back(own.parent_path() / "share" / "refmap" / "scenes");
  }
  dirs.emplace_back(REFMAP_SCENES_INSTALL_DIR);
  dirs.emplace_back(REFMAP_SCENES_SOURCE_DIR);
  return dirs;
}

fs::path resolve_scene(const std::string& name_or_file, const fs::path& scratch_dir) {
  std::error_code ec;
  if (fs::is_regular_file(name_or_file, ec)) return name_or_file;
  std::ostringstream looked;
  looked << name_or_file;
  if (name_or_file.find('/') == std::string::npos) {
    for (const fs::path& dir : scene_search_path()) {
      const fs::path candidate = dir / (name_or_file + ".yaml");
      if (fs::is_regular_file(candidate, ec)) return candidate;
      looked << ", " << candidate.string();
    }
    if (name_or_file == kEmbeddedSceneName) {
      fs::create_directories(scratch_dir, ec);
      const fs::path out = scratch_dir / (std::string(kEmbeddedSceneName) + ".yaml");
      std::ofstream file(out, std::ios::trunc);
      if (file << kEmbeddedSceneYaml && file.flush()) return out;
      looked << " (and could not write the built-in copy to " << out.string() << ")";
    }
  }
  throw SimError("sim.scene '" + name_or_file + "': no such scene (looked at " + looked.str() + ")");
}

fs::path find_sim_binary(const std::string& configured) {
  if (!configured.empty()) {
    if (executable(configured)) return configured;
    throw SimError("sim.binary = " + configured + ": not an executable file");
  }
  if (const fs::path own = own_directory(); executable(own / "refmap-sim")) return own / "refmap-sim";
  if (const char* path = std::getenv("PATH")) {
    std::istringstream dirs(path);
    for (std::string dir; std::getline(dirs, dir, ':');) {
      if (!dir.empty() && executable(fs::path(dir) / "refmap-sim")) return fs::path(dir) / "refmap-sim";
    }
  }
  throw SimError("refmap-sim not found next to refmapd or on PATH (set sim.binary)");
}

SimProcess::SimProcess(const SimLaunch& launch) {
  std::error_code ec;
  fs::create_directories(launch.work_dir, ec);
  if (launch.remove_work_dir) remove_dir_ = launch.work_dir;
  const fs::path port_file = launch.work_dir / ("refmap-sim-" + std::to_string(::getpid()) + ".port");
  fs::remove(port_file, ec);

  std::ostringstream speed;
  speed << launch.speed;
  std::vector<std::string> args = {launch.binary.string(), "--scene", launch.scene.string(),
                                   "--listen", "127.0.0.1:0", "--speed", speed.str(),
                                   "--port-file", port_file.string(), "--quiet"};
  if (launch.loop) args.emplace_back("--loop");
  args.insert(args.end(), launch.extra_args.begin(), launch.extra_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  pid_ = ::fork();
  if (pid_ < 0) throw SimError("cannot start refmap-sim: fork failed");
  if (pid_ == 0) {
    // Child: only async-signal-safe calls until exec. It dies with refmapd, keeps none of its
    // descriptors (the HTTP listener, captures) and gets the default signal mask back.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::close_range(3, ~0U, 0);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }

  const auto deadline = std::chrono::steady_clock::now() + launch.start_timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw SimError("refmap-sim exited at start (" +
                     (WIFEXITED(status) ? "status " + std::to_string(WEXITSTATUS(status))
                                        : "signal " + std::to_string(WTERMSIG(status))) +
                     "); run it by hand to see why: " + launch.binary.string() + " --scene " +
                     launch.scene.string());
    }
    std::ifstream in(port_file);
    unsigned port = 0;
    if (in >> port && port > 0 && port <= 65535) {
      port_ = static_cast<std::uint16_t>(port);
      fs::remove(port_file, ec);
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  terminate();
  throw SimError("refmap-sim did not start listening within " +
                 std::to_string(launch.start_timeout.count()) + " ms");
}

SimProcess::~SimProcess() {
  terminate();
  std::error_code ec;
  if (!remove_dir_.empty()) fs::remove_all(remove_dir_, ec);
}

bool SimProcess::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) pid_ = -1;
  return pid_ > 0;
}

void SimProcess::terminate() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  for (int i = 0; i < 200; ++i) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

}  // namespace refmap::daemon
