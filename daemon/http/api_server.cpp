#include "daemon/http/api_server.hpp"

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <future>
#include <map>
#include <optional>
#include <thread>
#include <unordered_map>
#include <vector>

#include "daemon/http/api_json.hpp"
#include "daemon/http/api_router.hpp"
#include "daemon/http/foxglove_hub.hpp"
#include "daemon/http/foxglove_publisher.hpp"
#include "daemon/http/live_queue.hpp"
#include "daemon/http/rate_limiter.hpp"

#include <spdlog/spdlog.h>

namespace refmap::daemon::http {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
namespace websocket = boost::beast::websocket;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

// How long a closing connection may take to let the peer read our last bytes (the error
// response before a close, the WebSocket close frame) before the socket is cut.
constexpr auto kCloseGrace = std::chrono::seconds(10);
constexpr auto kLingerTime = std::chrono::seconds(2);
constexpr std::size_t kLingerBytes = 1 << 20;
constexpr int kMaxRejecting = 64;  // connections being turned away with 503 at once
// A GET waiting for the 3D stage's next encoding of the map looks again this often.
constexpr auto kMap3dPoll = std::chrono::milliseconds(20);

std::chrono::nanoseconds period(double hz) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / hz));
}

std::chrono::milliseconds millis(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

}  // namespace

// A connection the server can close at stop().
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  explicit Connection(ApiServer::Impl& server);
  virtual ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  virtual void shutdown() = 0;

 protected:
  void enlist();  // after construction, when shared_from_this() works
  template <typename T>
  std::shared_ptr<T> self() {
    return std::static_pointer_cast<T>(shared_from_this());
  }
  ApiServer::Impl& server_;
};

class LiveSession;

// One connection's share of its client address (HTTP or WebSocket; moved on upgrade): the
// per-address count grows while it lives.
class AddressSlot {
 public:
  AddressSlot() = default;
  AddressSlot(std::map<net::ip::address, int>& table, const net::ip::address& address)
      : table_(&table), address_(address) {
    ++(*table_)[address_];
  }
  AddressSlot(AddressSlot&& other) noexcept : table_(other.table_), address_(other.address_) {
    other.table_ = nullptr;
  }
  AddressSlot& operator=(AddressSlot&&) = delete;
  AddressSlot(const AddressSlot&) = delete;
  ~AddressSlot() {
    if (table_ == nullptr) return;
    const auto it = table_->find(address_);
    if (--it->second == 0) table_->erase(it);
  }

 private:
  std::map<net::ip::address, int>* table_ = nullptr;
  net::ip::address address_;
};

struct ApiServer::Impl {
  Impl(HttpOptions o, ApiBackend& b, LiveFeed* f, const pipeline::TrajectoryLog* t)
      : options(std::move(o)),
        backend(b),
        feed(f),
        trajectory(t),
        router(options, backend, trajectory, counters),
        limiter(options.rate_limit_per_s, options.rate_limit_burst),
        foxglove_hub(options, counters, backend.map3d_enabled()),
        foxglove(options, router, trajectory, foxglove_hub) {}

  std::string start();
  void stop();
  void accept();
  void on_accept(beast::error_code ec, tcp::socket socket);
  void refuse_at_once(tcp::socket& socket);
  void schedule_tick();
  void tick();
  void shutdown_all();
  void greet(LiveSession& client);  // hello, current map and objects
  LiveQueue::Frame objects_frame();
  LiveQueue::Frame map3d_frame();  // the latest 3D snapshot's "map3d" frame, or nullptr

  HttpOptions options;
  ApiBackend& backend;
  LiveFeed* feed;
  const pipeline::TrajectoryLog* trajectory;
  HttpCounters counters;
  ApiRouter router;
  RateLimiter limiter;
  foxglove::FoxgloveHub foxglove_hub;  // the Foxglove WebSocket protocol (docs/foxglove.md)
  foxglove::FoxglovePublisher foxglove;

