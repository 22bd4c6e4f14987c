// HTTP/1.1 connections of the live map server: requests to the router, upgrades to the
// WebSocket sessions, and the manners of closing (docs/api.md).
#include <array>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <optional>

#include "daemon/http/api_json.hpp"
#include "daemon/http/live_session.hpp"
#include "daemon/http/server_core.hpp"

namespace refmap::daemon::http {

namespace bhttp = boost::beast::http;
namespace websocket = boost::beast::websocket;

namespace {

constexpr auto kLingerTime = std::chrono::seconds(2);
constexpr std::size_t kLingerBytes = 1 << 20;
// A GET waiting for the 3D stage's next encoding of the map looks again this often.
constexpr auto kMap3dPoll = std::chrono::milliseconds(20);

class HttpSession final : public Connection {
 public:
  HttpSession(ApiServer::Impl& server, tcp::socket&& socket, const net::ip::address& remote,
              bool reject)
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
      Response res =
          error_response(503, "too_many_connections",
                         "the server has " + std::to_string(server_.options.max_connections) +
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
                              if (ec == net::error::eof)
                                return self->linger();  // the client is done
                              if (ec) return self->cut();
                              self->read_head();
                            });
  }

  void read_head() {
    stream_.expires_after(millis(server_.options.request_head_timeout_s));
    bhttp::async_read_header(
        stream_, buffer_, *parser_,
        [self = self<HttpSession>()](beast::error_code ec, std::size_t) {
          if (ec || self->parser_->is_done()) return self->on_read(ec);
          self->stream_.expires_after(millis(self->server_.options.idle_timeout_s));
          bhttp::async_read(
              self->stream_, self->buffer_, *self->parser_,
              [self](beast::error_code body_ec, std::size_t) { self->on_read(body_ec); });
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
        return respond(
            error_response(431, "header_too_large",
                           "the request header exceeds " +
                               std::to_string(server_.options.max_header_bytes) + " bytes"),
            true);
      }
      if (ec == bhttp::error::body_limit) {
        server_.counters.count(Rejection::kPayloadTooLarge);
        return respond(
            error_response(413, "payload_too_large",
                           "the request body exceeds " +
                               std::to_string(server_.options.max_body_bytes) + " bytes"),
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
      Response res =
          error_response(429, "rate_limited",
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
      const std::size_t q = target.find('?');
      LiveRequest wants;
      if (std::string bad =
              parse_live_query(q == std::string_view::npos ? "" : target.substr(q + 1), wants);
          !bad.empty()) {
        server_.counters.count(Rejection::kBadRequest);
        return respond(error_response(400, "bad_query", bad, v), true);  // the upgrade is off
      }
      server_.counters.count_response(101);
      auto live =
          std::make_shared<LiveSession>(server_, std::move(stream_), std::move(slot_), wants);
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
      if (Clock::now() < self->wait_deadline_ &&
          self->server_.router.map3d_pending(self->waiting_)) {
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

}  // namespace

void start_http_session(ApiServer::Impl& server, tcp::socket&& socket,
                        const net::ip::address& remote, bool reject) {
  std::make_shared<HttpSession>(server, std::move(socket), remote, reject)->start();
}

}  // namespace refmap::daemon::http
