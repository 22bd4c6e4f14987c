// Issue 16 (and issue 17's HTTP parts): the server on a robot's network. Browsers' Origin rules
// and CORS, HEAD and OPTIONS, the per-address connection cap and the request-head deadline, all
// over real loopback sockets. 127.0.0.1 and 127.0.0.2 are different client addresses on Linux's
// loopback, so one test process can be both the attacker and the other client.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <vector>

#include "daemon/http/api_server.hpp"
#include "http_test_support.hpp"
#include "tests/support/timeout_scale.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;
using Clock = std::chrono::steady_clock;

const net::ip::address kAttacker = net::ip::make_address("127.0.0.1");
const net::ip::address kOther = net::ip::make_address("127.0.0.2");

class HardeningTest : public ServerTest<> {
 protected:
  // A connection from `from` (any port).
  std::unique_ptr<beast::tcp_stream> connect_from(const net::ip::address& from) {
    auto s = std::make_unique<beast::tcp_stream>(loop_.ioc());
    s->socket().open(tcp::v4());
    s->socket().bind(tcp::endpoint(from, 0));
    s->expires_after(kDeadline);
    await(s->async_connect(tcp::endpoint(kAttacker, port_), use_completion));
    return s;
  }
  Response send(bhttp::request<bhttp::string_body> req) { return fetch(loop_, port_, req); }
  static bhttp::request<bhttp::string_body> with_origin(bhttp::request<bhttp::string_body> req,
                                                        const std::string& origin) {
    req.set(bhttp::field::origin, origin);
    return req;
  }
  // True when the server closed `s` (EOF or reset) before `limit`; false if it stayed open.
  static bool closed_by_server(beast::tcp_stream& s, std::chrono::milliseconds limit,
                               std::string* got = nullptr) {
    std::array<char, 512> chunk{};
    for (;;) {
      s.expires_after(limit);
      try {
        const std::size_t n = await(s.async_read_some(net::buffer(chunk), use_completion));
        if (got) got->append(chunk.data(), n);
      } catch (const boost::system::system_error& e) {
        return e.code() != beast::error::timeout;
      }
    }
  }

};

TEST_F(HardeningTest, CrossOriginPostIsRefusedOnLoopbackWithoutToken) {
  start();  // loopback, no token: a browser page must still not reset the map
  Response res =
      send(with_origin(make_request(bhttp::verb::post, "/api/v1/reset"), "http://evil.example"));
  EXPECT_EQ(res.result_int(), 403);
  EXPECT_EQ(nlohmann::json::parse(res.body())["error"], "origin_not_allowed");
  res =
      send(with_origin(make_request(bhttp::verb::post, "/api/v1/save"), "null"));  // sandboxed page
  EXPECT_EQ(res.result_int(), 403);
  EXPECT_TRUE(backend_.commands().empty());
  EXPECT_EQ(server_->counters().get(Rejection::kForbiddenOrigin), 2u);
  // Without an Origin (curl, refmap-pull) the command goes through.
  EXPECT_EQ(send(make_request(bhttp::verb::post, "/api/v1/reset")).result_int(), 202);
  // A cross-origin GET is answered (the browser keeps it from the page: no CORS header).
  res = send(with_origin(make_request(bhttp::verb::get, "/api/v1/status"), "http://evil.example"));
  EXPECT_EQ(res.result_int(), 200);
  EXPECT_EQ(res.count(bhttp::field::access_control_allow_origin), 0u);
  EXPECT_EQ(res[bhttp::field::vary], "Origin");
}

TEST_F(HardeningTest, AllowedOriginsGetCorsHeadersAndMayPostWithTheToken) {
  HttpOptions options;
  options.token = "s3cret";
  options.allowed_origins = {"http://dashboard.local:3000"};
  start(options);
  auto post =
      with_origin(make_request(bhttp::verb::post, "/api/v1/save"), "http://dashboard.local:3000");
  Response res = send(post);
  EXPECT_EQ(res.result_int(), 401);  // the origin is allowed, the token is still needed
  EXPECT_EQ(res[bhttp::field::access_control_allow_origin], "http://dashboard.local:3000");
  post.set(bhttp::field::authorization, "Bearer s3cret");
  res = send(post);
  EXPECT_EQ(res.result_int(), 202);
  res = send(
      with_origin(make_request(bhttp::verb::get, "/api/v1/status"), "http://dashboard.local:3000"));
  EXPECT_EQ(res.result_int(), 200);
  EXPECT_EQ(res[bhttp::field::access_control_allow_origin], "http://dashboard.local:3000");
  EXPECT_NE(std::string(res[bhttp::field::access_control_expose_headers]).find("ETag"),
            std::string::npos);
  // Another port of the same host is another origin.
  res = send(
      with_origin(make_request(bhttp::verb::post, "/api/v1/save"), "http://dashboard.local:3001"));
  EXPECT_EQ(res.result_int(), 403);
}

