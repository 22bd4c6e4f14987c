// Replay of captures and plain byte files through ReplyParser into a ScanSink.
#include "drivers/scip/replay_source.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/scip/encoding.hpp"
#include "drivers/scip/reply_encoder.hpp"
#include "drivers/scip/reply_parser.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::scip {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr std::int64_t kMs = 1'000'000;

struct Delivered {
  Scan scan;
  std::int64_t host_time_ns;
  std::uint64_t sensor_time_ms;
  std::uint32_t raw_stamp_ms;
  Clock::time_point wall;
};

class CollectingSink : public ScanSink {
 public:
  void on_scan(const TimedScan& s) override {
    scans.push_back({s.scan, s.host_time_ns, s.sensor_time_ms, s.raw_stamp_ms, Clock::now()});
    if (on_each) on_each();
  }
  void on_link(LinkState state) override { links.push_back(state); }
  void on_device(const DeviceInfo& d) override { devices.push_back(d); }
  std::vector<Delivered> scans;
  std::vector<LinkState> links;
  std::vector<DeviceInfo> devices;
  std::function<void()> on_each;
};

// Scans of a byte stream fed to ReplyParser directly: the reference.
std::vector<Scan> parse_directly(const std::string& bytes) {
  struct Sink : ReplySink {
    std::vector<Scan> scans;
    void on_reply(const Reply& r) override {
      if (r.scan()) scans.push_back(*r.scan());
    }
  } sink;
  ReplyParser parser;
  parser.feed(bytes, sink);
  return sink.scans;
}

void expect_same_scan(const Scan& a, const Scan& b) {
  EXPECT_EQ(a.echo, b.echo);
  EXPECT_EQ(a.timestamp_ms, b.timestamp_ms);
  EXPECT_EQ(a.steps, b.steps);
}

// A continuous NE reply with `steps` steps, two echoes on every third step.
std::string scan_reply(std::uint32_t stamp, int steps = 20) {
  MeasurementRequest request;
  request.kind = Measurement::NE;
  request.start_step = 0;
  request.end_step = steps - 1;
  std::vector<StepEchoes> data(static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) {
    auto& s = data[static_cast<std::size_t>(i)];
    s.count = i % 3 == 0 ? 2 : 1;
    s.echo[0] = Echo{static_cast<std::uint32_t>(1000 + i + stamp % 100), 500};
    s.echo[1] = Echo{static_cast<std::uint32_t>(3000 + i), 200};
  }
  std::string out, scratch;
  append_scan_reply(out, echo_text(request), "99", stamp, traits(request.kind), data, scratch);
  return out;
}

class ReplaySourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("refmap_replay_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

  // One session; scan i received at t0 + i * period, split in two records to exercise
  // replies that straddle records.
  fs::path synthetic_capture(const std::string& name, int scans, std::int64_t period_ns,
                             std::uint32_t first_stamp = 1000) {
    const auto p = file(name);
    CaptureWriter w(p);
    const std::int64_t t0 = 5'000 * kMs;
    w.on_connected(t0 - kMs);
    for (int i = 0; i < scans; ++i) {
      const std::string reply =
          scan_reply((first_stamp + static_cast<std::uint32_t>(i) * 25) & 0xffffff);
      const std::size_t half = reply.size() / 2;
      w.on_bytes(Direction::FromSensor, t0 + i * period_ns - 1, reply.substr(0, half));
      w.on_bytes(Direction::FromSensor, t0 + i * period_ns, reply.substr(half));
    }
    return p;
  }

  fs::path dir_;
};

// The real session wrapped into a capture: the host's requests (.cmds) and the sensor's
// bytes in chunks, as a client would have recorded them.
fs::path wrap_real_session(const fs::path& out, const std::string& raw, const std::string& cmds) {
  CaptureWriter w(out);
  std::int64_t t = 1'000 * kMs;
  w.on_connected(t);
  std::istringstream lines(cmds);
  for (std::string line; std::getline(lines, line);)
    w.on_bytes(Direction::ToSensor, t += kMs, line + "\n");
  for (std::size_t pos = 0, chunk = 1; pos < raw.size(); pos += chunk, chunk = chunk * 3 % 1021 + 1)
    w.on_bytes(Direction::FromSensor, t += kMs, std::string_view(raw).substr(pos, chunk));
  return out;
}

