// refmap-sim's SCIP server over real loopback TCP, with a fake renderer of known ranges.
#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <thread>

#include "drivers/scip/client.hpp"
#include "tests/support/timeout_scale.hpp"
#include "tests/tools/sim/sim_server_support.hpp"
#include "tools/sim/server.hpp"

namespace refmap::sim {
namespace {

using namespace std::chrono_literals;
using testing::FakeRenderer;
using testing::TestClient;

// A server on a free loopback port, its io_context on a thread.
class RunningServer {
 public:
  explicit RunningServer(ServerConfig config = {}, double duration = 1e6) {
    config.address = "127.0.0.1";
    config.port = 0;
    renderer.duration = duration;
    server = std::make_unique<Server>(io, renderer, std::move(config));
    server->on_finished([this] { io.stop(); });
    thread = std::thread([this] { io.run(); });
  }
  ~RunningServer() { stop(); }
  void stop() {
    if (!thread.joinable()) return;
    server->stop();
    thread.join();
  }
  // Waits until the server finished by itself (--once).
  bool join_within(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (io.stopped()) {
        thread.join();
        return true;
      }
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }
  std::uint16_t port() const { return server->port(); }

  FakeRenderer renderer;
  boost::asio::io_context io;
  std::unique_ptr<Server> server;
  std::thread thread;
};

ServerConfig fast(double speed = 0.0) {
  ServerConfig c;
  c.speed = speed;
  return c;
}

TEST(ScipServer, HandshakeIsFastWithEveryTerminator) {
  RunningServer s(fast(1.0));
  TestClient c(s.port());
  ASSERT_TRUE(c.connected());
  const std::vector<std::string> requests = {"\n", "QT\n", "PP\r", "VV\r\n", "II\n", "PP\r\n"};
  std::size_t expected = 0;
  for (const std::string& r : requests) {
    const auto sent = std::chrono::steady_clock::now();
    ASSERT_TRUE(c.send(r));
    if (r == "\n") continue;
    ++expected;
    ASSERT_TRUE(c.wait_replies(expected, 1s)) << r;
    EXPECT_LT(c.reply_times.back() - sent, 140ms) << r;
  }
  ASSERT_EQ(c.sink.replies.size(), 5u);
  EXPECT_EQ(c.sink.replies[0].echo, "QT");
  EXPECT_EQ(c.sink.replies[1].echo, "PP");
  EXPECT_EQ(c.sink.replies[2].echo, "VV");
  EXPECT_EQ(c.sink.replies[3].echo, "II");
  EXPECT_EQ(c.sink.replies[3].state->time_ms, 0u);
  EXPECT_EQ(c.received.find('\r'), std::string::npos);  // LF only
  EXPECT_TRUE(c.sink.errors.empty());
}

TEST(ScipServer, EveryCommandAndErrorStatusOverTcp) {
  RunningServer s(fast());
  TestClient c(s.port());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"XX", "0E"},
      {"VV", "00"},
      {"PP", "00"},
      {"II", "00"},
      {"VVX", "0D"},
      {"GD0000108001", "10"},
      {"BM", "00"},
      {"BM", "02"},
      {"GD0000108001", "00"},
      {"GE0000108001", "00"},
      {"GS0000108001", "00"},
      {"HD0000108001", "00"},
      {"HE0000108001", "00"},
      {"GD00001080", "0C"},
      {"GD0000108001;" + std::string(17, 'a'), "0G"},
      {"GD0000108001;%", "0H"},
      {"GDx000108001", "01"},
      {"GD0000x08001", "02"},
      {"GD00001080x1", "03"},
      {"GD0000108101", "04"},
      {"GD0200010001", "05"},
      {"MD0000108001x00", "06"},
      {"MD00001080010x0", "07"},
      {"QT", "00"},
      {"TM1", "04"},
      {"TM2", "03"},
      {"TM0", "00"},
      {"TM0", "02"},
      {"TM1", "00"},
      {"PP", "10"},
      {"TM9", "01"},
      {"TM2", "00"},
      {"RS", "00"},
      {"RT", "00"},
      {"%ST", "00"},
  };
  for (const auto& [request, status] : cases) ASSERT_TRUE(c.send(request + "\n"));
  ASSERT_TRUE(c.wait_replies(cases.size()));
  ASSERT_EQ(c.sink.replies.size(), cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(c.sink.replies[i].echo, cases[i].first);
    EXPECT_EQ(c.sink.replies[i].status, cases[i].second) << cases[i].first;
  }
  EXPECT_TRUE(c.sink.errors.empty());
}

