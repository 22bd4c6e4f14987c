// Record a live client session (scripted peer over loopback TCP, with a reconnect) through
// CaptureWriter, replay the file, and get the scans the live client decoded.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/client.hpp"
#include "drivers/scip/replay_source.hpp"
#include "tests/support/eventually.hpp"
#include "tests/support/scripted_peer.hpp"

namespace refmap::scip {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using refmap::testing::ConnectionScript;
using refmap::testing::PeerOptions;
using refmap::testing::ScriptedPeer;

struct Copy {
  Scan scan;
  std::int64_t host_time_ns;
  std::uint64_t sensor_time_ms;
  std::uint32_t raw_stamp_ms;
};

class CopyingSink : public ScanSink {
 public:
  void on_scan(const TimedScan& t) override {
    std::lock_guard lock(mutex_);
    scans_.push_back({t.scan, t.host_time_ns, t.sensor_time_ms, t.raw_stamp_ms});
  }
  void on_device(const DeviceInfo& d) override {
    std::lock_guard lock(mutex_);
    devices_.push_back(d);
  }
  std::vector<Copy> scans() const {
    std::lock_guard lock(mutex_);
    return scans_;
  }
  std::size_t count() const {
    std::lock_guard lock(mutex_);
    return scans_.size();
  }
  std::vector<DeviceInfo> devices() const {
    std::lock_guard lock(mutex_);
    return devices_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<Copy> scans_;
  std::vector<DeviceInfo> devices_;
};

using refmap::testing::eventually;

TEST(CaptureRoundTrip, ReplayOfARecordedSessionGivesTheLiveScans) {
  spdlog::set_level(spdlog::level::err);
  const fs::path path =
      fs::temp_directory_path() / ("refmap_roundtrip_" + std::to_string(::getpid()) + ".refcap");
  PeerOptions peer_options;
  // The first connection closes after 10 scans: the capture holds two sessions.
  peer_options.connections = {ConnectionScript{.close_after_scans = 10, .skip_scans = {}},
                              ConnectionScript{}};
  ScriptedPeer peer(peer_options);

  const ClientOptions o = testing::fast_client_options(peer);

  CopyingSink live;
  {
    CaptureWriter writer(path);
    Client client(o, live, &writer);
    std::thread runner([&] { client.run(); });
    const bool enough = eventually([&] { return live.count() >= 25; });
    client.stop();
    runner.join();
    writer.close();
    ASSERT_TRUE(enough) << "live client got " << live.count() << " scans";
    ASSERT_TRUE(writer.good()) << writer.error();
    EXPECT_EQ(writer.bytes_written(), fs::file_size(path));
  }

  const auto live_scans = live.scans();
  ReplayOptions options;
  options.clock = ReplayClock::SensorStamp;  // the live client's clock model
  CopyingSink replayed;
  const ReplayReport report = ReplaySource(path, options, replayed).run();
  EXPECT_TRUE(report.complete()) << report.end_message;
  EXPECT_FALSE(report.plain_bytes);
  EXPECT_EQ(report.sessions, 2u);
  EXPECT_LE(report.parse_errors, 1u);        // at most a reply cut by stop()
  ASSERT_EQ(replayed.devices().size(), 2u);  // one DeviceInfo record per handshake
  EXPECT_EQ(replayed.devices()[0].params.dmin_mm, 23);
  EXPECT_EQ(replayed.devices()[0].version.serial, "H0000001");

  const auto replay_scans = replayed.scans();
  // The capture may hold a scan that arrived while the client was stopping.
  ASSERT_GE(replay_scans.size(), live_scans.size());
  EXPECT_LE(replay_scans.size(), live_scans.size() + 1);
  for (std::size_t i = 0; i < live_scans.size(); ++i) {
    SCOPED_TRACE("scan " + std::to_string(i));
    EXPECT_EQ(replay_scans[i].scan.echo, live_scans[i].scan.echo);
    EXPECT_EQ(replay_scans[i].scan.timestamp_ms, live_scans[i].scan.timestamp_ms);
    EXPECT_EQ(replay_scans[i].scan.steps, live_scans[i].scan.steps);
    EXPECT_EQ(replay_scans[i].raw_stamp_ms, live_scans[i].raw_stamp_ms);
    EXPECT_EQ(replay_scans[i].sensor_time_ms, live_scans[i].sensor_time_ms);
    // Same estimator over the same recorded times; TM1 send times differ by the tap call.
    EXPECT_LT(std::llabs(replay_scans[i].host_time_ns - live_scans[i].host_time_ns), 2'000'000);
  }
  fs::remove(path);
}

}  // namespace
}  // namespace refmap::scip
