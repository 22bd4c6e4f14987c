#include "drivers/motor/dynamixel_motor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/write.hpp>
#include <boost/lockfree/spsc_queue.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "drivers/motor/angle_unwrapper.hpp"
#include "drivers/motor/packet.hpp"
#include "drivers/motor/protocol.hpp"

namespace refmap::motor {

std::string_view to_string(MotorState state) {
  switch (state) {
    case MotorState::Stopped:
      return "stopped";
    case MotorState::Connecting:
      return "connecting";
    case MotorState::Starting:
      return "starting";
    case MotorState::Running:
      return "running";
    case MotorState::Stalled:
      return "stalled";
    case MotorState::OverTemperature:
      return "over-temperature";
    case MotorState::HardwareError:
      return "hardware-error";
  }
  return "unknown";
}

namespace {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

std::int64_t to_ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

enum class Outcome : std::uint8_t { Ok, Timeout, LinkLost, Rejected, Stop };

struct Counters {
  std::atomic<MotorState> state{MotorState::Stopped};
  std::atomic<std::uint64_t> readings{0}, ring_overflows{0}, timeouts{0}, retries{0}, bad_crc{0},
      malformed{0}, status_errors{0}, alerts{0}, stalls{0}, over_temperature{0},
      watchdog_expiries{0}, sessions{0}, reconnects{0}, open_failures{0}, start_failures{0};
  std::atomic<std::uint8_t> hardware_error{0};
  std::atomic<int> temperature_c{-1};
  std::atomic<std::uint16_t> model_number{0};
  std::atomic<double> angle_rad{0.0};
  std::atomic<std::int64_t> last_reading_ns{0};
};

// A status reply as the transaction layer hands it up. `params` lives in the parser.
struct Reply {
  StatusError error{};
  std::span<const std::uint8_t> params;
  std::int64_t send_ns = 0;
  std::int64_t receive_ns = 0;
};

}  // namespace

struct DynamixelMotor::Impl {
  explicit Impl(DynamixelOptions o) : options(std::move(o)), ring(options.ring_capacity) {}

  DynamixelOptions options;
  Counters counters;
  boost::lockfree::spsc_queue<MotorReading> ring;
  std::atomic<double> target_rpm{0.0};
  std::atomic<bool> stop_requested{false};
  std::thread thread;

  // Owned by the thread:
  asio::io_context io;
  asio::serial_port port{io};
  PacketParser parser;
  PacketBuffer request;
  std::array<std::uint8_t, 512> rx{};
  AngleUnwrapper unwrapper;
  std::uint64_t parser_bad_crc_seen = 0, parser_malformed_seen = 0;
  double applied_rpm = 0.0;
  std::uint32_t session = 0;
  std::uint64_t sequence = 0;
  bool have_tick = false;
  std::uint16_t last_tick = 0;
  std::uint64_t motor_time_ms = 0;
  bool stall_ref_valid = false;
  std::int64_t stall_ref_ticks = 0;
  Clock::time_point stall_ref_time{};
  Clock::time_point hardware_retry_at{};
  Clock::time_point next_watchdog_check{};
  std::int32_t last_velocity = 0;

  void set_state(MotorState s) { counters.state.store(s); }
  MotorState state() const { return counters.state.load(); }

  // --- link -----------------------------------------------------------------------------

  bool open_port() {
    boost::system::error_code ec;
    port.open(options.device, ec);
    if (ec) {
      counters.open_failures.fetch_add(1);
      spdlog::debug("motor: cannot open {}: {}", options.device, ec.message());
      return false;
    }
    const int fd = port.native_handle();
    // Exclusive: a second process opening the servo's port would interleave packets.
    if (::ioctl(fd, TIOCEXCL) != 0) {
      spdlog::warn("motor: {}: TIOCEXCL failed: {}", options.device, std::strerror(errno));
      close_port();
      counters.open_failures.fetch_add(1);
      return false;
    }
    port.set_option(asio::serial_port::baud_rate(options.baud), ec);
    if (!ec) port.set_option(asio::serial_port::character_size(8), ec);
    if (!ec) port.set_option(asio::serial_port::parity(asio::serial_port::parity::none), ec);
    if (!ec) port.set_option(asio::serial_port::stop_bits(asio::serial_port::stop_bits::one), ec);
    if (!ec)
      port.set_option(asio::serial_port::flow_control(asio::serial_port::flow_control::none), ec);
    termios tio{};
    if (ec || ::tcgetattr(fd, &tio) != 0) {
      spdlog::warn("motor: {}: cannot configure the port", options.device);
      close_port();
      counters.open_failures.fetch_add(1);
      return false;
    }
    ::cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    tio.c_cc[VMIN] = 1;
    tio.c_cc[VTIME] = 0;
    ::tcsetattr(fd, TCSANOW, &tio);
    ::tcflush(fd, TCIOFLUSH);
    parser.reset();
    return true;
  }

