// What the end-to-end tests of refmapd share (real refmapd and refmap-sim processes, HTTP over
// loopback, the files a run leaves): the names they use, where the built binaries are, and the
// wait for a status that holds. A test file says `using namespace refmap::testing::refmapd_e2e;`.
#pragma once

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/support/child_process.hpp"
#include "tests/support/http_get.hpp"
#include "tests/support/shared_data.hpp"
#include "tests/support/timeout_scale.hpp"

namespace refmap::testing::refmapd_e2e {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using refmap::testing::ChildProcess;
using refmap::testing::free_tcp_port;
using refmap::testing::http_get;
using refmap::testing::http_request;
using refmap::testing::HttpReply;
using refmap::testing::read_file;
using refmap::testing::scaled_speed;

// Where the build puts refmapd, refmap-sim and refmap-capture.
inline const std::string kBin = REFMAP_BIN_DIR;
// The bundled scenes.
inline const fs::path kScenes = fs::path(REFMAP_SOURCE_DIR) / "config/scenes";

// Polls GET /api/v1/status until `done(status)` holds; the status JSON (null on timeout). The
// timeout follows the build's REFMAP_TEST_TIMEOUT_SCALE.
template <typename Done>
nlohmann::json wait_status(unsigned short port, Done done, std::chrono::seconds timeout = 60s) {
  const auto deadline = std::chrono::steady_clock::now() + refmap::testing::scaled(timeout);
  while (std::chrono::steady_clock::now() < deadline) {
    const HttpReply r = http_get(port, "/api/v1/status");
    if (r.status == 200) {
      const auto j = nlohmann::json::parse(r.body, nullptr, false);
      if (!j.is_discarded() && done(j)) return j;
    }
    std::this_thread::sleep_for(100ms);
  }
  return nullptr;
}

}  // namespace refmap::testing::refmapd_e2e
