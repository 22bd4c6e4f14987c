// The Ethernet client against a scripted SCIP peer over real loopback TCP.
#include "drivers/scip/client.hpp"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <chrono>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "tests/support/eventually.hpp"
#include "tests/support/scripted_peer.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::scip {
namespace {

using namespace std::chrono_literals;
using refmap::testing::ConnectionScript;
using refmap::testing::PeerOptions;
using refmap::testing::ScriptedPeer;

// Waits for a condition (not a sleep standing in for an assertion): polls until it holds.
using refmap::testing::eventually;

struct ReceivedScan {
  int index;     // the peer's scan index (step 0's range - 1000)
  bool matches;  // decoded content equals what the peer sent
  std::int64_t host_time_ns;
  std::uint64_t sensor_time_ms;
  std::uint32_t raw_stamp_ms;
  int remaining;
};

class RecordingSink : public ScanSink {
 public:
  explicit RecordingSink(MeasurementRequest request) : request_(std::move(request)) {}
  void on_scan(const TimedScan& t) override {
    const Scan& s = t.scan;
    const int index = s.steps.empty() ? -1 : static_cast<int>(s.steps[0].echo[0].range_mm) - 1000;
    auto expected = ScriptedPeer::scan_steps(index, request_);
    if (!traits(request_.kind).multi_echo) {
      for (auto& step : expected) step.count = 1;  // single-echo commands send the first only
    }
    const bool matches = s.steps == expected &&
                         s.echo.kind == request_.kind && s.echo.start_step == request_.start_step &&
                         s.echo.end_step == request_.end_step;
    std::lock_guard lock(mutex_);
    scans_.push_back({index, matches, t.host_time_ns, t.sensor_time_ms, t.raw_stamp_ms,
                      s.echo.num_scans});
  }
  void on_link(LinkState state) override {
    std::lock_guard lock(mutex_);
    links_.push_back(state);
  }
  void on_device(const DeviceInfo& device) override {
    std::lock_guard lock(mutex_);
    device_ = device;
  }
  std::vector<ReceivedScan> scans() const {
    std::lock_guard lock(mutex_);
    return scans_;
  }
  std::size_t scan_count() const {
    std::lock_guard lock(mutex_);
    return scans_.size();
  }
  std::vector<LinkState> links() const {
    std::lock_guard lock(mutex_);
    return links_;
  }
  DeviceInfo device() const {
    std::lock_guard lock(mutex_);
    return device_;
  }

 private:
  MeasurementRequest request_;
  mutable std::mutex mutex_;
  std::vector<ReceivedScan> scans_;
  std::vector<LinkState> links_;
  DeviceInfo device_;
};

ClientOptions options_for(const ScriptedPeer& peer) { return testing::fast_client_options(peer); }

// Runs a client on its own thread; stops and joins on destruction.
class RunningClient {
 public:
  RunningClient(ClientOptions options, ScanSink& sink, WireTap* tap = nullptr)
      : client_(std::move(options), sink, tap), thread_([this] {
          client_.run();
          returned_ = true;
        }) {}
  ~RunningClient() { stop(); }
  void stop() {
    client_.stop();
    if (thread_.joinable()) thread_.join();
  }
  bool returned() const { return returned_; }
  const ClientCounters& counters() const { return client_.counters(); }

