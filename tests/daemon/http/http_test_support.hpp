// What the map server tests share: a backend with known data, a client that talks real HTTP
// and WebSocket over loopback (Beast, with deadlines so a broken server fails a test instead of
// hanging it), and decoders for PGM and PNG written independently of the server.
#pragma once

#include <gtest/gtest.h>
#include <png.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdint>
#include <future>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/api_backend.hpp"
#include "daemon/http/api_server.hpp"
#include "daemon/http/completion_future.hpp"
#include "daemon/live_feed.hpp"
#include "pipeline/trajectory_log.hpp"
#include "pipeline/pipeline2d.hpp"
#include "slam/occupancy_export.hpp"

namespace refmap::daemon::http::testing {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
namespace websocket = boost::beast::websocket;
using tcp = net::ip::tcp;
using namespace std::chrono_literals;

inline constexpr auto kDeadline = 30s;  // generous: CI machines are loaded

// A 5 x 3 grid: row 0 (lowest y) free, row 1 free-occupied-free-unknown-free, row 2 unknown.
inline slam::OccupancyGrid known_grid() {
  using O = slam::Occupancy;
  slam::OccupancyGrid g;
  g.width = 5;
  g.height = 3;
  g.resolution = 0.05f;
  g.origin = {-1.0f, 2.0f};
  g.cells = {O::kFree,    O::kFree,     O::kFree,    O::kFree,    O::kFree,  //
             O::kFree,    O::kOccupied, O::kFree,    O::kUnknown, O::kFree,  //
             O::kUnknown, O::kUnknown,  O::kUnknown, O::kUnknown, O::kUnknown};
  return g;
}
// The same grid as image rows, top (highest y) first: 254 free, 0 occupied, 205 unknown.
inline std::vector<std::uint8_t> known_pixels() {
  return {205, 205, 205, 205, 205,  //
          254, 0,   254, 205, 254,  //
          254, 254, 254, 254, 254};
}

inline std::shared_ptr<const pipeline::MapSnapshot> snapshot_of(slam::OccupancyGrid grid,
                                                                std::uint64_t version) {
  auto s = std::make_shared<pipeline::MapSnapshot>();
  s->version = version;
  s->scans = version * 40;
  s->pose = {1.0, 2.0, 0.5};
  s->grid = std::move(grid);
  return s;
}

class TestBackend : public ApiBackend {
 public:
  nlohmann::json status() const override { return {{"mode", "test"}, {"scans", 42}}; }
  std::shared_ptr<const pipeline::MapSnapshot> map() const override { return map_.load(); }
  nlohmann::json objects() const override {
    const std::uint64_t v = objects_version_.load();
    return {{"version", v}, {"objects", nlohmann::json::array({{{"id", v}}})}};
  }
  std::uint64_t objects_version() const override { return objects_version_.load(); }
  std::string metrics() const override {
    return "# TYPE refmap_scans_total counter\nrefmap_scans_total 42\n";
  }
  CommandReply command(std::string_view name, const nlohmann::json& body) override {
    std::lock_guard lock(mutex_);
    commands_.emplace_back(std::string(name), body);
    if (name == "reset" && body.contains("refuse")) return {409, {{"error", "refused"}}};
    return {202, {{"accepted", std::string(name)}}};
  }

  void publish(std::shared_ptr<const pipeline::MapSnapshot> s) { map_.store(std::move(s)); }
  void bump_objects() { objects_version_.fetch_add(1); }
  std::vector<std::pair<std::string, nlohmann::json>> commands() const {
    std::lock_guard lock(mutex_);
    return commands_;
  }

 private:
  std::atomic<std::shared_ptr<const pipeline::MapSnapshot>> map_;
  std::atomic<std::uint64_t> objects_version_{0};
  mutable std::mutex mutex_;
  std::vector<std::pair<std::string, nlohmann::json>> commands_;
};

// The client side's io_context, on a thread of its own; operations are awaited as futures of
// plain values (use_completion, daemon/http/completion_future.hpp): an error is thrown as a
// system_error on the awaiting thread, not handed over as an exception_ptr.
class ClientLoop {
 public:
  ClientLoop() : work_(net::make_work_guard(ioc_)), thread_([this] { ioc_.run(); }) {}
  ~ClientLoop() {
    work_.reset();
    ioc_.stop();
    thread_.join();
  }
  net::io_context& ioc() { return ioc_; }

