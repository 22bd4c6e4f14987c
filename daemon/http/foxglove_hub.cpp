#include "daemon/http/foxglove_hub.hpp"

#include <algorithm>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstring>

#include "daemon/http/api_json.hpp"
#include "daemon/http/live_queue.hpp"
#include "daemon/http/queued_websocket.hpp"

namespace refmap::daemon::http::foxglove {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
namespace websocket = boost::beast::websocket;
using nlohmann::json;

namespace {

// Subscribe requests list one entry per channel; this is ample and bounds what a client sends.
constexpr std::size_t kMaxClientMessage = 64 * 1024;
constexpr std::size_t kMaxSubscriptions = 64;
constexpr std::uint8_t kMessageData = 1;  // server binary opcode

// Where a channel's messages go in the slow-client queue: state replaces its waiting
// predecessor, events are dropped when too many wait.
FrameKind kind_of(Channel c) {
  switch (c) {
    case Channel::kMap:
      return FrameKind::kMap;
    case Channel::kObjects:
      return FrameKind::kObjects;
    case Channel::kMap3d:
      return FrameKind::kMap3d;
    case Channel::kTrajectory:
      return FrameKind::kTrajectory;
    default:
      return FrameKind::kEvent;
  }
}

bool is_state(Channel c) { return kind_of(c) != FrameKind::kEvent || c == Channel::kTransforms; }

std::string header_value(const Request& request, bhttp::field f) {
  const auto it = request.find(f);
  return it == request.end() ? std::string() : std::string(sv(it->value()));
}

Payload text(const json& j) { return std::make_shared<const std::string>(dump(j)); }

Payload status(int level, std::string message, std::string_view id = {}) {
  json j = {{"op", "status"}, {"level", level}, {"message", std::move(message)}};
  if (!id.empty()) j["id"] = id;
  return text(j);
}

// opcode 1 | subscription id u32 LE | timestamp u64 LE ns | payload
Payload message_data(std::uint32_t subscription, std::int64_t time_ns, const std::string& payload) {
  std::string frame(1 + 4 + 8 + payload.size(), '\0');
  frame[0] = static_cast<char>(kMessageData);
  const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(time_ns, 0));
  for (int i = 0; i < 4; ++i)
    frame[static_cast<std::size_t>(1 + i)] = static_cast<char>(subscription >> (8 * i));
  for (int i = 0; i < 8; ++i)
    frame[static_cast<std::size_t>(5 + i)] = static_cast<char>(t >> (8 * i));
  std::memcpy(frame.data() + 13, payload.data(), payload.size());
  return std::make_shared<const std::string>(std::move(frame));
}

}  // namespace

bool wants_foxglove(const Request& request) {
  const std::string_view target = sv(request.target());
  const std::string_view path = target.substr(0, target.find('?'));
  if (path != kPath && path != "/") return false;
  // "a, b, c": the client's subprotocols in order of preference.
  const std::string offered = header_value(request, bhttp::field::sec_websocket_protocol);
  std::string_view rest = offered;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    std::string_view item = rest.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item == kSubprotocol) return true;
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
  }
  return false;
}