TEST_F(HardeningTest, OptionsAnswersPreflightsForAllowedOriginsOnly) {
  HttpOptions options;
  options.allowed_origins = {"https://ops.example"};
  start(options);
  auto pre =
      with_origin(make_request(bhttp::verb::options, "/api/v1/reset"), "https://ops.example");
  pre.set(bhttp::field::access_control_request_method, "POST");
  pre.set(bhttp::field::access_control_request_headers, "authorization");
  Response res = send(pre);
  EXPECT_EQ(res.result_int(), 204);
  EXPECT_EQ(res[bhttp::field::allow], "POST, OPTIONS");
  EXPECT_EQ(res[bhttp::field::access_control_allow_origin], "https://ops.example");
  EXPECT_EQ(res[bhttp::field::access_control_allow_methods], "POST, OPTIONS");
  EXPECT_NE(std::string(res[bhttp::field::access_control_allow_headers]).find("Authorization"),
            std::string::npos);
  res = send(
      with_origin(make_request(bhttp::verb::options, "/api/v1/reset"), "https://evil.example"));
  EXPECT_EQ(res.result_int(), 403);
  res = send(make_request(bhttp::verb::options, "/api/v1/map.png"));  // no Origin: what is allowed
  EXPECT_EQ(res.result_int(), 204);
  EXPECT_EQ(res[bhttp::field::allow], "GET, HEAD, OPTIONS");
  EXPECT_EQ(send(make_request(bhttp::verb::options, "/api/v1/nothing")).result_int(), 404);
  EXPECT_TRUE(backend_.commands().empty());
}