TEST_F(ReplaySourceTest, CaptureOfRealBytesGivesTheScansOfTheParser) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const std::string raw =
      refmap::testing::read_file(refmap::testing::shared_path("captures/utm-30lx-session.raw"));
  const std::string cmds =
      refmap::testing::read_file(refmap::testing::shared_path("captures/utm-30lx-session.cmds"));
  const auto reference = parse_directly(raw);
  ASSERT_EQ(reference.size(), 1u);

  const auto p = wrap_real_session(file("utm.refcap"), raw, cmds);
  CollectingSink sink;
  ReplaySource replay(p, ReplayOptions{}, sink);
  const ReplayReport report = replay.run();
  EXPECT_TRUE(report.complete()) << report.end_message;
  EXPECT_FALSE(report.plain_bytes);
  EXPECT_EQ(report.sessions, 1u);
  EXPECT_EQ(report.sensor_bytes, raw.size());
  EXPECT_EQ(report.parse_errors, 0u);
  EXPECT_EQ(report.replies, 11u);
  EXPECT_EQ(report.error_status, 2u);  // BM 02, CR00 04
  ASSERT_EQ(sink.scans.size(), reference.size());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    expect_same_scan(sink.scans[i].scan, reference[i]);
    EXPECT_EQ(sink.scans[i].raw_stamp_ms, reference[i].timestamp_ms);
    EXPECT_EQ(sink.scans[i].sensor_time_ms, reference[i].timestamp_ms);
  }
  EXPECT_EQ(sink.scans[0].scan.steps.size(), 1081u);
  EXPECT_EQ(sink.links.front(), LinkState::Streaming);
  EXPECT_EQ(sink.links.back(), LinkState::Stopped);
}

TEST_F(ReplaySourceTest, RawFileIsAcceptedAsPlainSensorBytes) {
  for (const char* name : {"captures/utm-30lx-session.raw", "captures/uxm-30lx-e-session.raw"}) {
    REFMAP_REQUIRE_SHARED(name);
    SCOPED_TRACE(name);
    const auto path = refmap::testing::shared_path(name);
    const auto reference = parse_directly(refmap::testing::read_file(path));
    CollectingSink sink;
    ReplaySource replay(path, ReplayOptions{}, sink);
    const ReplayReport report = replay.run();
    EXPECT_TRUE(report.plain_bytes);
    EXPECT_TRUE(report.complete()) << report.end_message;
    EXPECT_EQ(report.records, 1u);
    EXPECT_EQ(report.parse_errors, 0u);
    ASSERT_EQ(sink.scans.size(), reference.size());
    ASSERT_EQ(sink.scans.size(), 1u);
    expect_same_scan(sink.scans[0].scan, reference[0]);
    // No host times in a plain file: the sensor clock stands in.
    EXPECT_EQ(sink.scans[0].host_time_ns,
              static_cast<std::int64_t>(reference[0].timestamp_ms) * kMs);
  }
}

TEST_F(ReplaySourceTest, DeviceInfoRecordsReachTheSink) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const std::string raw =
      refmap::testing::read_file(refmap::testing::shared_path("captures/utm-30lx-session.raw"));
  // The VV, PP and II replies as the handshake saw them (each ends in an empty line).
  const std::size_t pp = raw.find("PP\n"), ii = raw.find("II\n"), bm = raw.find("BM\n");
  const std::size_t vv = raw.rfind("VV\n", pp);
  DeviceInfo device;
  device.vv_reply = raw.substr(vv, pp - vv);
  device.pp_reply = raw.substr(pp, ii - pp);
  device.ii_reply = raw.substr(ii, bm - ii);
  const auto p = file("dev.refcap");
  {
    CaptureWriter w(p);
    w.on_connected(1);
    w.on_bytes(Direction::FromSensor, 2, raw);
    w.on_device(device);
  }
  CollectingSink sink;
  ReplaySource(p, ReplayOptions{}, sink).run();
  ASSERT_EQ(sink.devices.size(), 1u);
  EXPECT_EQ(sink.devices[0].version.serial, "00903971");
  EXPECT_EQ(sink.devices[0].params.dmin_mm, 23);
  EXPECT_EQ(sink.devices[0].params.front_step, 540);
  EXPECT_EQ(sink.devices[0].state.laser, "ON");
  EXPECT_EQ(sink.devices[0].pp_reply, device.pp_reply);
}

