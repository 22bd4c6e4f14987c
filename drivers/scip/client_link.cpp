// The client's socket: deadlines, reads and writes, replies to commands, connect and quit.
#include <spdlog/spdlog.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/write.hpp>

#include "drivers/scip/client_impl.hpp"

namespace refmap::scip {
namespace {
namespace asio = boost::asio;
}  // namespace

void Client::Impl::arm(Clock::duration timeout) {
  timed_out = false;
  const std::uint64_t generation = ++deadline_generation;
  deadline.expires_after(timeout);
  deadline.async_wait([this, generation](const error_code& ec) {
    if (ec || generation != deadline_generation) return;
    timed_out = true;
    error_code ignored;
    socket.cancel(ignored);
  });
}

void Client::Impl::disarm() {
  ++deadline_generation;
  deadline.cancel();
}

void Client::Impl::on_stop() {
  stopping = true;
  error_code ignored;
  socket.cancel(ignored);
  resolver.cancel();
  pause.cancel();
}

auto Client::Impl::read_some(Clock::duration timeout, std::size_t& n) -> awaitable<error_code> {
  error_code ec;
  arm(timeout);
  n = co_await socket.async_read_some(asio::buffer(buffer), with_ec(ec));
  disarm();
  chunk_ns = now_ns();
  if (n > 0) {
    counters.bytes += n;
    if (tap) tap->on_bytes(Direction::FromSensor, chunk_ns, std::string_view(buffer.data(), n));
  }
  co_return ec;
}

auto Client::Impl::read_chunk(Clock::duration timeout, std::size_t& n) -> awaitable<bool> {
  const error_code ec = co_await read_some(timeout, n);
  if (stopping) co_return false;
  if (ec && !timed_out) link_error = ec;
  co_return !ec;
}

auto Client::Impl::send(std::string_view text) -> awaitable<bool> {
  if (stopping && text != "QT\n") co_return false;
  if (tap) tap->on_bytes(Direction::ToSensor, now_ns(), text);
  error_code ec;
  arm(options.reply_timeout);
  co_await asio::async_write(socket, asio::buffer(text.data(), text.size()), with_ec(ec));
  disarm();
  if (ec && !timed_out) link_error = ec;
  co_return !ec;
}

auto Client::Impl::wait(Clock::duration d) -> awaitable<bool> {
  if (stopping) co_return false;
  error_code ec;
  pause.expires_after(d);
  co_await pause.async_wait(with_ec(ec));
  co_return !stopping;
}

auto Client::Impl::await_reply(std::string_view echo) -> awaitable<std::optional<OwnedReply>> {
  const auto until = Clock::now() + options.reply_timeout;
  for (;;) {
    while (!pending.empty()) {
      OwnedReply r = std::move(pending.front());
      pending.pop_front();
      if (r.echo == echo) co_return r;
    }
    const auto left = until - Clock::now();
    std::size_t n = 0;
    if (left <= Clock::duration::zero() || !co_await read_chunk(left, n)) {
      if (!stopping) {
        spdlog::warn(
            "scip {}: no answer to {} ({})", name, echo,
            timed_out || left <= Clock::duration::zero() ? "timeout" : link_error.message());
      }
      co_return std::nullopt;
    }
    feed(std::string_view(buffer.data(), n));
  }
}

// Sends a command and waits for its reply; logs a status other than 00/99.
auto Client::Impl::command(std::string_view line) -> awaitable<std::optional<OwnedReply>> {
  if (!co_await send(line)) co_return std::nullopt;
  auto reply = co_await await_reply(line.substr(0, line.size() - 1));
  if (reply && !reply->ok())
    spdlog::warn("scip {}: {}", name, describe_status(reply->echo, reply->status));
  co_return reply;
}

auto Client::Impl::connect() -> awaitable<bool> {
  error_code ec;
  tcp::endpoint endpoint;
  const auto address = asio::ip::make_address(options.host, ec);
  if (!ec) {
    endpoint = tcp::endpoint(address, options.port);
  } else {
    const auto results =
        co_await resolver.async_resolve(options.host, std::to_string(options.port), with_ec(ec));
    if (stopping) co_return false;
    if (ec || results.empty()) {
      spdlog::warn("scip {}: cannot resolve: {}", name, ec ? ec.message() : "no address");
      co_return false;
    }
    endpoint = *results.begin();
  }
  socket.open(endpoint.protocol(), ec);
  if (ec) co_return false;
  arm(options.connect_timeout);
  co_await socket.async_connect(endpoint, with_ec(ec));
  disarm();
  if (stopping || ec) {
    if (!stopping) {
      spdlog::warn("scip {}: connect failed: {}", name, timed_out ? "timeout" : ec.message());
    }
    close();
    co_return false;
  }
  socket.set_option(tcp::no_delay(true), ec);
  if (tap) tap->on_connected(now_ns());
  co_return true;
}

void Client::Impl::close() {
  error_code ignored;
  socket.shutdown(tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
}

auto Client::Impl::quit() -> awaitable<void> {
  // Closing a socket whose scans are still unread makes the kernel answer with RST, and the
  // sensor (or any peer) may then lose the QT it has not read yet, leaving the laser on. So the
  // scans in flight are read, as replies outside a stream, and dropped until QT's own reply or
  // the reply timeout.
  streaming = false;
  pending.clear();
  handshake_bytes.clear();
  handshake_base = parser.offset();
  if (!co_await send("QT\n")) co_return;
  for (const auto until = Clock::now() + options.reply_timeout; Clock::now() < until;) {
    std::size_t n = 0;
    const error_code ec = co_await read_some(until - Clock::now(), n);
    feed(std::string_view(buffer.data(), n));
    for (; !pending.empty(); pending.pop_front()) {
      if (pending.front().echo == "QT") co_return;
    }
    if (ec) co_return;
  }
}

}  // namespace refmap::scip
