// The server in front of a REAL 2D pipeline: refmap-sim's ray tracer renders the office-mirror
// scene, the pipeline maps it, and the map is fetched over HTTP and WebSocket while it grows.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <yaml-cpp/yaml.h>

#include "daemon/http/api_server.hpp"
#include "http_test_support.hpp"
#include "tests/support/timeout_scale.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;

using refmap::test_support::office_scans;

// The daemon's side, reduced to what the server reads: the pipeline's published snapshot.
class PipelineBackend : public ApiBackend {
 public:
  explicit PipelineBackend(const pipeline::Pipeline2d& pipe) : pipe_(pipe) {}
  nlohmann::json status() const override { return {{"processed", pipe_.stats().slam.processed}}; }
  std::shared_ptr<const pipeline::MapSnapshot> map() const override { return pipe_.snapshot(); }
  nlohmann::json objects() const override { return {{"version", 0}, {"objects", nlohmann::json::array()}}; }
  std::uint64_t objects_version() const override { return 0; }
  std::string metrics() const override { return {}; }
  CommandReply command(std::string_view, const nlohmann::json&) override { return {501, {}}; }

 private:
  const pipeline::Pipeline2d& pipe_;
};

TEST(PipelineServing, MapIsServedWhileThePipelineRuns) {
  const auto scans = office_scans(320);
  LiveFeed feed;
  pipeline::Pipeline2dOptions options;
  options.snapshot_every_scans = 40;
  pipeline::Pipeline2d pipe(options, &feed);
  PipelineBackend backend(pipe);
  HttpOptions http;
  http.port = 0;
  http.live_map_rate_hz = 100.0;
  http.rate_limit_per_s = 0.0;
  ApiServer server(http, backend, &feed, &pipe.trajectory_log());
  ASSERT_EQ(server.start(), "");
  ClientLoop loop;
  LiveClient live(loop, server.port());
  ASSERT_EQ((*live.next())["type"], "hello");

  std::atomic<bool> fed{false};
  std::thread driver([&] {
    for (std::size_t k = 0; k < scans.size(); ++k) {
      pipe.on_scan(scip::TimedScan{scans[k], static_cast<std::int64_t>(k) * 25'000'000,
                                   static_cast<std::uint64_t>(k) * 25, scans[k].timestamp_ms});
      std::this_thread::sleep_for(4ms);  // a scanner's pace, roughly: the map grows while we look
    }
    fed = true;
  });

  // Poll like a map viewer: PGM with If-None-Match, and the YAML and PNG of the same version.
  std::map<std::uint64_t, std::string> pgm_by_version;
  std::string etag;
  while (!fed) {
    auto req = make_request(bhttp::verb::get, "/api/v1/map.pgm");
    if (!etag.empty()) req.set(bhttp::field::if_none_match, etag);
    const Response pgm = fetch(loop, server.port(), req);
    if (pgm.result_int() == 200) {
      etag = std::string(pgm[bhttp::field::etag]);
      const std::uint64_t version = std::stoull(etag.substr(1));
      const auto image = decode_pgm(pgm.body());
      ASSERT_TRUE(image) << "version " << version;
      const Response png = get(loop, server.port(), "/api/v1/map.png");
      const Response yaml = get(loop, server.port(), "/api/v1/map.yaml");
      ASSERT_EQ(png.result_int(), 200);
      ASSERT_EQ(yaml.result_int(), 200);
      if (png[bhttp::field::etag] == etag && yaml[bhttp::field::etag] == etag) {
        const auto png_image = decode_png(png.body());
        ASSERT_TRUE(png_image);
        EXPECT_EQ(png_image->width, image->width);
        EXPECT_EQ(png_image->height, image->height);
        EXPECT_EQ(png_image->pixels, image->pixels);
        EXPECT_EQ(YAML::Load(yaml.body())["image"].as<std::string>(), "map.pgm");
      }
      pgm_by_version[version] = pgm.body();
    } else {
      ASSERT_TRUE(pgm.result_int() == 304 || pgm.result_int() == 503) << pgm.result_int();
    }
    std::this_thread::sleep_for(20ms);
  }
  driver.join();
  // Seen growing: more than one version while the scans came in.
  EXPECT_GE(pgm_by_version.size(), 2u);

  // Once the pipeline has processed everything, the served map is the last snapshot's, exactly.
  // The SLAM stage counts a scan before it publishes the snapshot that scan completes (under
  // TSan the count was seen complete with the snapshot one version behind): wait for both.
  const auto published = [&] {
    const auto snapshot = pipe.snapshot();
    return pipe.stats().slam.processed >= scans.size() && snapshot &&
           snapshot->version >= scans.size() / 40;
  };
  const auto deadline = std::chrono::steady_clock::now() + ::refmap::testing::scaled(60s);
  while (!published() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  const auto last = pipe.snapshot();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->version, scans.size() / 40);
  const Response pgm = get(loop, server.port(), "/api/v1/map.pgm");
  const Response yaml = get(loop, server.port(), "/api/v1/map.yaml");
  EXPECT_EQ(pgm[bhttp::field::etag], "\"" + std::to_string(last->version) + "\"");
  EXPECT_EQ(pgm.body(), slam::to_pgm(last->grid));
  EXPECT_EQ(yaml.body(), slam::to_map_yaml(last->grid, "map.pgm"));

  // The live client saw maps of growing versions, and poses for the scans.
  std::uint64_t live_version = 0, live_poses = 0;
  while (live_version < last->version || live_poses < scans.size()) {
    const auto frame = live.next();
    ASSERT_TRUE(frame) << "closed: " << live.close_reason().reason;
    if ((*frame)["type"] == "map") {
      EXPECT_GT((*frame)["version"].get<std::uint64_t>(), live_version);
      live_version = (*frame)["version"];
    } else if ((*frame)["type"] == "poses") {
      live_poses += (*frame)["poses"].size();
    }
  }
  EXPECT_EQ(live_version, last->version);
  EXPECT_EQ(live_poses, scans.size());
  const auto trajectory = nlohmann::json::parse(get(loop, server.port(), "/api/v1/trajectory").body());
  EXPECT_EQ(trajectory["poses"].size(), scans.size());
  EXPECT_EQ(server.counters().ws_frames_dropped.load(), 0u);
  live.close();
  server.stop();
  pipe.finish();
}

}  // namespace
}  // namespace refmap::daemon::http
