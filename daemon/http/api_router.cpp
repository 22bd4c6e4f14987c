#include "daemon/http/api_router.hpp"

#include <array>
#include <boost/beast/http/field.hpp>
#include <boost/beast/http/verb.hpp>
#include <charconv>
#include <exception>

#include "daemon/http/api_json.hpp"
#include "daemon/http/cross_origin.hpp"
#include "daemon/http/http_responses.hpp"
#include "daemon/http/live_page.hpp"
#include "daemon/http/map_overlay.hpp"
#include "pipeline/trajectory_tum.hpp"
#include "version/build_info.hpp"

namespace refmap::daemon::http {

namespace bhttp = boost::beast::http;

namespace {

struct Route {
  std::string_view path;
  bhttp::verb method;
};

constexpr std::array<Route, 17> kRoutes{{
    {"/", bhttp::verb::get},  // the live page (docs/page.md)
    {"/refmap.js", bhttp::verb::get},
    {"/refmap.css", bhttp::verb::get},
    {"/api/v1/status", bhttp::verb::get},
    {"/api/v1/map.pgm", bhttp::verb::get},
    {"/api/v1/map.yaml", bhttp::verb::get},
    {"/api/v1/map.png", bhttp::verb::get},
    {"/api/v1/trajectory", bhttp::verb::get},
    {"/api/v1/scan", bhttp::verb::get},
    {"/api/v1/objects", bhttp::verb::get},
    {"/api/v1/map3d.bt", bhttp::verb::get},
    {"/api/v1/cloud.pcd", bhttp::verb::get},
    {"/api/v1/live", bhttp::verb::get},
    {"/api/v1/postfilter", bhttp::verb::post},
    {"/api/v1/save", bhttp::verb::post},
    {"/api/v1/reset", bhttp::verb::post},
    {"/metrics", bhttp::verb::get},
}};

// Compares without an early exit, so the time taken does not tell how much of the token matched.
bool same_secret(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (b.empty() ? 0 : b[i % b.size()]));
  }
  return diff == 0;
}

}  // namespace

Response error_response(unsigned status, std::string_view code, std::string_view reason,
                        unsigned version) {
  return make_response(static_cast<bhttp::status>(status), kJson, error_body(code, reason),
                       version);
}

void LatestScan::set(const LiveScanFrame& frame) {
  *frame_ = frame;
  ++generation_;
}

void LatestScan::encode() {
  if (encoded_ == generation_) return;
  nlohmann::json j = scan_json(*frame_);
  body_ = dump(j);
  j["type"] = "scan";
  live_frame_ = std::make_shared<const std::string>(dump(j));
  encoded_ = generation_;
}

const std::string& LatestScan::body() {
  encode();
  return body_;
}

const std::shared_ptr<const std::string>& LatestScan::live_frame() {
  encode();
  return live_frame_;
}

ApiRouter::ApiRouter(const HttpOptions& options, ApiBackend& backend,
                     const pipeline::TrajectoryLog* trajectory, HttpCounters& counters)
    : options_(options), backend_(backend), trajectory_(trajectory), counters_(counters) {}

MapEncodings* ApiRouter::map() { return maps_.update(backend_.map()); }

Response ApiRouter::handle(const Request& request) {
  const std::string_view target = sv(request.target());
  const std::size_t q = target.find('?');
  const std::string_view path = target.substr(0, q);
  const std::string_view query = q == std::string_view::npos ? "" : target.substr(q + 1);
  Response res = [&] {
    if (auto refused = refuse_foreign_origin(options_, request)) {
      counters_.count(Rejection::kForbiddenOrigin);
      return std::move(*refused);
    }
    try {
      return dispatch(request, path, query);
    } catch (const std::exception& e) {
      return error_response(500, "internal", e.what(), request.version());
    }
  }();
  if (request.method() == bhttp::verb::head) {
    // The GET's headers, Content-Length included, without its body (RFC 9110 9.3.2).
    const std::size_t length = res.body().size();
    res.body().clear();
    res.content_length(length);
  }
  add_cors_headers(options_, request, res);
  return res;
}

