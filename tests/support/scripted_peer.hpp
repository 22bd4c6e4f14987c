// A scripted SCIP 2.0 sensor on 127.0.0.1 (ephemeral port) for tests: a real TCP server on its
// own thread (Boost.Asio) that answers like a UTM-30LX-EW with real bytes.
//
//   ScriptedPeer peer;                       // listening; peer.port() for the client
//   ScriptedPeer late({.listen = false});    // port reserved but refusing; late.listen() later
//
// It answers VV/PP/II (encoder defaults or raw replies, e.g. from a real capture through
// reply_from_capture), QT, BM, RS/RT, TM0/TM1/TM2 (a sensor clock running with the host clock
// from `first_stamp_ms`), and every measurement command (single shot: one scan; continuous: a
// scan every `scan_period` with the stamp advancing `stamp_step_ms`, 99 status, remaining
// count in the echo). Unknown commands get 0E. Each connection follows a ConnectionScript
// (close after N scans, stall, corrupt a check character, skip scans); the last script
// repeats for later connections. Scan content is a deterministic function of the scan's
// peer-wide index (scan_steps), and step 0's range is 1000 + index so a receiver can tell which
// scan it got. Observations (commands, counts) are thread-safe; wait_for() blocks on them.
#pragma once

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <istream>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "drivers/scip/command.hpp"
#include "drivers/scip/encoding.hpp"
#include "drivers/scip/reply.hpp"
#include "drivers/scip/reply_encoder.hpp"
#include "tests/support/timeout_scale.hpp"

#include "drivers/scip/client.hpp"

namespace refmap::testing {

// What one connection does. Scan numbers count from 0 within the connection.
struct ConnectionScript {
  int close_after_scans = -1;   // close the connection once this many scans were sent
  int stall_after_scans = -1;   // then go silent: no scans, no answers, link kept open
  int corrupt_scan = -1;        // this scan's first data line gets a wrong check character
  std::vector<int> skip_scans;  // these scans are not sent, their stamp slot passes (drops)
  // A continuous request's acknowledgement and this many first scans go out in one write, as a
  // sensor streaming at once (or refmap-sim at --speed 0) puts them in one TCP segment.
  int scans_with_start = 0;
};

struct PeerOptions {
  bool listen = true;  // false: bound but not listening (connection refused) until listen()
  std::chrono::microseconds scan_period{5000};  // wall-clock time between scan replies
  std::uint32_t stamp_step_ms = 25;            // sensor stamp advance per scan (2400 rpm)
  std::uint32_t first_stamp_ms = 0x123456;     // sensor clock when the peer starts
  std::string protocol = "SCIP 2.0";           // PROT of the default VV reply
  std::string vv_reply, pp_reply, ii_reply;    // complete raw replies; empty: defaults
  int tm0_failures = 0;                        // TM0 answered with tm0_fail_status this often
  std::string tm0_fail_status = "0M";
  std::vector<ConnectionScript> connections;   // per connection; the last repeats
};

class ScriptedPeer {
 public:
  explicit ScriptedPeer(PeerOptions options = {})
      : options_(std::move(options)), epoch_(std::chrono::steady_clock::now()) {
    using boost::asio::ip::tcp;
    acceptor_.open(tcp::v4());
    acceptor_.set_option(tcp::acceptor::reuse_address(true));
    acceptor_.bind(tcp::endpoint(boost::asio::ip::address_v4::loopback(), 0));
    port_ = acceptor_.local_endpoint().port();
    if (options_.listen) start_listening();
    thread_ = std::thread([this] { io_.run(); });
  }

  ~ScriptedPeer() {
    boost::asio::post(io_, [this] {
      boost::system::error_code ignored;
      acceptor_.close(ignored);
      if (auto s = session_.lock()) s->close();
      work_.reset();
    });
    thread_.join();
  }

  ScriptedPeer(const ScriptedPeer&) = delete;
  ScriptedPeer& operator=(const ScriptedPeer&) = delete;

  std::uint16_t port() const { return port_; }
  void listen() {
    boost::asio::post(io_, [this] { start_listening(); });
  }
  // Sends raw bytes on the current connection (e.g. garbage mid-stream).
  void inject(std::string bytes) {
    boost::asio::post(io_, [this, b = std::move(bytes)]() mutable {
      if (auto s = session_.lock()) s->send(std::move(b));
    });
  }

