#include "daemon/http/api_server.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "http_test_support.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;

class ApiServerTest : public ServerTest<> {
 protected:

  Response get(const std::string& target) { return testing::get(loop_, port_, target); }
  Response post(const std::string& target, std::string body = {}, std::string token = {}) {
    auto req = make_request(bhttp::verb::post, target, std::move(body));
    if (!token.empty()) req.set(bhttp::field::authorization, "Bearer " + token);
    return fetch(loop_, port_, req);
  }
  static nlohmann::json json(const Response& res) { return nlohmann::json::parse(res.body()); }
  static void expect_error(const Response& res, unsigned status, const std::string& code) {
    EXPECT_EQ(res.result_int(), status);
    EXPECT_EQ(res[bhttp::field::content_type], "application/json");
    const auto j = json(res);
    EXPECT_EQ(j.at("error"), code);
    EXPECT_FALSE(j.at("reason").get<std::string>().empty());
  }

};

TEST_F(ApiServerTest, StatusObjectsAndMetricsAreServed) {
  start();
  const Response status = get("/api/v1/status");
  ASSERT_EQ(status.result_int(), 200);
  EXPECT_EQ(status[bhttp::field::content_type], "application/json");
  // The backend's document, plus the version and build of this binary as CMake configured it.
  EXPECT_EQ(json(status), (nlohmann::json{{"mode", "test"},
                                          {"scans", 42},
                                          {"version", REFMAP_PROJECT_VERSION},
                                          {"build",
                                           {{"commit", REFMAP_GIT_COMMIT},
                                            {"build_type", REFMAP_BUILD_TYPE},
                                            {"compiler", REFMAP_COMPILER}}}}));

  backend_.bump_objects();
  const auto objects = json(get("/api/v1/objects"));
  EXPECT_EQ(objects["version"], 1);
  EXPECT_EQ(objects["objects"].size(), 1u);

  const Response metrics = get("/metrics");
  ASSERT_EQ(metrics.result_int(), 200);
  EXPECT_EQ(metrics[bhttp::field::content_type], "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_NE(metrics.body().find("refmap_scans_total 42\n"), std::string::npos);
  // The three requests before this one were answered 200.
  EXPECT_NE(metrics.body().find("refmap_http_requests_total{code=\"2xx\"} 2\n"), std::string::npos)
      << metrics.body();
  EXPECT_NE(metrics.body().find("# TYPE refmap_http_requests_total counter"), std::string::npos);
  EXPECT_NE(metrics.body().find("# TYPE refmap_build_info gauge\n"), std::string::npos);
  EXPECT_NE(
      metrics.body().find("\nrefmap_build_info{version=\"" REFMAP_PROJECT_VERSION
                          "\",commit=\"" REFMAP_GIT_COMMIT "\",build_type=\"" REFMAP_BUILD_TYPE
                          "\",compiler=\"" REFMAP_COMPILER "\"} 1\n"),
      std::string::npos)
      << metrics.body();
}

TEST_F(ApiServerTest, MapIsUnavailableBeforeTheFirstSnapshot) {
  start();
  for (const char* path : {"/api/v1/map.pgm", "/api/v1/map.yaml", "/api/v1/map.png"}) {
    const Response res = get(path);
    expect_error(res, 503, "no_map");
    EXPECT_EQ(json(res)["reason"], "no map yet");
  }
  expect_error(get("/api/v1/scan"), 503, "no_scan");
}

TEST_F(ApiServerTest, PgmYamlAndPngDescribeTheSameMap) {
  start();
  backend_.publish(snapshot_of(known_grid(), 7));
  const Response pgm = get("/api/v1/map.pgm");
  const Response yaml = get("/api/v1/map.yaml");
  const Response png = get("/api/v1/map.png");
  ASSERT_EQ(pgm.result_int(), 200);
  ASSERT_EQ(yaml.result_int(), 200);
  ASSERT_EQ(png.result_int(), 200);
  EXPECT_EQ(pgm[bhttp::field::content_type], "image/x-portable-graymap");
  EXPECT_EQ(png[bhttp::field::content_type], "image/png");
  for (const auto* res : {&pgm, &yaml, &png}) EXPECT_EQ((*res)[bhttp::field::etag], "\"7\"");

  const auto pgm_image = decode_pgm(pgm.body());
  ASSERT_TRUE(pgm_image);
  EXPECT_EQ(pgm_image->width, 5);
  EXPECT_EQ(pgm_image->height, 3);
  EXPECT_EQ(pgm_image->pixels, known_pixels());

  const auto png_image = decode_png(png.body());
  ASSERT_TRUE(png_image);
  EXPECT_EQ(png_image->width, 5);
  EXPECT_EQ(png_image->height, 3);
  EXPECT_EQ(png_image->pixels, known_pixels());

  const YAML::Node y = YAML::Load(yaml.body());
  EXPECT_EQ(y["image"].as<std::string>(), "map.pgm");
  EXPECT_FLOAT_EQ(y["resolution"].as<float>(), 0.05f);
  EXPECT_FLOAT_EQ(y["origin"][0].as<float>(), -1.0f);
  EXPECT_FLOAT_EQ(y["origin"][1].as<float>(), 2.0f);
  EXPECT_EQ(y["negate"].as<int>(), 0);
}

TEST_F(ApiServerTest, EtagLetsPollersSkipUnchangedMaps) {
  start();
  backend_.publish(snapshot_of(known_grid(), 3));
  auto req = make_request(bhttp::verb::get, "/api/v1/map.png");
  req.set(bhttp::field::if_none_match, "\"3\"");
  Response res = fetch(loop_, port_, req);
  EXPECT_EQ(res.result_int(), 304);
  EXPECT_TRUE(res.body().empty());
  EXPECT_EQ(res[bhttp::field::etag], "\"3\"");
  req.set(bhttp::field::if_none_match, "\"1\", W/\"3\"");
  EXPECT_EQ(fetch(loop_, port_, req).result_int(), 304);
  // A new snapshot: the old tag no longer matches.
  backend_.publish(snapshot_of(known_grid(), 4));
  req.set(bhttp::field::if_none_match, "\"3\"");
  res = fetch(loop_, port_, req);
  EXPECT_EQ(res.result_int(), 200);
  EXPECT_EQ(res[bhttp::field::etag], "\"4\"");
}

TEST_F(ApiServerTest, TrajectoryCanBePolledIncrementally) {
  start();
  for (std::uint64_t i = 0; i < 5; ++i) {
    pipeline::TrajectoryEntry e;
    e.sequence = 10 + i;
    e.host_time_ns = static_cast<std::int64_t>(i) * 500'000'000;
    e.pose = {0.1 * static_cast<double>(i), -0.2, 0.25};
    e.accepted = i != 2;
    trajectory_.append(e);
  }
  const auto all = json(get("/api/v1/trajectory"));
  ASSERT_EQ(all["poses"].size(), 5u);
  EXPECT_EQ(all["next"], 5);
  EXPECT_EQ(all["poses"][3]["sequence"], 13);
  EXPECT_DOUBLE_EQ(all["poses"][3]["time"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(all["poses"][3]["x"].get<double>(), 0.1 * 3);
  EXPECT_DOUBLE_EQ(all["poses"][3]["y"].get<double>(), -0.2);
  EXPECT_DOUBLE_EQ(all["poses"][3]["yaw"].get<double>(), 0.25);
  EXPECT_EQ(all["poses"][2]["accepted"], false);
  const auto tail = json(get("/api/v1/trajectory?since=3"));
  ASSERT_EQ(tail["poses"].size(), 2u);
  EXPECT_EQ(tail["poses"][0]["sequence"], 13);
  EXPECT_EQ(json(get("/api/v1/trajectory?since=99"))["poses"].size(), 0u);
  expect_error(get("/api/v1/trajectory?since=-1"), 400, "bad_query");
  expect_error(get("/api/v1/trajectory?since=abc"), 400, "bad_query");

  // TUM: "t tx ty tz qx qy qz qw" a line; the quaternion of a rotation by yaw about z.
  const Response tum = get("/api/v1/trajectory?format=tum&since=3");
  ASSERT_EQ(tum.result_int(), 200);
  EXPECT_EQ(tum[bhttp::field::content_type], "text/plain; charset=utf-8");
  std::istringstream lines(tum.body());
  for (std::uint64_t i = 3; i < 5; ++i) {
    double t = 0, tx = 0, ty = 0, tz = 1, qx = 1, qy = 1, qz = 0, qw = 0;
    ASSERT_TRUE(lines >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw) << tum.body();
    EXPECT_DOUBLE_EQ(t, 0.5 * static_cast<double>(i));
    EXPECT_NEAR(tx, 0.1 * static_cast<double>(i), 1e-6);
    EXPECT_NEAR(ty, -0.2, 1e-6);
    EXPECT_EQ(tz, 0.0);
    EXPECT_EQ(qx, 0.0);
    EXPECT_EQ(qy, 0.0);
    EXPECT_NEAR(qz, std::sin(0.125), 1e-9);
    EXPECT_NEAR(qw, std::cos(0.125), 1e-9);
  }
  std::string rest;
  EXPECT_FALSE(lines >> rest) << "two poses since index 3, then nothing: " << rest;
  EXPECT_EQ(get("/api/v1/trajectory?format=tum&since=99").body(), "");
  expect_error(get("/api/v1/trajectory?format=csv"), 400, "bad_query");
  expect_error(get("/api/v1/trajectory?format="), 400, "bad_query");
}

TEST_F(ApiServerTest, ScanIsTheLatestMaskedScanWithLabels) {
  start();
  LiveScanFrame frame;
  frame.scan.sequence = 77;
  frame.scan.host_time_ns = 2'500'000'000;
  frame.scan.angle_min_rad = -1.0f;
  frame.scan.angle_increment_rad = 0.5f;
  frame.scan.beam_count = 5;
  frame.scan.point_count = 2;
  frame.scan.points[0] = {1.0f, 0.5f, 3000.0f, 0, 0, pipeline::EchoLabel::kValid};
  frame.scan.points[1] = {2.0f, -0.25f, 8000.0f, 1, 0, pipeline::EchoLabel::kSurface};
  frame.scan.held_back_count = 1;
  frame.scan.held_back[0] = {4.0f, -0.5f, 1200.0f, 1, 1, pipeline::EchoLabel::kAffected};
  frame.scan.object_count = 1;
  frame.scan.objects[0].first = {2.0f, -1.0f};
  frame.scan.objects[0].last = {2.0f, 1.0f};
  frame.pose = {3.0, 4.0, 0.5};
  frame.accepted = true;
  slam::ScanResult result;
  result.pose = frame.pose;
  result.accepted = true;
  feed_.on_scan(frame.scan, result);
  // The server drains the feed on its own timer.
  Response res = get("/api/v1/scan");
  for (int i = 0; i < 2000 && res.result_int() == 503; ++i) {
    std::this_thread::sleep_for(10ms);
    res = get("/api/v1/scan");
  }
  ASSERT_EQ(res.result_int(), 200);
  const auto j = json(res);
  EXPECT_EQ(j["sequence"], 77);
  EXPECT_DOUBLE_EQ(j["time"].get<double>(), 2.5);
  EXPECT_EQ(j["pose"], (nlohmann::json{{"x", 3.0}, {"y", 4.0}, {"yaw", 0.5}}));
  EXPECT_EQ(j["accepted"], true);
  EXPECT_EQ(j["beam_count"], 5);
  EXPECT_DOUBLE_EQ(j["angle_min"].get<double>(), -1.0);
  EXPECT_DOUBLE_EQ(j["angle_increment"].get<double>(), 0.5);
  EXPECT_EQ(j["points"], nlohmann::json::parse(R"([[1.0,0.5,3000.0,"valid"],
      [2.0,-0.25,8000.0,"surface"],[4.0,-0.5,1200.0,"affected"]])"));
  EXPECT_EQ(j["objects"], nlohmann::json::parse(R"([{"a":[2.0,-1.0],"b":[2.0,1.0]}])"));
}

TEST_F(ApiServerTest, CommandsNeedTheTokenAndAJsonBody) {
  HttpOptions options;
  options.token = "s3cret";
  start(options);
  Response res = post("/api/v1/save");
  expect_error(res, 401, "unauthorized");
  EXPECT_EQ(res[bhttp::field::www_authenticate], "Bearer realm=\"refmap\"");
  res = post("/api/v1/save", "", "wrong");
  expect_error(res, 401, "invalid_token");
  EXPECT_NE(res[bhttp::field::www_authenticate].find("Bearer"), std::string::npos);
  res = post("/api/v1/save", "", "s3cre");  // a prefix is not the token
  EXPECT_EQ(res.result_int(), 401);
  EXPECT_TRUE(backend_.commands().empty());

  res = post("/api/v1/save", "", "s3cret");
  EXPECT_EQ(res.result_int(), 202);
  EXPECT_EQ(json(res)["accepted"], "save");
  res = post("/api/v1/postfilter", R"({"region": [1, 2]})", "s3cret");
  EXPECT_EQ(res.result_int(), 202);
  res = post("/api/v1/reset", R"({"refuse": true})", "s3cret");
  EXPECT_EQ(res.result_int(), 409);  // the backend's own refusal is passed on
  expect_error(post("/api/v1/reset", "{not json", "s3cret"), 400, "bad_json");
  expect_error(post("/api/v1/reset", "[1, 2]", "s3cret"), 400, "bad_json");

  const auto commands = backend_.commands();
  ASSERT_EQ(commands.size(), 3u);
  EXPECT_EQ(commands[0].first, "save");
  EXPECT_EQ(commands[0].second, nlohmann::json::object());
  EXPECT_EQ(commands[1].first, "postfilter");
  EXPECT_EQ(commands[1].second["region"], nlohmann::json::array({1, 2}));
  EXPECT_EQ(commands[2].first, "reset");
  // GETs never need the token.
  EXPECT_EQ(get("/api/v1/status").result_int(), 200);
  EXPECT_EQ(server_->counters().get(Rejection::kUnauthorized), 3u);
}

TEST_F(ApiServerTest, UnknownPathsAndWrongMethodsAreRefused) {
  start();
  expect_error(get("/api/v1/nothing"), 404, "not_found");
  expect_error(get("/index.html"), 404, "not_found");  // "/" is the live page (docs/page.md)
  expect_error(get("/api/v2/status"), 404, "not_found");
  Response res = post("/api/v1/status");
  expect_error(res, 405, "method_not_allowed");
  EXPECT_EQ(res[bhttp::field::allow], "GET, HEAD, OPTIONS");
  res = get("/api/v1/save");
  expect_error(res, 405, "method_not_allowed");
  EXPECT_EQ(res[bhttp::field::allow], "POST, OPTIONS");
  res = fetch(loop_, port_, make_request(bhttp::verb::delete_, "/api/v1/map.png"));
  EXPECT_EQ(res.result_int(), 405);
  // The live endpoint without the upgrade.
  expect_error(get("/api/v1/live"), 426, "upgrade_required");
  EXPECT_EQ(server_->counters().get(Rejection::kNotFound), 3u);
  EXPECT_EQ(server_->counters().get(Rejection::kMethodNotAllowed), 3u);
}

TEST_F(ApiServerTest, OversizedBodiesAndHeadersAreRefused) {
  HttpOptions options;
  options.max_body_bytes = 1000;
  options.max_header_bytes = 1024;
  start(options);
  // A body over the limit, sent whole: the answer still arrives (no reset).
  Response res = post("/api/v1/save", std::string(5000, ' '));
  expect_error(res, 413, "payload_too_large");
  EXPECT_FALSE(res.keep_alive());
  EXPECT_EQ(post("/api/v1/save", "{}").result_int(), 202);  // at most the limit is fine

  auto req = make_request(bhttp::verb::get, "/api/v1/status");
  req.set("X-Padding", std::string(2000, 'x'));
  res = fetch(loop_, port_, req);
  expect_error(res, 431, "header_too_large");
  EXPECT_EQ(server_->counters().get(Rejection::kPayloadTooLarge), 1u);
  EXPECT_EQ(server_->counters().get(Rejection::kHeaderTooLarge), 1u);
}

TEST_F(ApiServerTest, RateLimitAnswers429WithRetryAfter) {
  HttpOptions options;
  options.rate_limit_per_s = 0.5;  // so slow that no token comes back during the test
  options.rate_limit_burst = 5;
  start(options);
  auto s = connect(loop_, port_);
  const auto req = make_request(bhttp::verb::get, "/api/v1/status");
  for (int i = 0; i < 5; ++i) EXPECT_EQ(roundtrip(*s, req).result_int(), 200) << i;
  const Response res = roundtrip(*s, req);
  expect_error(res, 429, "rate_limited");
  EXPECT_GE(std::stoi(std::string(res[bhttp::field::retry_after])), 1);
  EXPECT_TRUE(res.keep_alive());  // the connection stays usable
  EXPECT_EQ(roundtrip(*s, req).result_int(), 429);
  EXPECT_EQ(server_->counters().get(Rejection::kRateLimited), 2u);
}

TEST_F(ApiServerTest, ConnectionsBeyondTheLimitGet503) {
  HttpOptions options;
  options.max_connections = 3;
  start(options);
  const auto req = make_request(bhttp::verb::get, "/api/v1/status");
  std::vector<std::unique_ptr<beast::tcp_stream>> held;
  for (int i = 0; i < 3; ++i) {
    held.push_back(connect(loop_, port_));
    EXPECT_EQ(roundtrip(*held.back(), req).result_int(), 200);  // accepted and serving
  }
  const Response res = fetch(loop_, port_, req);
  expect_error(res, 503, "too_many_connections");
  EXPECT_EQ(res[bhttp::field::retry_after], "1");
  held.clear();  // closing frees the slots
  Response again = fetch(loop_, port_, req);
  for (int i = 0; i < 500 && again.result_int() == 503; ++i) {
    std::this_thread::sleep_for(10ms);
    again = fetch(loop_, port_, req);
  }
  EXPECT_EQ(again.result_int(), 200);
  EXPECT_GE(server_->counters().get(Rejection::kTooManyConnections), 1u);
}

TEST_F(ApiServerTest, MalformedHttpGets400AndTheServerCarriesOn) {
  start();
  const std::string answer = raw_exchange(loop_, port_, "\x16\x03\x01 garbage \r\n\r\n");
  EXPECT_TRUE(answer.starts_with("HTTP/1.1 400")) << answer;
  EXPECT_NE(answer.find("\"error\":\"bad_request\""), std::string::npos);
  // Binary noise, a request line with no version, a truncated request, nothing at all.
  std::string noise;
  for (int i = 0; i < 4096; ++i) noise += static_cast<char>((i * 131 + 7) % 256);
  EXPECT_TRUE(raw_exchange(loop_, port_, noise).starts_with("HTTP/1.1 400"));
  EXPECT_TRUE(raw_exchange(loop_, port_, "GET /api/v1/status\r\n\r\n").starts_with("HTTP/1.1 400"));
  EXPECT_TRUE(raw_exchange(loop_, port_, "GET /api/v1/sta", true).starts_with("HTTP/1.1 400"));
  EXPECT_EQ(raw_exchange(loop_, port_, "", true), "");
  EXPECT_EQ(get("/api/v1/status").result_int(), 200);
}

TEST_F(ApiServerTest, HalfClosedClientStillGetsItsAnswer) {
  start();
  const std::string answer = raw_exchange(
      loop_, port_, "GET /api/v1/status HTTP/1.1\r\nHost: x\r\n\r\n", /*half_close=*/true);
  EXPECT_TRUE(answer.starts_with("HTTP/1.1 200")) << answer;
  EXPECT_NE(answer.find("\"mode\":\"test\""), std::string::npos);
  // Two pipelined requests on one connection, then half-closed: both answered, in order.
  const std::string two = raw_exchange(loop_, port_,
                                       "GET /api/v1/status HTTP/1.1\r\nHost: x\r\n\r\n"
                                       "GET /api/v1/nope HTTP/1.1\r\nHost: x\r\n\r\n",
                                       true);
  const auto first = two.find("HTTP/1.1 200"), second = two.find("HTTP/1.1 404");
  EXPECT_NE(first, std::string::npos);
  EXPECT_NE(second, std::string::npos);
  EXPECT_LT(first, second);
}

TEST_F(ApiServerTest, StartReportsBadOptionsAndBusyPorts) {
  HttpOptions bad;
  bad.live_queue_frames = 0;
  ApiServer a(bad, backend_, nullptr, nullptr);
  EXPECT_NE(a.start().find("live_queue_frames"), std::string::npos);
  start();
  HttpOptions same;
  same.port = port_;
  ApiServer b(same, backend_, nullptr, nullptr);
  EXPECT_NE(b.start(), "");
}

TEST_F(ApiServerTest, StopIsCleanWithClientsConnected) {
  start();
  backend_.publish(snapshot_of(known_grid(), 1));
  auto idle = connect(loop_, port_);     // connected, said nothing
  auto partial = connect(loop_, port_);  // half a request
  await(net::async_write(*partial, net::buffer(std::string("GET /api/v1/st")), use_completion));
  LiveClient live(loop_, port_);
  ASSERT_EQ((*live.next())["type"], "hello");
  server_->stop();
  // The live client learns the server went away.
  while (live.next()) {
  }
  EXPECT_EQ(live.close_reason().code, websocket::close_code::going_away);
  server_->stop();  // idempotent
  EXPECT_EQ(server_->counters().connections_open.load(), 0);
}

}  // namespace
}  // namespace refmap::daemon::http