// One Foxglove client.
class FoxgloveSession : public std::enable_shared_from_this<FoxgloveSession>,
                        public QueuedWebSocket<FoxgloveSession> {
 public:
  FoxgloveSession(FoxgloveHub& hub, beast::tcp_stream&& stream)
      : QueuedWebSocket(std::move(stream), hub.options(), hub.counters()), hub_(hub) {
    hub_.counters().connections_open.fetch_add(1, std::memory_order_relaxed);
  }
  ~FoxgloveSession() {
    hub_.leave(this);
    if (accepted_) hub_.counters().ws_clients.fetch_sub(1, std::memory_order_relaxed);
    hub_.counters().connections_open.fetch_sub(1, std::memory_order_relaxed);
  }
  FoxgloveSession(const FoxgloveSession&) = delete;
  FoxgloveSession& operator=(const FoxgloveSession&) = delete;

  void start(Request request) {
    hub_.enlist(this);
    request_ = std::move(request);
    beast::get_lowest_layer(ws_).expires_never();
    auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.idle_timeout = std::chrono::milliseconds(
        static_cast<std::int64_t>(hub_.options().idle_timeout_s * 1000.0));
    timeouts.keep_alive_pings = true;
    ws_.set_option(timeouts);
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(bhttp::field::server, "refmapd");
      res.set(bhttp::field::sec_websocket_protocol, bsv(kSubprotocol));
    }));
    ws_.read_message_max(kMaxClientMessage);
    ws_.async_accept(request_,
                     [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  bool subscribed(Channel c) const {
    return std::any_of(subscriptions_.begin(), subscriptions_.end(),
                       [c](const auto& s) { return s.second == c; });
  }

  void send(Channel c, std::int64_t time_ns, const Payload& payload) {
    for (const auto& [id, channel] : subscriptions_) {
      if (channel == c) push(kind_of(c), message_data(id, time_ns, *payload));
    }
  }

  void shutdown() { close_for_stop(); }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return;
    accepted_ = true;
    hub_.counters().ws_clients.fetch_add(1, std::memory_order_relaxed);
    hub_.counters().ws_connects.fetch_add(1, std::memory_order_relaxed);
    push(FrameKind::kControl, text({{"op", "serverInfo"},
                                    {"name", "refmapd"},
                                    {"capabilities", json::array()},
                                    {"supportedEncodings", json::array({"json"})},
                                    {"metadata", {{"api", "refmap /api/v1"}}}}));
    json channels = json::array();
    for (const ChannelInfo* c : hub_.channels()) channels.push_back(advertised(*c));
    push(FrameKind::kControl, text({{"op", "advertise"}, {"channels", std::move(channels)}}));
    read();
  }

  void read() {
    ws_.async_read(inbox_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->cut();
      if (self->ws_.got_text()) {
        self->on_text(beast::buffers_to_string(self->inbox_.data()));
      } else {
        self->push(FrameKind::kControl,
                   status(2, "refmapd takes no binary messages (no clientPublish)"));
      }
      self->inbox_.clear();
      self->read();
    });
  }

  void on_text(const std::string& message) {
    const json j = json::parse(message, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      return push(FrameKind::kControl, status(2, "not a JSON object with an \"op\""));
    }
    const std::string op = j["op"].get<std::string>();
    if (op == "subscribe") return subscribe(j);
    if (op == "unsubscribe") return unsubscribe(j);
    push(FrameKind::kControl, status(2, "unsupported operation \"" + op + "\""));
  }

  void subscribe(const json& j) {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      return push(FrameKind::kControl, status(2, "subscribe: \"subscriptions\" must be an array"));
    }
    for (const json& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s["id"].is_number_unsigned() ||
          !s.contains("channelId") || !s["channelId"].is_number_unsigned()) {
        push(FrameKind::kControl,
             status(2, "subscribe: each subscription needs unsigned \"id\" and \"channelId\""));
        continue;
      }
      const std::uint64_t id = s["id"].get<std::uint64_t>(),
                          channel = s["channelId"].get<std::uint64_t>();
      const auto& advertised = hub_.channels();
      const auto it =
          std::find_if(advertised.begin(), advertised.end(),
                       [channel](const ChannelInfo* c) { return id_of(c->id) == channel; });
      if (id > UINT32_MAX || it == advertised.end()) {
        push(FrameKind::kControl, status(1, "subscribe: no channel " + std::to_string(channel)));
        continue;
      }
      const auto sub = static_cast<std::uint32_t>(id);
      if (subscriptions_.count(sub) != 0) {
        push(FrameKind::kControl,
             status(2, "subscribe: subscription id " + std::to_string(id) + " is in use"));
        continue;
      }
      if (subscriptions_.size() >= kMaxSubscriptions) {
        push(FrameKind::kControl,
             status(2,
                    "subscribe: at most " + std::to_string(kMaxSubscriptions) + " subscriptions"));
        continue;
      }
      subscriptions_.emplace(sub, (*it)->id);
      // The channel's current state at once: a late subscriber sees the map without waiting.
      for (const FoxgloveHub::Kept& k : hub_.kept((*it)->id)) {
        push(kind_of((*it)->id), message_data(sub, k.time_ns, *k.payload));
      }
    }
  }

  void unsubscribe(const json& j) {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      return push(FrameKind::kControl,
                  status(2, "unsubscribe: \"subscriptionIds\" must be an array"));
    }
    for (const json& id : j["subscriptionIds"]) {
      if (id.is_number_unsigned())
        subscriptions_.erase(static_cast<std::uint32_t>(id.get<std::uint64_t>()));
    }
  }

  friend class QueuedWebSocket<FoxgloveSession>;
  std::shared_ptr<FoxgloveSession> shared_session() { return shared_from_this(); }
  // Control frames are the JSON text messages; everything else is binary message data.
  void on_sending(FrameKind kind) { ws_.text(kind == FrameKind::kControl); }
  static Payload dropped_notice(std::uint64_t n) {
    return status(1, std::to_string(n) + " messages dropped: the connection is too slow",
                  "dropped");
  }
  static Payload too_slow_notice(std::uint64_t n) {
    return status(2, "too slow: " + std::to_string(n) + " messages dropped; closing", "dropped");
  }

  FoxgloveHub& hub_;
  Request request_;
  beast::flat_buffer inbox_;
  std::unordered_map<std::uint32_t, Channel> subscriptions_;  // subscription id -> channel
};

