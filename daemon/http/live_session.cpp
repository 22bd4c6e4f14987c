#include "daemon/http/live_session.hpp"

#include "daemon/http/api_json.hpp"

namespace refmap::daemon::http {

namespace bhttp = boost::beast::http;
namespace websocket = boost::beast::websocket;

std::string parse_live_query(std::string_view query, LiveRequest& out) {
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t eq = pair.find('=');
    const std::string_view key = pair.substr(0, eq);
    const std::string_view value = eq == std::string_view::npos ? "" : pair.substr(eq + 1);
    if (key == "map" && (value == "full" || value == "tiles")) {
      out.map_tiles = value == "tiles";
    } else if (key == "status" && (value == "0" || value == "1")) {
      out.status = value == "1";
    } else if (key == "map" || key == "status") {
      return std::string(key) + " must be " + (key == "map" ? "full or tiles" : "0 or 1");
    } else if (!pair.empty()) {
      return "unknown parameter " + std::string(key) + " (map, status)";
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

LiveSession::LiveSession(ApiServer::Impl& server, beast::tcp_stream&& stream, AddressSlot&& slot,
                         LiveRequest asked)
    : Connection(server),
      wants(asked),
      slot_(std::move(slot)),
      ws_(std::move(stream)),
      queue_(static_cast<std::size_t>(server.options.live_queue_frames),
             static_cast<std::uint64_t>(server.options.live_drop_limit)),
      deadline_(ws_.get_executor()) {}

LiveSession::~LiveSession() {
  if (!accepted_) return;
  std::erase(server_.live_clients, this);
  server_.counters.ws_clients.fetch_sub(1, std::memory_order_relaxed);
}

void LiveSession::start(Request request) {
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
  ws_.async_accept(request_,
                   [self = self<LiveSession>()](beast::error_code ec) { self->on_accept(ec); });
}

void LiveSession::push(FrameKind kind, const LiveQueue::Frame& frame) {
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

void LiveSession::shutdown() {
  if (!accepted_ || close_started_) return cut();
  // What waits is dropped; the frame in flight finishes, then the close goes out.
  closing_ = true;
  queue_.clear_waiting();
  close_reason_ = websocket::close_reason(websocket::close_code::going_away, "server stopping");
  close_grace_ = std::chrono::seconds(1);
  arm_deadline(close_grace_);
  send_next();
}

void LiveSession::on_accept(beast::error_code ec) {
  if (ec || server_.stopping) return;
  accepted_ = true;
  server_.counters.ws_clients.fetch_add(1, std::memory_order_relaxed);
  server_.counters.ws_connects.fetch_add(1, std::memory_order_relaxed);
  server_.live_clients.push_back(this);
  ws_.text(true);
  server_.greet(*this);
  read();
}

void LiveSession::read() {
  ws_.async_read(inbox_, [self = self<LiveSession>()](beast::error_code ec, std::size_t) {
    if (ec) return self->cut();  // closed by the peer, timed out or cut
    self->inbox_.clear();
    self->read();
  });
}

void LiveSession::send_next() {
  if (const LiveQueue::Frame* frame = queue_.next()) {
    if (queue_.front_kind() == FrameKind::kMap) map_received_ = map_queued_;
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

void LiveSession::on_write(beast::error_code ec) {
  if (ec) return cut();
  server_.counters.ws_frames_sent.fetch_add(1, std::memory_order_relaxed);
  if (const std::uint64_t missed = queue_.written(); missed > 0 && !closing_) {
    queue_.push(FrameKind::kControl, dropped_frame(missed));
  }
  send_next();
}

LiveQueue::Frame LiveSession::dropped_frame(std::uint64_t n) {
  return std::make_shared<const std::string>(dump({{"type", "dropped"}, {"frames", n}}));
}

// Too slow: forget what waits, say how much was lost, then close with 1008.
void LiveSession::close_slow() {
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

void LiveSession::begin_close(const websocket::close_reason& reason,
                              std::chrono::nanoseconds grace) {
  close_started_ = true;
  arm_deadline(grace);
  ws_.async_close(reason, [self = self<LiveSession>()](beast::error_code) { self->cut(); });
}

void LiveSession::arm_deadline(std::chrono::nanoseconds grace) {
  deadline_.expires_after(grace);
  deadline_.async_wait([self = self<LiveSession>()](beast::error_code ec) {
    if (!ec) self->cut();
  });
}

// Hard close: every pending operation completes with an error and the session goes.
void LiveSession::cut() {
  beast::error_code ignored;
  beast::get_lowest_layer(ws_).socket().close(ignored);
  deadline_.cancel();
}

}  // namespace refmap::daemon::http
