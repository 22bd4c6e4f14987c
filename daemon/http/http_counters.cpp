#include "daemon/http/http_counters.hpp"

namespace refmap::daemon::http {

const char* to_string(Rejection r) {
  switch (r) {
    case Rejection::kBadRequest:
      return "bad_request";
    case Rejection::kUnauthorized:
      return "unauthorized";
    case Rejection::kNotFound:
      return "not_found";
    case Rejection::kMethodNotAllowed:
      return "method_not_allowed";
    case Rejection::kPayloadTooLarge:
      return "payload_too_large";
    case Rejection::kHeaderTooLarge:
      return "header_too_large";
    case Rejection::kRateLimited:
      return "rate_limited";
    case Rejection::kTooManyConnections:
      return "too_many_connections";
    case Rejection::kTooManyFromAddress:
      return "too_many_from_address";
    case Rejection::kForbiddenOrigin:
      return "origin_not_allowed";
    case Rejection::kHeadTimeout:
      return "head_timeout";
    case Rejection::kCount:
      break;
  }
  return "unknown";
}

namespace {

void family(std::string& out, const char* name, const char* type, const char* help) {
  out += "# HELP ";
  out += name;
  out += ' ';
  out += help;
  out += "\n# TYPE ";
  out += name;
  out += ' ';
  out += type;
  out += '\n';
}

template <typename T>
void sample(std::string& out, const char* name, const std::string& labels, T value) {
  out += name;
  out += labels;
  out += ' ';
  out += std::to_string(value);
  out += '\n';
}

}  // namespace

std::string to_prometheus(const HttpCounters& c) {
  constexpr auto relaxed = std::memory_order_relaxed;
  std::string out;
  family(out, "refmap_http_connections_accepted_total", "counter", "TCP connections accepted.");
  sample(out, "refmap_http_connections_accepted_total", "", c.connections_accepted.load(relaxed));
  family(out, "refmap_http_connections_open", "gauge", "Open HTTP and WebSocket connections.");
  sample(out, "refmap_http_connections_open", "", c.connections_open.load(relaxed));
  family(out, "refmap_http_requests_received_total", "counter", "HTTP requests received.");
  sample(out, "refmap_http_requests_received_total", "", c.requests.load(relaxed));
  family(out, "refmap_http_requests_total", "counter", "HTTP responses sent, by status class.");
  for (unsigned cls = 1; cls <= 5; ++cls) {
    sample(out, "refmap_http_requests_total", "{code=\"" + std::to_string(cls) + "xx\"}",
           c.responses_of_class(cls));
  }
  family(out, "refmap_http_rejected_total", "counter", "Requests refused, by reason.");
  for (std::size_t r = 0; r < static_cast<std::size_t>(Rejection::kCount); ++r) {
    const auto reason = static_cast<Rejection>(r);
    sample(out, "refmap_http_rejected_total", std::string("{reason=\"") + to_string(reason) + "\"}",
           c.get(reason));
  }
  family(out, "refmap_http_ws_clients", "gauge", "WebSocket clients following /api/v1/live.");
  sample(out, "refmap_http_ws_clients", "", c.ws_clients.load(relaxed));
  family(out, "refmap_http_ws_connects_total", "counter", "WebSocket clients accepted.");
  sample(out, "refmap_http_ws_connects_total", "", c.ws_connects.load(relaxed));
  family(out, "refmap_http_ws_frames_sent_total", "counter", "WebSocket frames sent.");
  sample(out, "refmap_http_ws_frames_sent_total", "", c.ws_frames_sent.load(relaxed));
  family(out, "refmap_http_ws_frames_dropped_total", "counter",
         "WebSocket frames dropped because a client's queue was full.");
  sample(out, "refmap_http_ws_frames_dropped_total", "", c.ws_frames_dropped.load(relaxed));
  family(out, "refmap_http_ws_slow_disconnects_total", "counter",
         "WebSocket clients closed with 1008 for being too slow.");
  sample(out, "refmap_http_ws_slow_disconnects_total", "", c.ws_slow_disconnects.load(relaxed));
  family(out, "refmap_http_handler_exceptions_total", "counter",
         "Exceptions that escaped a handler of the server loop (each logged; the loop went on).");
  sample(out, "refmap_http_handler_exceptions_total", "", c.handler_exceptions.load(relaxed));
  return out;
}

}  // namespace refmap::daemon::http