 private:
  Client client_;
  std::atomic<bool> returned_{false};
  std::thread thread_;
};

// Indices of the delivered scans are consecutive except at `gaps`.
std::vector<int> missing_indices(const std::vector<ReceivedScan>& scans) {
  std::vector<int> missing;
  for (std::size_t i = 1; i < scans.size(); ++i) {
    for (int k = scans[i - 1].index + 1; k < scans[i].index; ++k) missing.push_back(k);
  }
  return missing;
}

class ClientTest : public ::testing::Test {
 protected:
  void SetUp() override { spdlog::set_level(spdlog::level::err); }
  void TearDown() override { spdlog::set_level(spdlog::level::info); }
};

TEST(ClientOptions, DefaultMeasurementIsNe0000108001000) {
  EXPECT_EQ(encode_request(ClientOptions{}.measurement), "NE0000108001000\n");
  EXPECT_EQ(ClientOptions{}.host, "192.168.0.10");
  EXPECT_EQ(ClientOptions{}.port, 10940);
}

TEST_F(ClientTest, HandshakesSynchronisesAndStreamsScansAsSent) {
  ScriptedPeer peer;
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 20; }));
  client.stop();

  const auto commands = peer.commands();
  const std::vector<std::string> expected_start = {"",    "QT",  "VV",  "PP",  "II", "TM0",
                                                   "TM1", "TM1", "TM1", "TM1", "TM2",
                                                   "NE0000108001000"};
  ASSERT_GE(commands.size(), expected_start.size());
  EXPECT_EQ(std::vector<std::string>(commands.begin(), commands.begin() + 12), expected_start);
  // stop() returns once the sensor has answered QT, so the peer has read it by then.
  EXPECT_EQ(commands.back(), "QT");

  const DeviceInfo device = sink.device();
  EXPECT_EQ(device.version.protocol, "SCIP 2.0");
  EXPECT_EQ(device.params.model, "UTM-30LX-EW");
  EXPECT_EQ(device.params.scan_rpm, 2400);
  EXPECT_EQ(device.vv_reply.substr(0, 7), "VV\n00P\n");
  EXPECT_EQ(device.pp_reply.substr(device.pp_reply.size() - 2), "\n\n");

  const auto scans = sink.scans();
  const ClientCounters& c = client.counters();
  EXPECT_EQ(c.scans, scans.size());
  EXPECT_EQ(scans.front().index, 0);
  EXPECT_TRUE(missing_indices(scans).empty());
  for (const auto& s : scans) EXPECT_TRUE(s.matches) << "scan " << s.index;
  EXPECT_EQ(c.check_errors, 0u);
  EXPECT_EQ(c.parse_errors, 0u);
  EXPECT_EQ(c.dropped_scans, 0u);
  EXPECT_EQ(c.reconnects, 0u);
  EXPECT_GT(c.bytes, 20u * 5000u);

  // Offset from TM1 within a few ms of the peer's true clock (loopback round trips).
  EXPECT_TRUE(c.time_synchronised);
  EXPECT_NEAR(static_cast<double>(c.clock_offset_ns), static_cast<double>(peer.true_offset_ns()),
              3e6);
  // Host time = unwrapped stamp + offset; stamps 25 ms apart.
  for (std::size_t i = 1; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].sensor_time_ms - scans[i - 1].sensor_time_ms, 25u);
    EXPECT_EQ(scans[i].host_time_ns - scans[i - 1].host_time_ns, 25'000'000);
  }
  EXPECT_EQ(scans[0].sensor_time_ms, scans[0].raw_stamp_ms);
  const auto links = sink.links();
  EXPECT_EQ(links.back(), LinkState::Stopped);
  EXPECT_NE(std::find(links.begin(), links.end(), LinkState::Streaming), links.end());
}

TEST_F(ClientTest, ScansArrivingWithTheStartAcknowledgementAreDelivered) {
  // The acknowledgement and the first three scans in one segment: none of them may be taken
  // for a stray handshake reply (refmap-sim at --speed 0 does this; a lossless run lost 0-2).
  PeerOptions options;
  options.connections = {ConnectionScript{}};
  options.connections[0].scans_with_start = 3;
  ScriptedPeer peer(options);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 10; }));
  client.stop();
  const auto scans = sink.scans();
  EXPECT_EQ(scans.front().index, 0);
  EXPECT_TRUE(missing_indices(scans).empty());
  for (const auto& s : scans) EXPECT_TRUE(s.matches) << "scan " << s.index;
  EXPECT_EQ(client.counters().dropped_scans, 0u);
}

TEST_F(ClientTest, RealUtm30lxInformationRepliesAreAccepted) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const std::string raw = testing::read_file(testing::shared_path("captures/utm-30lx-session.raw"));
  PeerOptions o;
  o.vv_reply = ScriptedPeer::reply_from_capture(raw, "VV");
  o.pp_reply = ScriptedPeer::reply_from_capture(raw, "PP");
  o.ii_reply = ScriptedPeer::reply_from_capture(raw, "II");
  ASSERT_FALSE(o.ii_reply.empty());
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 3; }));
  client.stop();
  const DeviceInfo device = sink.device();
  EXPECT_EQ(device.vv_reply, o.vv_reply);
  EXPECT_EQ(device.pp_reply, o.pp_reply);
  EXPECT_EQ(device.ii_reply, o.ii_reply);
  EXPECT_EQ(device.version.serial, "00903971");
  EXPECT_EQ(device.params.dmax_mm, 60000);
  EXPECT_EQ(device.state.time_ms, 0x4991D0u);
}

TEST_F(ClientTest, BadCheckCharacterIsCountedAndTheStreamContinues) {
  PeerOptions o;
  o.connections = {ConnectionScript{.corrupt_scan = 5, .skip_scans = {}}};
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 15; }));
  client.stop();
  const ClientCounters& c = client.counters();
  EXPECT_EQ(c.check_errors, 1u);
  EXPECT_EQ(c.parse_errors, 1u);
  EXPECT_EQ(c.reconnects, 0u);
  EXPECT_EQ(missing_indices(sink.scans()), std::vector<int>{5});
  // The corrupt scan arrived and was discarded: its 50 ms stamp gap is a rejected scan, not one
  // the sensor or the wire lost.
  EXPECT_EQ(c.rejected_scans, 1u) << "the discarded scan leaves a 50 ms stamp gap";
  EXPECT_EQ(c.dropped_scans, 0u);
  for (const auto& s : sink.scans()) EXPECT_TRUE(s.matches);
}