TEST(ScipServer, ContinuousScansWithRemainingCountClusterAndFraming) {
  RunningServer s(fast(4.0));
  TestClient c(s.port());
  ASSERT_TRUE(c.send("ME0010011003105\n"));
  ASSERT_TRUE(c.wait_replies(6));
  EXPECT_EQ(c.sink.replies[0].status, "00");
  for (int i = 1; i <= 5; ++i) {
    const auto& r = c.sink.replies[static_cast<std::size_t>(i)];
    EXPECT_EQ(r.status, "99");
    EXPECT_EQ(r.echo, "ME00100110031" + std::string("0") + std::to_string(5 - i));
    ASSERT_TRUE(r.scan);
    // Scan interval 1: every other scan period.
    EXPECT_EQ(r.scan->timestamp_ms, static_cast<std::uint32_t>(50 * (i - 1)));
    ASSERT_EQ(r.scan->steps.size(), 34u);  // ceil(101 / 3)
    // Fake ranges grow with the step: each group reports its first (smallest) step; scene time
    // advances 2 periods per measured scan.
    EXPECT_EQ(r.scan->steps[1].echo[0].range_mm, 1000u + 13 + 2 * (i - 1));
    EXPECT_EQ(r.scan->steps[1].count, 1);  // ME: one echo
  }
  EXPECT_FALSE(c.wait_replies(7, 200ms));  // nothing after the last scan
  // Every line: LF only, at most 64 data characters plus the check character.
  std::size_t start = 0;
  for (std::size_t i = 0; i < c.received.size(); ++i) {
    if (c.received[i] != '\n') continue;
    EXPECT_LE(i - start, 65u);
    start = i + 1;
  }
  EXPECT_TRUE(c.sink.errors.empty());
}

TEST(ScipServer, ScansAre25MsApartInRealTime) {
  RunningServer s(fast(1.0));
  TestClient c(s.port());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(c.send("MD0000108000010\n"));
  ASSERT_TRUE(c.wait_replies(11));
  const auto took = c.reply_times.back() - t0;
  EXPECT_GE(took, 240ms);
  EXPECT_LE(took, 400ms);
  RunningServer fast10(fast(10.0));
  TestClient c10(fast10.port());
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(c10.send("MD0000108000010\n"));
  ASSERT_TRUE(c10.wait_replies(11));
  EXPECT_LE(c10.reply_times.back() - t1, 120ms);
  EXPECT_EQ(c10.sink.replies.back().scan->timestamp_ms, 225u);  // stamps stay 25 ms apart
}

TEST(ScipServer, OneClientAtATime) {
  RunningServer s(fast());
  TestClient first(s.port());
  ASSERT_TRUE(first.send("VV\n"));
  ASSERT_TRUE(first.wait_replies(1));
  TestClient second(s.port());
  second.send("VV\n");
  EXPECT_TRUE(second.wait_closed(2s));
  EXPECT_TRUE(second.sink.replies.empty());
  ASSERT_TRUE(first.send("PP\n"));
  EXPECT_TRUE(first.wait_replies(2));
  first.close();
  std::this_thread::sleep_for(50ms);
  TestClient third(s.port());
  ASSERT_TRUE(third.send("II\n"));
  EXPECT_TRUE(third.wait_replies(1));
  s.stop();
  EXPECT_EQ(s.server->counters().sessions, 2u);
  EXPECT_EQ(s.server->counters().rejected, 1u);
}

TEST(ScipServer, HugeAndBinaryRequestLinesDoNotHurt) {
  RunningServer s(fast());
  TestClient c(s.port());
  ASSERT_TRUE(c.send(std::string(100000, 'A') + "\n"));
  std::string binary;
  for (int i = 0; i < 5000; ++i) binary.push_back(static_cast<char>((i * 37) % 256));
  ASSERT_TRUE(c.send(binary + "\nVV\n"));
  ASSERT_TRUE(c.wait_until([&] {
    const std::size_t vv = c.received.rfind("\nVV\n00P\n");
    return vv != std::string::npos && c.received.find("SERI:", vv) != std::string::npos &&
           c.received.ends_with("\n\n");
  })) << c.received.substr(c.received.size() > 300 ? c.received.size() - 300 : 0);
  EXPECT_EQ(c.sink.replies.back().echo, "VV");
  EXPECT_EQ(c.sink.replies.front().status, "0D");
  EXPECT_FALSE(c.closed());
}

