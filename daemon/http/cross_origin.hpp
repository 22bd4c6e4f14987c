// Browser rules of the live map server (docs/api.md, "Browsers and CORS"). A page in a browser
// on the robot can send a POST to 127.0.0.1 without the user's knowledge; the browser tells
// which page with its Origin header. State-changing requests from an origin not listed in
// http.allowed_origins are refused; listed origins get CORS headers, so their dashboards can
// read the JSON, and OPTIONS preflights are answered. Pure: request in, headers out.
#pragma once

#include <boost/beast/http/verb.hpp>
#include <optional>
#include <string>

#include "daemon/http/api_router.hpp"
#include "daemon/http/http_options.hpp"

namespace refmap::daemon::http {

// Anything but GET, HEAD and OPTIONS may change the daemon's state.
bool state_changing(const Request& request);

// 403 origin_not_allowed for a state-changing request whose Origin header is present and not
// allowed; nullopt when it may go on (no Origin: not a browser's cross-site request).
std::optional<Response> refuse_foreign_origin(const HttpOptions& options, const Request& request);

// Access-Control-Allow-Origin (and Vary, Expose-Headers) when the request's Origin is allowed.
void add_cors_headers(const HttpOptions& options, const Request& request, Response& response);

// "GET, HEAD, OPTIONS" for a GET resource, "POST, OPTIONS" for a command.
std::string allowed_methods(boost::beast::http::verb route_method);

// The answer to OPTIONS on a resource served with `route_method`: 204 with Allow, plus the
// preflight headers for an allowed origin; 403 for a preflight from any other origin.
Response preflight(const HttpOptions& options, const Request& request,
                   boost::beast::http::verb route_method);

}  // namespace refmap::daemon::http