TEST_F(ClientTest, ReconnectsAndResumesWhenThePeerCloses) {
  PeerOptions o;
  o.connections = {ConnectionScript{.close_after_scans = 10, .skip_scans = {}}, ConnectionScript{}};
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 25; }));
  client.stop();
  const ClientCounters& c = client.counters();
  EXPECT_EQ(c.reconnects, 1u);
  EXPECT_EQ(c.sessions, 2u);
  EXPECT_EQ(peer.connections(), 2);
  EXPECT_EQ(c.stalls, 0u);
  const auto scans = sink.scans();
  EXPECT_EQ(scans[9].index, 9);
  EXPECT_TRUE(missing_indices(scans).empty());
  const auto commands = peer.commands();
  EXPECT_EQ(std::count(commands.begin(), commands.end(), "NE0000108001000"), 2);
  EXPECT_EQ(std::count(commands.begin(), commands.end(), "VV"), 2) << "re-handshake";
}

TEST_F(ClientTest, WaitsForAnAbsentPeerAndConnectsWhenItAppears) {
  PeerOptions o;
  o.listen = false;
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return client.counters().connect_failures >= 3; }));
  EXPECT_EQ(peer.connections(), 0);
  peer.listen();
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 5; }));
  client.stop();
  EXPECT_EQ(client.counters().reconnects, 0u) << "the first connection is not a reconnect";
  EXPECT_EQ(peer.connections(), 1);
}

TEST_F(ClientTest, StalledStreamIsAFaultAndReconnects) {
  PeerOptions o;
  o.connections = {ConnectionScript{.stall_after_scans = 5, .skip_scans = {}}, ConnectionScript{}};
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  ClientOptions co = options_for(peer);
  co.stall_timeout = 150ms;
  RunningClient client(co, sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 15; }));
  client.stop();
  const ClientCounters& c = client.counters();
  EXPECT_EQ(c.stalls, 1u);
  EXPECT_EQ(c.reconnects, 1u);
  EXPECT_EQ(peer.connections(), 2);
}

TEST_F(ClientTest, RefusesAPeerThatIsNotScip2AndRetries) {
  PeerOptions o;
  o.protocol = "SCIP 1.1";
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return client.counters().refused_devices >= 2; }));
  client.stop();
  EXPECT_EQ(client.counters().scans, 0u);
  EXPECT_GE(peer.connections(), 2) << "retried with backoff";
  const auto commands = peer.commands();
  EXPECT_EQ(std::count_if(commands.begin(), commands.end(),
                          [](const std::string& c) { return c.rfind("NE", 0) == 0; }),
            0);
  EXPECT_EQ(std::count(commands.begin(), commands.end(), "PP"), 0);
}

TEST_F(ClientTest, AcceptsTheScip22ThatTheUtm30lxEwReports) {
  PeerOptions o;
  o.protocol = "SCIP 2.2";  // protocol spec Table 18
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 2; }));
}

TEST_F(ClientTest, StopSendsQtAndRunReturnsPromptly) {
  ScriptedPeer peer;
  RecordingSink sink(MeasurementRequest{});
  ClientOptions co = options_for(peer);
  co.stall_timeout = 10s;
  co.reply_timeout = 10s;
  RunningClient client(co, sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 3; }));
  const auto t0 = std::chrono::steady_clock::now();
  client.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, refmap::testing::scaled(1s));
  EXPECT_TRUE(client.returned());
  ASSERT_FALSE(peer.commands().empty());
  EXPECT_EQ(peer.commands().back(), "QT");
  EXPECT_EQ(client.counters().link, LinkState::Stopped);
}

TEST_F(ClientTest, StopWhileWaitingForAnAbsentScannerReturnsPromptly) {
  PeerOptions o;
  o.listen = false;
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  ClientOptions co = options_for(peer);
  co.backoff_initial = 10s;
  RunningClient client(co, sink);
  ASSERT_TRUE(eventually([&] { return client.counters().connect_failures >= 1; }));
  const auto t0 = std::chrono::steady_clock::now();
  client.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, refmap::testing::scaled(1s));
}

TEST_F(ClientTest, DroppedScansAreCountedFromStampGaps) {
  PeerOptions o;
  o.connections = {ConnectionScript{.skip_scans = {10, 20, 21}}};
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 30; }));
  client.stop();
  EXPECT_EQ(client.counters().dropped_scans, 3u);
  EXPECT_EQ(client.counters().check_errors, 0u);
}