Response ApiRouter::dispatch(const Request& request, std::string_view path,
                             std::string_view query) {
  const unsigned v = request.version();
  const auto route = std::find_if(kRoutes.begin(), kRoutes.end(),
                                  [&](const Route& r) { return r.path == path; });
  if (route == kRoutes.end()) {
    counters_.count(Rejection::kNotFound);
    return error_response(404, "not_found", "no such resource: " + std::string(path), v);
  }
  if (request.method() == bhttp::verb::options) return preflight(options_, request, route->method);
  const bool head_of_get = request.method() == bhttp::verb::head && route->method == bhttp::verb::get;
  if (request.method() != route->method && !head_of_get) {
    counters_.count(Rejection::kMethodNotAllowed);
    const std::string allowed = allowed_methods(route->method);
    Response res = error_response(405, "method_not_allowed", path == kLivePath
                                                                 ? "use a WebSocket GET"
                                                                 : "allowed: " + allowed,
                                  v);
    res.set(bhttp::field::allow, allowed);
    return res;
  }
  if (const auto page = live_page_file(path)) {
    Response res = make_response(bhttp::status::ok, page->content_type, std::string(page->body), v);
    res.set(bhttp::field::cache_control, "no-cache");
    return res;
  }
  const std::string_view name = path.starts_with(kApiPrefix) ? path.substr(kApiPrefix.size()) : path;
  if (name == "status") {
    return json_response(status_json(), v);
  }
  if (name == "objects") return json_response(backend_.objects(), v);
  if (name == "map.png") {
    if (const auto overlays = query_value(query, "overlay")) {
      MapEncodings* m = map();
      if (m == nullptr || m->empty()) return error_response(503, "no_map", "no map yet", v);
      return serve_map_overlay(request, *m, *overlays);
    }
  }
  if (name == "map.pgm" || name == "map.yaml" || name == "map.png") return serve_map(request, name);
  if (name == "trajectory") return serve_trajectory(request, query);
  if (name == "map3d.bt") return serve_map3d(request);
  if (name == "cloud.pcd") return serve_cloud(request, query);
  if (name == "scan") {
    if (scan_.empty()) return error_response(503, "no_scan", "no scan yet", v);
    return make_response(bhttp::status::ok, kJson, scan_.body(), v);
  }
  if (name == "live") {
    Response res = error_response(426, "upgrade_required",
                                  "/api/v1/live is a WebSocket: send an Upgrade request", v);
    res.set(bhttp::field::upgrade, "websocket");
    return res;
  }
  if (name == "/metrics") {
    std::string text = backend_.metrics();
    if (!text.empty() && text.back() != '\n') text += '\n';
    text += to_prometheus(counters_);
    text += build::prometheus_build_info();
    return make_response(bhttp::status::ok, "text/plain; version=0.0.4; charset=utf-8",
                         std::move(text), v);
  }
  return serve_command(request, name);
}

Response ApiRouter::serve_map(const Request& request, std::string_view format) {
  const unsigned v = request.version();
  MapEncodings* m = map();
  if (m == nullptr || m->empty()) return error_response(503, "no_map", "no map yet", v);
  const std::string etag = m->etag();
  const auto inm = request.find(bhttp::field::if_none_match);
  if (inm != request.end() && etag_matches(sv(inm->value()), etag)) return not_modified(etag, v);
  Response res = format == "map.pgm"    ? make_response(bhttp::status::ok, "image/x-portable-graymap",
                                                        m->pgm(), v)
                 : format == "map.yaml" ? make_response(bhttp::status::ok, "application/yaml",
                                                        m->yaml(), v)
                                        : make_response(bhttp::status::ok, "image/png", m->png(), v);
  res.set(bhttp::field::etag, etag);
  res.set(bhttp::field::cache_control, "no-cache");
  res.set("X-Map-Version", std::to_string(m->snapshot().version));
  return res;
}