  void close_port() {
    boost::system::error_code ec;
    if (port.is_open()) port.close(ec);
  }

  void sync_parser_counters() {
    const ParserCounters& c = parser.counters();
    counters.bad_crc.fetch_add(c.bad_crc - parser_bad_crc_seen);
    counters.malformed.fetch_add(c.malformed - parser_malformed_seen);
    parser_bad_crc_seen = c.bad_crc;
    parser_malformed_seen = c.malformed;
  }

  void feed(std::size_t n) {
    std::span<const std::uint8_t> in(rx.data(), n);
    while (!in.empty()) {
      in = in.subspan(parser.feed(in));
      // Only called with no reply awaited: whatever is complete is stale.
      if (!in.empty())
        while (parser.next()) {
        }
    }
  }

  // Whatever arrived since the last transaction (a late reply after a timeout) is dropped, so
  // it cannot be taken for the answer to the next request.
  Outcome drain_input() {
    const int fd = port.native_handle();
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      const int r = ::poll(&p, 1, 0);
      if (r == 0) break;
      if (r < 0) return errno == EINTR ? Outcome::Ok : Outcome::LinkLost;
      if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) return Outcome::LinkLost;
      const ssize_t n = ::read(fd, rx.data(), rx.size());
      if (n <= 0) return Outcome::LinkLost;
      feed(static_cast<std::size_t>(n));
    }
    while (parser.next()) {
    }
    sync_parser_counters();
    // A stale reply's first half would otherwise swallow the start of the next reply.
    parser.reset();
    return Outcome::Ok;
  }

  Outcome read_some_until(Clock::time_point deadline, std::size_t& n) {
    boost::system::error_code result = asio::error::would_block;
    n = 0;
    port.async_read_some(asio::buffer(rx), [&](const boost::system::error_code& ec, std::size_t k) {
      result = ec;
      n = k;
    });
    io.restart();
    io.run_until(deadline);
    if (result == asio::error::would_block) {
      boost::system::error_code ignored;
      port.cancel(ignored);
      io.restart();
      io.run();
    }
    if (!result) return Outcome::Ok;
    if (result == asio::error::operation_aborted) return Outcome::Timeout;
    return Outcome::LinkLost;
  }

  Outcome await_reply(Clock::time_point deadline, Reply& reply) {
    for (;;) {
      while (auto packet = parser.next()) {
        if (!packet->is_status() || packet->id != options.id) continue;
        reply.error = packet->error;
        reply.params = packet->params;
        reply.receive_ns = to_ns(Clock::now());
        sync_parser_counters();
        return Outcome::Ok;
      }
      sync_parser_counters();
      std::size_t n = 0;
      const Outcome o = read_some_until(deadline, n);
      if (o != Outcome::Ok) return o;
      std::span<const std::uint8_t> in(rx.data(), n);
      // A 512-byte read always fits after next() returned nullopt (the parser keeps room).
      in = in.subspan(parser.feed(in));
      if (!in.empty()) parser.reset();  // cannot happen; never loop on a full parser
    }
  }

  // One request, resent after a timeout up to options.retries times.
  Outcome exchange(const PacketBuffer& packet, Reply& reply) {
    for (int attempt = 0; attempt <= options.retries; ++attempt) {
      if (attempt > 0) counters.retries.fetch_add(1);
      if (drain_input() != Outcome::Ok) return Outcome::LinkLost;
      boost::system::error_code ec;
      const Clock::time_point sent = Clock::now();
      reply.send_ns = to_ns(sent);
      asio::write(port, asio::buffer(packet.bytes().data(), packet.size()), ec);
      if (ec) return Outcome::LinkLost;
      const Outcome o = await_reply(sent + options.reply_timeout, reply);
      if (o != Outcome::Timeout) return o;
      counters.timeouts.fetch_add(1);
    }
    return Outcome::Timeout;
  }

  // A transaction whose reply must carry no error and `expect_params` bytes (-1: any).
  Outcome transact(const PacketBuffer& packet, Reply& reply, int expect_params) {
    const Outcome o = exchange(packet, reply);
    if (o != Outcome::Ok) return o;
    if (reply.error.alert) counters.alerts.fetch_add(1);
    if (!reply.error.ok()) {
      counters.status_errors.fetch_add(1);
      return Outcome::Rejected;
    }
    if (expect_params >= 0 && reply.params.size() != static_cast<std::size_t>(expect_params)) {
      counters.malformed.fetch_add(1);
      return Outcome::Rejected;
    }
    return Outcome::Ok;
  }

  Outcome write_u8(std::uint16_t address, std::uint8_t value) {
    encode_write_u8(options.id, address, value, request);
    Reply reply;
    return transact(request, reply, 0);
  }
  Outcome write_u32(std::uint16_t address, std::uint32_t value) {
    encode_write_u32(options.id, address, value, request);
    Reply reply;
    return transact(request, reply, 0);
  }
  Outcome read_u8(std::uint16_t address, std::uint8_t& value) {
    encode_read(options.id, address, 1, request);
    Reply reply;
    const Outcome o = transact(request, reply, 1);
    if (o == Outcome::Ok) value = reply.params[0];
    return o;
  }
  Outcome write_goal(double rpm) {
    applied_rpm = rpm;
    return write_u32(address::kGoalVelocity,
                     static_cast<std::uint32_t>(velocity_units_from_rpm(rpm)));
  }

  // --- sequences --------------------------------------------------------------------------

  Outcome reboot() {
    encode_reboot(options.id, request);
    Reply reply;
    const Outcome o = exchange(request, reply);
    if (o == Outcome::LinkLost) return o;
    if (!sleep_for(options.reboot_wait)) return Outcome::Stop;
    return Outcome::Ok;
  }

  Outcome start_sequence(std::string& why) {
    set_state(MotorState::Starting);
    for (int attempt = 0; attempt < 2; ++attempt) {
      encode_ping(options.id, request);
      Reply reply;
      Outcome o = transact(request, reply, 3);
      if (o != Outcome::Ok) {
        why = "no valid answer to ping";
        return o;
      }
      const std::uint16_t model = read_u16(reply.params.data());
      counters.model_number.store(model);
      if (!options.models.empty() &&
          std::find(options.models.begin(), options.models.end(), model) == options.models.end()) {
        why = "unexpected model number " + std::to_string(model);
        return Outcome::Rejected;
      }
      std::uint8_t hw = 0;
      if ((o = write_u8(address::kTorqueEnable, 0)) != Outcome::Ok ||
          (o = read_u8(address::kHardwareErrorStatus, hw)) != Outcome::Ok) {
        why = "torque off / hardware error status";
        return o;
      }
      counters.hardware_error.store(hw);
      if (hw != 0) {
        spdlog::warn("motor: hardware error status 0x{:02x} latched", hw);
        if (!options.reboot_on_hardware_error || attempt > 0) {
          why = "hardware error latched";
          set_state(MotorState::HardwareError);
          return Outcome::Rejected;
        }
        if ((o = reboot()) != Outcome::Ok) return o;
        continue;
      }
      const double rpm = target_rpm.load();
      const auto watchdog_units = static_cast<std::uint8_t>(options.bus_watchdog.count() / 20);
      // Watchdog 0 first: an expired watchdog (-1) blocks goal writes until cleared.
      if ((o = write_u8(address::kBusWatchdog, 0)) != Outcome::Ok ||
          (o = write_u8(address::kOperatingMode, kVelocityMode)) != Outcome::Ok ||
          (o = write_u8(address::kReturnDelay, 0)) != Outcome::Ok ||
          (o = write_u8(address::kBusWatchdog, watchdog_units)) != Outcome::Ok ||
          (o = write_u8(address::kTorqueEnable, 1)) != Outcome::Ok ||
          (o = write_goal(rpm)) != Outcome::Ok) {
        why = "configuration write failed";
        return o;
      }
      unwrapper.reanchor();
      ++session;
      have_tick = false;
      stall_ref_valid = false;
      counters.sessions.fetch_add(1);
      set_state(MotorState::Running);
      spdlog::info("motor: {} model {} rotating at {} rpm (goal {} units)", options.device, model,
                   rpm, velocity_units_from_rpm(rpm));
      return Outcome::Ok;
    }
    why = "hardware error persists after reboot";
    return Outcome::Rejected;
  }

  // Goal 0 and torque off; best effort (the watchdog covers an unreachable motor).
  void stop_motor() {
    if (!port.is_open()) return;
    write_goal(0.0);
    write_u8(address::kTorqueEnable, 0);
  }

  // --- polling ----------------------------------------------------------------------------

  void publish(const Reply& reply) {
    const StateBlock s = decode_state_block(reply.params.data());
    last_velocity = s.velocity;
    const std::int64_t ticks = unwrapper.update(s.position);
    MotorReading r;
    r.host_send_ns = reply.send_ns;
    r.host_receive_ns = reply.receive_ns;
    r.angle_rad = static_cast<double>(ticks) * kRadPerTick;
    r.velocity_rad_s = s.velocity * kRadPerSecondPerVelocityUnit;
    r.current_ma = s.current * kMilliampPerCurrentUnit;
    r.position_ticks = s.position;
    r.motor_tick_ms = s.realtime_tick_ms;
    if (!have_tick) {
      motor_time_ms = s.realtime_tick_ms;
      have_tick = true;
    } else {
      motor_time_ms += static_cast<std::uint64_t>(
          (s.realtime_tick_ms - last_tick + kRealtimeTickModulo) % kRealtimeTickModulo);
    }
    last_tick = s.realtime_tick_ms;
    r.motor_time_ms = motor_time_ms;
    r.session = session;
    r.sequence = ++sequence;
    if (!ring.push(r)) counters.ring_overflows.fetch_add(1);
    counters.readings.fetch_add(1);
    counters.angle_rad.store(r.angle_rad);
    counters.last_reading_ns.store(r.host_receive_ns);
    check_stall(ticks, Clock::now());
  }

  void check_stall(std::int64_t ticks, Clock::time_point now) {
    const MotorState s = state();
    if ((s != MotorState::Running && s != MotorState::Stalled) ||
        velocity_units_from_rpm(applied_rpm) == 0) {
      stall_ref_valid = false;
      return;
    }
    if (!stall_ref_valid ||
        std::llabs(ticks - stall_ref_ticks) >= options.stall_min_advance_ticks) {
      stall_ref_valid = true;
      stall_ref_ticks = ticks;
      stall_ref_time = now;
      if (s == MotorState::Stalled) {
        spdlog::info("motor: moving again");
        set_state(MotorState::Running);
      }
    } else if (s == MotorState::Running && now - stall_ref_time >= options.stall_timeout) {
      counters.stalls.fetch_add(1);
      set_state(MotorState::Stalled);
      spdlog::warn("motor: stalled (goal {} rpm, angle not advancing for {} ms)", applied_rpm,
                   options.stall_timeout.count());
    }
  }

  Outcome on_alert() {
    if (state() == MotorState::HardwareError) return Outcome::Ok;
    std::uint8_t hw = 0;
    const Outcome o = read_u8(address::kHardwareErrorStatus, hw);
    if (o != Outcome::Ok) return o == Outcome::LinkLost ? o : Outcome::Ok;
    counters.hardware_error.store(hw);
    if (hw != 0) {
      // The servo has switched its torque off itself; it needs a reboot to move again.
      spdlog::error("motor: hardware error status 0x{:02x}", hw);
      set_state(MotorState::HardwareError);
      hardware_retry_at = Clock::now() + options.hardware_error_retry;
    }
    return Outcome::Ok;
  }

  Outcome check_temperature() {
    std::uint8_t t = 0;
    const Outcome o = read_u8(address::kPresentTemperature, t);
    if (o != Outcome::Ok) return o == Outcome::LinkLost ? o : Outcome::Ok;
    counters.temperature_c.store(t);
    const MotorState s = state();
    if (t >= options.temperature_limit_c && s != MotorState::OverTemperature) {
      spdlog::error("motor: temperature {} C at or above the limit {} C: torque off", t,
                    options.temperature_limit_c);
      // Torque off before the state says so: whoever sees OverTemperature sees it done.
      const Outcome off = write_u8(address::kTorqueEnable, 0);
      counters.over_temperature.fetch_add(1);
      set_state(MotorState::OverTemperature);
      if (off == Outcome::LinkLost) return Outcome::LinkLost;
    } else if (s == MotorState::OverTemperature &&
               t <= options.temperature_limit_c - options.temperature_hysteresis_c) {
      spdlog::info("motor: cooled to {} C: restarting", t);
      std::string why;
      const Outcome r = start_sequence(why);
      if (r != Outcome::Ok) {
        set_state(MotorState::OverTemperature);
        return r == Outcome::LinkLost ? r : Outcome::Ok;
      }
    }
    return Outcome::Ok;
  }

  // A servo at rest with a goal set may be blocked, or its bus watchdog fired because this
  // thread was silent too long (a frozen host): then it stays stopped until the watchdog is
  // cleared and the goal written again, so restart.
  Outcome check_watchdog(Clock::time_point now) {
    const MotorState s = state();
    if ((s != MotorState::Running && s != MotorState::Stalled) || last_velocity != 0 ||
        velocity_units_from_rpm(applied_rpm) == 0 || now < next_watchdog_check)
      return Outcome::Ok;
    next_watchdog_check = now + std::chrono::milliseconds(100);
    std::uint8_t watchdog = 0;
    const Outcome o = read_u8(address::kBusWatchdog, watchdog);
    if (o != Outcome::Ok) return o == Outcome::LinkLost ? o : Outcome::Ok;
    if (watchdog != 0xFF) return Outcome::Ok;  // -1: expired
    counters.watchdog_expiries.fetch_add(1);
    spdlog::warn("motor: the servo's bus watchdog had expired: restarting the rotation");
    std::string why;
    const Outcome r = start_sequence(why);
    if (r != Outcome::Ok) {
      spdlog::warn("motor: restart after watchdog expiry failed: {}", why);
      return Outcome::LinkLost;  // reopen and start over with back-off
    }
    return Outcome::Ok;
  }

  Outcome poll_loop() {
    Clock::time_point next = Clock::now();
    Clock::time_point next_temperature = next;
    int consecutive_timeouts = 0;
    while (!stop_requested.load()) {
      std::this_thread::sleep_until(next);
      if (stop_requested.load()) return Outcome::Stop;
      const Clock::time_point now = Clock::now();
      next += options.poll_period;
      if (next < now) next = now + options.poll_period;  // fell behind: do not burst

      const double rpm = target_rpm.load();
      if (rpm != applied_rpm &&
          (state() == MotorState::Running || state() == MotorState::Stalled)) {
        if (write_goal(rpm) == Outcome::LinkLost) return Outcome::LinkLost;
        stall_ref_valid = false;
      }

      encode_read(options.id, kStateBlockAddress, kStateBlockLength, request);
      Reply reply;
      const Outcome o = exchange(request, reply);
      if (o == Outcome::LinkLost) return o;
      if (o == Outcome::Timeout) {
        // A motor that lost power answers nothing but the adapter stays: reopen and restart.
        if (++consecutive_timeouts >= options.max_consecutive_timeouts) return Outcome::LinkLost;
        continue;
      }
      consecutive_timeouts = 0;
      if (!reply.error.ok()) {
        counters.status_errors.fetch_add(1);
      } else if (reply.params.size() != kStateBlockLength) {
        counters.malformed.fetch_add(1);
      } else {
        publish(reply);  // before on_alert(): `reply` points into the parser
        if (check_watchdog(now) == Outcome::LinkLost) return Outcome::LinkLost;
      }
      if (reply.error.alert) {
        counters.alerts.fetch_add(1);
        if (on_alert() == Outcome::LinkLost) return Outcome::LinkLost;
      }

      if (now >= next_temperature) {
        next_temperature = now + options.temperature_period;
        if (check_temperature() == Outcome::LinkLost) return Outcome::LinkLost;
      }
      if (state() == MotorState::HardwareError && options.reboot_on_hardware_error &&
          now >= hardware_retry_at) {
        hardware_retry_at = now + options.hardware_error_retry;
        if (reboot() != Outcome::Ok) return Outcome::LinkLost;
        std::string why;
        const Outcome r = start_sequence(why);
        if (r == Outcome::LinkLost) return r;
        if (r != Outcome::Ok) {
          spdlog::warn("motor: restart after hardware error failed: {}", why);
          set_state(MotorState::HardwareError);
        }
      }
    }
    return Outcome::Stop;
  }

  // Interruptible by stop(); false when stopped.
  bool sleep_for(std::chrono::milliseconds d) {
    const Clock::time_point until = Clock::now() + d;
    while (!stop_requested.load()) {
      const Clock::time_point now = Clock::now();
      if (now >= until) return true;
      std::this_thread::sleep_for(
          std::min<Clock::duration>(until - now, std::chrono::milliseconds(10)));
    }
    return false;
  }

  void run() {
    std::chrono::milliseconds backoff = options.backoff_initial;
    bool had_session = false;
    while (!stop_requested.load()) {
      set_state(MotorState::Connecting);
      if (open_port()) {
        std::string why;
        const Outcome started = start_sequence(why);
        if (started == Outcome::Ok) {
          backoff = options.backoff_initial;
          had_session = true;
          const Outcome ended = poll_loop();
          if (ended == Outcome::Stop) break;
          spdlog::warn("motor: link to {} lost; reconnecting", options.device);
        } else if (!stop_requested.load()) {
          counters.start_failures.fetch_add(1);
          spdlog::warn("motor: start sequence on {} failed: {}", options.device, why);
          if (started != Outcome::LinkLost) stop_motor();
        }
        close_port();
      }
      if (stop_requested.load()) break;
      if (had_session) {
        counters.reconnects.fetch_add(1);
        had_session = false;
      }
      set_state(MotorState::Connecting);
      if (!sleep_for(backoff)) break;
      backoff = std::min(backoff * 2, options.backoff_max);
    }
    stop_motor();
    close_port();
    set_state(MotorState::Stopped);
  }
};

