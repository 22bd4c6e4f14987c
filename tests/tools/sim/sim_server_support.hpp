// Test doubles for the refmap-sim server tests: a renderer with known ranges, a reply
// collector over the lead's ReplyParser, and a raw POSIX loopback client.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "drivers/scip/reply_parser.hpp"
#include "tools/sim/sensor_state.hpp"

namespace refmap::sim::testing {

// Step s of the scan starting at scene time t: echo k at 1000 + s + 100 k + (t in 25 ms periods)
// mm, intensity 500 + s; 1 + s % 3 echoes. Override `step` for other patterns.
class FakeRenderer final : public ScanRenderer {
 public:
  std::function<scip::StepEchoes(int step, double t)> step = [](int s, double t) {
    scip::StepEchoes e;
    e.count = static_cast<std::uint8_t>(1 + s % 3);
    const auto period = static_cast<std::uint32_t>(std::lround(t / 0.025));
    for (int k = 0; k < e.count; ++k)
      e.echo[static_cast<std::size_t>(k)] = {
          static_cast<std::uint32_t>(1000 + s + 100 * k) + period,
          static_cast<std::uint32_t>(500 + s)};
    return e;
  };
  double duration = 1e6;              // s: a long trajectory unless a test sets it
  std::vector<double> times;          // scene times rendered
  std::vector<std::uint32_t> stamps;  // stamps announced

  void render(double scene_time_s, std::span<scip::StepEchoes> steps) override {
    times.push_back(scene_time_s);
    for (std::size_t i = 0; i < steps.size(); ++i)
      steps[i] = step(static_cast<int>(i), scene_time_s);
  }
  void stamped(std::uint32_t stamp) override { stamps.push_back(stamp); }
  double duration_s() const override { return duration; }
};

// A decoded reply, copied out of the parser's callback.
struct Decoded {
  std::string echo, status;
  std::optional<scip::Scan> scan;
  scip::KeyValues fields;
  std::optional<std::uint32_t> time_ms;  // TM1
  std::optional<scip::StateInfo> state;  // II
};

class Collector final : public scip::ReplySink {
 public:
  void on_reply(const scip::Reply& r) override {
    Decoded d;
    d.echo = std::string(r.echo);
    d.status = std::string(r.status);
    if (const scip::Scan* s = r.scan()) d.scan = *s;
    d.fields = r.fields;
    if (auto* t = std::get_if<scip::TimeInfo>(&r.body)) d.time_ms = t->timestamp_ms;
    if (auto* st = std::get_if<scip::StateInfo>(&r.body)) d.state = *st;
    replies.push_back(std::move(d));
  }
  void on_error(const scip::ParseError& e) override { errors.push_back(e); }
  std::vector<Decoded> replies;
  std::vector<scip::ParseError> errors;
};

// Feeds the bytes of a SensorState reply and returns what it decoded.
inline std::vector<Decoded> decode(const std::string& bytes) {
  scip::ReplyParser parser;
  Collector c;
  parser.feed(bytes, c);
  return c.replies;
}

// Blocking loopback client with deadlines; everything received is kept in `received`.
class TestClient {
 public:
  explicit TestClient(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~TestClient() { close(); }
  TestClient(const TestClient&) = delete;
  TestClient& operator=(const TestClient&) = delete;

  bool connected() const { return connected_; }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  // Reads until `count` replies were decoded in total, the peer closed, or the timeout.
  bool wait_replies(std::size_t count,
                    std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (sink.replies.size() < count) {
      if (!read_some(end)) return sink.replies.size() >= count;
    }
    return true;
  }
  // Reads until `done()` holds, the peer closed, or the timeout.
  bool wait_until(const std::function<bool()>& done,
                  std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (!read_some(end)) return done();
    }
    return true;
  }
  // Reads until the peer closes (true) or the timeout (false).
  bool wait_closed(std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (read_some(end)) {
    }
    return closed_;
  }
  bool closed() const { return closed_; }

  std::string received;
  scip::ReplyParser parser;
  Collector sink;
  std::vector<std::chrono::steady_clock::time_point> reply_times;  // host time per reply

 private:
  bool read_some(std::chrono::steady_clock::time_point end) {
    if (closed_ || fd_ < 0) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      closed_ = true;
      return false;
    }
    received.append(buf, static_cast<std::size_t>(n));
    const std::size_t before = sink.replies.size();
    parser.feed(std::string_view(buf, static_cast<std::size_t>(n)), sink);
    for (std::size_t i = before; i < sink.replies.size(); ++i)
      reply_times.push_back(std::chrono::steady_clock::now());
    return true;
  }

  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
};

}  // namespace refmap::sim::testing
