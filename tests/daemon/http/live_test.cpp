// WebSocket /api/v1/live over loopback: the greeting, pushed updates, and the slow-client policy.
#include <gtest/gtest.h>

#include "daemon/http/api_server.hpp"
#include "daemon/http/map_encoding.hpp"
#include "http_test_support.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;

pipeline::TrajectoryEntry entry(std::uint64_t sequence) {
  pipeline::TrajectoryEntry e;
  e.sequence = sequence;
  e.host_time_ns = static_cast<std::int64_t>(sequence) * 25'000'000;
  e.pose = {0.01 * static_cast<double>(sequence), 0.5, -0.25};
  e.accepted = true;
  return e;
}

// A masked scan of `points` valid points (its JSON is about 30 bytes a point).
void push_scan(LiveFeed& feed, std::uint64_t sequence, int points) {
  static pipeline::MaskedScan scan;
  scan.sequence = sequence;
  scan.beam_count = 1081;
  scan.point_count = points;
  for (int i = 0; i < points; ++i) {
    scan.points[static_cast<std::size_t>(i)] = {1.0f + 0.001f * static_cast<float>(i), -2.5f,
                                                 3000.0f, 0, 0, pipeline::EchoLabel::kValid};
  }
  feed.on_scan(scan, slam::ScanResult{});
}

class LiveTest : public ServerTest<> {
 protected:
};

TEST_F(LiveTest, HelloThenMapThenPushedPosesMapsObjectsAndScans) {
  HttpOptions options;
  options.live_map_rate_hz = 50.0;
  start(options);
  trajectory_.append(entry(0));  // history: not pushed, GET trajectory has it
  backend_.publish(snapshot_of(known_grid(), 1));

  LiveClient client(loop_, port_);
  const auto hello = client.next();
  ASSERT_TRUE(hello);
  EXPECT_EQ((*hello)["type"], "hello");
  EXPECT_EQ((*hello)["api"], 1);
  EXPECT_DOUBLE_EQ((*hello)["map_rate_hz"].get<double>(), 50.0);

  const auto map = client.next();
  ASSERT_TRUE(map);
  EXPECT_EQ((*map)["type"], "map");
  EXPECT_EQ((*map)["version"], 1);
  EXPECT_EQ((*map)["scans"], 40);
  EXPECT_EQ((*map)["width"], 5);
  EXPECT_EQ((*map)["height"], 3);
  EXPECT_NEAR((*map)["resolution"].get<double>(), 0.05, 1e-7);
  EXPECT_DOUBLE_EQ((*map)["origin"][0].get<double>(), -1.0);
  EXPECT_DOUBLE_EQ((*map)["origin"][1].get<double>(), 2.0);
  // png_base64 is the PNG of GET map.png, byte for byte.
  const Response png = get(loop_, port_, "/api/v1/map.png");
  EXPECT_EQ((*map)["png_base64"], base64(png.body()));
  const auto image = decode_png(png.body());
  ASSERT_TRUE(image);
  EXPECT_EQ(image->pixels, known_pixels());

  trajectory_.append(entry(1));
  trajectory_.append(entry(2));
  std::vector<std::uint64_t> sequences;
  while (sequences.size() < 2) {
    const auto poses = client.next_of("poses");
    ASSERT_TRUE(poses);
    for (const auto& p : (*poses)["poses"]) sequences.push_back(p["sequence"].get<std::uint64_t>());
  }
  EXPECT_EQ(sequences, (std::vector<std::uint64_t>{1, 2}));

  backend_.publish(snapshot_of(known_grid(), 2));
  const auto map2 = client.next_of("map");
  ASSERT_TRUE(map2);
  EXPECT_EQ((*map2)["version"], 2);

  backend_.bump_objects();
  const auto objects = client.next_of("objects");
  ASSERT_TRUE(objects);
  EXPECT_EQ((*objects)["version"], 1);
  EXPECT_EQ((*objects)["objects"].size(), 1u);

  push_scan(feed_, 99, 3);
  const auto scan = client.next_of("scan");
  ASSERT_TRUE(scan);
  EXPECT_EQ((*scan)["sequence"], 99);
  EXPECT_EQ((*scan)["points"].size(), 3u);
  EXPECT_EQ((*scan)["points"][2], nlohmann::json::parse(R"([1.002, -2.5, 3000.0, "valid"])"));
  client.close();
}