  // Server thread state.
  std::unordered_map<Connection*, std::weak_ptr<Connection>> connections;
  std::vector<LiveSession*> live_clients;
  std::map<net::ip::address, int> per_address;  // open connections by client address
  int rejecting = 0;
  bool stopping = false;
  std::size_t poses_sent = 0;  // trajectory entries already pushed as "poses"
  std::uint64_t objects_frame_version = 0;
  LiveQueue::Frame objects_frame_cache;
  std::shared_ptr<const pipeline::Map3dSnapshot> map3d_snapshot;  // of map3d_frame_cache
  LiveQueue::Frame map3d_frame_cache;

  std::atomic<std::uint16_t> bound_port{0};
  std::promise<void> finished;
  // Destroyed first (declared last): pending handlers, and the sessions they keep alive, go
  // while everything above still exists.
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  net::steady_timer ticker{ioc};
  net::steady_timer accept_pause{ioc};
  std::thread thread;
};

Connection::Connection(ApiServer::Impl& server) : server_(server) {
  server_.counters.connections_open.fetch_add(1, std::memory_order_relaxed);
}

Connection::~Connection() {
  server_.connections.erase(this);
  server_.counters.connections_open.fetch_sub(1, std::memory_order_relaxed);
}

void Connection::enlist() { server_.connections.emplace(this, weak_from_this()); }

// ---------------------------------------------------------------------------------------------
// WebSocket /api/v1/live

class LiveSession final : public Connection {
 public:
  LiveSession(ApiServer::Impl& server, beast::tcp_stream&& stream, AddressSlot&& slot)
      : Connection(server),
        slot_(std::move(slot)),
        ws_(std::move(stream)),
        queue_(static_cast<std::size_t>(server.options.live_queue_frames),
               static_cast<std::uint64_t>(server.options.live_drop_limit)),
        deadline_(ws_.get_executor()) {}

  ~LiveSession() override {
    if (!accepted_) return;
    std::erase(server_.live_clients, this);
    server_.counters.ws_clients.fetch_sub(1, std::memory_order_relaxed);
  }

