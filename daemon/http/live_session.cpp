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
      QueuedWebSocket(std::move(stream), server.options, server.counters),
      wants(asked),
      slot_(std::move(slot)) {}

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

void LiveSession::on_sending(FrameKind kind) {
  if (kind == FrameKind::kMap) map_received_ = map_queued_;
}

LiveQueue::Frame LiveSession::dropped_notice(std::uint64_t n) {
  return std::make_shared<const std::string>(dump({{"type", "dropped"}, {"frames", n}}));
}

}  // namespace refmap::daemon::http
