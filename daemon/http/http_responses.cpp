#include "daemon/http/http_responses.hpp"

#include <boost/beast/http/field.hpp>

#include "daemon/http/api_json.hpp"

namespace refmap::daemon::http {

namespace bhttp = boost::beast::http;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

Response make_response(bhttp::status status, std::string_view content_type, std::string body,
                       unsigned version) {
  Response res{status, version};
  res.set(bhttp::field::server, "refmapd");
  res.set(bhttp::field::content_type, bsv(content_type));
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

Response not_modified(const std::string& etag, unsigned version) {
  Response res{bhttp::status::not_modified, version};
  res.set(bhttp::field::server, "refmapd");
  res.set(bhttp::field::etag, etag);
  res.set(bhttp::field::cache_control, "no-cache");
  return res;
}

Response json_response(const nlohmann::json& j, unsigned version) {
  return make_response(bhttp::status::ok, kJson, dump(j), version);
}

// If-None-Match: a list of entity tags (weak ones compare too, RFC 9110 13.1.2), or "*".
bool etag_matches(std::string_view if_none_match, std::string_view etag) {
  while (!if_none_match.empty()) {
    const std::size_t comma = if_none_match.find(',');
    std::string_view tag = trim(if_none_match.substr(0, comma));
    if (tag.starts_with("W/")) tag.remove_prefix(2);
    if (tag == "*" || tag == etag) return true;
    if (comma == std::string_view::npos) break;
    if_none_match.remove_prefix(comma + 1);
  }
  return false;
}

}  // namespace refmap::daemon::http