FoxgloveHub::FoxgloveHub(const HttpOptions& options, HttpCounters& counters, bool with_3d)
    : options_(options), counters_(counters) {
  for (Channel c : kAllChannels) {
    const ChannelInfo& info = channel_info(c);
    if (!info.needs_3d || with_3d) channels_.push_back(&info);
  }
}

FoxgloveHub::~FoxgloveHub() = default;

void FoxgloveHub::accept(beast::tcp_stream&& stream, Request request) {
  if (stopping_) return;
  std::make_shared<FoxgloveSession>(*this, std::move(stream))->start(std::move(request));
}

bool FoxgloveHub::subscribed(Channel channel) const {
  return std::any_of(sessions_.begin(), sessions_.end(),
                     [channel](const FoxgloveSession* s) { return s->subscribed(channel); });
}

void FoxgloveHub::publish(Channel channel, std::int64_t time_ns, const Payload& payload) {
  if (!payload) return;
  if (is_state(channel)) latest_[id_of(channel)] = {time_ns, payload};
  // Copy: a send may close a session, which leaves the list when its handlers finish.
  const std::vector<FoxgloveSession*> sessions = sessions_;
  for (FoxgloveSession* s : sessions) s->send(channel, time_ns, payload);
}

void FoxgloveHub::keep_static_transform(std::int64_t time_ns, const Payload& payload) {
  static_transform_ = {time_ns, payload};
}

std::vector<FoxgloveHub::Kept> FoxgloveHub::kept(Channel channel) const {
  std::vector<Kept> out;
  if (channel == Channel::kTransforms && static_transform_.payload)
    out.push_back(static_transform_);
  if (const auto it = latest_.find(id_of(channel)); it != latest_.end()) out.push_back(it->second);
  return out;
}

void FoxgloveHub::shutdown_all() {
  stopping_ = true;
  std::vector<std::shared_ptr<FoxgloveSession>> open;
  for (FoxgloveSession* s : sessions_) {
    if (auto alive = s->weak_from_this().lock()) open.push_back(std::move(alive));
  }
  for (auto& s : open) s->shutdown();
}

void FoxgloveHub::enlist(FoxgloveSession* session) { sessions_.push_back(session); }
void FoxgloveHub::leave(FoxgloveSession* session) { std::erase(sessions_, session); }

}  // namespace refmap::daemon::http::foxglove
