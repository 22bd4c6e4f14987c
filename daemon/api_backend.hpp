// What the live map server (daemon/http/) serves, and the commands it forwards. Implemented by
// the running daemon (daemon/service.hpp); every method may be called from the server thread
// while the pipeline runs, and none of them may block on the pipeline: they read published
// snapshots and atomics only.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline2d.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"  // Map3dSnapshot (no PCL, no OctoMap)

namespace refmap::daemon {

struct CommandReply {
  int http_status = 200;  // 2xx done/accepted, 4xx refused (body carries "error": reason)
  nlohmann::json body = nlohmann::json::object();
};

class ApiBackend {
 public:
  virtual ~ApiBackend() = default;

  // GET /api/v1/status (docs/api.md lists the keys).
  virtual nlohmann::json status() const = 0;
  // The latest published map; nullptr before the first one.
  virtual std::shared_ptr<const pipeline::MapSnapshot> map() const = 0;
  // Issue 7: whether the 3D stage runs (rig.enabled), and its latest snapshot (nullptr before
  // the first sweep is mapped, or with 3D off). GET map3d.bt, cloud.pcd, WebSocket "map3d".
  virtual bool map3d_enabled() const { return false; }
  virtual std::shared_ptr<const pipeline::Map3dSnapshot> map3d() const { return nullptr; }
  // Asks the 3D stage to make these pipeline::Map3dParts for its next publication (they are
  // made only on request: GET map3d.bt, cloud.pcd?source=map, status, metrics, live clients).
  virtual void request_map3d(unsigned /*parts*/) {}
  // GET /api/v1/objects: {"version": N, "objects": [...]}; version grows with every change.
  virtual nlohmann::json objects() const = 0;
  virtual std::uint64_t objects_version() const = 0;
  // GET /metrics: the Prometheus text exposition format (version 0.0.4).
  virtual std::string metrics() const = 0;
  // POST /api/v1/<name> for name in {postfilter, save, reset}; `body` is the parsed request body
  // (an empty object when there was none).
  virtual CommandReply command(std::string_view name, const nlohmann::json& body) = 0;
};

}  // namespace refmap::daemon
