// The 3D endpoints of the router (docs/api.md): map3d.bt and cloud.pcd, and whether a GET of
// them must wait for the 3D stage's next encoding.
#include <boost/beast/http/field.hpp>

#include "daemon/cloud/pcd_encoding.hpp"
#include "daemon/http/api_json.hpp"
#include "daemon/http/api_router.hpp"
#include "daemon/http/http_responses.hpp"

namespace refmap::daemon::http {

namespace bhttp = boost::beast::http;

unsigned ApiRouter::map3d_part(std::string_view path, std::string_view query) {
  if (path == "/api/v1/map3d.bt") return pipeline::kMap3dBinary;
  if (path == "/api/v1/cloud.pcd") {
    const auto source = query_value(query, "source");
    return !source || *source == "map" ? pipeline::kMap3dOccupied : 0u;
  }
  return 0u;
}

bool ApiRouter::map3d_pending(const Request& request) {
  if (request.method() != bhttp::verb::get) return false;
  const std::string_view target = sv(request.target());
  const std::size_t q = target.find('?');
  const unsigned part =
      map3d_part(target.substr(0, q), q == std::string_view::npos ? "" : target.substr(q + 1));
  if (part == 0 || !backend_.map3d_enabled()) return false;
  const auto snapshot = backend_.map3d();
  if (!snapshot) return false;  // 503 no_map3d at once
  backend_.request_map3d(part);
  return !snapshot->final && !snapshot->fresh(static_cast<pipeline::Map3dPart>(part));
}

const std::string& CloudCache::pcd(const std::shared_ptr<const pipeline::Map3dSnapshot>& snapshot,
                                   Source source) {
  if (source == Source::kMap && snapshot->occupied.value != centres_) {
    centres_ = snapshot->occupied.value;
    map_.reset();
  }
  if (source == Source::kSweep && snapshot != sweep_snapshot_) {
    sweep_snapshot_ = snapshot;
    sweep_.reset();
  }
  std::optional<std::string>& bytes = source == Source::kMap ? map_ : sweep_;
  if (!bytes) {
    std::vector<cloud::CloudPoint> points;
    if (source == Source::kMap) {
      points.reserve(centres_->size());
      for (const Eigen::Vector3f& c : *centres_) points.push_back({c.x(), c.y(), c.z(), 0.0f, 0});
    } else {
      points.reserve(snapshot->cloud.size());
      for (const pipeline::CloudPoint3& p : snapshot->cloud) {
        points.push_back({p.x, p.y, p.z, p.intensity, static_cast<std::uint32_t>(p.label)});
      }
    }
    bytes = cloud::encode_pcd_binary(points);
  }
  return *bytes;
}

// 404 with 3D off, 503 before the first 3D snapshot; nullopt when there is one to serve.
std::optional<Response> ApiRouter::no_map3d(
    const Request& request, const std::shared_ptr<const pipeline::Map3dSnapshot>& snapshot) const {
  if (!backend_.map3d_enabled()) {
    return error_response(404, "no_3d", "3D is off (rig.enabled: false): there is no 3D map",
                          request.version());
  }
  if (!snapshot) {
    return error_response(503, "no_map3d",
                          "no 3D map yet: the first sweep (half a rig turn) is not mapped",
                          request.version());
  }
  return std::nullopt;
}

// A 3D snapshot whose map encoding is not there yet (none made so far): retry shortly.
namespace {
Response not_encoded_yet(unsigned v) {
  Response res = error_response(503, "no_map3d",
                                "the 3D map is being encoded for the next sweep: try again", v);
  res.set(bhttp::field::retry_after, "1");
  return res;
}
}  // namespace

// The map's encodings carry the version of the snapshot they were made for (it may be older
// than the newest snapshot when the wait for the next one ran out): ETag and version say which.
Response ApiRouter::serve_map3d(const Request& request) {
  const unsigned v = request.version();
  const auto snapshot = backend_.map3d();
  if (auto refused = no_map3d(request, snapshot)) return std::move(*refused);
  if (!snapshot->octomap_bt.value) return not_encoded_yet(v);
  const std::uint64_t version = snapshot->octomap_bt.version;
  const std::string etag = "\"3d-" + std::to_string(version) + "\"";
  const auto inm = request.find(bhttp::field::if_none_match);
  if (inm != request.end() && etag_matches(sv(inm->value()), etag)) return not_modified(etag, v);
  Response res =
      make_response(bhttp::status::ok, "application/octet-stream", *snapshot->octomap_bt.value, v);
  res.set(bhttp::field::etag, etag);
  res.set(bhttp::field::cache_control, "no-cache");
  res.set(bhttp::field::content_disposition, "attachment; filename=\"map3d.bt\"");
  res.set("X-Map3d-Version", std::to_string(version));
  return res;
}

Response ApiRouter::serve_cloud(const Request& request, std::string_view query) {
  const unsigned v = request.version();
  CloudCache::Source source = CloudCache::Source::kMap;
  if (const auto value = query_value(query, "source")) {
    if (*value == "sweep") {
      source = CloudCache::Source::kSweep;
    } else if (*value != "map") {
      counters_.count(Rejection::kBadRequest);
      return error_response(400, "bad_query",
                            "source must be map (the map's occupied voxel centres) or sweep (the "
                            "latest filtered sweep)",
                            v);
    }
  }
  const auto snapshot = backend_.map3d();
  if (auto refused = no_map3d(request, snapshot)) return std::move(*refused);
  const bool map = source == CloudCache::Source::kMap;
  if (map && !snapshot->occupied.value) return not_encoded_yet(v);
  const std::size_t points = map ? snapshot->occupied.value->size() : snapshot->cloud.size();
  const std::uint64_t version = map ? snapshot->occupied.version : snapshot->version;
  Response res = make_response(bhttp::status::ok, "application/octet-stream",
                               clouds_.pcd(snapshot, source), v);
  res.set(bhttp::field::cache_control, "no-cache");
  res.set(bhttp::field::etag, "\"3d-" + std::to_string(version) + (map ? "-map" : "-sweep") + "\"");
  res.set(bhttp::field::content_disposition, "attachment; filename=\"cloud.pcd\"");
  res.set("X-Map3d-Version", std::to_string(version));
  res.set("X-Points", std::to_string(points));
  return res;
}

}  // namespace refmap::daemon::http