  void start(Request request) {
    enlist();
    request_ = std::move(request);
    beast::get_lowest_layer(ws_).expires_never();  // the websocket keeps its own timeouts
    websocket::stream_base::timeout timeouts =
        websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.idle_timeout = millis(server_.options.idle_timeout_s);
    timeouts.keep_alive_pings = true;
    ws_.set_option(timeouts);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(bhttp::field::server, "refmapd"); }));
    ws_.read_message_max(4096);  // clients have nothing to say
    ws_.async_accept(request_, [self = self<LiveSession>()](beast::error_code ec) {
      self->on_accept(ec);
    });
  }

  void push(FrameKind kind, const LiveQueue::Frame& frame) {
    if (closing_ || !frame) return;
    switch (queue_.push(kind, frame)) {
      case LiveQueue::Push::kQueued:
        break;
      case LiveQueue::Push::kDropped:
        server_.counters.ws_frames_dropped.fetch_add(1, std::memory_order_relaxed);
        break;
      case LiveQueue::Push::kTooSlow:
        server_.counters.ws_frames_dropped.fetch_add(1, std::memory_order_relaxed);
        close_slow();
        break;
    }
    send_next();
  }

  // Per-client pacing of map and scan frames.
  const pipeline::MapSnapshot* map_sent = nullptr;
  std::uint64_t map_version_sent = 0;
  Clock::time_point map_time{};
  std::uint64_t scan_generation_sent = 0;
  Clock::time_point scan_time{};
  std::uint64_t objects_version_sent = 0;
  std::uint64_t map3d_version_sent = 0;
  std::size_t poses_from = 0;  // trajectory index this client's poses start at

  void shutdown() override {
    if (!accepted_ || close_started_) return cut();
    // What waits is dropped; the frame in flight finishes, then the close goes out.
    closing_ = true;
    queue_.clear_waiting();
    close_reason_ = websocket::close_reason(websocket::close_code::going_away, "server stopping");
    close_grace_ = std::chrono::seconds(1);
    arm_deadline(close_grace_);
    send_next();
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec || server_.stopping) return;
    accepted_ = true;
    server_.counters.ws_clients.fetch_add(1, std::memory_order_relaxed);
    server_.counters.ws_connects.fetch_add(1, std::memory_order_relaxed);
    server_.live_clients.push_back(this);
    ws_.text(true);
    server_.greet(*this);
    read();
  }

  void read() {
    ws_.async_read(inbox_, [self = self<LiveSession>()](beast::error_code ec, std::size_t) {
      if (ec) return self->cut();  // closed by the peer, timed out or cut
      self->inbox_.clear();
      self->read();
    });
  }

  void send_next() {
    if (const LiveQueue::Frame* frame = queue_.next()) {
      ws_.async_write(net::buffer(**frame),
                      [self = self<LiveSession>(), keep = *frame](beast::error_code ec, std::size_t) {
                        self->on_write(ec);
                      });
      return;
    }
    if (closing_ && !queue_.in_flight() && !close_started_) {
      begin_close(close_reason_, close_grace_);
    }
  }

  void on_write(beast::error_code ec) {
    if (ec) return cut();
    server_.counters.ws_frames_sent.fetch_add(1, std::memory_order_relaxed);
    if (const std::uint64_t missed = queue_.written(); missed > 0 && !closing_) {
      queue_.push(FrameKind::kControl, dropped_frame(missed));
    }
    send_next();
  }

  static LiveQueue::Frame dropped_frame(std::uint64_t n) {
    return std::make_shared<const std::string>(dump({{"type", "dropped"}, {"frames", n}}));
  }

  // Too slow: forget what waits, say how much was lost, then close with 1008.
  void close_slow() {
    const std::uint64_t n = queue_.drops_unreported();
    server_.counters.ws_slow_disconnects.fetch_add(1, std::memory_order_relaxed);
    queue_.clear_waiting();
    queue_.push(FrameKind::kControl, dropped_frame(n));
    closing_ = true;
    close_reason_ = websocket::close_reason(websocket::close_code::policy_error,
                                            "too slow: " + std::to_string(n) + " frames dropped");
    // A client that never reads never lets the last frames out: cut it after the grace time.
    arm_deadline(kCloseGrace);
  }

  void begin_close(const websocket::close_reason& reason, std::chrono::nanoseconds grace) {
    close_started_ = true;
    arm_deadline(grace);
    ws_.async_close(reason, [self = self<LiveSession>()](beast::error_code) { self->cut(); });
  }

  void arm_deadline(std::chrono::nanoseconds grace) {
    deadline_.expires_after(grace);
    deadline_.async_wait([self = self<LiveSession>()](beast::error_code ec) {
      if (!ec) self->cut();
    });
  }

  // Hard close: every pending operation completes with an error and the session goes.
  void cut() {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    deadline_.cancel();
  }

  AddressSlot slot_;
  websocket::stream<beast::tcp_stream> ws_;
  Request request_;
  LiveQueue queue_;
  beast::flat_buffer inbox_;
  net::steady_timer deadline_;
  websocket::close_reason close_reason_;
  std::chrono::nanoseconds close_grace_ = kCloseGrace;
  bool accepted_ = false, closing_ = false, close_started_ = false;
};

// ---------------------------------------------------------------------------------------------
// HTTP/1.1

class HttpSession final : public Connection {
 public:
  HttpSession(ApiServer::Impl& server, tcp::socket&& socket, const net::ip::address& remote, bool reject)
      : Connection(server),
        slot_(server.per_address, remote),
        stream_(std::move(socket)),
        wait_timer_(stream_.get_executor()),
        remote_(remote),
        reject_(reject) {
    if (reject_) ++server_.rejecting;
  }
  ~HttpSession() override {
    if (reject_) --server_.rejecting;
  }