TEST_F(ReplaySourceTest, FastReplayDeliversEveryScanInOrder) {
  const int n = 300;
  const auto p = synthetic_capture("fast.refcap", n, 25 * kMs, 0xffffff - 100 * 25);  // wraps
  CollectingSink sink;
  ReplaySource replay(p, ReplayOptions{}, sink);
  const auto report = replay.run();
  EXPECT_TRUE(report.complete()) << report.end_message;
  EXPECT_EQ(report.scans, static_cast<std::uint64_t>(n));
  EXPECT_EQ(report.parse_errors, 0u);
  ASSERT_EQ(sink.scans.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto& d = sink.scans[static_cast<std::size_t>(i)];
    // Receive clock: the time of the record that completed the reply.
    EXPECT_EQ(d.host_time_ns, 5'000 * kMs + i * 25 * kMs);
    EXPECT_EQ(d.sensor_time_ms, 0xffffffu - 100 * 25 + static_cast<std::uint64_t>(i) * 25);
    EXPECT_EQ(d.raw_stamp_ms, d.sensor_time_ms & 0xffffff);
    expect_same_scan(d.scan, parse_directly(scan_reply(d.raw_stamp_ms))[0]);
  }
}

TEST_F(ReplaySourceTest, PacedReplayKeepsOrderAndRecordedSpacing) {
  const int n = 8;
  const std::int64_t period = 40 * kMs;
  const auto p = synthetic_capture("paced.refcap", n, period);
  CollectingSink sink;
  ReplayOptions options;
  options.paced = true;
  options.speed = 4.0;  // 10 ms between scans
  ReplaySource replay(p, options, sink);
  const auto report = replay.run();
  EXPECT_TRUE(report.complete());
  ASSERT_EQ(sink.scans.size(), static_cast<std::size_t>(n));
  for (int i = 1; i < n; ++i) {
    const auto& a = sink.scans[0];
    const auto& b = sink.scans[static_cast<std::size_t>(i)];
    EXPECT_EQ(b.host_time_ns - a.host_time_ns, i * period);
    // Never early: a scan is due at (recorded time since the first) / speed.
    const auto waited =
        std::chrono::duration_cast<std::chrono::nanoseconds>(b.wall - a.wall).count();
    EXPECT_GE(waited, i * period / 4 - kMs) << "scan " << i;
    EXPECT_GE(b.wall, sink.scans[static_cast<std::size_t>(i - 1)].wall);
  }
}

TEST_F(ReplaySourceTest, StopInterruptsAPacedWait) {
  const auto p = synthetic_capture("slow.refcap", 3, 3600'000 * kMs);  // an hour apart
  CollectingSink sink;
  ReplayOptions options;
  options.paced = true;
  ReplaySource replay(p, options, sink);
  ReplayReport report;
  // The sink is the replay thread's until join(): this thread only watches an atomic.
  std::atomic<int> delivered{0};
  sink.on_each = [&] { delivered.fetch_add(1); };
  const auto start = Clock::now();
  std::thread runner([&] { report = replay.run(); });
  while (delivered.load() == 0 && Clock::now() - start < std::chrono::seconds(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  replay.stop();
  runner.join();
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(10));
  EXPECT_TRUE(report.stopped);
  EXPECT_EQ(report.scans, 1u);
  EXPECT_EQ(sink.links.back(), LinkState::Stopped);
}

TEST_F(ReplaySourceTest, DamagedCaptureReplaysUpToTheDamage) {
  const auto p = synthetic_capture("full.refcap", 10, 25 * kMs);
  const std::string bytes = refmap::testing::read_file(p);
  { std::ofstream(file("cut.refcap"), std::ios::binary) << bytes.substr(0, bytes.size() - 7); }
  CollectingSink cut_sink;
  const auto cut = ReplaySource(file("cut.refcap"), ReplayOptions{}, cut_sink).run();
  EXPECT_EQ(cut.end_status, CaptureStatus::Truncated);
  EXPECT_NE(cut.end_message.find("truncated"), std::string::npos) << cut.end_message;
  EXPECT_EQ(cut.scans, 9u);
  EXPECT_EQ(cut.parse_errors, 1u);  // the first half of the last reply, cut off

  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x01);
  { std::ofstream(file("flip.refcap"), std::ios::binary) << flipped; }
  CollectingSink flip_sink;
  const auto flip = ReplaySource(file("flip.refcap"), ReplayOptions{}, flip_sink).run();
  EXPECT_EQ(flip.end_status, CaptureStatus::Corrupt);
  EXPECT_LT(flip.end_offset, bytes.size() / 2 + 1);
  EXPECT_GT(flip.scans, 0u);
  EXPECT_LT(flip.scans, 10u);

  {
    std::ofstream(file("garbage.refcap"), std::ios::binary) << std::string("REFMAPCAP\0\x07\0", 12);
  }
  CollectingSink bad_sink;
  const auto bad = ReplaySource(file("garbage.refcap"), ReplayOptions{}, bad_sink).run();
  EXPECT_EQ(bad.end_status, CaptureStatus::UnsupportedVersion);
  EXPECT_EQ(bad.scans, 0u);
}

TEST_F(ReplaySourceTest, LoopRepeatsWithIncreasingHostTimes) {
  const auto p = synthetic_capture("loop.refcap", 4, 25 * kMs);
  CollectingSink sink;
  ReplayOptions options;
  options.loop = true;
  options.max_passes = 3;
  const auto report = ReplaySource(p, options, sink).run();
  EXPECT_EQ(report.passes, 3u);
  ASSERT_EQ(sink.scans.size(), 12u);
  for (std::size_t i = 1; i < sink.scans.size(); ++i)
    EXPECT_GT(sink.scans[i].host_time_ns, sink.scans[i - 1].host_time_ns) << i;
  EXPECT_EQ(sink.scans[4].host_time_ns - sink.scans[3].host_time_ns, 25 * kMs);
}

TEST_F(ReplaySourceTest, SensorClockUsesRecordedTimeQueries) {
  // TM1 sent at 10 ms, answered (sensor time 500 ms) at 12 ms: offset = 11 ms - 500 ms.
  const auto p = file("tm.refcap");
  {
    CaptureWriter w(p);
    w.on_connected(0);
    for (int i = 0; i < 3; ++i) {
      const std::int64_t send = (10 + 20 * i) * kMs;
      const std::int64_t rtt = (i == 1 ? 2 : 6) * kMs;  // the second has the shortest round trip
      const auto sensor = static_cast<std::uint32_t>(500 + 20 * i + (i == 1 ? 0 : 2));
      w.on_bytes(Direction::ToSensor, send, "TM1\n");
      std::string reply = "TM1\n00P\n";
      append_checked_line(reply, encode_value(sensor, 4));
      reply += '\n';
      w.on_bytes(Direction::FromSensor, send + rtt, reply);
    }
    w.on_bytes(Direction::FromSensor, 100 * kMs, "TM2\n00P\n\n");
    w.on_bytes(Direction::FromSensor, 700 * kMs, scan_reply(600));
  }
  CollectingSink sink;
  ReplayOptions options;
  options.clock = ReplayClock::SensorStamp;
  options.stamp_to_first_step = std::chrono::microseconds(-1000);
  const auto report = ReplaySource(p, options, sink).run();
  EXPECT_EQ(report.parse_errors, 0u);
  ASSERT_EQ(sink.scans.size(), 1u);
  const std::int64_t offset = 31 * kMs - 520 * kMs;
  EXPECT_NEAR(static_cast<double>(sink.scans[0].host_time_ns),
              static_cast<double>(600 * kMs + offset - kMs), 1e5);
}

TEST_F(ReplaySourceTest, SessionsAreIndependent) {
  const auto p = file("sessions.refcap");
  const std::string first = scan_reply(100), second = scan_reply(200);
  {
    CaptureWriter w(p);
    w.on_connected(1 * kMs);
    w.on_bytes(Direction::FromSensor, 2 * kMs, first);
    w.on_bytes(Direction::FromSensor, 3 * kMs, second.substr(0, 40));  // cut by the reconnect
    w.on_connected(10 * kMs);
    w.on_bytes(Direction::FromSensor, 11 * kMs, second);
  }
  struct Observer : ReplySink {
    std::vector<std::uint64_t> reply_offsets, error_offsets;
    void on_reply(const Reply& r) override { reply_offsets.push_back(r.offset); }
    void on_error(const ParseError& e) override { error_offsets.push_back(e.offset); }
  } observer;
  CollectingSink sink;
  const auto report = ReplaySource(p, ReplayOptions{}, sink, &observer).run();
  // Offsets count the sensor's bytes only.
  EXPECT_EQ(observer.reply_offsets, (std::vector<std::uint64_t>{0, first.size() + 40}));
  EXPECT_EQ(observer.error_offsets, (std::vector<std::uint64_t>{first.size()}));
  EXPECT_EQ(report.sessions, 2u);
  EXPECT_EQ(report.parse_errors, 1u);
  ASSERT_EQ(sink.scans.size(), 2u);
  EXPECT_EQ(sink.scans[0].raw_stamp_ms, 100u);
  EXPECT_EQ(sink.scans[1].raw_stamp_ms, 200u);
  EXPECT_EQ(sink.scans[1].host_time_ns, 11 * kMs);
}

// The client quits with QT and reads the scans still in flight until QT's reply, dropping them
// (drivers/scip/client_link.cpp): a replay drops them too, and the next request streams again.
TEST_F(ReplaySourceTest, ScansAfterTheHostsQuitAreNotDelivered) {
  const auto p = file("quit.refcap");
  {
    CaptureWriter w(p);
    w.on_connected(1 * kMs);
    w.on_bytes(Direction::ToSensor, 2 * kMs, "NE0000001901000\n");
    w.on_bytes(Direction::FromSensor, 3 * kMs, scan_reply(100) + scan_reply(125));
    w.on_bytes(Direction::ToSensor, 4 * kMs, "QT\n");
    std::string quit_reply;
    append_status_reply(quit_reply, "QT", "00");
    w.on_bytes(Direction::FromSensor, 5 * kMs, scan_reply(150) + scan_reply(175) + quit_reply);
    w.on_bytes(Direction::ToSensor, 6 * kMs, "NE0000001901000\n");
    w.on_bytes(Direction::FromSensor, 7 * kMs, scan_reply(200));
  }
  CollectingSink sink;
  const auto report = ReplaySource(p, ReplayOptions{}, sink).run();
  std::vector<std::uint32_t> stamps;
  for (const auto& d : sink.scans) stamps.push_back(d.raw_stamp_ms);
  EXPECT_EQ(stamps, (std::vector<std::uint32_t>{100, 125, 200}));
  EXPECT_EQ(report.scans_after_quit, 2u);
  EXPECT_EQ(report.parse_errors, 0u);
}

TEST_F(ReplaySourceTest, MissingFileIsReportedNotThrown) {
  CollectingSink sink;
  const auto report = ReplaySource(file("nope.refcap"), ReplayOptions{}, sink).run();
  EXPECT_EQ(report.end_status, CaptureStatus::IoError);
  EXPECT_FALSE(report.end_message.empty());
  EXPECT_EQ(report.scans, 0u);
}

}  // namespace
}  // namespace refmap::scip
