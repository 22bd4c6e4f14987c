// refmap-capture --from-ubh end to end: the real recording becomes a capture whose replay
// gives the recorded ranges and intensities, and which refmapd --replay maps.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/replay_source.hpp"
#include "drivers/ubh/ubh_file.hpp"
#include "drivers/ubh/ubh_to_scip.hpp"
#include "tests/drivers/ubh/real_recording.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::ubh {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using refmap::testing::ChildProcess;

using testing::kRecording;
using testing::recording_path;
const std::string kBin = REFMAP_BIN_DIR;

struct Collected : scip::ScanSink {
  std::vector<std::vector<scip::StepEchoes>> scans;
  std::vector<std::uint64_t> stamps;
  std::vector<std::int64_t> host_times;
  scip::DeviceInfo device;
  void on_scan(const scip::TimedScan& s) override {
    scans.push_back(s.scan.steps);
    stamps.push_back(s.sensor_time_ms);
    host_times.push_back(s.host_time_ns);
  }
  void on_device(const scip::DeviceInfo& d) override { device = d; }
};

class UbhConvert : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refmap_ubh_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(UbhConvert, ReplayGivesTheRecordedScans) {
  REFMAP_REQUIRE_SHARED(kRecording);
  const fs::path input = recording_path();
  const fs::path capture = dir_ / "hokuyo.refcap";
  ChildProcess convert({kBin + "/refmap-capture", "--from-ubh", input.string(), capture.string()},
                       dir_ / "convert.log");
  ASSERT_EQ(convert.wait(60s).value_or(-1), 0) << convert.log();

  std::string error;
  const auto rec = read_ubh_file(input, &error);
  ASSERT_TRUE(rec) << error;
  Collected got;
  scip::ReplaySource replay(capture, {}, got);
  const scip::ReplayReport report = replay.run();
  EXPECT_TRUE(report.complete()) << report.end_message;
  EXPECT_EQ(report.parse_errors, 0u);
  EXPECT_EQ(report.sessions, 1u);
  ASSERT_EQ(got.scans.size(), rec->scans.size());
  for (std::size_t i = 0; i < got.scans.size(); ++i) {
    ASSERT_EQ(got.scans[i], rec->scans[i].steps) << "scan " << i;
    EXPECT_EQ(got.stamps[i], static_cast<std::uint64_t>(rec->scans[i].timestamp_ms));
    EXPECT_EQ(got.host_times[i], rec->scans[i].timestamp_ms * 1'000'000);
  }
  EXPECT_EQ(got.device.params.model, "UTM-30LX-EW");
  EXPECT_EQ(got.device.params.angular_resolution, 1440);
  EXPECT_EQ(got.device.params.front_step, 540);
  EXPECT_EQ(got.device.params.dmin_mm, 23);
  EXPECT_EQ(got.device.params.scan_rpm, 2400);
  EXPECT_EQ(got.device.version.serial, "H1420945");

  // The capture's wall clock is the first [logtime] (read as UTC): 2016-05-31 21:24:36.614.
  scip::CaptureReader reader(capture);
  EXPECT_EQ(reader.header().created_unix_ns, 1464729876614000000LL);

  // refmapd maps it: every scan processed, none refused.
  ChildProcess daemon({kBin + "/refmapd", "--replay", capture.string(), "--http", "off",
                       "--output-dir", (dir_ / "out").string()},
                      dir_ / "refmapd.log");
  ASSERT_EQ(daemon.wait(120s).value_or(-1), 0) << daemon.log();
  const auto run = nlohmann::json::parse(refmap::testing::read_file(dir_ / "out/run.json"));
  EXPECT_EQ(run["replay"]["scans"], 52);
  EXPECT_EQ(run["replay"]["parse_errors"], 0);
  EXPECT_EQ(run["replay"]["complete"], true);
  EXPECT_EQ(run["stats"]["processed"], 52) << run.dump(1);
}

TEST_F(UbhConvert, DumpPrintsTheScans) {
  REFMAP_REQUIRE_SHARED(kRecording);
  const fs::path out = dir_ / "dump.txt";
  const std::string cmd = "'" + kBin + "/refmap-scip-dump' --json '" + recording_path().string() +
                          "' > '" + out.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::vector<nlohmann::json> scans;
  std::istringstream lines(refmap::testing::read_file(out));
  for (std::string line; std::getline(lines, line);) {
    auto j = nlohmann::json::parse(line);
    if (j.contains("ranges_mm")) scans.push_back(std::move(j));
  }
  ASSERT_EQ(scans.size(), 52u);
  EXPECT_EQ(scans[0]["timestamp_ms"], 1445694);
  EXPECT_EQ(scans[0]["step_count"], 1078);
  EXPECT_EQ(scans[0]["ranges_mm"][0][0], 435);
  EXPECT_EQ(scans[0]["intensities"][0][0], 2383);
}

// A header without the step range cannot become a SCIP session: a clear error, no file.
TEST_F(UbhConvert, MissingStepRangeIsAClearError) {
  const fs::path input = dir_ / "bad.ubh";
  {
    std::ofstream f(input);
    f << "[model]\nUTM-30LX-EW\n[timestamp]\n1\n[logtime]\nx\n[scan]\n1|2;3|4\n";
  }
  const auto rec = read_ubh_file(input, nullptr);
  ASSERT_TRUE(rec);
  EXPECT_THROW(to_scip_session(*rec), std::invalid_argument);
  ChildProcess convert(
      {kBin + "/refmap-capture", "--from-ubh", input.string(), (dir_ / "bad.refcap").string()},
      dir_ / "bad.log");
  EXPECT_EQ(convert.wait(30s).value_or(-1), 1);
  EXPECT_NE(convert.log().find("startStep"), std::string::npos) << convert.log();
}

TEST(UbhLogtime, ParsesAsUtc) {
  EXPECT_EQ(parse_logtime_ns("1970-01-01 00:00:01.500"), 1'500'000'000LL);
  EXPECT_EQ(parse_logtime_ns("2016-05-31 21:24:36"), 1464729876000000000LL);
  EXPECT_FALSE(parse_logtime_ns("2016-02-30 00:00:00"));
  EXPECT_FALSE(parse_logtime_ns("yesterday"));
  EXPECT_FALSE(parse_logtime_ns("2016-05-31 21:24:36.6x4"));
}

}  // namespace
}  // namespace refmap::ubh
