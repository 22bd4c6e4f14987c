// The HTTP endpoints of /api/v1 and /metrics (docs/api.md): request in, response out. No I/O;
// the server thread owns it, so its caches need no locks. Rate limiting, connection limits,
// parse errors and the WebSocket upgrade are the connection's business (api_server.cpp).
#pragma once

#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "daemon/api_backend.hpp"
#include "daemon/http/http_counters.hpp"
#include "daemon/http/http_options.hpp"
#include "daemon/http/map_encoding.hpp"
#include "daemon/live_feed.hpp"
#include "pipeline/trajectory_log.hpp"

namespace refmap::daemon::http {

using Request = boost::beast::http::request<boost::beast::http::string_body>;
using Response = boost::beast::http::response<boost::beast::http::string_body>;

// Beast 1.74 speaks boost::string_view.
inline std::string_view sv(boost::beast::string_view s) { return {s.data(), s.size()}; }
inline boost::beast::string_view bsv(std::string_view s) { return {s.data(), s.size()}; }

inline constexpr std::string_view kApiPrefix = "/api/v1/";
inline constexpr std::string_view kLivePath = "/api/v1/live";

// A JSON error response: {"error": code, "reason": reason}.
Response error_response(unsigned status, std::string_view code, std::string_view reason,
                        unsigned version = 11);

// The newest masked scan drained from the LiveFeed, and its JSON encoded once on demand.
class LatestScan {
 public:
  LatestScan() : frame_(std::make_unique<LiveScanFrame>()) {}
  void set(const LiveScanFrame& frame);  // copies into preallocated storage
  bool empty() const { return generation_ == 0; }
  std::uint64_t generation() const { return generation_; }  // grows with every set()
  const std::string& body();                                 // GET /api/v1/scan
  const std::shared_ptr<const std::string>& live_frame();    // {"type":"scan", ...}

 private:
  void encode();
  std::unique_ptr<LiveScanFrame> frame_;
  std::uint64_t generation_ = 0, encoded_ = 0;
  std::string body_;
  std::shared_ptr<const std::string> live_frame_;
};

// PCD encodings of the latest 3D snapshot (GET /api/v1/cloud.pcd), each made once per snapshot
// (the map's: once per set of occupied centres) on first request. Server thread only.
class CloudCache {
 public:
  enum class Source : std::uint8_t { kMap, kSweep };
  // The bytes for `snapshot` (not null; kMap: with occupied centres); re-encoded when they changed.
  const std::string& pcd(const std::shared_ptr<const pipeline::Map3dSnapshot>& snapshot, Source source);

 private:
  std::shared_ptr<const pipeline::Map3dSnapshot> sweep_snapshot_;
  std::shared_ptr<const std::vector<Eigen::Vector3f>> centres_;
  std::optional<std::string> map_, sweep_;
};

class ApiRouter {
 public:
  ApiRouter(const HttpOptions& options, ApiBackend& backend,
            const pipeline::TrajectoryLog* trajectory, HttpCounters& counters);

  Response handle(const Request& request);
  // GET /api/v1/status's document: the backend's status with "version" and "build".
  nlohmann::json status_json() const;

  // GET map3d.bt and cloud.pcd?source=map serve an encoding of the whole map that the 3D stage
  // makes only on request. For those this asks for it for the next publication (a client that
  // pulls every sweep is then answered at once) and says whether the request should wait for
  // it: the newest snapshot's encoding is older than the snapshot and more snapshots will come.
  bool map3d_pending(const Request& request);

  // The current map's encodings (nullptr before the first snapshot).
  MapEncodings* map();
  LatestScan& scan() { return scan_; }
  ApiBackend& backend() { return backend_; }

 private:
  Response dispatch(const Request& request, std::string_view path, std::string_view query);
  Response serve_map(const Request& request, std::string_view format);
  // map.png?overlay=...: the map with the path, objects and robot drawn (map_overlay.hpp).
  Response serve_map_overlay(const Request& request, MapEncodings& map, std::string_view overlays);
  Response serve_trajectory(const Request& request, std::string_view query);
  // Issue 7: the 3D map's OctoMap binary and point clouds.
  Response serve_map3d(const Request& request);
  Response serve_cloud(const Request& request, std::string_view query);
  // The Map3dPart a GET needs (0: none).
  static unsigned map3d_part(std::string_view path, std::string_view query);
  std::optional<Response> no_map3d(const Request& request,
                                   const std::shared_ptr<const pipeline::Map3dSnapshot>& snapshot) const;
  Response serve_command(const Request& request, std::string_view name);
  std::optional<Response> check_token(const Request& request) const;

  const HttpOptions& options_;
  ApiBackend& backend_;
  const pipeline::TrajectoryLog* trajectory_;
  HttpCounters& counters_;
  MapCache maps_;
  LatestScan scan_;
  CloudCache clouds_;
};

}  // namespace refmap::daemon::http