  void start() {
    enlist();
    if (reject_) {
      // Said before the request is read: nothing the client sends changes the answer.
      server_.counters.count(Rejection::kTooManyConnections);
      Response res = error_response(503, "too_many_connections",
                                    "the server has " +
                                        std::to_string(server_.options.max_connections) +
                                        " connections open; try again later");
      res.set(bhttp::field::retry_after, "1");
      return respond(std::move(res), true);
    }
    read();
  }

  void shutdown() override { cut(); }

 private:
  // The first request's head must arrive within request_head_timeout_s of the connection's
  // start; a kept-alive connection may idle for idle_timeout_s, then its next head gets as long.
  void read() {
    parser_.emplace();
    parser_->header_limit(server_.options.max_header_bytes);
    parser_->body_limit(server_.options.max_body_bytes);
    if (!served_any_ || buffer_.size() > 0) return read_head();
    stream_.expires_after(millis(server_.options.idle_timeout_s));
    stream_.async_read_some(buffer_.prepare(kFirstRead),
                            [self = self<HttpSession>()](beast::error_code ec, std::size_t n) {
                              self->buffer_.commit(n);
                              if (ec == net::error::eof) return self->linger();  // the client is done
                              if (ec) return self->cut();
                              self->read_head();
                            });
  }

  void read_head() {
    stream_.expires_after(millis(server_.options.request_head_timeout_s));
    bhttp::async_read_header(stream_, buffer_, *parser_,
                             [self = self<HttpSession>()](beast::error_code ec, std::size_t) {
                               if (ec || self->parser_->is_done()) return self->on_read(ec);
                               self->stream_.expires_after(millis(self->server_.options.idle_timeout_s));
                               bhttp::async_read(self->stream_, self->buffer_, *self->parser_,
                                                 [self](beast::error_code body_ec, std::size_t) {
                                                   self->on_read(body_ec);
                                                 });
                             });
  }

  void on_read(beast::error_code ec) {
    if (ec == bhttp::error::end_of_stream) return linger();  // the client is done
    if (ec) {
      if (ec == beast::error::timeout && !parser_->is_header_done()) {
        server_.counters.count(Rejection::kHeadTimeout);
        return cut();  // said nothing, or too slowly: no time for manners
      }
      if (ec.category() != bhttp::make_error_code(bhttp::error::end_of_stream).category() &&
          ec != bhttp::error::partial_message) {
        return cut();  // reset, timeout, cut at stop
      }
      server_.counters.requests.fetch_add(1, std::memory_order_relaxed);
      if (ec == bhttp::error::header_limit) {
        server_.counters.count(Rejection::kHeaderTooLarge);
        return respond(error_response(431, "header_too_large",
                                      "the request header exceeds " +
                                          std::to_string(server_.options.max_header_bytes) +
                                          " bytes"),
                       true);
      }
      if (ec == bhttp::error::body_limit) {
        server_.counters.count(Rejection::kPayloadTooLarge);
        return respond(error_response(413, "payload_too_large",
                                      "the request body exceeds " +
                                          std::to_string(server_.options.max_body_bytes) +
                                          " bytes"),
                       true);
      }
      server_.counters.count(Rejection::kBadRequest);
      return respond(error_response(400, "bad_request", "malformed HTTP: " + ec.message()), true);
    }
    server_.counters.requests.fetch_add(1, std::memory_order_relaxed);
    Request request = parser_->release();
    const unsigned v = request.version();
    if (const auto d = server_.limiter.take(remote_); !d.allowed) {
      server_.counters.count(Rejection::kRateLimited);
      Response res = error_response(
          429, "rate_limited",
          "more than " + std::to_string(server_.options.rate_limit_per_s) +
              " requests per second from this address",
          v);
      res.set(bhttp::field::retry_after, std::to_string(d.retry_after_s));
      return respond(std::move(res), !request.keep_alive());
    }
    const std::string_view target = sv(request.target());
    if (websocket::is_upgrade(request) && foxglove::wants_foxglove(request)) {
      server_.counters.count_response(101);
      server_.foxglove_hub.accept(std::move(stream_), std::move(request));
      return;  // the stream is the Foxglove session's now
    }
    if (websocket::is_upgrade(request) && target.substr(0, target.find('?')) == kLivePath) {
      server_.counters.count_response(101);
      auto live = std::make_shared<LiveSession>(server_, std::move(stream_), std::move(slot_));
      live->start(std::move(request));
      return;  // the stream is the live session's now
    }
    // The map's 3D encodings are made on request, for the 3D stage's next publication.
    if (server_.router.map3d_pending(request) && server_.options.map3d_wait_s > 0.0) {
      waiting_ = std::move(request);
      wait_deadline_ = Clock::now() + millis(server_.options.map3d_wait_s);
      return wait_for_map3d();
    }
    Response res = server_.router.handle(request);
    const bool close = !request.keep_alive();
    respond(std::move(res), close);
  }