TEST_F(HardeningTest, HeadOfEveryGetHasItsHeadersAndNoBody) {
  start();
  backend_.publish(snapshot_of(known_grid(), 3));
  for (const char* target :
       {"/api/v1/status", "/api/v1/map.pgm", "/api/v1/map.yaml", "/api/v1/map.png",
        "/api/v1/trajectory", "/api/v1/objects", "/api/v1/scan", "/metrics", "/api/v1/live",
        "/api/v1/map3d.bt", "/api/v1/cloud.pcd"}) {
    const Response got = send(make_request(bhttp::verb::get, target));
    // Raw bytes: nothing may follow the header block of a HEAD response.
    const std::string raw = raw_exchange(
        loop_, port_,
        std::string("HEAD ") + target + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    const std::size_t end = raw.find("\r\n\r\n");
    ASSERT_NE(end, std::string::npos) << target;
    EXPECT_EQ(raw.size(), end + 4) << target << ": a body after the header";
    EXPECT_TRUE(raw.starts_with("HTTP/1.1 " + std::to_string(got.result_int()))) << target << raw;
    if (got.result_int() == 200) {
      EXPECT_NE(raw.find("Content-Length: " + std::to_string(got.body().size()) + "\r\n"),
                std::string::npos)
          << target << raw;
    }
  }
  // A command is not a GET: HEAD is not allowed there.
  EXPECT_EQ(send(make_request(bhttp::verb::head, "/api/v1/reset")).result_int(), 405);
}

TEST_F(HardeningTest, ASilentConnectionIsClosedAfterTheHeadDeadline) {
  HttpOptions options;
  options.request_head_timeout_s = 0.3;
  start(options);
  auto silent = connect_from(kAttacker);
  EXPECT_TRUE(closed_by_server(*silent, 20s));
  // One that trickles a byte every 100 ms never completes its head in time either.
  auto trickle = connect_from(kAttacker);
  const std::string head = "GET /api/v1/status HTTP/1.1\r\nHost: x\r\n\r\n";
  bool cut = false;
  for (char ch : head) {
    try {
      await(net::async_write(*trickle, net::buffer(&ch, 1), use_completion));
    } catch (const std::exception&) {
      cut = true;
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  std::string answer;
  if (!cut) cut = closed_by_server(*trickle, 20s, &answer);
  EXPECT_TRUE(cut);
  EXPECT_EQ(answer.find("HTTP/1.1 200"), std::string::npos) << answer;
  EXPECT_GE(server_->counters().get(Rejection::kHeadTimeout), 2u);
  // A prompt client is served.
  EXPECT_EQ(get(loop_, port_, "/api/v1/status").result_int(), 200);
}

// Issue 16's acceptance: 200 half-open connections from one address; the other client gets
// every request answered, the attacker's connections beyond its share are closed at once.
TEST_F(HardeningTest, TwoHundredHalfOpenConnectionsFromOneAddressDenyNobodyElse) {
  // The defaults: 64 connections, 16 per address, 5 s for a request head. The head deadline is
  // scaled for slow builds: under a sanitizer, opening the 200 connections can take longer than
  // 5 s, and the first ones' deadline would then free share slots before the attack is in place.
  const HttpOptions defaults;
  HttpOptions options;
  options.request_head_timeout_s *= ::refmap::testing::timeout_scale();
  start(options);
  constexpr int kAttack = 200;
  std::vector<std::unique_ptr<beast::tcp_stream>> attack;
  for (int i = 0; i < kAttack; ++i) {
    attack.push_back(connect_from(kAttacker));
    // Half a request, never finished: the classic slow-headers hold.
    await(net::async_write(*attack.back(), net::buffer(std::string("GET /api/v1/st")),
                           use_completion));
  }
  // Wait (bounded) until the server has turned away every connection beyond the share.
  const std::uint64_t expected_refused = kAttack - defaults.max_connections_per_address;
  const auto refusals_due = Clock::now() + ::refmap::testing::scaled(5s);
  while (Clock::now() < refusals_due &&
         server_->counters().get(Rejection::kTooManyFromAddress) < expected_refused) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(server_->counters().get(Rejection::kTooManyFromAddress), expected_refused);

  // The other client: 100 requests (within the default rate-limit burst), each on a fresh
  // connection, while the attack holds.
  std::vector<double> ms;
  const auto req = make_request(bhttp::verb::get, "/api/v1/status");
  for (int i = 0; i < 100; ++i) {
    const auto t0 = Clock::now();
    auto s = connect_from(kOther);
    const Response res = roundtrip(*s, req);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    ASSERT_EQ(res.result_int(), 200) << "request " << i;
  }
  std::sort(ms.begin(), ms.end());
  const double p50 = ms[ms.size() / 2], p99 = ms[ms.size() * 99 / 100 - 1], worst = ms.back();
  RecordProperty("other_client_p50_ms", std::to_string(p50));
  RecordProperty("other_client_p99_ms", std::to_string(p99));
  std::printf(
      "other client during the attack: p50 %.2f ms, p99 %.2f ms, max %.2f ms over %zu requests\n",
      p50, p99, worst, ms.size());

  // Of the attacker's connections, the ones beyond its share were closed by the server.
  int closed = 0;
  for (auto& s : attack) {
    if (closed_by_server(*s, ::refmap::testing::scaled(1s))) ++closed;
    if (closed >= static_cast<int>(expected_refused)) break;
  }
  EXPECT_GE(closed, static_cast<int>(expected_refused));
  attack.clear();
}

TEST_F(HardeningTest, WebSocketClientsCountTowardsTheirAddressShare) {
  HttpOptions options;
  options.max_connections_per_address = 2;
  start(options);
  LiveClient a(loop_, port_), b(loop_, port_);  // both from 127.0.0.1
  ASSERT_EQ((*a.next())["type"], "hello");
  ASSERT_EQ((*b.next())["type"], "hello");
  auto third = connect_from(kAttacker);
  std::string answer;
  EXPECT_TRUE(closed_by_server(*third, 20s, &answer));
  EXPECT_TRUE(answer.empty() || answer.starts_with("HTTP/1.1 503")) << answer;
  // Another address is served meanwhile.
  auto other = connect_from(kOther);
  EXPECT_EQ(roundtrip(*other, make_request(bhttp::verb::get, "/api/v1/status")).result_int(), 200);
}

}  // namespace
}  // namespace refmap::daemon::http
