// The log lines of a long final Post-Filter run (issue 17): their text from known readings, the
// watch on a real thread with a real spdlog sink, and refmapd's own log at the end of a replay.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/progress_report.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::daemon {
namespace {

using namespace std::chrono_literals;
using pipeline::RunProgress;

TEST(FinalRunLog, OneLineAnIntervalWithStepAndCount) {
  FinalRunLog log("final 2D Post-Filter", 100.0, 5.0);
  const RunProgress::Reading relabel{"re-labelling the history", "scans", 120, 480};
  EXPECT_FALSE(log.poll(relabel, 104.9));
  EXPECT_EQ(
      log.poll(relabel, 105.0).value_or(""),
      "refmapd: final 2D Post-Filter: re-labelling the history, 120/480 scans (25%), 5 s so far");
  EXPECT_FALSE(log.poll(relabel, 109.0));  // 4 s after the last line
  const RunProgress::Reading fitting{"fitting objects", "surface points", 0, 0};
  EXPECT_EQ(log.poll(fitting, 110.2).value_or(""),
            "refmapd: final 2D Post-Filter: fitting objects, 10 s so far");
  EXPECT_EQ(log.poll(RunProgress::Reading{}, 115.2).value_or(""),
            "refmapd: final 2D Post-Filter: storing the last input, 15 s so far");
  EXPECT_EQ(log.done_line(171.24), "refmapd: final 2D Post-Filter: done in 71.2 s");
}

TEST(FinalRunLog, CountsPastTheTotalShowAtMostAHundredPercent) {
  FinalRunLog log("final 3D Post-Filter", 0.0, 5.0);
  EXPECT_EQ(log.poll({"re-labelling the history and voting", "objects", 7, 6}, 6.0).value_or(""),
            "refmapd: final 3D Post-Filter: re-labelling the history and voting, 7/6 objects "
            "(100%), 6 s so far");
}

// Collects what the default logger writes, for one test.
class CapturedLog {
 public:
  CapturedLog()
      : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256)),
        previous_(spdlog::default_logger()) {
    sink_->set_pattern("%v");
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("captured", sink_));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::vector<std::string> lines() const { return sink_->last_formatted(); }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
  std::shared_ptr<spdlog::logger> previous_;
};

TEST(FinalRunWatch, LogsTheStepsOfARunOnAnotherThreadThenItsDuration) {
  CapturedLog captured;
  RunProgress progress;
  {
    const FinalRunWatch watch("final 2D Post-Filter", progress, 0.25);
    // The run: four scans re-labelled, 0.2 s each, on its own thread.
    std::thread run([&progress] {
      progress.begin("re-labelling the history", "scans", 4);
      for (int i = 0; i < 4; ++i) {
        std::this_thread::sleep_for(200ms);
        progress.advance();
      }
      progress.end();
    });
    run.join();
  }
  const std::vector<std::string> lines = captured.lines();
  ASSERT_GE(lines.size(), 2U);
  const std::regex step(
      "refmapd: final 2D Post-Filter: re-labelling the history, [0-4]/4 scans \\([0-9]+%\\), "
      "[0-9]+ s so far\r?\n?");
  int steps = 0;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i)
    steps += std::regex_match(lines[i], step) ? 1 : 0;
  EXPECT_GE(steps, 1) << lines.front();
  EXPECT_TRUE(std::regex_match(
      lines.back(), std::regex("refmapd: final 2D Post-Filter: done in 0\\.[0-9] s\r?\n?")))
      << lines.back();
}

TEST(FinalRunWatch, RefmapdLogsTheFinalPostFilterOfAReplay) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-ew-me-52scans.ubh");
  namespace fs = std::filesystem;
  const std::string bin = REFMAP_BIN_DIR;
  const fs::path dir =
      fs::temp_directory_path() / ("refmap-final-run-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path capture = dir / "52scans.refcap";
  testing::ChildProcess convert(
      {bin + "/refmap-capture", "--from-ubh",
       testing::shared_path("captures/utm-30lx-ew-me-52scans.ubh").string(), "-o",
       capture.string()},
      dir / "convert.log");
  ASSERT_EQ(convert.wait(60s).value_or(-1), 0) << convert.log();
  testing::ChildProcess replay({bin + "/refmapd", "--replay", capture.string(), "--http", "off"},
                               dir / "replay.log");
  ASSERT_EQ(replay.wait(120s).value_or(-1), 0) << replay.log();
  const std::string log = replay.log();
  EXPECT_TRUE(
      std::regex_search(log, std::regex("refmapd: final 2D Post-Filter: done in [0-9]+\\.[0-9] s")))
      << log;
  // Not on a terminal: no progress line.
  EXPECT_EQ(log.find('\r'), std::string::npos) << log;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace refmap::daemon
