// The Foxglove WebSocket protocol server side (subprotocol foxglove.websocket.v1,
// docs/foxglove.md): the sessions of the Foxglove clients connected to the live map server, what
// they subscribed to, and the latest message of each channel for clients that subscribe later.
// Server thread only (the ApiServer's io_context); it never makes the pipeline wait. A slow
// client is handled as on /api/v1/live (LiveQueue: events dropped and reported in a status
// message, then a close with 1008).
#pragma once

#include <boost/beast/core/tcp_stream.hpp>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "daemon/http/api_router.hpp"
#include "daemon/http/foxglove_channels.hpp"
#include "daemon/http/http_counters.hpp"
#include "daemon/http/http_options.hpp"

namespace refmap::daemon::http::foxglove {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";
inline constexpr std::string_view kPath = "/foxglove";

using Payload = std::shared_ptr<const std::string>;

// Whether `request` (a WebSocket upgrade) is for this protocol: it offers the subprotocol
// foxglove.websocket.v1 (Sec-WebSocket-Protocol) and targets /foxglove or /.
bool wants_foxglove(const Request& request);

class FoxgloveSession;

class FoxgloveHub {
 public:
  FoxgloveHub(const HttpOptions& options, HttpCounters& counters, bool with_3d);
  ~FoxgloveHub();
  FoxgloveHub(const FoxgloveHub&) = delete;
  FoxgloveHub& operator=(const FoxgloveHub&) = delete;

  // Takes the connection of an upgrade request that wants_foxglove().
  void accept(boost::beast::tcp_stream&& stream, Request request);

  // Whether any client is subscribed to `channel` (what is not wanted is not encoded).
  bool subscribed(Channel channel) const;
  bool has_clients() const { return !sessions_.empty(); }
  // One message on `channel` to every subscriber. State channels (map, transforms, trajectory,
  // objects, 3D map) keep it for clients that subscribe later.
  void publish(Channel channel, std::int64_t time_ns, const Payload& payload);
  // A second message kept for late subscribers of the transforms channel (base_link -> laser
  // next to the latest map -> base_link).
  void keep_static_transform(std::int64_t time_ns, const Payload& payload);

  // Every session closes (1001 "going away").
  void shutdown_all();

  // Sessions (FoxgloveSession) enlist and leave themselves.
  void enlist(FoxgloveSession* session);
  void leave(FoxgloveSession* session);
  const HttpOptions& options() const { return options_; }
  HttpCounters& counters() { return counters_; }
  const std::vector<const ChannelInfo*>& channels() const { return channels_; }
  struct Kept {
    std::int64_t time_ns = 0;
    Payload payload;
  };
  // The kept messages of `channel` (empty for event channels and before the first message).
  std::vector<Kept> kept(Channel channel) const;

 private:
  const HttpOptions& options_;
  HttpCounters& counters_;
  std::vector<const ChannelInfo*> channels_;  // advertised
  std::vector<FoxgloveSession*> sessions_;
  std::unordered_map<std::uint32_t, Kept> latest_;  // by channel id
  Kept static_transform_;
  bool stopping_ = false;
};

}  // namespace refmap::daemon::http::foxglove