 private:
  net::io_context ioc_;
  net::executor_work_guard<net::io_context::executor_type> work_;
  std::thread thread_;
};

template <typename T>
auto await(std::future<T> f) {
  if (f.wait_for(kDeadline + 5s) != std::future_status::ready) throw std::runtime_error("deadline");
  return value_or_throw(f.get());
}

inline std::unique_ptr<beast::tcp_stream> connect(ClientLoop& loop, std::uint16_t port) {
  auto s = std::make_unique<beast::tcp_stream>(loop.ioc());
  s->expires_after(kDeadline);
  await(s->async_connect(tcp::endpoint(net::ip::address_v4::loopback(), port), use_completion));
  return s;
}

using Response = bhttp::response<bhttp::string_body>;

inline bhttp::request<bhttp::string_body> make_request(bhttp::verb method, std::string target,
                                                       std::string body = {}) {
  bhttp::request<bhttp::string_body> req{method, target, 11};
  req.set(bhttp::field::host, "127.0.0.1");
  req.body() = std::move(body);
  if (method == bhttp::verb::post || !req.body().empty()) req.prepare_payload();
  return req;
}

inline Response roundtrip(beast::tcp_stream& s, const bhttp::request<bhttp::string_body>& req) {
  s.expires_after(kDeadline);
  await(bhttp::async_write(s, req, use_completion));
  beast::flat_buffer buffer;
  Response res;
  bhttp::response_parser<bhttp::string_body> parser;
  parser.body_limit(64 << 20);
  if (req.method() == bhttp::verb::head) parser.skip(true);
  await(bhttp::async_read(s, buffer, parser, use_completion));
  return parser.release();
}

// One request on a fresh connection.
inline Response fetch(ClientLoop& loop, std::uint16_t port,
                      const bhttp::request<bhttp::string_body>& req) {
  auto s = connect(loop, port);
  return roundtrip(*s, req);
}
inline Response get(ClientLoop& loop, std::uint16_t port, std::string target) {
  return fetch(loop, port, make_request(bhttp::verb::get, std::move(target)));
}

// Raw bytes out, everything the server answers until it closes (or the deadline).
inline std::string raw_exchange(ClientLoop& loop, std::uint16_t port, const std::string& bytes,
                                bool half_close = false) {
  auto s = connect(loop, port);
  await(net::async_write(*s, net::buffer(bytes), use_completion));
  if (half_close) s->socket().shutdown(tcp::socket::shutdown_send);
  std::string answer;
  std::array<char, 4096> chunk{};
  for (;;) {
    s->expires_after(kDeadline);
    auto f = s->async_read_some(net::buffer(chunk), use_completion);
    try {
      answer.append(chunk.data(), await(std::move(f)));
    } catch (const std::exception&) {
      break;  // EOF (or reset after the answer)
    }
  }
  return answer;
}

// WebSocket client of /api/v1/live.
class LiveClient {
 public:
  LiveClient(ClientLoop& loop, std::uint16_t port, int receive_buffer = 0,
             const std::string& target = "/api/v1/live")
      : ws_(loop.ioc()) {
    auto& sock = beast::get_lowest_layer(ws_).socket();
    sock.open(tcp::v4());
    if (receive_buffer > 0) sock.set_option(net::socket_base::receive_buffer_size(receive_buffer));
    await(beast::get_lowest_layer(ws_).async_connect(
        tcp::endpoint(net::ip::address_v4::loopback(), port), use_completion));
    websocket::stream_base::timeout t{};
    t.handshake_timeout = kDeadline;
    t.idle_timeout = kDeadline;
    t.keep_alive_pings = false;
    ws_.set_option(t);
    ws_.read_message_max(64 << 20);
    await(ws_.async_handshake("127.0.0.1", target, use_completion));
  }

  // The next text frame as JSON; nullopt when the server closed (close_reason() says why).
  std::optional<nlohmann::json> next() {
    beast::flat_buffer buffer;
    try {
      await(ws_.async_read(buffer, use_completion));
    } catch (const std::exception&) {
      return std::nullopt;
    }
    return nlohmann::json::parse(beast::buffers_to_string(buffer.data()));
  }
  // The next text frame as it came; nullopt when the server closed.
  std::optional<std::string> next_raw() {
    beast::flat_buffer buffer;
    try {
      await(ws_.async_read(buffer, use_completion));
    } catch (const std::exception&) {
      return std::nullopt;
    }
    return beast::buffers_to_string(buffer.data());
  }
  // Frames until one of `type` arrives (returned), or nullopt at close.
  std::optional<nlohmann::json> next_of(const std::string& type) {
    while (auto f = next()) {
      if ((*f)["type"] == type) return f;
    }
    return std::nullopt;
  }
  websocket::close_reason close_reason() const { return ws_.reason(); }
  void close() {
    try {
      await(ws_.async_close(websocket::close_code::normal, use_completion));
    } catch (const std::exception&) {
    }
  }

 private:
  websocket::stream<beast::tcp_stream> ws_;
};

// --- independent decoders -------------------------------------------------------------------

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // rows top first
};

inline std::optional<Image> decode_pgm(const std::string& pgm) {
  std::istringstream in(pgm);
  std::string magic;
  int w = 0, h = 0, maxval = 0;
  in >> magic >> w >> h >> maxval;
  if (magic != "P5" || maxval != 255 || w <= 0 || h <= 0) return std::nullopt;
  in.get();  // the single whitespace before the raster
  Image img{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w * h))};
  in.read(reinterpret_cast<char*>(img.pixels.data()), static_cast<std::streamsize>(w * h));
  if (in.gcount() != w * h) return std::nullopt;
  return img;
}

inline std::optional<Image> decode_png(const std::string& bytes) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size())) return std::nullopt;
  image.format = PNG_FORMAT_GRAY;
  Image img{static_cast<int>(image.width), static_cast<int>(image.height), {}};
  img.pixels.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, img.pixels.data(), 0, nullptr)) return std::nullopt;
  return img;
}

// --- a server on loopback ---------------------------------------------------------------------

// A real ApiServer on a free loopback port over `Backend`, a live feed and a trajectory log,
// with the client loop to talk to it. Declared so that the server goes first.
template <typename Backend = TestBackend>
class ServerTest : public ::testing::Test {
 protected:
  void start(HttpOptions options = {}) {
    options.port = 0;
    server_ = std::make_unique<ApiServer>(options, backend_, &feed_, &trajectory_);
    ASSERT_EQ(server_->start(), "");
    port_ = server_->port();
    ASSERT_NE(port_, 0);
  }
  Backend backend_;
  LiveFeed feed_{16};
  pipeline::TrajectoryLog trajectory_;
  ClientLoop loop_;
  std::unique_ptr<ApiServer> server_;
  std::uint16_t port_ = 0;
};

}  // namespace refmap::daemon::http::testing
