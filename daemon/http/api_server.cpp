#include "daemon/http/api_server.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/post.hpp>
#include <boost/beast/http.hpp>

#include "daemon/http/api_json.hpp"
#include "daemon/http/live_session.hpp"
#include "daemon/http/server_core.hpp"

namespace refmap::daemon::http {

namespace {

constexpr int kMaxRejecting = 64;  // connections being turned away with 503 at once

}  // namespace

Connection::Connection(ApiServer::Impl& server) : server_(server) {
  server_.counters.connections_open.fetch_add(1, std::memory_order_relaxed);
}

Connection::~Connection() {
  server_.connections.erase(this);
  server_.counters.connections_open.fetch_sub(1, std::memory_order_relaxed);
}

void Connection::enlist() { server_.connections.emplace(this, weak_from_this()); }

std::string ApiServer::Impl::start() {
  if (std::string bad = options.validate(); !bad.empty()) return bad;
  beast::error_code ec;
  const auto address = net::ip::make_address(options.address, ec);
  if (ec) return "address " + options.address + ": " + ec.message();
  const tcp::endpoint endpoint(address, options.port);
  const std::string where = options.address + ":" + std::to_string(options.port);
  if (acceptor.open(endpoint.protocol(), ec); ec) return "open " + where + ": " + ec.message();
  acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (acceptor.bind(endpoint, ec); ec) return "bind " + where + ": " + ec.message();
  if (acceptor.listen(net::socket_base::max_listen_connections, ec); ec) {
    return "listen " + where + ": " + ec.message();
  }
  bound_port.store(acceptor.local_endpoint().port(), std::memory_order_release);
  poses_sent = trajectory ? trajectory->size() : 0;
  accept();
  schedule_tick();
  thread = std::thread([this] {
    // A handler that throws (a backend failing where no request can carry the error) loses
    // its own work only; the loop goes on.
    for (;;) {
      try {
        ioc.run();
        break;
      } catch (const std::exception& e) {
        counters.handler_exceptions.fetch_add(1, std::memory_order_relaxed);
        spdlog::error("http: a handler failed: {} (the server goes on)", e.what());
      } catch (...) {
        counters.handler_exceptions.fetch_add(1, std::memory_order_relaxed);
        spdlog::error("http: a handler failed with a non-standard exception (the server goes on)");
      }
    }
    finished.set_value();
  });
  return {};
}

void ApiServer::Impl::accept() {
  acceptor.async_accept(
      [this](beast::error_code ec, tcp::socket socket) { on_accept(ec, std::move(socket)); });
}

void ApiServer::Impl::on_accept(beast::error_code ec, tcp::socket socket) {
  if (stopping) return;
  if (!ec) {
    counters.connections_accepted.fetch_add(1, std::memory_order_relaxed);
    beast::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    const auto remote = socket.remote_endpoint(ignored).address();
    const auto mine = per_address.find(remote);
    const bool full =
        static_cast<std::int64_t>(connections.size()) - rejecting >= options.max_connections;
    if (mine != per_address.end() && mine->second >= options.max_connections_per_address) {
      counters.count(Rejection::kTooManyFromAddress);
      refuse_at_once(socket);
    } else if (full && rejecting >= kMaxRejecting) {
      counters.count(Rejection::kTooManyConnections);
      socket.close(ignored);  // a flood: no time for manners
    } else {
      start_http_session(*this, std::move(socket), remote, full);
    }
  } else if (ec != net::error::operation_aborted) {
    // Out of file descriptors, say: accepting again at once would spin; let connections end.
    accept_pause.expires_after(std::chrono::milliseconds(100));
    accept_pause.async_wait([this](beast::error_code wait_ec) {
      if (!wait_ec && !stopping) accept();
    });
    return;
  }
  accept();
}

// A best-effort 503 in one non-blocking write (it fits any socket buffer), then close: the
// client's address holds its share of connections, and this one gets no session at all.
void ApiServer::Impl::refuse_at_once(tcp::socket& socket) {
  static const std::string kAnswer = [] {
    const std::string body = error_body(
        "too_many_from_address", "this address has its share of connections open; close one first");
    return "HTTP/1.1 503 Service Unavailable\r\nServer: refmapd\r\nContent-Type: "
           "application/json\r\n"
           "Retry-After: 1\r\nConnection: close\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  beast::error_code ignored;
  socket.non_blocking(true, ignored);
  socket.write_some(net::buffer(kAnswer), ignored);
  socket.shutdown(tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
}

void ApiServer::Impl::schedule_tick() {
  ticker.expires_after(period(options.feed_poll_hz));
  ticker.async_wait([this](beast::error_code ec) {
    if (ec || stopping) return;
    tick();
    schedule_tick();
  });
}

LiveQueue::Frame ApiServer::Impl::objects_frame() {
  const std::uint64_t version = backend.objects_version();
  if (!objects_frame_cache || objects_frame_version != version) {
    nlohmann::json j = backend.objects();
    if (!j.is_object()) j = {{"objects", std::move(j)}};
    j["type"] = "objects";
    if (!j.contains("version")) j["version"] = version;
    objects_frame_cache = std::make_shared<const std::string>(dump(j));
    objects_frame_version = version;
  }
  return objects_frame_cache;
}

LiveQueue::Frame ApiServer::Impl::map3d_frame() {
  auto snapshot = backend.map3d();
  if (!snapshot) return nullptr;
  if (snapshot != map3d_snapshot) {
    nlohmann::json j = map3d_frame_json(*snapshot, /*with_objects=*/true);
    j["objects_changed"] =
        !map3d_snapshot || !same_objects3d(map3d_snapshot->objects, snapshot->objects);
    map3d_frame_cache = std::make_shared<const std::string>(dump(j));
    map3d_snapshot = std::move(snapshot);
  }
  return map3d_frame_cache;
}

void ApiServer::Impl::greet(LiveSession& client) {
  // Before the hello can reach the client (a write may go out at once): every pose added after
  // the client has read its hello is pushed to it.
  client.poses_from = trajectory ? trajectory->size() : 0;
  const nlohmann::json hello = {{"type", "hello"},
                                {"api", 1},
                                {"map_rate_hz", options.live_map_rate_hz},
                                {"scan_rate_hz", options.live_scan_rate_hz},
                                {"queue_frames", options.live_queue_frames},
                                {"drop_limit", options.live_drop_limit}};
  client.push(FrameKind::kControl, std::make_shared<const std::string>(dump(hello)));
  const auto now = Clock::now();
  if (MapEncodings* map = router.map(); map != nullptr && !map->empty())
    send_map(client, *map, now);
  try {
    if (const std::uint64_t v = backend.objects_version(); v > 0) {
      client.push(FrameKind::kObjects, objects_frame());
      client.objects_version_sent = v;
    }
    if (const auto frame = map3d_frame()) {
      client.push(FrameKind::kMap3d, frame);
      client.map3d_version_sent = map3d_snapshot->version;
    }
  } catch (const std::exception&) {
    // Objects and the 3D map come with the next change.
  }
}

void ApiServer::Impl::send_map(LiveSession& client, MapEncodings& map, Clock::time_point now) {
  LiveQueue::Frame frame = map.live_frame();
  if (client.wants.map_tiles) {
    map_tiles.observe(map);
    const LiveSession::MapHeld held = client.map_received();
    if (held.epoch != 0 && map_tiles.can_update(held.epoch, held.version)) {
      frame = map_tiles.frame_since(held.version);
    }
    client.map_queued({map_tiles.epoch(), map_tiles.version()});
  }
  client.push(FrameKind::kMap, frame);
  client.map_sent = &map.snapshot();
  client.map_version_sent = map.snapshot().version;
  client.map_time = now;
}

LiveQueue::Frame ApiServer::Impl::status_frame() {
  if (!status_cache) {
    nlohmann::json j = router.status_json();
    j["type"] = "status";
    status_cache = std::make_shared<const std::string>(dump(j));
  }
  return status_cache;
}

void ApiServer::Impl::tick() {
  const auto now = Clock::now();
  if (feed != nullptr) {
    feed->drain([this, now](const LiveScanFrame& frame) {
      router.scan().set(frame);
      foxglove.on_scan(frame, now);
    });
  }
  foxglove.tick(now);

  // Poses [from, to) as one frame: a replay at speed adds many per tick, and one frame per
  // pose would fill a fast client's queue as surely as a slow one's.
  auto poses_frame = [this](std::size_t from, std::size_t to) -> LiveQueue::Frame {
    if (from >= to) return nullptr;
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t i = from; i < to; ++i) list.push_back(pose_json(trajectory->at(i)));
    return std::make_shared<const std::string>(
        dump({{"type", "poses"}, {"poses", std::move(list)}}));
  };
  const std::size_t pose_end = trajectory ? trajectory->size() : 0;
  const std::size_t pose_begin = poses_sent;
  poses_sent = pose_end;
  if (live_clients.empty()) return;
  // Their map3d frames carry the map's counts, made on request.
  if (backend.map3d_enabled()) backend.request_map3d(pipeline::kMap3dOccupied);
  const LiveQueue::Frame poses = poses_frame(pose_begin, pose_end);

  MapEncodings* map = nullptr;
  LiveQueue::Frame objects, map3d;
  try {
    map = router.map();
    if (const std::uint64_t v = backend.objects_version(); v > 0) objects = objects_frame();
    map3d = map3d_frame();
  } catch (const std::exception&) {
    // A backend that throws loses this tick's map and objects, not the server.
  }
  LatestScan& scan = router.scan();
  const auto map_period = period(options.live_map_rate_hz);
  const auto scan_period = period(options.live_scan_rate_hz);
  const auto status_period = period(options.live_status_rate_hz);
  status_cache = nullptr;
  // Copy: a push may close a client, which leaves the list when its handlers finish.
  const std::vector<LiveSession*> clients = live_clients;
  for (LiveSession* c : clients) {
    if (map != nullptr && !map->empty() &&
        (c->map_sent != &map->snapshot() || c->map_version_sent != map->snapshot().version) &&
        now - c->map_time >= map_period) {
      send_map(*c, *map, now);
    }
    if (c->wants.status && now - c->status_time >= status_period) {
      c->push(FrameKind::kStatus, status_frame());
      c->status_time = now;
    }
    if (objects && c->objects_version_sent != objects_frame_version) {
      c->push(FrameKind::kObjects, objects);
      c->objects_version_sent = objects_frame_version;
    }
    if (map3d && c->map3d_version_sent != map3d_snapshot->version) {  // one per 3D snapshot
      c->push(FrameKind::kMap3d, map3d);
      c->map3d_version_sent = map3d_snapshot->version;
    }
    if (c->poses_from <= pose_begin) {
      if (poses) c->push(FrameKind::kEvent, poses);
    } else if (const auto own = poses_frame(c->poses_from, pose_end)) {  // joined since last tick
      c->push(FrameKind::kEvent, own);
    }
    c->poses_from = std::max(c->poses_from, pose_end);
    if (!scan.empty() && c->scan_generation_sent != scan.generation() &&
        now - c->scan_time >= scan_period) {
      c->push(FrameKind::kEvent, scan.live_frame());
      c->scan_generation_sent = scan.generation();
      c->scan_time = now;
    }
  }
}

void ApiServer::Impl::shutdown_all() {
  stopping = true;
  beast::error_code ignored;
  acceptor.close(ignored);
  ticker.cancel();
  accept_pause.cancel();
  std::vector<std::shared_ptr<Connection>> open;
  for (auto& [ptr, weak] : connections) {
    if (auto c = weak.lock()) open.push_back(std::move(c));
  }
  for (auto& c : open) c->shutdown();
  foxglove_hub.shutdown_all();
}

void ApiServer::Impl::stop() {
  if (!thread.joinable()) return;
  net::post(ioc, [this] { shutdown_all(); });
  // Normally every connection is gone within the WebSocket close grace; past it, abandon
  // whatever is still pending (its handlers are destroyed with the io_context).
  if (finished.get_future().wait_for(std::chrono::seconds(3)) != std::future_status::ready) {
    ioc.stop();
  }
  thread.join();
}

ApiServer::ApiServer(HttpOptions options, ApiBackend& backend, LiveFeed* feed,
                     const pipeline::TrajectoryLog* trajectory)
    : impl_(std::make_unique<Impl>(std::move(options), backend, feed, trajectory)) {}

ApiServer::~ApiServer() { stop(); }

std::string ApiServer::start() {
  if (impl_->thread.joinable() || impl_->stopping) return "the server was started before";
  return impl_->start();
}

std::uint16_t ApiServer::port() const { return impl_->bound_port.load(std::memory_order_acquire); }
void ApiServer::stop() { impl_->stop(); }
void ApiServer::record_to(foxglove::MessageSink* sink) { impl_->foxglove.set_recorder(sink); }

void ApiServer::finish_recording() {
  if (!impl_->thread.joinable()) {
    impl_->foxglove.set_recorder(nullptr);
    return;
  }
  std::promise<void> done;
  net::post(impl_->ioc, [this, &done] {
    Impl& s = *impl_;
    // What the feed still holds, then the final state, then no more.
    if (s.feed != nullptr) {
      s.feed->drain([&s](const LiveScanFrame& frame) {
        s.router.scan().set(frame);
        s.foxglove.on_scan(frame, Clock::now());
      });
    }
    s.foxglove.flush();
    s.foxglove.set_recorder(nullptr);
    done.set_value();
  });
  done.get_future().wait();
}
const HttpCounters& ApiServer::counters() const { return impl_->counters; }
const HttpOptions& ApiServer::options() const { return impl_->options; }

}  // namespace refmap::daemon::http
