#include "daemon/http/cross_origin.hpp"

#include <boost/beast/http/field.hpp>

namespace refmap::daemon::http {

namespace bhttp = boost::beast::http;

namespace {

// Preflight results may be cached this long (s): the list only changes with a restart.
constexpr const char* kPreflightMaxAge = "600";

std::optional<std::string_view> origin_of(const Request& request) {
  const auto it = request.find(bhttp::field::origin);
  if (it == request.end()) return std::nullopt;
  return sv(it->value());
}

Response forbidden_origin(std::string_view origin, unsigned version) {
  return error_response(403, "origin_not_allowed",
                        "requests from the web page at " + std::string(origin) +
                            " are not allowed (http.allowed_origins)",
                        version);
}

}  // namespace

bool state_changing(const Request& request) {
  const bhttp::verb m = request.method();
  return m != bhttp::verb::get && m != bhttp::verb::head && m != bhttp::verb::options;
}

std::optional<Response> refuse_foreign_origin(const HttpOptions& options, const Request& request) {
  if (!state_changing(request)) return std::nullopt;
  const auto origin = origin_of(request);
  if (!origin || options.origin_allowed(*origin)) return std::nullopt;
  return forbidden_origin(*origin, request.version());
}

void add_cors_headers(const HttpOptions& options, const Request& request, Response& response) {
  const auto origin = origin_of(request);
  if (!origin) return;
  response.set(bhttp::field::vary, "Origin");
  if (!options.origin_allowed(*origin)) return;
  response.set(bhttp::field::access_control_allow_origin, bsv(*origin));
  response.set(bhttp::field::access_control_expose_headers,
               "ETag, Retry-After, X-Map-Version, X-Map3d-Version, X-Points");
}

std::string allowed_methods(bhttp::verb route_method) {
  return route_method == bhttp::verb::get
             ? "GET, HEAD, OPTIONS"
             : std::string(bhttp::to_string(route_method)) + ", OPTIONS";
}

Response preflight(const HttpOptions& options, const Request& request, bhttp::verb route_method) {
  const unsigned v = request.version();
  const auto origin = origin_of(request);
  if (origin && !options.origin_allowed(*origin)) return forbidden_origin(*origin, v);
  Response res{bhttp::status::no_content, v};
  res.set(bhttp::field::server, "refmapd");
  res.set(bhttp::field::allow, allowed_methods(route_method));
  if (origin) {
    res.set(bhttp::field::access_control_allow_origin, bsv(*origin));
    res.set(bhttp::field::access_control_allow_methods, allowed_methods(route_method));
    res.set(bhttp::field::access_control_allow_headers,
            "Authorization, Content-Type, If-None-Match");
    res.set(bhttp::field::access_control_max_age, kPreflightMaxAge);
    res.set(bhttp::field::vary, "Origin");
  }
  return res;
}

}  // namespace refmap::daemon::http
