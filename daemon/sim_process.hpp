// Mode sim: refmapd runs refmap-sim as a child process on a bundled scene and streams from it
// like from a real scanner (the simulator is a real SCIP server on loopback).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace refmap::daemon {

class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where bundled scenes are looked for, in order: <refmapd's dir>/../share/refmap/scenes, the
// installed data directory, the source tree's config/scenes; $REFMAP_SCENES_DIR replaces them.
std::vector<std::filesystem::path> scene_search_path();

// `name_or_file`: an existing file, or a bundled scene's name ("corridor-glass"). The default
// scene is also compiled in: when no copy is found it is written to `scratch_dir`. Throws
// SimError naming every place it looked.
std::filesystem::path resolve_scene(const std::string& name_or_file,
                                    const std::filesystem::path& scratch_dir);

// `configured` if not empty (must be executable), else refmap-sim next to this executable,
// else on PATH. Throws SimError.
std::filesystem::path find_sim_binary(const std::string& configured);

struct SimLaunch {
  std::filesystem::path binary;
  std::filesystem::path scene;
  std::filesystem::path work_dir;  // the port file goes here
  bool remove_work_dir = false;    // a private scratch directory: removed once the simulator has exited
  double speed = 1.0;
  bool loop = true;
  std::vector<std::string> extra_args;  // e.g. fault flags
  std::chrono::milliseconds start_timeout{15000};
};

class SimProcess {
 public:
  // Starts refmap-sim on 127.0.0.1, port 0, and waits until it listens. Throws SimError.
  explicit SimProcess(const SimLaunch& launch);
  // SIGTERM, then SIGKILL if it has not exited within two seconds.
  ~SimProcess();
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  std::uint16_t port() const { return port_; }
  pid_t pid() const { return pid_; }
  // False once the child has exited (reaped).
  bool running();

 private:
  void terminate();

  pid_t pid_ = -1;
  std::uint16_t port_ = 0;
  std::filesystem::path remove_dir_;  // SimLaunch::remove_work_dir
};

}  // namespace refmap::daemon
