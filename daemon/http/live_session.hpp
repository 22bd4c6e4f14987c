// One client of the WebSocket /api/v1/live (docs/api.md): its queue of frames (LiveQueue), its
// pacing, and the close handshakes. Server thread only.
#pragma once

#include <boost/beast/websocket.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/http/queued_websocket.hpp"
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

class LiveSession final : public Connection, public QueuedWebSocket<LiveSession> {
 public:
  LiveSession(ApiServer::Impl& server, beast::tcp_stream&& stream, AddressSlot&& slot,
              LiveRequest wants);
  ~LiveSession() override;

  void start(Request request);
  void shutdown() override { close_for_stop(); }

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
  friend class QueuedWebSocket<LiveSession>;
  std::shared_ptr<LiveSession> shared_session() { return self<LiveSession>(); }
  LiveQueue::Frame dropped_notice(std::uint64_t n);
  LiveQueue::Frame too_slow_notice(std::uint64_t n) { return dropped_notice(n); }
  void on_sending(FrameKind kind);

  void on_accept(beast::error_code ec);
  void read();

  AddressSlot slot_;
  Request request_;
  beast::flat_buffer inbox_;
  MapHeld map_queued_, map_received_;
};

}  // namespace refmap::daemon::http
