#include "tools/sim/server.hpp"

#include <array>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <utility>

#include "drivers/scip/reply_encoder.hpp"

namespace refmap::sim {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using boost::system::error_code;

constexpr std::size_t kMaxQueuedBytes = 256 * 1024;  // stop reading requests beyond this

Clock::duration host_seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Closes with an RST (SO_LINGER 0): the client sees the connection refused/reset at once.
void reset_socket(tcp::socket& socket) {
  error_code ec;
  socket.set_option(tcp::socket::linger(true, 0), ec);
  socket.close(ec);
}

}  // namespace

struct Server::Impl : std::enable_shared_from_this<Impl> {
  struct Session {
    explicit Session(tcp::socket s) : socket(std::move(s)), timer(socket.get_executor()) {}
    tcp::socket socket;
    asio::steady_timer timer;
    std::array<char, 4096> rx{};
    std::string line;         // request being received
    bool discarding = false;  // an over-long request line: skipped to its terminator
    bool last_cr = false;     // CR seen: an LF right after it belongs to the same terminator
    std::string writing, queued;
    bool write_busy = false;
    bool slot_due = false;  // a scan period fired while the previous write was in flight
    bool reading_paused = false;
    bool close_after_flush = false;
    bool stalled = false;
    Clock::time_point accepted;
    Clock::time_point deadline;  // host time of the next scan period
    std::uint64_t scans = 0;     // scans sent in this session
  };

  Impl(asio::io_context& context, ScanRenderer& renderer, ServerConfig c)
      : io(context),
        config(std::move(c)),
        state(renderer, config.sensor),
        byte_faults(config.faults),
        acceptor(context),
        started(Clock::now()) {
    const tcp::endpoint endpoint(asio::ip::make_address(config.address), config.port);
    acceptor.open(endpoint.protocol());
    acceptor.set_option(tcp::acceptor::reuse_address(true));
    acceptor.bind(endpoint);
    acceptor.listen(1);
  }

  void log(const std::string& message) const {
    if (config.log) config.log(message);
  }

  Clock::duration period() const {
    if (config.speed <= 0.0) return Clock::duration::zero();
    return host_seconds(kScanPeriodMs / 1000.0 / config.speed);
  }

  void sync_host_clock() {
    if (config.clock != ClockMode::host) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
    const double speed = config.speed > 0.0 ? config.speed : 1.0;
    state.advance_to(static_cast<std::uint64_t>(elapsed * speed * 1000.0));
  }

  void accept() {
    acceptor.async_accept([self = shared_from_this()](error_code ec, tcp::socket socket) {
      if (self->stopped) return;
      if (!ec) self->on_accept(std::move(socket));
      self->accept();
    });
  }

  void on_accept(tcp::socket socket) {
    if (Clock::now() - started < host_seconds(config.faults.refuse_seconds)) {
      ++counters.faults.refused;
      log("connection refused (--refuse-seconds)");
      reset_socket(socket);
      return;
    }
    if (session) {  // one client at a time, as the sensor
      ++counters.rejected;
      log("second connection rejected: a client is connected");
      reset_socket(socket);
      return;
    }
    error_code ec;
    socket.set_option(tcp::no_delay(true), ec);
    session = std::make_shared<Session>(std::move(socket));
    session->accepted = Clock::now();
    state.begin_session();
    ++counters.sessions;
    log("client connected");
    read(session);
  }

  void read(const std::shared_ptr<Session>& s) {
    s->socket.async_read_some(asio::buffer(s->rx),
                              [self = shared_from_this(), s](error_code ec, std::size_t n) {
                                if (s != self->session) return;
                                if (ec) return self->close_session("client closed the link");
                                self->on_bytes(s, n);
                              });
  }