  // Every request line received (terminator stripped; "" for a bare LF), all connections.
  std::vector<std::string> commands() const {
    std::lock_guard lock(mutex_);
    return commands_;
  }
  int connections() const {
    std::lock_guard lock(mutex_);
    return connections_;
  }
  int scans_sent() const {
    std::lock_guard lock(mutex_);
    return scans_sent_;
  }
  // Waits until `done()` holds (it may call the accessors above), re-checking whenever the
  // peer records something; false on timeout.
  bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout) const {
    const auto until = std::chrono::steady_clock::now() + scaled(timeout);
    for (;;) {
      std::uint64_t seen;
      {
        std::lock_guard lock(mutex_);
        seen = generation_;
      }
      if (done()) return true;
      bool changed;
      {
        std::unique_lock lock(mutex_);
        changed = changed_.wait_until(lock, until, [&] { return generation_ != seen; });
      }
      // done() takes the lock itself: it is called with the lock released.
      if (!changed) return done();
    }
  }

  // The sensor clock (ms, raw 24-bit) at host steady time `t`.
  std::uint32_t sensor_ms_at(std::chrono::steady_clock::time_point t) const {
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t - epoch_).count();
    return static_cast<std::uint32_t>((options_.first_stamp_ms + static_cast<std::uint64_t>(ms)) &
                                      0xffffffu);
  }
  // host - sensor in ns, as a client should estimate it (steady clock).
  std::int64_t true_offset_ns() const {
    const auto epoch_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(epoch_.time_since_epoch()).count();
    return epoch_ns - static_cast<std::int64_t>(options_.first_stamp_ms) * 1'000'000;
  }

  // Deterministic content of the scan with peer-wide index `index`: varied ranges, intensities,
  // error codes and up to three echoes.
  static std::vector<scip::StepEchoes> scan_steps(int index, const scip::MeasurementRequest& r) {
    std::vector<scip::StepEchoes> steps(static_cast<std::size_t>(r.step_count()));
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const auto u = static_cast<std::uint32_t>(i);
      const auto k = static_cast<std::uint32_t>(index);
      scip::StepEchoes& s = steps[i];
      s.count = i % 29 == 7 ? 3 : i % 7 == 3 ? 2 : 1;
      for (std::uint8_t e = 0; e < s.count; ++e) {
        s.echo[e] = {500 + (u * 37 + k * 11 + e * 1500u) % 29000, (u * 13 + k + e) % 4000};
      }
      if (i % 50 == 11) s.echo[0].range_mm = 1;  // "no object" error code
    }
    if (!steps.empty()) steps[0].echo[0].range_mm = 1000 + static_cast<std::uint32_t>(index);
    return steps;
  }

  // The first reply in a raw capture whose echo line is `echo`, through its empty line.
  static std::string reply_from_capture(std::string_view raw, std::string_view echo) {
    std::string head = std::string(echo) + "\n";
    for (std::size_t pos = 0; pos < raw.size();) {
      if (raw.substr(pos, head.size()) == head) {
        const std::size_t end = raw.find("\n\n", pos);
        if (end == std::string_view::npos) break;
        return std::string(raw.substr(pos, end + 2 - pos));
      }
      const std::size_t next = raw.find("\n\n", pos);
      if (next == std::string_view::npos) break;
      pos = next + 2;
    }
    return {};
  }

 private:
  using tcp = boost::asio::ip::tcp;

   class Session : public std::enable_shared_from_this<Session> {
   public:
    Session(ScriptedPeer& peer, tcp::socket socket, ConnectionScript script)
        : peer_(peer), socket_(std::move(socket)), timer_(socket_.get_executor()),
          script_(std::move(script)) {}

    void start() { read(); }

    void close() {
      boost::system::error_code ignored;
      timer_.cancel();
      socket_.shutdown(tcp::socket::shutdown_both, ignored);
      socket_.close(ignored);
    }

    void send(std::string bytes) {
      if (batching_) {
        batch_ += bytes;
        return;
      }
      out_.push_back(std::move(bytes));
      if (out_.size() == 1) write_front();
    }

   private:
    void read() {
      boost::asio::async_read_until(
          socket_, in_, '\n', [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
            if (ec) {
              self->close();
              return;
            }
            std::istream is(&self->in_);
            std::string line;
            std::getline(is, line);
            if (!line.empty() && line.back() == '\r') line.pop_back();
            self->peer_.record_command(line);
            if (!self->silent_) self->handle(line);
            self->read();
          });
    }

    void write_front() {
      if (out_.front().empty()) {  // the close marker
        close();
        out_.clear();
        return;
      }
      boost::asio::async_write(socket_, boost::asio::buffer(out_.front()),
                               [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
                                 if (ec) {
                                   self->close();
                                   return;
                                 }
                                 self->out_.pop_front();
                                 if (!self->out_.empty()) self->write_front();
                               });
    }

    void status(std::string_view echo, std::string_view status) {
      std::string out;
      scip::append_status_reply(out, echo, status);
      send(std::move(out));
    }

    void handle(const std::string& line) {
      const PeerOptions& o = peer_.options_;
      if (line.empty()) return;  // a bare LF (clients drain with it)
      const std::string code = line.substr(0, line.find(';'));
      if (code == "VV" || code == "PP" || code == "II") {
        send(information(code, line));
      } else if (code == "QT") {
        streaming_ = false;
        timer_.cancel();
        tm_mode_ = false;
        status(line, "00");
      } else if (code == "BM") {
        status(line, laser_ ? "02" : "00");
        laser_ = true;
      } else if (code == "RS" || code == "RT") {
        streaming_ = false;
        timer_.cancel();
        tm_mode_ = false;
        laser_ = false;
        status(line, "00");
      } else if (code == "TM0") {
        if (peer_.tm0_failures_left_ > 0) {
          --peer_.tm0_failures_left_;
          status(line, o.tm0_fail_status);
        } else {
          status(line, tm_mode_ ? "02" : "00");
          tm_mode_ = true;
        }
      } else if (code == "TM1") {
        if (!tm_mode_) return status(line, "04");
        std::string out = line + "\n";
        scip::append_checked_line(out, "00");
        std::string t;
        scip::append_encoded(t, peer_.sensor_ms_at(std::chrono::steady_clock::now()), 4);
        scip::append_checked_line(out, t);
        out.push_back('\n');
        send(std::move(out));
      } else if (code == "TM2") {
        status(line, tm_mode_ ? "00" : "03");
        tm_mode_ = false;
      } else if (auto request = scip::parse_measurement_request(line)) {
        measure(line, *request);
      } else {
        status(line, "0E");
      }
    }

    std::string information(const std::string& code, const std::string& line) {
      const PeerOptions& o = peer_.options_;
      const std::string& raw = code == "VV" ? o.vv_reply : code == "PP" ? o.pp_reply : o.ii_reply;
      if (!raw.empty()) return raw;
      std::string out = line + "\n";
      scip::append_checked_line(out, "00");
      if (code == "VV") {
        scip::append_key_value(out, "VEND", "Hokuyo Automatic Co.,Ltd.");
        scip::append_key_value(out, "PROD", "SOKUIKI Sensor TOP-URG UTM-30LX-EW");
        scip::append_key_value(out, "FIRM", "1.1.0(2011-09-30)");
        scip::append_key_value(out, "PROT", o.protocol);
        scip::append_key_value(out, "SERI", "H0000001");
      } else if (code == "PP") {
        scip::append_key_value(out, "MODL", "UTM-30LX-EW");
        scip::append_key_value(out, "DMIN", "23");
        scip::append_key_value(out, "DMAX", "60000");
        scip::append_key_value(out, "ARES", "1440");
        scip::append_key_value(out, "AMIN", "0");
        scip::append_key_value(out, "AMAX", "1080");
        scip::append_key_value(out, "AFRT", "540");
        scip::append_key_value(out, "SCAN", "2400");
      } else {
        scip::append_key_value(out, "MODL", "UTM-30LX-EW");
        scip::append_key_value(out, "LASR", laser_ ? "ON" : "OFF");
        scip::append_key_value(out, "SCSP", "Initial(2400[rpm])");
        scip::append_key_value(out, "MESM", "Measuring by Normal Mode");
        scip::append_key_value(out, "SBPS", "Ethernet 100 [Mbps]");
        char hex[8];
        std::snprintf(hex, sizeof hex, "%06X", peer_.sensor_ms_at(std::chrono::steady_clock::now()));
        scip::append_key_value(out, "TIME", hex);
        scip::append_key_value(out, "STAT", "Stable 000 no error.");
      }
      out.push_back('\n');
      return out;
    }

    void measure(const std::string& line, const scip::MeasurementRequest& r) {
      if (tm_mode_) return status(line, "10");  // no measurement in time-adjust mode
      if (r.end_step > 1080) return status(line, "04");
      if (r.end_step < r.start_step) return status(line, "05");
      request_ = r;
      stamp_ = peer_.sensor_ms_at(std::chrono::steady_clock::now());
      if (!scip::traits(r.kind).continuous) {
        laser_ = true;
        send_scan(line, "00");
        return;
      }
      batching_ = script_.scans_with_start > 0;
      status(line, "00");
      laser_ = true;
      streaming_ = true;
      scan_in_request_ = 0;
      for (int i = 0; i < script_.scans_with_start && streaming_; ++i) emit_next();
      if (batching_) {
        batching_ = false;
        send(std::move(batch_));
        batch_.clear();
      }
      next_tick_ = std::chrono::steady_clock::now();
      tick();
    }

    void tick() {
      next_tick_ += peer_.options_.scan_period;
      timer_.expires_at(next_tick_);
      timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
        if (ec || !self->streaming_ || self->silent_) return;
        self->emit_next();
        if (self->streaming_ && !self->silent_) self->tick();
      });
    }

    void emit_next() {
      const int n = scan_in_connection_;
      if (script_.stall_after_scans >= 0 && n >= script_.stall_after_scans) {
        silent_ = true;
        return;
      }
      scip::MeasurementRequest echo = request_;
      ++scan_in_request_;
      if (request_.num_scans > 0) echo.num_scans = request_.num_scans - scan_in_request_;
      else echo.num_scans = 0;
      const bool skip =
          std::find(script_.skip_scans.begin(), script_.skip_scans.end(), n) != script_.skip_scans.end();
      if (!skip) send_scan(scip::echo_text(echo), "99");
      ++scan_in_connection_;
      stamp_ = (stamp_ + peer_.options_.stamp_step_ms) & 0xffffffu;
      if (request_.num_scans > 0 && echo.num_scans == 0) streaming_ = false;
      if (script_.close_after_scans >= 0 && scan_in_connection_ >= script_.close_after_scans) {
        streaming_ = false;
        send(std::string());  // close once everything is written
      }
    }

    void send_scan(std::string_view echo, std::string_view st) {
      const int index = peer_.next_scan_index();
      const auto steps = scan_steps(index, request_);
      std::string out, scratch;
      scip::append_scan_reply(out, echo, st, stamp_, scip::traits(request_.kind), steps, scratch);
      if (scan_in_connection_ == script_.corrupt_scan) {
        // Line 4 is the first data line: make its check character wrong.
        std::size_t pos = 0;
        for (int i = 0; i < 4; ++i) pos = out.find('\n', pos) + 1;
        char& check = out[pos - 2];
        check = check == 'A' ? 'B' : 'A';
      }
      send(std::move(out));
    }

    ScriptedPeer& peer_;
    tcp::socket socket_;
    boost::asio::steady_timer timer_;
    ConnectionScript script_;
    boost::asio::streambuf in_;
    std::deque<std::string> out_;
    scip::MeasurementRequest request_;
    std::uint32_t stamp_ = 0;
    int scan_in_connection_ = 0, scan_in_request_ = 0;
    bool streaming_ = false, tm_mode_ = false, laser_ = false, silent_ = false;
    bool batching_ = false;  // send() appends to batch_ instead of writing
    std::string batch_;
    std::chrono::steady_clock::time_point next_tick_{};
  };

  void start_listening() {
    boost::system::error_code ec;
    acceptor_.listen(tcp::socket::max_listen_connections, ec);
    if (!ec) accept();
  }

  void accept() {
    acceptor_.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
      if (ec) return;
      int index;
      {
        std::lock_guard lock(mutex_);
        index = connections_++;
        ++generation_;
      }
      changed_.notify_all();
      if (auto old = session_.lock()) old->close();  // one client at a time, like the sensor
      ConnectionScript script;
      if (!options_.connections.empty()) {
        script = options_.connections[std::min<std::size_t>(static_cast<std::size_t>(index),
                                                            options_.connections.size() - 1)];
      }
      auto s = std::make_shared<Session>(*this, std::move(socket), std::move(script));
      session_ = s;
      s->start();
      accept();
    });
  }

  void record_command(const std::string& line) {
    {
      std::lock_guard lock(mutex_);
      commands_.push_back(line);
      ++generation_;
    }
    changed_.notify_all();
  }

  int next_scan_index() {
    int index;
    {
      std::lock_guard lock(mutex_);
      index = scans_sent_++;
      ++generation_;
    }
    changed_.notify_all();
    return index;
  }

  PeerOptions options_;
  std::chrono::steady_clock::time_point epoch_;
  boost::asio::io_context io_;
  std::unique_ptr<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> work_{
      std::make_unique<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>>(
          io_.get_executor())};
  tcp::acceptor acceptor_{io_};
  std::uint16_t port_ = 0;
  std::weak_ptr<Session> session_;
  int tm0_failures_left_ = options_.tm0_failures;
  std::thread thread_;

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::vector<std::string> commands_;
  int connections_ = 0;
  int scans_sent_ = 0;
  std::uint64_t generation_ = 0;  // bumped on every recorded change
};

// Client options for tests against a ScriptedPeer: short timeouts and backoff so reconnects,
// stalls and retries happen within a test's time.
inline scip::ClientOptions fast_client_options(const ScriptedPeer& peer) {
  using namespace std::chrono_literals;
  scip::ClientOptions o;
  o.host = "127.0.0.1";
  o.port = peer.port();
  o.connect_timeout = 500ms;
  o.reply_timeout = 500ms;
  o.stall_timeout = 300ms;
  o.backoff_initial = 10ms;
  o.backoff_max = 80ms;
  o.drain_time = 10ms;
  o.time_sync_queries = 4;
  o.time_sync_timeout = 300ms;
  o.time_sync_retry = 20ms;
  return o;
}

}  // namespace refmap::testing