TEST_F(LiveTest, NoMapFrameBeforeTheFirstSnapshot) {
  start({});
  LiveClient client(loop_, port_);
  EXPECT_EQ((*client.next())["type"], "hello");
  trajectory_.append(entry(0));
  const auto next = client.next();
  ASSERT_TRUE(next);
  EXPECT_EQ((*next)["type"], "poses");
}

TEST_F(LiveTest, SlowClientIsDroppedThenClosedWhileAFastOneKeepsReceiving) {
  HttpOptions options;
  options.live_queue_frames = 16;
  options.live_drop_limit = 40;
  options.feed_poll_hz = 100.0;
  options.live_scan_rate_hz = 50.0;
  start(options);

  LiveClient slow(loop_, port_, /*receive_buffer=*/4096);
  ASSERT_EQ((*slow.next())["type"], "hello");  // then it stops reading

  LiveClient fast(loop_, port_);
  ASSERT_EQ((*fast.next())["type"], "hello");
  std::atomic<int> fast_poses{0}, fast_after_close{0};
  std::atomic<bool> fast_closed{false}, slow_gone{false};
  std::thread reader([&] {
    while (const auto frame = fast.next_raw()) {
      if (frame->find("\"type\":\"poses\"") != std::string::npos) {
        ++fast_poses;
        if (slow_gone) ++fast_after_close;
        if (fast_after_close >= 20) break;
      }
    }
    fast_closed = !fast.next_raw().has_value() && fast_after_close < 20;
  });

  // Poses and big scans until the server gives up on the slow client, then some more.
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  std::uint64_t seq = 0;
  while (fast_after_close < 20 && std::chrono::steady_clock::now() < deadline) {
    trajectory_.append(entry(seq));
    push_scan(feed_, seq, 1000);
    ++seq;
    if (server_->counters().ws_slow_disconnects.load() > 0) slow_gone = true;
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_TRUE(slow_gone) << "the slow client was never closed";
  reader.join();
  EXPECT_GE(fast_after_close.load(), 20) << "the fast client stopped receiving";
  EXPECT_FALSE(fast_closed);

  // The slow client now reads what was let out: frames, the drop count, then the close.
  std::optional<nlohmann::json> dropped;
  while (const auto frame = slow.next_raw()) {
    const auto j = nlohmann::json::parse(*frame);
    if (j["type"] == "dropped") dropped = j;
  }
  ASSERT_TRUE(dropped);
  const auto n = (*dropped)["frames"].get<std::uint64_t>();
  EXPECT_GT(n, 40u);
  EXPECT_EQ(slow.close_reason().code, websocket::close_code::policy_error);
  EXPECT_EQ(std::string(slow.close_reason().reason.data(), slow.close_reason().reason.size()),
            "too slow: " + std::to_string(n) + " frames dropped");
  EXPECT_GE(server_->counters().ws_frames_dropped.load(), n);
  EXPECT_EQ(server_->counters().ws_slow_disconnects.load(), 1u);
  fast.close();
}

TEST_F(LiveTest, ManyClientsAndGarbageDoNotDisturbTheFeed) {
  start({});
  std::vector<std::unique_ptr<LiveClient>> clients;
  for (int i = 0; i < 5; ++i) {
    clients.push_back(std::make_unique<LiveClient>(loop_, port_));
    ASSERT_EQ((*clients.back()->next())["type"], "hello");
  }
  // A WebSocket upgrade with a broken handshake, and raw garbage, meanwhile.
  const std::string bad = raw_exchange(loop_, port_,
                                       "GET /api/v1/live HTTP/1.1\r\nHost: x\r\nUpgrade: "
                                       "websocket\r\nConnection: Upgrade\r\n\r\n");
  EXPECT_TRUE(bad.starts_with("HTTP/1.1 4")) << bad;
  raw_exchange(loop_, port_, std::string(3000, '\xff'));
  trajectory_.append(entry(5));
  for (auto& c : clients) {
    const auto poses = c->next_of("poses");
    ASSERT_TRUE(poses);
    EXPECT_EQ((*poses)["poses"][0]["sequence"], 5);
  }
  EXPECT_EQ(server_->counters().ws_clients.load(), 5);
  clients.clear();
}

}  // namespace
}  // namespace refmap::daemon::http