  // Spec 2.3: a request ends in LF, CR or CR LF.
  void on_bytes(const std::shared_ptr<Session>& s, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const char c = s->rx[i];
      if (c == '\n' && s->last_cr) {
        s->last_cr = false;
        continue;
      }
      s->last_cr = c == '\r';
      if (c == '\r' || c == '\n') {
        if (!s->discarding) on_request(s);
        s->line.clear();
        s->discarding = false;
        if (s->close_after_flush) break;
        continue;
      }
      if (s->discarding) continue;
      if (s->line.size() >= kMaxRequestLine) {  // spec 3.3.1: Error-command-long
        scip::append_status_reply(s->queued, s->line, "0D");
        s->line.clear();
        s->discarding = true;
        continue;
      }
      s->line.push_back(c);
    }
    flush(s);
    if (s != session) return;
    if (s->close_after_flush) return;
    if (s->queued.size() > kMaxQueuedBytes) {
      s->reading_paused = true;  // resumed once the client reads its replies
    } else {
      read(s);
    }
  }

  void on_request(const std::shared_ptr<Session>& s) {
    sync_host_clock();
    const bool booting = Clock::now() - s->accepted < host_seconds(config.faults.tm0_fail_seconds);
    state.set_tm0_blocked(booting);
    if (booting && s->line.rfind("TM0", 0) == 0) ++counters.faults.tm0_failures;
    const bool was_streaming = state.streaming();
    state.handle_request(s->line, s->queued);
    ++counters.requests;
    if (state.reboot_requested()) {
      log("RB: rebooting, link dropped");
      s->close_after_flush = true;
      return;
    }
    if (!was_streaming && state.streaming()) {
      s->deadline = Clock::now();
      arm_period(s);
    }
  }

  void arm_period(const std::shared_ptr<Session>& s) {
    s->deadline += period();
    const auto now = Clock::now();
    if (s->deadline < now - std::chrono::seconds(1)) s->deadline = now;  // no catch-up burst
    s->timer.expires_at(s->deadline);
    s->timer.async_wait([self = shared_from_this(), s](error_code ec) {
      if (ec || s != self->session) return;
      if (s->write_busy) {
        s->slot_due = true;  // the next scan is written only when the previous one is out
        return;
      }
      self->run_period(s);
    });
  }

  void run_period(const std::shared_ptr<Session>& s) {
    if (!state.streaming()) return;
    sync_host_clock();
    const std::size_t begin = s->queued.size();
    const bool sent = state.scan_period(s->queued);
    if (state.trajectory_ended()) {
      log("trajectory ended (--once)");
      s->close_after_flush = true;
      flush(s);
      return;
    }
    if (sent) {
      ++s->scans;
      ++counters.scans_sent;
      byte_faults.corrupt_data_checks(s->queued, begin, counters.faults);
      byte_faults.maybe_garbage(counters.scans_sent, s->queued, counters.faults);
      const FaultConfig& f = config.faults;
      if (f.drop_after > 0 && s->scans == f.drop_after) {
        ++counters.faults.drops;
        log("dropping the link (--drop-after)");
        s->close_after_flush = true;
      }
      if (f.stall_after > 0 && s->scans == f.stall_after && !s->stalled) {
        s->stalled = true;
        ++counters.faults.stalls;
        log("stalling (--stall-after)");
        // The silence starts now: a schedule that is behind (speed 0, a slow host) would
        // otherwise shorten it by the lag.
        s->deadline = std::max(s->deadline, Clock::now()) + host_seconds(f.stall_seconds);
      }
    }
    flush(s);
    if (s == session && !s->close_after_flush) arm_period(s);
  }

  void flush(const std::shared_ptr<Session>& s) {
    if (s != session || s->write_busy) return;
    if (s->queued.empty()) {
      if (s->close_after_flush) close_session("link closed");
      return;
    }
    std::swap(s->writing, s->queued);
    s->queued.clear();
    s->write_busy = true;
    asio::async_write(s->socket, asio::buffer(s->writing),
                      [self = shared_from_this(), s](error_code ec, std::size_t n) {
                        if (s != self->session) return;
                        s->write_busy = false;
                        if (ec) return self->close_session("write failed");
                        self->counters.bytes_sent += n;
                        if (s->slot_due) {
                          s->slot_due = false;
                          self->run_period(s);
                        }
                        self->flush(s);
                        if (s == self->session && s->reading_paused &&
                            s->queued.size() <= kMaxQueuedBytes && !s->close_after_flush) {
                          s->reading_paused = false;
                          self->read(s);
                        }
                      });
  }

  void close_session(const char* reason) {
    if (!session) return;
    log(std::string("session closed: ") + reason);
    error_code ec;
    session->timer.cancel();
    session->socket.shutdown(tcp::socket::shutdown_both, ec);
    session->socket.close(ec);
    session.reset();
    if (state.trajectory_ended() && !finished) {
      finished = true;
      close_acceptor();
      if (finished_callback) finished_callback();
    }
  }

  void close_acceptor() {
    stopped = true;
    error_code ec;
    acceptor.close(ec);
  }

  asio::io_context& io;
  ServerConfig config;
  SensorState state;
  ByteFaults byte_faults;
  tcp::acceptor acceptor;
  Clock::time_point started;
  ServerCounters counters;
  std::shared_ptr<Session> session;
  bool stopped = false;
  bool finished = false;
  std::function<void()> finished_callback;
};

Server::Server(boost::asio::io_context& io, ScanRenderer& renderer, ServerConfig config)
    : impl_(std::make_shared<Impl>(io, renderer, std::move(config))) {
  impl_->accept();
}

Server::~Server() {
  impl_->close_acceptor();
  impl_->close_session("server shut down");
}

std::uint16_t Server::port() const {
  error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

void Server::stop() {
  asio::post(impl_->io, [impl = impl_] {
    impl->close_acceptor();
    impl->close_session("server stopped");
  });
}

bool Server::finished() const { return impl_->finished; }
void Server::on_finished(std::function<void()> callback) {
  impl_->finished_callback = std::move(callback);
}
const ServerCounters& Server::counters() const { return impl_->counters; }

}  // namespace refmap::sim
