// The response builders the router's endpoints share (api_router.cpp, api_router_3d.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "daemon/http/api_router.hpp"

namespace refmap::daemon::http {

inline constexpr std::string_view kJson = "application/json";

Response make_response(boost::beast::http::status status, std::string_view content_type,
                       std::string body, unsigned version);
// 304 to a conditional GET whose If-None-Match names the current representation.
Response not_modified(const std::string& etag, unsigned version);
Response json_response(const nlohmann::json& j, unsigned version);
// Without the spaces and tabs at either end.
std::string_view trim(std::string_view s);
// Whether an If-None-Match header names `etag` (a list, or *).
bool etag_matches(std::string_view if_none_match, std::string_view etag);

}  // namespace refmap::daemon::http
