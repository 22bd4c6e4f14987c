// Issue 16: refmapd's threads under the commands that cross them. POST /reset (the server's
// thread) while the Post-Filter's map updates are submitted (its thread); SIGHUP reloads that
// replace the checkpointer and the watchdog (the main thread) while status and save requests
// use them (the server's thread). Real refmapd and refmap-sim processes over loopback; under
// ThreadSanitizer (scripts/sanitize.sh) the same run checks the races themselves.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "tests/daemon/refmapd_e2e.hpp"
#include "tests/support/timeout_scale.hpp"

namespace {

using namespace refmap::testing::refmapd_e2e;
using refmap::testing::scaled;
using refmap::testing::timeout_scale;

nlohmann::json status_of(unsigned short port) {
  const auto r = http_get(port, "/api/v1/status");
  if (r.status != 200) return nullptr;
  return nlohmann::json::parse(r.body, nullptr, false);
}

TEST(Lifecycle, ResetsDuringPostFilterUpdatesAndReloadsDuringRequests) {
  const fs::path dir =
      fs::temp_directory_path() / ("refmap-lifecycle-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path config = dir / "refmap.yaml";
  const auto write_config = [&](int interval_s, double stall_s) {
    std::ofstream(config, std::ios::trunc) << "mode: sim\ncheckpoint:\n  interval_s: " << interval_s
                                           << "\nwatchdog:\n  stall_limit_s: " << stall_s << "\n";
  };
  // Waits, the watchdog's limit and the pace follow REFMAP_TEST_TIMEOUT_SCALE: a sanitizer
  // build runs refmapd several times slower (at 4x it lost track and published no map in 60 s).
  const double scale = timeout_scale();
  const auto stall_limit = [scale](double s) { return s * scale; };
  write_config(2, stall_limit(5));
  const unsigned short port = free_tcp_port();
  ChildProcess refmapd({REFMAP_BIN_DIR "/refmapd", "--config", config.string(), "--speed",
                        std::to_string(4.0 / scale), "--state-dir", (dir / "state").string(),
                        "--http", "127.0.0.1:" + std::to_string(port),
                        // The test's clients ask far faster than the default 50 per second allows.
                        "--set", "http.rate_limit_per_s=10000", "--set", "http.rate_burst=10000"},
                       dir / "refmapd.log");
  // Wait (bounded) for the map and a first Post-Filter run.
  nlohmann::json s;
  for (const auto due = std::chrono::steady_clock::now() + scaled(60s);
       std::chrono::steady_clock::now() < due;) {
    s = status_of(port);
    if (s.is_object() && !s["map"].is_null()) break;
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(s.is_object() && !s["map"].is_null()) << refmapd.log();

  std::atomic<bool> stop{false};
  std::atomic<int> resets_accepted{0}, bad_answers{0}, requests{0};
  std::thread commands(
      [&] {  // POST /postfilter then /reset: resets land among the filter's updates
        while (!stop) {
          const auto pf = http_request(port, "POST", "/api/v1/postfilter");
          const auto reset = http_request(port, "POST", "/api/v1/reset");
          if (reset.status == 202) ++resets_accepted;
          if (pf.status != 202 || (reset.status != 202 && reset.status != 503)) ++bad_answers;
          requests += 2;
          std::this_thread::sleep_for(150ms);
        }
      });
  std::thread readers([&] {  // status and save, while the checkpointer is being replaced
    while (!stop) {
      const auto st = http_get(port, "/api/v1/status");
      const auto save = http_request(port, "POST", "/api/v1/save");
      if (st.status != 200 || save.status != 202) ++bad_answers;
      requests += 2;
      std::this_thread::sleep_for(10ms);
    }
  });
  int hups = 0;
  for (int i = 0; i < 16; ++i) {
    write_config(i % 2 == 0 ? 1 : 2,
                 stall_limit(i % 2 == 0 ? 4 : 5));  // both reloadable: both replaced
    refmapd.signal(SIGHUP);
    ++hups;
    std::this_thread::sleep_for(scaled(300ms));
  }
  stop = true;
  commands.join();
  readers.join();
  ASSERT_TRUE(refmapd.running()) << refmapd.log();
  EXPECT_EQ(bad_answers.load(), 0) << refmapd.log();
  EXPECT_GT(requests.load(), 50);
  EXPECT_GT(resets_accepted.load(), 0);
  // Every accepted reset is applied once (with the next scan); the reloads were each applied;
  // the last checkpointer a reload installed writes (a slow build, e.g. under ThreadSanitizer,
  // may need several of its intervals for the SLAM stage's state: waited for, bounded).
  nlohmann::json last;
  for (const auto due = std::chrono::steady_clock::now() + scaled(60s);
       std::chrono::steady_clock::now() < due;) {
    last = status_of(port);
    if (last.is_object() && last["counters"]["map_resets"] == resets_accepted.load() &&
        last["counters"]["reloads"].get<int>() >= 1 &&
        last["checkpoint"]["written"].get<int>() > 0) {
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(last.is_object());
  EXPECT_EQ(last["counters"]["map_resets"], resets_accepted.load());
  EXPECT_GE(last["counters"]["reloads"].get<int>(), 1);
  EXPECT_LE(last["counters"]["reloads"].get<int>(), hups);  // pending SIGHUPs may merge into one
  EXPECT_GT(last["postfilter"]["runs"].get<int>(), 0);
  EXPECT_GT(last["checkpoint"]["written"].get<int>(), 0);
  refmapd.signal(SIGTERM);
  EXPECT_EQ(refmapd.wait(60s).value_or(-1), 0) << refmapd.log();
  fs::remove_all(dir);
}

}  // namespace