  // Until the newest 3D snapshot carries a fresh encoding, or the wait runs out: then the newest
  // encoding there is (its version in the ETag), or 503 with Retry-After when none was made yet.
  void wait_for_map3d() {
    wait_timer_.expires_after(kMap3dPoll);
    wait_timer_.async_wait([self = self<HttpSession>()](beast::error_code ec) {
      if (ec || self->server_.stopping) return self->cut();
      if (Clock::now() < self->wait_deadline_ && self->server_.router.map3d_pending(self->waiting_)) {
        return self->wait_for_map3d();
      }
      Response res = self->server_.router.handle(self->waiting_);
      self->respond(std::move(res), !self->waiting_.keep_alive());
    });
  }

  void respond(Response&& res, bool close) {
    served_any_ = true;
    server_.counters.count_response(res.result_int());
    res.keep_alive(!close);
    response_ = std::move(res);
    stream_.expires_after(kCloseGrace);
    bhttp::async_write(stream_, response_,
                       [self = self<HttpSession>(), close](beast::error_code ec, std::size_t) {
                         if (ec) return self->cut();
                         if (close || self->server_.stopping) return self->linger();
                         self->read();
                       });
  }

  // Half-close, then read and discard what the client still sends until it closes too, so
  // unread request bytes do not turn our close into a reset that loses the response.
  void linger() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream_.expires_after(kLingerTime);
    drain();
  }

  void drain() {
    stream_.async_read_some(net::buffer(scratch_),
                            [self = self<HttpSession>()](beast::error_code ec, std::size_t n) {
                              self->drained_ += n;
                              if (ec || self->drained_ > kLingerBytes) return self->cut();
                              self->drain();
                            });
  }

  void cut() {
    beast::error_code ignored;
    stream_.socket().close(ignored);
    wait_timer_.cancel();
  }

  static constexpr std::size_t kFirstRead = 1024;
  AddressSlot slot_;
  beast::tcp_stream stream_;
  net::steady_timer wait_timer_;
  Request waiting_;  // a GET waiting for the 3D map's encoding
  Clock::time_point wait_deadline_{};
  beast::flat_buffer buffer_;
  std::optional<bhttp::request_parser<bhttp::string_body>> parser_;
  Response response_;
  net::ip::address remote_;
  std::array<char, 4096> scratch_{};
  std::size_t drained_ = 0;
  bool reject_;
  bool served_any_ = false;
};

// ---------------------------------------------------------------------------------------------
// The server

