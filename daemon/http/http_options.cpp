#include "daemon/http/http_options.hpp"

#include <boost/asio/ip/address.hpp>
#include <sstream>

namespace refmap::daemon::http {

namespace {

template <typename T>
std::string out_of_range(const char* field, T value, const char* allowed) {
  std::ostringstream s;
  s << field << " = " << value << ": " << allowed;
  return s.str();
}

}  // namespace

std::string origin_problem(std::string_view origin) {
  // An Origin is serialised as scheme "://" host [":" port], nothing after (RFC 6454 6.1).
  const std::size_t scheme_end = origin.find("://");
  if (scheme_end == std::string_view::npos || scheme_end == 0) return "must be scheme://host[:port]";
  const std::string_view scheme = origin.substr(0, scheme_end);
  if (scheme != "http" && scheme != "https") return "must start with http:// or https://";
  const std::string_view rest = origin.substr(scheme_end + 3);
  if (rest.empty()) return "has no host";
  for (const char ch : rest) {
    if (ch == '/' || ch == '?' || ch == '#' || ch == ' ' || static_cast<unsigned char>(ch) < 0x21) {
      return "must be scheme://host[:port] with no path, no trailing slash and no spaces";
    }
  }
  return {};
}

bool HttpOptions::origin_allowed(std::string_view origin) const {
  for (const std::string& o : allowed_origins) {
    if (o == origin) return true;
  }
  return false;
}

std::string HttpOptions::validate() const {
  boost::system::error_code ec;
  boost::asio::ip::make_address(address, ec);
  if (ec) return "address = " + address + ": must be an IPv4 or IPv6 address";
  if (max_header_bytes < 512 || max_header_bytes > (1u << 20))
    return out_of_range("max_header_bytes", max_header_bytes, "must be in [512, 1048576]");
  if (max_body_bytes > (64ull << 20))
    return out_of_range("max_body_bytes", max_body_bytes, "must be in [0, 67108864]");
  if (max_connections < 1 || max_connections > 100000)
    return out_of_range("max_connections", max_connections, "must be in [1, 100000]");
  if (max_connections_per_address < 1 || max_connections_per_address > 100000)
    return out_of_range("max_connections_per_address", max_connections_per_address, "must be in [1, 100000]");
  if (!(request_head_timeout_s > 0.0 && request_head_timeout_s <= 600.0))
    return out_of_range("request_head_timeout_s", request_head_timeout_s, "must be in (0, 600]");
  for (const std::string& o : allowed_origins) {
    if (const std::string problem = origin_problem(o); !problem.empty()) {
      return "allowed_origins: " + o + ": " + problem;
    }
  }
  if (!(rate_limit_per_s >= 0.0 && rate_limit_per_s <= 1e6))
    return out_of_range("rate_limit_per_s", rate_limit_per_s, "must be in [0, 1e6] (0: off)");
  if (!(rate_limit_burst >= 1.0 && rate_limit_burst <= 1e6))
    return out_of_range("rate_limit_burst", rate_limit_burst, "must be in [1, 1e6]");
  if (!(idle_timeout_s > 0.0 && idle_timeout_s <= 3600.0))
    return out_of_range("idle_timeout_s", idle_timeout_s, "must be in (0, 3600]");
  if (!(live_map_rate_hz > 0.0 && live_map_rate_hz <= 100.0))
    return out_of_range("live_map_rate_hz", live_map_rate_hz, "must be in (0, 100]");
  if (!(live_scan_rate_hz > 0.0 && live_scan_rate_hz <= 100.0))
    return out_of_range("live_scan_rate_hz", live_scan_rate_hz, "must be in (0, 100]");
  if (!(live_status_rate_hz > 0.0 && live_status_rate_hz <= 100.0))
    return out_of_range("live_status_rate_hz", live_status_rate_hz, "must be in (0, 100]");
  if (live_queue_frames < 1 || live_queue_frames > 65536)
    return out_of_range("live_queue_frames", live_queue_frames, "must be in [1, 65536]");
  if (live_drop_limit < 1 || live_drop_limit > 1000000)
    return out_of_range("live_drop_limit", live_drop_limit, "must be in [1, 1000000]");
  if (!(feed_poll_hz > 0.0 && feed_poll_hz <= 1000.0))
    return out_of_range("feed_poll_hz", feed_poll_hz, "must be in (0, 1000]");
  if (!(map3d_wait_s >= 0.0 && map3d_wait_s <= 60.0))
    return out_of_range("map3d_wait_s", map3d_wait_s, "must be in [0, 60]");
  return {};
}

}  // namespace refmap::daemon::http