// Drawn per request (the path and objects change between map snapshots), so no ETag.
Response ApiRouter::serve_map_overlay(const Request& request, MapEncodings& map,
                                      std::string_view overlays) {
  const unsigned v = request.version();
  std::string problem;
  const auto layers = parse_overlays(overlays, problem);
  if (!layers) {
    counters_.count(Rejection::kBadRequest);
    return error_response(400, "bad_query", problem, v);
  }
  std::vector<slam::Pose2> path;
  if (trajectory_ != nullptr && (layers->trajectory || layers->robot)) {
    const std::size_t n = trajectory_->size();
    path.reserve(n);
    for (std::size_t i = 0; i < n; ++i) path.push_back(trajectory_->at(i).pose);
  }
  std::vector<OverlayObject> objects;
  if (layers->objects) objects = overlay_objects(backend_.objects());
  Response res = make_response(bhttp::status::ok, "image/png",
                               overlay_png(map.snapshot().grid, *layers, path, objects), v);
  res.set(bhttp::field::cache_control, "no-cache");
  res.set("X-Map-Version", std::to_string(map.snapshot().version));
  return res;
}

nlohmann::json ApiRouter::status_json() const {
  nlohmann::json status = backend_.status();
  status["version"] = build_version();
  status["build"] = build_json();
  return status;
}

Response ApiRouter::serve_trajectory(const Request& request, std::string_view query) {
  const unsigned v = request.version();
  if (trajectory_ == nullptr) {
    return error_response(503, "no_trajectory", "this server has no trajectory log", v);
  }
  std::size_t since = 0;
  if (const auto value = query_value(query, "since")) {
    const auto [end, ec] = std::from_chars(value->data(), value->data() + value->size(), since);
    if (ec != std::errc() || end != value->data() + value->size() || value->empty()) {
      counters_.count(Rejection::kBadRequest);
      return error_response(400, "bad_query", "since must be a non-negative integer", v);
    }
  }
  const std::string_view format = query_value(query, "format").value_or("json");
  if (format == "tum") {
    std::vector<pipeline::TrajectoryEntry> entries;
    trajectory_->copy_to(entries, since);
    return make_response(bhttp::status::ok, "text/plain; charset=utf-8", pipeline::to_tum(entries),
                         v);
  }
  if (format != "json") {
    counters_.count(Rejection::kBadRequest);
    return error_response(
        400, "bad_query",
        "format must be json (the default) or tum (TUM: timestamp tx ty tz qx qy qz qw)", v);
  }
  return json_response(trajectory_json(*trajectory_, since), v);
}

std::optional<Response> ApiRouter::check_token(const Request& request) const {
  if (options_.token.empty()) return std::nullopt;
  const auto auth = request.find(bhttp::field::authorization);
  const bool present = auth != request.end();
  constexpr std::string_view kScheme = "Bearer ";
  if (present) {
    const std::string_view value = sv(auth->value());
    if (value.size() > kScheme.size() && value.substr(0, kScheme.size()) == kScheme &&
        same_secret(trim(value.substr(kScheme.size())), options_.token)) {
      return std::nullopt;
    }
  }
  counters_.count(Rejection::kUnauthorized);
  Response res = error_response(
      401, present ? "invalid_token" : "unauthorized",
      present ? "the bearer token is wrong" : "this command needs Authorization: Bearer <token>",
      request.version());
  res.set(bhttp::field::www_authenticate,
          present ? "Bearer realm=\"refmap\", error=\"invalid_token\"" : "Bearer realm=\"refmap\"");
  return res;
}

Response ApiRouter::serve_command(const Request& request, std::string_view name) {
  const unsigned v = request.version();
  if (auto refused = check_token(request)) return std::move(*refused);
  nlohmann::json body = nlohmann::json::object();
  if (!trim(request.body()).empty()) {
    body = nlohmann::json::parse(request.body(), nullptr, /*allow_exceptions=*/false);
    if (body.is_discarded() || !body.is_object()) {
      counters_.count(Rejection::kBadRequest);
      return error_response(400, "bad_json", "the body must be empty or a JSON object", v);
    }
  }
  CommandReply reply = backend_.command(name, body);
  const int status = reply.http_status >= 200 && reply.http_status <= 599 ? reply.http_status : 500;
  return make_response(static_cast<bhttp::status>(status), kJson, dump(reply.body), v);
}

}  // namespace refmap::daemon::http