std::string ApiServer::Impl::start() {
  if (std::string bad = options.validate(); !bad.empty()) return bad;
  beast::error_code ec;
  const auto address = net::ip::make_address(options.address, ec);
  if (ec) return "address " + options.address + ": " + ec.message();
  const tcp::endpoint endpoint(address, options.port);
  const std::string where = options.address + ":" + std::to_string(options.port);
  if (acceptor.open(endpoint.protocol(), ec); ec) return "open " + where + ": " + ec.message();
  acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (acceptor.bind(endpoint, ec); ec) return "bind " + where + ": " + ec.message();
  if (acceptor.listen(net::socket_base::max_listen_connections, ec); ec) {
    return "listen " + where + ": " + ec.message();
  }
  bound_port.store(acceptor.local_endpoint().port(), std::memory_order_release);
  poses_sent = trajectory ? trajectory->size() : 0;
  accept();
  schedule_tick();
  thread = std::thread([this] {
    // A handler that throws (a backend failing where no request can carry the error) loses
    // its own work only; the loop goes on.
    for (;;) {
      try {
        ioc.run();
        break;
      } catch (const std::exception& e) {
        counters.handler_exceptions.fetch_add(1, std::memory_order_relaxed);
        spdlog::error("http: a handler failed: {} (the server goes on)", e.what());
      } catch (...) {
        counters.handler_exceptions.fetch_add(1, std::memory_order_relaxed);
        spdlog::error("http: a handler failed with a non-standard exception (the server goes on)");
      }
    }
    finished.set_value();
  });
  return {};
}

void ApiServer::Impl::accept() {
  acceptor.async_accept(
      [this](beast::error_code ec, tcp::socket socket) { on_accept(ec, std::move(socket)); });
}

void ApiServer::Impl::on_accept(beast::error_code ec, tcp::socket socket) {
  if (stopping) return;
  if (!ec) {
    counters.connections_accepted.fetch_add(1, std::memory_order_relaxed);
    beast::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    const auto remote = socket.remote_endpoint(ignored).address();
    const auto mine = per_address.find(remote);
    const bool full = static_cast<std::int64_t>(connections.size()) - rejecting >=
                      options.max_connections;
    if (mine != per_address.end() && mine->second >= options.max_connections_per_address) {
      counters.count(Rejection::kTooManyFromAddress);
      refuse_at_once(socket);
    } else if (full && rejecting >= kMaxRejecting) {
      counters.count(Rejection::kTooManyConnections);
      socket.close(ignored);  // a flood: no time for manners
    } else {
      std::make_shared<HttpSession>(*this, std::move(socket), remote, full)->start();
    }
  } else if (ec != net::error::operation_aborted) {
    // Out of file descriptors, say: accepting again at once would spin; let connections end.
    accept_pause.expires_after(std::chrono::milliseconds(100));
    accept_pause.async_wait([this](beast::error_code wait_ec) {
      if (!wait_ec && !stopping) accept();
    });
    return;
  }
  accept();
}

