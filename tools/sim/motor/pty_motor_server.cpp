#include "tools/sim/motor/pty_motor_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace refmap::sim::motor {

namespace m = refmap::motor;
using Clock = std::chrono::steady_clock;

struct PtyMotorServer::Impl {
  explicit Impl(PtyMotorServerOptions o)
      : options(std::move(o)), start(Clock::now()), emulator(options.servo, 0.0) {}

  PtyMotorServerOptions options;
  const Clock::time_point start;
  mutable std::mutex mutex;  // guards emulator (the serving thread vs. state()/injections)
  Xm430Emulator emulator;
  PtyMotorCounters counters;
  std::atomic<double> angle{0.0};
  std::atomic<bool> stopping{false};
  std::atomic<unsigned> drop_pending{0}, corrupt_pending{0};
  std::atomic<std::int64_t> unplug_request_ms{-1};  // replug delay of a pending unplug
  std::atomic<bool> is_plugged{false};
  std::thread thread;

  int master = -1, slave = -1;
  m::PacketParser parser;
  m::PacketBuffer reply;
  std::uint64_t reply_count = 0;
  bool scheduled_unplug_done = false;
  bool schedule_blocking = false;

  double now_s() const { return std::chrono::duration<double>(Clock::now() - start).count(); }
  void log(const std::string& line) const {
    if (options.log) options.log(line);
  }

  void open_pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0)
      throw std::runtime_error(std::string("motor emulator: posix_openpt: ") +
                               std::strerror(errno));
    std::array<char, 128> name{};
    if (::ptsname_r(master, name.data(), name.size()) != 0)
      throw std::runtime_error("motor emulator: ptsname_r failed");
    // The emulator keeps a slave descriptor open: the pty's raw settings persist and the master
    // does not see a hang-up while no client has the port open.
    slave = ::open(name.data(), O_RDWR | O_NOCTTY);
    if (slave < 0)
      throw std::runtime_error("motor emulator: cannot open " + std::string(name.data()));
    termios tio{};
    ::tcgetattr(slave, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave, TCSANOW, &tio);
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
    const std::string temp = options.link_path + ".tmp";
    ::unlink(temp.c_str());
    if (::symlink(name.data(), temp.c_str()) != 0 ||
        std::rename(temp.c_str(), options.link_path.c_str()) != 0)
      throw std::runtime_error("motor emulator: cannot create the symlink " + options.link_path);
    parser.reset();
    counters.ptys.fetch_add(1);
    is_plugged.store(true);
    log("motor: serving " + std::string(name.data()) + " at " + options.link_path);
  }

  void close_pty() {
    if (master >= 0) ::close(master);
    if (slave >= 0) ::close(slave);
    master = slave = -1;
    ::unlink(options.link_path.c_str());
    is_plugged.store(false);
  }

  void serve_bytes() {
    std::array<std::uint8_t, 512> buf{};
    for (;;) {
      const ssize_t n = ::read(master, buf.data(), buf.size());
      if (n <= 0) return;  // EAGAIN: drained
      std::span<const std::uint8_t> in(buf.data(), static_cast<std::size_t>(n));
      while (!in.empty()) {
        in = in.subspan(parser.feed(in));
        while (auto packet = parser.next()) {
          counters.packets.fetch_add(1);
          {
            std::lock_guard lock(mutex);
            emulator.handle(*packet, now_s(), reply);
          }
          if (!reply.empty()) send_reply();
        }
      }
      counters.garbage_bytes.store(parser.counters().garbage_bytes);
    }
  }

  static bool take(std::atomic<unsigned>& pending) {
    unsigned v = pending.load();
    while (v > 0 && !pending.compare_exchange_weak(v, v - 1)) {
    }
    return v > 0;
  }

  void send_reply() {
    ++reply_count;
    const MotorFaults& f = options.faults;
    if (take(drop_pending) || (f.drop_every > 0 && reply_count % f.drop_every == 0)) {
      counters.dropped.fetch_add(1);
      return;
    }
    if (take(corrupt_pending) || (f.bad_crc_every > 0 && reply_count % f.bad_crc_every == 0)) {
      reply.mutable_bytes().back() ^= 0x5A;  // the CRC's high byte
      counters.corrupted.fetch_add(1);
    }
    const auto bytes = reply.bytes();
    std::size_t at = 0;
    while (at < bytes.size()) {
      const ssize_t n = ::write(master, bytes.data() + at, bytes.size() - at);
      if (n <= 0) {
        if (n < 0 && errno == EAGAIN) {
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
          continue;
        }
        return;
      }
      at += static_cast<std::size_t>(n);
    }
    counters.replies.fetch_add(1);
  }

  void scheduled_faults(double t) {
    const MotorFaults& f = options.faults;
    if (f.stall_seconds > 0.0) {
      const bool block = t >= f.stall_after_s && t < f.stall_after_s + f.stall_seconds;
      if (block != schedule_blocking) {
        schedule_blocking = block;
        std::lock_guard lock(mutex);
        emulator.set_blocked(block);
        log(block ? "motor: shaft blocked (stall fault)" : "motor: shaft free again");
      }
    }
    if (f.unplug_after_s > 0.0 && !scheduled_unplug_done && t >= f.unplug_after_s) {
      scheduled_unplug_done = true;
      unplug_request_ms.store(static_cast<std::int64_t>(f.replug_seconds * 1000.0));
    }
  }

  void run() {
    Clock::time_point replug_at{};
    while (!stopping.load()) {
      const double t = now_s();
      scheduled_faults(t);
      if (const std::int64_t delay = unplug_request_ms.exchange(-1); delay >= 0 && master >= 0) {
        close_pty();
        counters.unplugs.fetch_add(1);
        replug_at = Clock::now() + std::chrono::milliseconds(delay);
        log("motor: unplugged for " + std::to_string(delay) + " ms");
      }
      if (master < 0) {
        if (Clock::now() >= replug_at) {
          try {
            open_pty();
          } catch (const std::exception& e) {
            log(e.what());
            replug_at = Clock::now() + std::chrono::milliseconds(100);
          }
        }
      } else {
        pollfd p{master, POLLIN, 0};
        if (::poll(&p, 1, 2) > 0 && (p.revents & POLLIN)) serve_bytes();
      }
      if (master < 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      std::lock_guard lock(mutex);
      emulator.advance(now_s());
      angle.store(emulator.angle_rad());
    }
  }
};

