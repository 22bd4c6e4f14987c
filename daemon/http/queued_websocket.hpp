// The sending half that every WebSocket session of the server shares (/api/v1/live and the
// Foxglove protocol): a LiveQueue per client (a slow client loses events, then is closed), one
// write in flight at a time, and the close handshake bounded by a deadline. Server thread only.
//
// `Session` derives from QueuedWebSocket<Session> (CRTP) and provides:
//   std::shared_ptr<Session> shared_session();           // keeps it alive in handlers
//   LiveQueue::Frame dropped_notice(std::uint64_t n);    // when the client caught up again
//   LiveQueue::Frame too_slow_notice(std::uint64_t n);   // the last frame before the 1008 close
//   void on_sending(FrameKind kind);                     // the frame of `kind` goes out now
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdint>
#include <string>

#include "daemon/http/http_counters.hpp"
#include "daemon/http/http_options.hpp"
#include "daemon/http/live_queue.hpp"

namespace refmap::daemon::http {

namespace net = boost::asio;
namespace beast = boost::beast;

template <class Session>
class QueuedWebSocket {
 public:
  // Queues `frame` (nothing once closing) and sends what is next.
  void push(FrameKind kind, LiveQueue::Frame frame) {
    if (closing_ || !frame) return;
    switch (queue_.push(kind, std::move(frame))) {
      case LiveQueue::Push::kQueued:
        break;
      case LiveQueue::Push::kDropped:
        counters_.ws_frames_dropped.fetch_add(1, std::memory_order_relaxed);
        break;
      case LiveQueue::Push::kTooSlow:
        counters_.ws_frames_dropped.fetch_add(1, std::memory_order_relaxed);
        close_slow();
        break;
    }
    send_next();
  }

  // At stop(): what waits is dropped, the frame in flight finishes, then 1001 goes out.
  void close_for_stop() {
    if (!accepted_ || close_started_) return cut();
    closing_ = true;
    queue_.clear_waiting();
    close_reason_ =
        beast::websocket::close_reason(beast::websocket::close_code::going_away, "server stopping");
    close_grace_ = std::chrono::seconds(1);
    arm_deadline(close_grace_);
    send_next();
  }

 protected:
  using Stream = beast::websocket::stream<beast::tcp_stream>;

  QueuedWebSocket(beast::tcp_stream&& stream, const HttpOptions& options, HttpCounters& counters)
      : ws_(std::move(stream)),
        queue_(static_cast<std::size_t>(options.live_queue_frames),
               static_cast<std::uint64_t>(options.live_drop_limit)),
        counters_(counters),
        deadline_(ws_.get_executor()) {}

  // Hard close: every pending operation completes with an error and the session goes.
  void cut() {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    deadline_.cancel();
  }

  Stream ws_;
  LiveQueue queue_;
  bool accepted_ = false;  // the handshake completed

 private:
  static constexpr auto kCloseGrace = std::chrono::seconds(10);

  Session& session() { return static_cast<Session&>(*this); }

  void send_next() {
    if (const LiveQueue::Frame* frame = queue_.next()) {
      session().on_sending(queue_.front_kind());
      ws_.async_write(net::buffer(**frame),
                      [self = session().shared_session(), keep = *frame](
                          beast::error_code ec, std::size_t) { self->on_written(ec); });
      return;
    }
    if (closing_ && !queue_.in_flight() && !close_started_) begin_close();
  }

  void on_written(beast::error_code ec) {
    if (ec) return cut();
    counters_.ws_frames_sent.fetch_add(1, std::memory_order_relaxed);
    if (const std::uint64_t missed = queue_.written(); missed > 0 && !closing_) {
      queue_.push(FrameKind::kControl, session().dropped_notice(missed));
    }
    send_next();
  }

  // Too slow: forget what waits, say how much was lost, then close with 1008.
  void close_slow() {
    const std::uint64_t n = queue_.drops_unreported();
    counters_.ws_slow_disconnects.fetch_add(1, std::memory_order_relaxed);
    queue_.clear_waiting();
    queue_.push(FrameKind::kControl, session().too_slow_notice(n));
    closing_ = true;
    close_reason_ =
        beast::websocket::close_reason(beast::websocket::close_code::policy_error,
                                       "too slow: " + std::to_string(n) + " frames dropped");
    close_grace_ = kCloseGrace;
    // A client that never reads never lets the last frames out: cut it after the grace time.
    arm_deadline(kCloseGrace);
  }

  void begin_close() {
    close_started_ = true;
    arm_deadline(close_grace_);
    ws_.async_close(close_reason_,
                    [self = session().shared_session()](beast::error_code) { self->cut(); });
  }

  void arm_deadline(std::chrono::nanoseconds grace) {
    deadline_.expires_after(grace);
    deadline_.async_wait([self = session().shared_session()](beast::error_code ec) {
      if (!ec) self->cut();
    });
  }

  HttpCounters& counters_;
  net::steady_timer deadline_;
  beast::websocket::close_reason close_reason_;
  std::chrono::nanoseconds close_grace_ = kCloseGrace;
  bool closing_ = false, close_started_ = false;
};

}  // namespace refmap::daemon::http
