// GET /api/v1/map3d.bt and cloud.pcd?source=map (issue 7) over real HTTP: the 3D stage encodes
// the whole map only when asked, so a GET that finds the newest snapshot without a fresh
// encoding asks for one and waits for the next publication (http.map3d_wait_s), then serves it;
// when the wait runs out, the newest encoding there is, with its own version; 503 and
// Retry-After when none was ever made. The backend here plays the 3D stage: it records what was
// asked for, and the test publishes snapshots by hand.
#include <gtest/gtest.h>

#include <future>

#include "daemon/http/api_server.hpp"
#include "http_test_support.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;

class Map3dBackend : public TestBackend {
 public:
  bool map3d_enabled() const override { return true; }
  std::shared_ptr<const pipeline::Map3dSnapshot> map3d() const override { return snapshot_.load(); }
  void request_map3d(unsigned parts) override { requested_.fetch_or(parts); }

  unsigned take_requests() { return requested_.exchange(0); }
  unsigned requests() const { return requested_.load(); }
  void publish(std::shared_ptr<const pipeline::Map3dSnapshot> s) { snapshot_.store(std::move(s)); }

 private:
  std::atomic<std::shared_ptr<const pipeline::Map3dSnapshot>> snapshot_;
  std::atomic<unsigned> requested_{0};
};

// Snapshot `version`; its binary and centres are those made for the versions given (0: none).
std::shared_ptr<const pipeline::Map3dSnapshot> snapshot(std::uint64_t version, std::uint64_t bt_version,
                                                        std::uint64_t centres_version) {
  auto s = std::make_shared<pipeline::Map3dSnapshot>();
  s->version = version;
  s->sweeps = version;
  if (bt_version > 0) {
    s->octomap_bt = {std::make_shared<const std::string>("bt of " + std::to_string(bt_version)), bt_version};
  }
  if (centres_version > 0) {
    // As many centres as the version they were made for: the reply's point count says which.
    std::vector<Eigen::Vector3f> centres(static_cast<std::size_t>(centres_version), Eigen::Vector3f(1, 2, 3));
    s->occupied = {std::make_shared<const std::vector<Eigen::Vector3f>>(std::move(centres)), centres_version};
  }
  s->cloud = {{0.5f, 0.5f, 0.5f, 100.0f, pipeline::EchoLabel::kValid}};
  return s;
}

class Map3dServingTest : public ServerTest<Map3dBackend> {
 protected:
  void start(double wait_s) {
    HttpOptions options;
    options.map3d_wait_s = wait_s;
    ServerTest::start(options);
  }
  std::future<Response> get_async(const std::string& target) {
    return std::async(std::launch::async, [this, target] { return testing::get(loop_, port_, target); });
  }
  // Until the server has asked for `parts` (generous: a loaded CI machine).
  bool wait_requested(unsigned parts) {
    for (int i = 0; i < 3000 && (backend_.requests() & parts) != parts; ++i) std::this_thread::sleep_for(10ms);
    return (backend_.requests() & parts) == parts;
  }
};

TEST_F(Map3dServingTest, AGetWaitsForTheNextPublicationToCarryTheMap) {
  start(30.0);
  backend_.publish(snapshot(1, 0, 0));  // nobody asked: no encoding
  auto reply = get_async("/api/v1/map3d.bt");
  ASSERT_TRUE(wait_requested(pipeline::kMap3dBinary));
  EXPECT_EQ(reply.wait_for(100ms), std::future_status::timeout) << "answered without a map";
  // The 3D stage's next publication, with what was asked for.
  ASSERT_EQ(backend_.take_requests() & pipeline::kMap3dOccupied, 0u);
  backend_.publish(snapshot(2, 2, 0));
  const Response first = reply.get();
  EXPECT_EQ(first.result_int(), 200);
  EXPECT_EQ(first.body(), "bt of 2");
  EXPECT_EQ(first["X-Map3d-Version"], "2");
  EXPECT_EQ(first[bhttp::field::etag], "\"3d-2\"");
  // Fresh now: the next GET is answered at once, and asks for the next sweep's binary again
  // (a client pulling every sweep never waits).
  const Response second = testing::get(loop_, port_, "/api/v1/map3d.bt");
  EXPECT_EQ(second.body(), "bt of 2");
  EXPECT_EQ(backend_.requests(), static_cast<unsigned>(pipeline::kMap3dBinary));
}

TEST_F(Map3dServingTest, WhenTheWaitRunsOutTheNewestEncodingIsServedWithItsVersion) {
  start(0.3);
  backend_.publish(snapshot(5, 3, 2));  // the binary made for 3, the centres for 2
  const Response bt = testing::get(loop_, port_, "/api/v1/map3d.bt");
  EXPECT_EQ(bt.result_int(), 200);
  EXPECT_EQ(bt.body(), "bt of 3");
  EXPECT_EQ(bt["X-Map3d-Version"], "3");
  EXPECT_EQ(bt[bhttp::field::etag], "\"3d-3\"");
  const Response map = testing::get(loop_, port_, "/api/v1/cloud.pcd?source=map");
  EXPECT_EQ(map.result_int(), 200);
  EXPECT_EQ(map["X-Points"], "2");
  EXPECT_EQ(map["X-Map3d-Version"], "2");
  EXPECT_EQ(map[bhttp::field::etag], "\"3d-2-map\"");
  EXPECT_EQ(backend_.take_requests(), static_cast<unsigned>(pipeline::kMap3dAllParts));
  // The latest sweep's cloud is in every snapshot: no request, no wait.
  const Response sweep = testing::get(loop_, port_, "/api/v1/cloud.pcd?source=sweep");
  EXPECT_EQ(sweep["X-Points"], "1");
  EXPECT_EQ(sweep["X-Map3d-Version"], "5");
  EXPECT_EQ(backend_.requests(), 0u);
  // Never made: 503, retry.
  backend_.publish(snapshot(6, 0, 0));
  const Response none = testing::get(loop_, port_, "/api/v1/map3d.bt");
  EXPECT_EQ(none.result_int(), 503);
  EXPECT_EQ(nlohmann::json::parse(none.body())["error"], "no_map3d");
  EXPECT_EQ(none[bhttp::field::retry_after], "1");
}

TEST_F(Map3dServingTest, TheFinalSnapshotAndAZeroWaitAnswerAtOnce) {
  start(0.0);
  backend_.publish(snapshot(4, 3, 3));
  const Response stale = testing::get(loop_, port_, "/api/v1/map3d.bt");  // no wait configured
  EXPECT_EQ(stale.body(), "bt of 3");
  EXPECT_EQ(backend_.take_requests(), static_cast<unsigned>(pipeline::kMap3dBinary));  // asked all the same
  server_->stop();
  start(30.0);
  auto last = std::const_pointer_cast<pipeline::Map3dSnapshot>(snapshot(7, 7, 7));
  last->final = true;
  backend_.publish(last);
  EXPECT_EQ(testing::get(loop_, port_, "/api/v1/map3d.bt").body(), "bt of 7");
}

TEST_F(Map3dServingTest, LiveClientsAskForTheMapsCounts) {
  start(30.0);
  backend_.publish(snapshot(1, 0, 0));
  EXPECT_EQ(backend_.requests(), 0u);
  LiveClient client(loop_, port_);
  ASSERT_TRUE(client.next_of("map3d").has_value());
  EXPECT_TRUE(wait_requested(pipeline::kMap3dOccupied));
}

}  // namespace
}  // namespace refmap::daemon::http