TEST(ScipServer, SessionStartsInStandbyAndSceneTimeRestarts) {
  RunningServer s(fast());
  {
    TestClient c(s.port());
    ASSERT_TRUE(c.send("BM\nMD0000000101000\n"));
    ASSERT_TRUE(c.wait_replies(6));
  }
  std::this_thread::sleep_for(50ms);
  TestClient c(s.port());
  ASSERT_TRUE(c.send("GD0000000101\nMD0000000101002\n"));
  ASSERT_TRUE(c.wait_replies(4));
  EXPECT_EQ(c.sink.replies[0].status, "10");  // laser off in the new session
  EXPECT_EQ(c.sink.replies[2].scan->steps[0].echo[0].range_mm, 1000u);  // scene time 0 again
  EXPECT_GT(c.sink.replies[2].scan->timestamp_ms, 0u);                  // the clock kept running
}

TEST(ScipServer, OnceClosesAndFinishesAtTheTrajectoryEnd) {
  ServerConfig config = fast();
  config.sensor.trajectory_end = TrajectoryEnd::once;
  RunningServer s(config, 0.1);
  TestClient c(s.port());
  ASSERT_TRUE(c.send("MD0000108001000\n"));
  EXPECT_TRUE(c.wait_closed());
  EXPECT_EQ(c.sink.replies.size(), 1u + 5u);  // t = 0 ... 0.1
  EXPECT_TRUE(s.join_within(2s));
  EXPECT_TRUE(s.server->finished());
}

TEST(ScipServerFaults, DropAfter) {
  ServerConfig config = fast();
  config.faults.drop_after = 3;
  RunningServer s(config);
  TestClient c(s.port());
  ASSERT_TRUE(c.send("MD0000108001000\n"));
  EXPECT_TRUE(c.wait_closed());
  EXPECT_EQ(c.sink.replies.size(), 4u);
}

TEST(ScipServerFaults, CorruptChecksAndGarbage) {
  ServerConfig config = fast();
  config.faults.corrupt_checks = 0.2;
  config.faults.garbage_every = 5;
  config.faults.seed = 7;
  RunningServer s(config);
  TestClient c(s.port());
  ASSERT_TRUE(c.send("MD0000108001040\n"));
  c.wait_replies(41, 3s);
  c.wait_closed(300ms);
  s.stop();
  const auto& f = s.server->counters().faults;
  EXPECT_GT(f.corrupted_lines, 0u);
  EXPECT_EQ(f.garbage_bursts, 8u);
  EXPECT_GT(c.parser.counters().check_errors, 0u);
  EXPECT_GT(c.parser.counters().resyncs, 0u);
  EXPECT_LT(c.parser.counters().scans, 40u);  // corrupted scans were rejected
}

// The silence is measured against bounds a slow host (a sanitizer build, a loaded machine)
// cannot break, not as the gap between two arrivals (a late second reply shortens that gap):
// a reply arrives no earlier than it was sent and the second scan was sent no earlier than the
// command, so the third scan, sent `stall` after the second, arrives `stall` or more after the
// command; the second arrives well before that, so the silence lies between the two.
TEST(ScipServerFaults, StallAfter) {
  const auto stall = refmap::testing::scaled(300ms);
  ServerConfig config = fast();
  config.faults.stall_after = 2;
  config.faults.stall_seconds = std::chrono::duration<double>(stall).count();
  RunningServer s(config);
  TestClient c(s.port());
  const auto sent = std::chrono::steady_clock::now();
  ASSERT_TRUE(c.send("MD0000108001004\n"));
  ASSERT_TRUE(c.wait_replies(5, 5s + stall));
  EXPECT_GE(c.reply_times[3] - sent, stall);
  EXPECT_LT(c.reply_times[2] - sent, stall / 3);         // no silence before the second scan
  EXPECT_EQ(c.sink.replies[3].scan->timestamp_ms, 50u);  // the clock paused with the stall
}

TEST(ScipServerFaults, RefuseSeconds) {
  ServerConfig config = fast();
  config.faults.refuse_seconds = 0.3;
  RunningServer s(config);
  {
    TestClient early(s.port());
    early.send("VV\n");
    EXPECT_TRUE(early.wait_closed(1s));
    EXPECT_TRUE(early.sink.replies.empty());
  }
  std::this_thread::sleep_for(350ms);
  TestClient late(s.port());
  ASSERT_TRUE(late.send("VV\n"));
  EXPECT_TRUE(late.wait_replies(1));
}