// A best-effort 503 in one non-blocking write (it fits any socket buffer), then close: the
// client's address holds its share of connections, and this one gets no session at all.
void ApiServer::Impl::refuse_at_once(tcp::socket& socket) {
  static const std::string kAnswer = [] {
    const std::string body = error_body("too_many_from_address",
                                        "this address has its share of connections open; close one first");
    return "HTTP/1.1 503 Service Unavailable\r\nServer: refmapd\r\nContent-Type: application/json\r\n"
           "Retry-After: 1\r\nConnection: close\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  beast::error_code ignored;
  socket.non_blocking(true, ignored);
  socket.write_some(net::buffer(kAnswer), ignored);
  socket.shutdown(tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
}

void ApiServer::Impl::schedule_tick() {
  ticker.expires_after(period(options.feed_poll_hz));
  ticker.async_wait([this](beast::error_code ec) {
    if (ec || stopping) return;
    tick();
    schedule_tick();
  });
}

LiveQueue::Frame ApiServer::Impl::objects_frame() {
  const std::uint64_t version = backend.objects_version();
  if (!objects_frame_cache || objects_frame_version != version) {
    nlohmann::json j = backend.objects();
    if (!j.is_object()) j = {{"objects", std::move(j)}};
    j["type"] = "objects";
    if (!j.contains("version")) j["version"] = version;
    objects_frame_cache = std::make_shared<const std::string>(dump(j));
    objects_frame_version = version;
  }
  return objects_frame_cache;
}

LiveQueue::Frame ApiServer::Impl::map3d_frame() {
  auto snapshot = backend.map3d();
  if (!snapshot) return nullptr;
  if (snapshot != map3d_snapshot) {
    nlohmann::json j = map3d_frame_json(*snapshot, /*with_objects=*/true);
    j["objects_changed"] = !map3d_snapshot || !same_objects3d(map3d_snapshot->objects, snapshot->objects);
    map3d_frame_cache = std::make_shared<const std::string>(dump(j));
    map3d_snapshot = std::move(snapshot);
  }
  return map3d_frame_cache;
}

void ApiServer::Impl::greet(LiveSession& client) {
  // Before the hello can reach the client (a write may go out at once): every pose added after
  // the client has read its hello is pushed to it.
  client.poses_from = trajectory ? trajectory->size() : 0;
  const nlohmann::json hello = {{"type", "hello"},
                                {"api", 1},
                                {"map_rate_hz", options.live_map_rate_hz},
                                {"scan_rate_hz", options.live_scan_rate_hz},
                                {"queue_frames", options.live_queue_frames},
                                {"drop_limit", options.live_drop_limit}};
  client.push(FrameKind::kControl, std::make_shared<const std::string>(dump(hello)));
  const auto now = Clock::now();
  if (MapEncodings* map = router.map(); map != nullptr && !map->empty()) {
    client.push(FrameKind::kMap, map->live_frame());
    client.map_sent = &map->snapshot();
    client.map_version_sent = map->snapshot().version;
    client.map_time = now;
  }
  try {
    if (const std::uint64_t v = backend.objects_version(); v > 0) {
      client.push(FrameKind::kObjects, objects_frame());
      client.objects_version_sent = v;
    }
    if (const auto frame = map3d_frame()) {
      client.push(FrameKind::kMap3d, frame);
      client.map3d_version_sent = map3d_snapshot->version;
    }
  } catch (const std::exception&) {
    // Objects and the 3D map come with the next change.
  }
}

void ApiServer::Impl::tick() {
  const auto now = Clock::now();
  if (feed != nullptr) {
    feed->drain([this, now](const LiveScanFrame& frame) {
      router.scan().set(frame);
      foxglove.on_scan(frame, now);
    });
  }
  foxglove.tick(now);

  // Poses [from, to) as one frame: a replay at speed adds many per tick, and one frame per
  // pose would fill a fast client's queue as surely as a slow one's.
  auto poses_frame = [this](std::size_t from, std::size_t to) -> LiveQueue::Frame {
    if (from >= to) return nullptr;
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t i = from; i < to; ++i) list.push_back(pose_json(trajectory->at(i)));
    return std::make_shared<const std::string>(
        dump({{"type", "poses"}, {"poses", std::move(list)}}));
  };
  const std::size_t pose_end = trajectory ? trajectory->size() : 0;
  const std::size_t pose_begin = poses_sent;
  poses_sent = pose_end;
  if (live_clients.empty()) return;
  // Their map3d frames carry the map's counts, made on request.
  if (backend.map3d_enabled()) backend.request_map3d(pipeline::kMap3dOccupied);
  const LiveQueue::Frame poses = poses_frame(pose_begin, pose_end);

  MapEncodings* map = nullptr;
  LiveQueue::Frame objects, map3d;
  try {
    map = router.map();
    if (const std::uint64_t v = backend.objects_version(); v > 0) objects = objects_frame();
    map3d = map3d_frame();
  } catch (const std::exception&) {
    // A backend that throws loses this tick's map and objects, not the server.
  }
  LatestScan& scan = router.scan();
  const auto map_period = period(options.live_map_rate_hz);
  const auto scan_period = period(options.live_scan_rate_hz);
  // Copy: a push may close a client, which leaves the list when its handlers finish.
  const std::vector<LiveSession*> clients = live_clients;
  for (LiveSession* c : clients) {
    if (map != nullptr && !map->empty() &&
        (c->map_sent != &map->snapshot() || c->map_version_sent != map->snapshot().version) &&
        now - c->map_time >= map_period) {
      c->push(FrameKind::kMap, map->live_frame());
      c->map_sent = &map->snapshot();
      c->map_version_sent = map->snapshot().version;
      c->map_time = now;
    }
    if (objects && c->objects_version_sent != objects_frame_version) {
      c->push(FrameKind::kObjects, objects);
      c->objects_version_sent = objects_frame_version;
    }
    if (map3d && c->map3d_version_sent != map3d_snapshot->version) {  // one per 3D snapshot
      c->push(FrameKind::kMap3d, map3d);
      c->map3d_version_sent = map3d_snapshot->version;
    }
    if (c->poses_from <= pose_begin) {
      if (poses) c->push(FrameKind::kEvent, poses);
    } else if (const auto own = poses_frame(c->poses_from, pose_end)) {  // joined since last tick
      c->push(FrameKind::kEvent, own);
    }
    c->poses_from = std::max(c->poses_from, pose_end);
    if (!scan.empty() && c->scan_generation_sent != scan.generation() &&
        now - c->scan_time >= scan_period) {
      c->push(FrameKind::kEvent, scan.live_frame());
      c->scan_generation_sent = scan.generation();
      c->scan_time = now;
    }
  }
}

void ApiServer::Impl::shutdown_all() {
  stopping = true;
  beast::error_code ignored;
  acceptor.close(ignored);
  ticker.cancel();
  accept_pause.cancel();
  std::vector<std::shared_ptr<Connection>> open;
  for (auto& [ptr, weak] : connections) {
    if (auto c = weak.lock()) open.push_back(std::move(c));
  }
  for (auto& c : open) c->shutdown();
  foxglove_hub.shutdown_all();
}

void ApiServer::Impl::stop() {
  if (!thread.joinable()) return;
  net::post(ioc, [this] { shutdown_all(); });
  // Normally every connection is gone within the WebSocket close grace; past it, abandon
  // whatever is still pending (its handlers are destroyed with the io_context).
  if (finished.get_future().wait_for(std::chrono::seconds(3)) != std::future_status::ready) {
    ioc.stop();
  }
  thread.join();
}

ApiServer::ApiServer(HttpOptions options, ApiBackend& backend, LiveFeed* feed,
                     const pipeline::TrajectoryLog* trajectory)
    : impl_(std::make_unique<Impl>(std::move(options), backend, feed, trajectory)) {}

ApiServer::~ApiServer() { stop(); }

std::string ApiServer::start() {
  if (impl_->thread.joinable() || impl_->stopping) return "the server was started before";
  return impl_->start();
}

std::uint16_t ApiServer::port() const { return impl_->bound_port.load(std::memory_order_acquire); }
void ApiServer::stop() { impl_->stop(); }
void ApiServer::record_to(foxglove::MessageSink* sink) { impl_->foxglove.set_recorder(sink); }

void ApiServer::finish_recording() {
  if (!impl_->thread.joinable()) {
    impl_->foxglove.set_recorder(nullptr);
    return;
  }
  std::promise<void> done;
  net::post(impl_->ioc, [this, &done] {
    Impl& s = *impl_;
    // What the feed still holds, then the final state, then no more.
    if (s.feed != nullptr) {
      s.feed->drain([&s](const LiveScanFrame& frame) {
        s.router.scan().set(frame);
        s.foxglove.on_scan(frame, Clock::now());
      });
    }
    s.foxglove.flush();
    s.foxglove.set_recorder(nullptr);
    done.set_value();
  });
  done.get_future().wait();
}
const HttpCounters& ApiServer::counters() const { return impl_->counters; }
const HttpOptions& ApiServer::options() const { return impl_->options; }

}  // namespace refmap::daemon::http