TEST_F(ClientTest, FiniteMeasurementCountsDropsFromRemainingScansAndEndsRun) {
  PeerOptions o;
  o.connections = {ConnectionScript{.skip_scans = {4}}};
  ScriptedPeer peer(o);
  MeasurementRequest request;
  request.kind = Measurement::ME;
  request.start_step = 100;
  request.end_step = 980;
  request.cluster = 2;
  request.num_scans = 12;
  RecordingSink sink(request);
  ClientOptions co = options_for(peer);
  co.measurement = request;
  co.time_sync = false;
  RunningClient client(co, sink);
  ASSERT_TRUE(eventually([&] { return client.returned(); }));
  const auto scans = sink.scans();
  ASSERT_EQ(scans.size(), 11u);
  EXPECT_EQ(scans.back().remaining, 0);
  for (const auto& s : scans) EXPECT_TRUE(s.matches);
  EXPECT_EQ(client.counters().dropped_scans, 1u);
  EXPECT_FALSE(client.counters().time_synchronised);
  const auto commands = peer.commands();
  EXPECT_EQ(std::count(commands.begin(), commands.end(), "TM0"), 0);
}

TEST_F(ClientTest, Tm0FailingAfterBootIsRetriedThenSynchronises) {
  PeerOptions o;
  o.tm0_failures = 3;
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 3; }));
  client.stop();
  const auto commands = peer.commands();
  EXPECT_EQ(std::count(commands.begin(), commands.end(), "TM0"), 4);
  EXPECT_TRUE(client.counters().time_synchronised);
  EXPECT_EQ(client.counters().error_status, 3u);
}

TEST_F(ClientTest, Tm0NeverAcceptedStreamsWithReceiveTimeEstimate) {
  PeerOptions o;
  o.tm0_failures = 1'000'000;
  ScriptedPeer peer(o);
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 3; }));
  client.stop();
  EXPECT_FALSE(client.counters().time_synchronised);
  const auto scans = sink.scans();
  // The receive-time estimate: the first scan's host time is its receive time at the latest.
  EXPECT_LE(scans.front().host_time_ns,
            std::chrono::duration_cast<std::chrono::nanoseconds>(
                std::chrono::steady_clock::now().time_since_epoch())
                .count());
  EXPECT_EQ(client.counters().reconnects, 0u);
}

TEST_F(ClientTest, GarbageOnTheWireIsSkipped) {
  ScriptedPeer peer;
  RecordingSink sink(MeasurementRequest{});
  RunningClient client(options_for(peer), sink);
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= 5; }));
  std::string garbage;
  std::uint32_t lcg = 7;
  for (int i = 0; i < 5000; ++i) {
    lcg = lcg * 1664525u + 1013904223u;
    garbage.push_back(static_cast<char>(lcg >> 24));
  }
  garbage += "\n\nNE0000108001000\n99b\n\n\n";  // a scan reply without its stamp
  peer.inject(garbage);
  const auto before = client.counters().parse_errors.load();
  ASSERT_TRUE(eventually([&] { return client.counters().parse_errors > before; }));
  const std::size_t n = sink.scan_count();
  ASSERT_TRUE(eventually([&] { return sink.scan_count() >= n + 10; }));
  client.stop();
  EXPECT_EQ(client.counters().reconnects, 0u);
}

}  // namespace
}  // namespace refmap::scip

namespace refmap::scip {
namespace {

// refmap-capture end to end: records a scripted peer for a fixed duration.
TEST_F(ClientTest, CaptureToolRecordsAPeerForADuration) {
  const std::filesystem::path tool = std::filesystem::path(REFMAP_BIN_DIR) / "refmap-capture";
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " not built (a dependency of this suite)";
  ScriptedPeer peer;
  const auto out = std::filesystem::temp_directory_path() /
                   ("refmap-capture-test-" + std::to_string(peer.port()) + ".cap");
  const std::string cmd = tool.string() + " --scanner 127.0.0.1:" + std::to_string(peer.port()) +
                          " --duration 0.5 --output " + out.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string bytes = testing::read_file(out);
  std::filesystem::remove(out);
  EXPECT_EQ(bytes.substr(0, 9), "REFMAPCAP");
  EXPECT_NE(bytes.find("NE0000108001000\n99"), std::string::npos) << "scans recorded";
  // The tool ends the session as a sensor expects: it exits after the reply to its QT, which
  // the recording holds (a closing socket with unread scans would reset the link instead).
  EXPECT_EQ(peer.commands().back(), "QT");
  const std::size_t last_scan = bytes.rfind("NE0000108001000\n99");
  const std::size_t quit_reply = bytes.rfind("QT\n00P\n\n");
  ASSERT_NE(quit_reply, std::string::npos);
  EXPECT_GT(quit_reply, last_scan) << "the reply to the closing QT is recorded after the scans";
}

}  // namespace
}  // namespace refmap::scip