TEST(ScipServerFaults, Tm0FailsRightAfterConnecting) {
  ServerConfig config = fast();
  config.faults.tm0_fail_seconds = 0.2;
  RunningServer s(config);
  TestClient c(s.port());
  ASSERT_TRUE(c.send("TM0\n"));
  ASSERT_TRUE(c.wait_replies(1));
  EXPECT_EQ(c.sink.replies[0].status, "10");
  std::this_thread::sleep_for(250ms);
  ASSERT_TRUE(c.send("TM0\n"));
  ASSERT_TRUE(c.wait_replies(2));
  EXPECT_EQ(c.sink.replies[1].status, "00");
}

TEST(ScipServer, SlowReaderGetsNoUnboundedQueue) {
  RunningServer s(fast());  // as fast as the socket takes it
  TestClient c(s.port());
  ASSERT_TRUE(c.send("NE0000108001000\n"));
  std::this_thread::sleep_for(500ms);  // not reading
  c.wait_replies(200, 2s);
  ASSERT_GE(c.sink.replies.size(), 200u);
  for (std::size_t i = 2; i < c.sink.replies.size(); ++i)  // no scan lost, none queued forever
    ASSERT_EQ(c.sink.replies[i].scan->timestamp_ms - c.sink.replies[i - 1].scan->timestamp_ms, 25u);
  s.stop();
  // The socket buffers hold a few MiB; without back-pressure there would be 10^4+ scans.
  EXPECT_LT(s.server->counters().scans_sent, 5000u);
}

std::string session_bytes(const ServerConfig& config) {
  RunningServer s(config);
  TestClient c(s.port());
  c.send("VV\nPP\nII\nTM0\nTM1\nTM1\nTM2\nBM\nGE0000108001\n");
  c.wait_replies(9, 1500ms);
  c.send("NE0000108001020\n");
  c.wait_until([&] { return c.received.find("NE0000108001000\n99b\n") != std::string::npos; });
  c.send("MS0100020002003\n");
  c.wait_until([&] { return c.received.find("MS0100020002000\n99b\n") != std::string::npos; });
  c.send("QT\nII\n");
  c.wait_until([&] {
    const std::size_t first = c.received.find("STAT:Stable 000 stable;");
    return first != std::string::npos &&
           c.received.find("STAT:Stable 000 stable;", first + 1) != std::string::npos &&
           c.received.ends_with("\n\n");
  });
  return c.received;
}

TEST(ScipServer, TwoRunsWithTheSameSeedSendTheSameBytes) {
  ServerConfig config = fast(8.0);
  config.faults.corrupt_checks = 0.05;
  config.faults.garbage_every = 7;
  config.faults.seed = 1234;
  const std::string a = session_bytes(config);
  const std::string b = session_bytes(config);
  EXPECT_GT(a.size(), 100000u);
  EXPECT_EQ(a, b);
  config.faults.seed = 99;
  EXPECT_NE(session_bytes(config), a);
}

// End to end: the lead's driver (handshake, time sync, NE stream) against the simulator.
class CountingSink final : public scip::ScanSink {
 public:
  explicit CountingSink(scip::Client*& client) : client_(client) {}
  void on_scan(const scip::TimedScan& scan) override {
    steps = scan.scan.steps.size();
    if (++scans == 20 && client_) client_->stop();
  }
  std::atomic<int> scans{0};
  std::size_t steps = 0;

 private:
  scip::Client*& client_;
};

TEST(ScipServer, TheRefmapDriverStreamsFromTheSimulator) {
  ServerConfig config = fast(8.0);
  config.faults.tm0_fail_seconds = 0.05;  // the driver must retry TM0
  RunningServer s(config);
  scip::ClientOptions options;
  options.host = "127.0.0.1";
  options.port = s.port();
  scip::Client* client_ptr = nullptr;
  CountingSink sink(client_ptr);
  scip::Client client(options, sink);
  client_ptr = &client;
  std::thread run([&] { client.run(); });
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (sink.scans < 20 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(10ms);
  client.stop();
  run.join();
  EXPECT_GE(sink.scans.load(), 20);
  EXPECT_EQ(sink.steps, 1081u);
  EXPECT_EQ(client.counters().check_errors.load(), 0u);
  EXPECT_EQ(client.counters().parse_errors.load(), 0u);
}

}  // namespace
}  // namespace refmap::sim