DynamixelMotor::DynamixelMotor(DynamixelOptions options) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument(why);
  impl_ = std::make_unique<Impl>(std::move(options));
  impl_->target_rpm.store(impl_->options.rpm);
}

DynamixelMotor::~DynamixelMotor() { stop(); }

void DynamixelMotor::start(double rpm) {
  if (!std::isfinite(rpm) || std::abs(rpm) > 60.0)
    throw std::invalid_argument("motor: rpm must be in [-60, 60]");
  impl_->target_rpm.store(rpm);
  if (impl_->thread.joinable()) return;  // running: the poll loop applies the new goal
  impl_->stop_requested.store(false);
  impl_->set_state(MotorState::Connecting);
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

void DynamixelMotor::stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  impl_->stop_requested.store(true);
  impl_->thread.join();
}

bool DynamixelMotor::pop_reading(MotorReading& out) { return impl_->ring.pop(out); }

MotorHealth DynamixelMotor::health() const {
  const Counters& c = impl_->counters;
  MotorHealth h;
  h.state = c.state.load();
  h.readings = c.readings.load();
  h.ring_overflows = c.ring_overflows.load();
  h.timeouts = c.timeouts.load();
  h.retries = c.retries.load();
  h.bad_crc = c.bad_crc.load();
  h.malformed = c.malformed.load();
  h.status_errors = c.status_errors.load();
  h.alerts = c.alerts.load();
  h.stalls = c.stalls.load();
  h.over_temperature = c.over_temperature.load();
  h.watchdog_expiries = c.watchdog_expiries.load();
  h.sessions = c.sessions.load();
  h.reconnects = c.reconnects.load();
  h.open_failures = c.open_failures.load();
  h.start_failures = c.start_failures.load();
  h.hardware_error = c.hardware_error.load();
  h.temperature_c = c.temperature_c.load();
  h.model_number = c.model_number.load();
  h.angle_rad = c.angle_rad.load();
  h.last_reading_ns = c.last_reading_ns.load();
  return h;
}

}  // namespace refmap::motor