PtyMotorServer::PtyMotorServer(PtyMotorServerOptions options) {
  if (options.link_path.empty()) throw std::runtime_error("motor emulator: no symlink path");
  impl_ = std::make_unique<Impl>(std::move(options));
  impl_->open_pty();
  impl_->angle.store(impl_->emulator.angle_rad());
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

PtyMotorServer::~PtyMotorServer() { stop(); }

void PtyMotorServer::stop() {
  if (!impl_ || impl_->stopping.exchange(true)) return;
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->close_pty();
}

const std::string& PtyMotorServer::link_path() const { return impl_->options.link_path; }
double PtyMotorServer::angle_rad() const { return impl_->angle.load(); }
Xm430State PtyMotorServer::state() const {
  std::lock_guard lock(impl_->mutex);
  impl_->emulator.advance(impl_->now_s());
  return impl_->emulator.state();
}
const PtyMotorCounters& PtyMotorServer::counters() const { return impl_->counters; }
void PtyMotorServer::drop_replies(unsigned n) { impl_->drop_pending.fetch_add(n); }
void PtyMotorServer::corrupt_replies(unsigned n) { impl_->corrupt_pending.fetch_add(n); }
void PtyMotorServer::set_blocked(bool blocked) {
  std::lock_guard lock(impl_->mutex);
  impl_->emulator.advance(impl_->now_s());
  impl_->emulator.set_blocked(blocked);
}
void PtyMotorServer::set_temperature(std::uint8_t celsius) {
  std::lock_guard lock(impl_->mutex);
  impl_->emulator.set_temperature(celsius);
}
void PtyMotorServer::set_hardware_error(std::uint8_t bits) {
  std::lock_guard lock(impl_->mutex);
  impl_->emulator.advance(impl_->now_s());
  impl_->emulator.set_hardware_error(bits);
}
void PtyMotorServer::expire_watchdog() {
  std::lock_guard lock(impl_->mutex);
  impl_->emulator.advance(impl_->now_s());
  impl_->emulator.expire_watchdog();
}
void PtyMotorServer::unplug(std::chrono::milliseconds replug_after) {
  impl_->unplug_request_ms.store(replug_after.count());
}
bool PtyMotorServer::plugged() const { return impl_->is_plugged.load(); }

}  // namespace refmap::sim::motor
