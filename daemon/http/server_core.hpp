// Inside the live map server (api_server.hpp): the state its sessions share on the server
// thread, and the pieces every session is made of. Not for use outside daemon/http.
#pragma once

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <chrono>
#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <thread>
#include <unordered_map>
#include <vector>

#include "daemon/http/api_router.hpp"
#include "daemon/http/api_server.hpp"
#include "daemon/http/foxglove_hub.hpp"
#include "daemon/http/foxglove_publisher.hpp"
#include "daemon/http/live_queue.hpp"
#include "daemon/http/map_tiles.hpp"
#include "daemon/http/rate_limiter.hpp"

namespace refmap::daemon::http {

namespace net = boost::asio;
namespace beast = boost::beast;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

// How long a closing connection may take to let the peer read our last bytes (the error
// response before a close, the WebSocket close frame) before the socket is cut.
inline constexpr auto kCloseGrace = std::chrono::seconds(10);

inline std::chrono::nanoseconds period(double hz) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / hz));
}

inline std::chrono::milliseconds millis(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000.0));
}

// A connection the server can close at stop().
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  explicit Connection(ApiServer::Impl& server);
  virtual ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  virtual void shutdown() = 0;

 protected:
  void enlist();  // after construction, when shared_from_this() works
  template <typename T>
  std::shared_ptr<T> self() {
    return std::static_pointer_cast<T>(shared_from_this());
  }
  ApiServer::Impl& server_;
};

class LiveSession;

// One connection's share of its client address (HTTP or WebSocket; moved on upgrade): the
// per-address count grows while it lives.
class AddressSlot {
 public:
  AddressSlot() = default;
  AddressSlot(std::map<net::ip::address, int>& table, const net::ip::address& address)
      : table_(&table), address_(address) {
    ++(*table_)[address_];
  }
  AddressSlot(AddressSlot&& other) noexcept : table_(other.table_), address_(other.address_) {
    other.table_ = nullptr;
  }
  AddressSlot& operator=(AddressSlot&&) = delete;
  AddressSlot(const AddressSlot&) = delete;
  ~AddressSlot() {
    if (table_ == nullptr) return;
    const auto it = table_->find(address_);
    if (--it->second == 0) table_->erase(it);
  }

 private:
  std::map<net::ip::address, int>* table_ = nullptr;
  net::ip::address address_;
};

// An accepted connection's HTTP session (http_session.cpp); `reject`: answered 503 at once.
void start_http_session(ApiServer::Impl& server, tcp::socket&& socket,
                        const net::ip::address& remote, bool reject);

struct ApiServer::Impl {
  Impl(HttpOptions o, ApiBackend& b, LiveFeed* f, const pipeline::TrajectoryLog* t)
      : options(std::move(o)),
        backend(b),
        feed(f),
        trajectory(t),
        router(options, backend, trajectory, counters),
        limiter(options.rate_limit_per_s, options.rate_limit_burst),
        foxglove_hub(options, counters, backend.map3d_enabled()),
        foxglove(options, router, trajectory, foxglove_hub) {}

  std::string start();
  void stop();
  void accept();
  void on_accept(beast::error_code ec, tcp::socket socket);
  void refuse_at_once(tcp::socket& socket);
  void schedule_tick();
  void tick();
  void shutdown_all();
  void greet(LiveSession& client);  // hello, current map and objects
  LiveQueue::Frame objects_frame();
  LiveQueue::Frame map3d_frame();   // the latest 3D snapshot's "map3d" frame, or nullptr
  LiveQueue::Frame status_frame();  // {"type":"status", GET status's keys}, made once per tick
  // The newest map to `client` if it has not got it: whole, or the tiles it lacks when it
  // asked for tiles and holds a map of the tracker's epoch.
  void send_map(LiveSession& client, MapEncodings& map, Clock::time_point now);

  HttpOptions options;
  ApiBackend& backend;
  LiveFeed* feed;
  const pipeline::TrajectoryLog* trajectory;
  HttpCounters counters;
  ApiRouter router;
  RateLimiter limiter;
  foxglove::FoxgloveHub foxglove_hub;  // the Foxglove WebSocket protocol (docs/foxglove.md)
  foxglove::FoxglovePublisher foxglove;

  // Server thread state.
  std::unordered_map<Connection*, std::weak_ptr<Connection>> connections;
  std::vector<LiveSession*> live_clients;
  std::map<net::ip::address, int> per_address;  // open connections by client address
  int rejecting = 0;
  bool stopping = false;
  std::size_t poses_sent = 0;  // trajectory entries already pushed as "poses"
  std::uint64_t objects_frame_version = 0;
  LiveQueue::Frame objects_frame_cache;
  std::shared_ptr<const pipeline::Map3dSnapshot> map3d_snapshot;  // of map3d_frame_cache
  LiveQueue::Frame map3d_frame_cache;
  MapTileTracker map_tiles;       // observed only while a client wants tiles
  LiveQueue::Frame status_cache;  // this tick's status frame
  Clock::time_point status_made{};

  std::atomic<std::uint16_t> bound_port{0};
  std::promise<void> finished;
  // Destroyed first (declared last): pending handlers, and the sessions they keep alive, go
  // while everything above still exists.
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  net::steady_timer ticker{ioc};
  net::steady_timer accept_pause{ioc};
  std::thread thread;
};

}  // namespace refmap::daemon::http
