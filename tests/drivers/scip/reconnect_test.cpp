// Issue 16: a scanner that refused connections for a while streams again within 2 s of its
// return, with the client's default options (those refmapd runs with: scanner.reconnect_max_s
// 1 s caps the backoff). A real loopback listener refuses (bound, not listening), then accepts.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "drivers/scip/client.hpp"
#include "tests/support/scripted_peer.hpp"

namespace refmap::scip {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::PeerOptions;
using testing::ScriptedPeer;

class FirstScanClock final : public ScanSink {
 public:
  void on_scan(const TimedScan&) override {
    if (!seen_.exchange(true)) at_ = Clock::now();
  }
  bool seen() const { return seen_.load(); }
  Clock::time_point at() const { return at_; }

 private:
  std::atomic<bool> seen_{false};
  Clock::time_point at_{};
};

// Seconds from the peer's return to the first scan after `refusing` of refused connections.
double reconnect_delay(std::chrono::milliseconds refusing) {
  PeerOptions o;
  o.listen = false;
  ScriptedPeer peer(o);
  ClientOptions options;  // the defaults, as refmapd's scanner.* keys give them
  options.host = "127.0.0.1";
  options.port = peer.port();
  FirstScanClock sink;
  Client client(options, sink);
  std::thread runner([&] { client.run(); });
  std::this_thread::sleep_for(refusing);
  const bool refused_meanwhile = client.counters().connect_failures.load() >= 2;
  const auto back = Clock::now();
  peer.listen();
  const auto give_up = back + 30s;  // bounded: a broken backoff fails, not hangs
  while (!sink.seen() && Clock::now() < give_up) std::this_thread::sleep_for(5ms);
  client.stop();
  runner.join();
  EXPECT_TRUE(refused_meanwhile);
  if (!sink.seen()) return 1e9;
  return std::chrono::duration<double>(sink.at() - back).count();
}

class ReconnectTest : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override { spdlog::set_level(spdlog::level::err); }
  void TearDown() override { spdlog::set_level(spdlog::level::info); }
};

TEST_P(ReconnectTest, ReturningScannerStreamsWithinTwoSeconds) {
  EXPECT_EQ(ClientOptions{}.backoff_max, 1000ms);
  const double delay = reconnect_delay(std::chrono::seconds(GetParam()));
  std::printf("refused %d s, then back: first scan after %.3f s\n", GetParam(), delay);
  RecordProperty("first_scan_after_s", std::to_string(delay));
  // The backoff is at most 1 s, the handshake (QT, VV, PP, II, TM sync, start) on loopback a
  // few ms: the 2 s of issue 16 hold with margin for a loaded machine.
  EXPECT_LT(delay, 2.0);
}

INSTANTIATE_TEST_SUITE_P(RefusedFor, ReconnectTest, ::testing::Values(4, 8));

}  // namespace
}  // namespace refmap::scip
