// One client of the WebSocket /api/v1/live (docs/api.md): its queue of frames (LiveQueue), its
// pacing, and the close handshakes. Server thread only.
#pragma once

#include <boost/beast/websocket.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/http/server_core.hpp"

namespace refmap::daemon::http {

// What a client asked for in the upgrade's query (docs/api.md): `map=full` (default) or
// `map=tiles`; `status=1` for a "status" frame a second (`status=0`, the default: none).
struct LiveRequest {
  bool map_tiles = false;
  bool status = false;
};
// Empty when `query` is understood, else why not (answered 400 before the upgrade).
std::string parse_live_query(std::string_view query, LiveRequest& out);

class LiveSession final : public Connection {
 public:
  LiveSession(ApiServer::Impl& server, beast::tcp_stream&& stream, AddressSlot&& slot,
              LiveRequest wants);
  ~LiveSession() override;

  void start(Request request);
  void push(FrameKind kind, const LiveQueue::Frame& frame);
  void shutdown() override;

  const LiveRequest wants;
  // Per-client pacing of map and scan frames.
  const pipeline::MapSnapshot* map_sent = nullptr;
  std::uint64_t map_version_sent = 0;
  Clock::time_point map_time{};
  std::uint64_t scan_generation_sent = 0;
  Clock::time_point scan_time{};
  std::uint64_t objects_version_sent = 0;
  std::uint64_t map3d_version_sent = 0;
  std::size_t poses_from = 0;  // trajectory index this client's poses start at
  Clock::time_point status_time{};

  // Tiles: the map a new "map_tiles" frame must start from is the one last taken off the
  // queue, not the last queued (a waiting map frame is replaced, its tiles with it).
  struct MapHeld {
    std::uint64_t epoch = 0, version = 0;  // MapTileTracker's; epoch 0: none
  };
  void map_queued(MapHeld held) { map_queued_ = held; }
  MapHeld map_received() const { return map_received_; }

 private:
  void on_accept(beast::error_code ec);
  void read();
  void send_next();
  void on_write(beast::error_code ec);
  static LiveQueue::Frame dropped_frame(std::uint64_t n);
  void close_slow();
  void begin_close(const beast::websocket::close_reason& reason, std::chrono::nanoseconds grace);
  void arm_deadline(std::chrono::nanoseconds grace);
  void cut();

  AddressSlot slot_;
  beast::websocket::stream<beast::tcp_stream> ws_;
  Request request_;
  LiveQueue queue_;
  beast::flat_buffer inbox_;
  net::steady_timer deadline_;
  beast::websocket::close_reason close_reason_;
  std::chrono::nanoseconds close_grace_ = kCloseGrace;
  MapHeld map_queued_, map_received_;
  bool accepted_ = false, closing_ = false, close_started_ = false;
};

}  // namespace refmap::daemon::http
