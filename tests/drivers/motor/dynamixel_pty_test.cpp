// The Dynamixel driver over a real pseudo-terminal against the XM430 emulator (in-process
// thread), with its faults. Ground truth: the emulator's shaft angle, sampled from the test
// thread with steady-clock brackets. Waits are generous (a loaded 2-core machine); nothing
// asserts speed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/motor/dynamixel_motor.hpp"
#include "drivers/motor/protocol.hpp"
#include "tests/support/timeout_scale.hpp"
#include "tools/sim/motor/pty_motor_server.hpp"

extern char** environ;

namespace refmap::motor {
namespace {

namespace emu = refmap::sim::motor;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// 10 rpm -> 44 units -> 44 x 0.229 rpm = 10.076 rpm = 687.9 ticks/s (the servo's units).
constexpr double kCommandedTicksPerSecond = 44 * 0.229 / 60.0 * 4096;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds limit = 15s) {
  const auto until = Clock::now() + refmap::testing::scaled(limit);
  while (Clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return done();
}

struct TruthSample {
  double ticks = 0;
  std::int64_t before_ns = 0, after_ns = 0;
};

class DynamixelPtyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/refmap-motor-XXXXXX";
    ASSERT_NE(::mkdtemp(pattern), nullptr);
    dir_ = pattern;
    link_ = dir_ + "/ttyMOTOR";
  }
  void TearDown() override {
    motor_.reset();
    server_.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  void serve(emu::Xm430Config servo = {}, emu::MotorFaults faults = {}) {
    emu::PtyMotorServerOptions o;
    o.link_path = link_;
    o.servo = servo;
    o.faults = faults;
    server_ = std::make_unique<emu::PtyMotorServer>(o);
  }

  DynamixelOptions options() const {
    DynamixelOptions o;
    o.device = link_;
    o.poll_period = 20ms;
    o.reply_timeout = 60ms;  // the pty answers in well under 1 ms; slack for a loaded machine
    o.retries = 1;
    o.stall_timeout = 300ms;
    o.temperature_period = 100ms;
    o.hardware_error_retry = 300ms;
    o.reboot_wait = 50ms;
    o.backoff_initial = 50ms;
    o.backoff_max = 200ms;
    // A loaded machine can starve a thread for hundreds of ms; a 500 ms watchdog would then
    // stop the emulated shaft and bend the ground-truth line. (Expiry has its own test.)
    o.bus_watchdog = 2000ms;
    return o;
  }

  void start(DynamixelOptions o) {
    motor_ = std::make_unique<DynamixelMotor>(o);
    motor_->start(o.rpm);
  }
  void start() { start(options()); }

  bool wait_state(MotorState s, std::chrono::milliseconds limit = 15s) {
    return wait_for([&] { return motor_->health().state == s; }, limit);
  }

  // Pops everything the driver published so far.
  void drain() {
    MotorReading r;
    while (motor_->pop_reading(r)) readings_.push_back(r);
  }
  // Keeps popping until `n` more readings arrived.
  bool collect(std::size_t n, std::chrono::milliseconds limit = 15s) {
    const std::size_t want = readings_.size() + n;
    return wait_for(
        [&] {
          drain();
          return readings_.size() >= want;
        },
        limit);
  }

  TruthSample truth() const {
    TruthSample t;
    t.before_ns = now_ns();
    t.ticks = server_->state().position_ticks;
    t.after_ns = now_ns();
    return t;
  }

  // Every reading between two truth samples lies on the truth line within the time it took
  // (send..receive), the samples' own brackets and the register's 1-tick rounding. Returns
  // the number of readings checked.
  std::size_t expect_on_truth(const TruthSample& a, const TruthSample& b) const {
    const double span_s = (b.before_ns + b.after_ns - a.before_ns - a.after_ns) / 2e9;
    const double v = (b.ticks - a.ticks) / span_s;  // ticks per second
    const double mid_a = (a.before_ns + a.after_ns) / 2e9;
    const double bracket_s = (a.after_ns - a.before_ns + b.after_ns - b.before_ns) / 1e9;
    std::size_t checked = 0;
    for (const MotorReading& r : readings_) {
      if (r.host_send_ns < a.after_ns || r.host_receive_ns > b.before_ns) continue;
      const double mid_s = (r.host_send_ns + r.host_receive_ns) / 2e9;
      const double expected = a.ticks + v * (mid_s - mid_a);
      const double tolerance = v * ((r.host_receive_ns - r.host_send_ns) / 2e9 + bracket_s) + 2.0;
      EXPECT_NEAR(r.angle_rad / kRadPerTick, expected, tolerance) << "reading " << r.sequence;
      ++checked;
    }
    return checked;
  }

  std::string dir_, link_;
  std::unique_ptr<emu::PtyMotorServer> server_;
  std::unique_ptr<DynamixelMotor> motor_;
  std::vector<MotorReading> readings_;
};

TEST_F(DynamixelPtyTest, StartSequenceLeavesVelocityModeTorqueOnAndTheWatchdogSet) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  const emu::Xm430State s = server_->state();
  EXPECT_EQ(s.operating_mode, kVelocityMode);
  EXPECT_TRUE(s.torque_enabled);
  EXPECT_EQ(s.bus_watchdog, 100) << "2000 ms in 20 ms units";
  EXPECT_EQ(s.return_delay, 0);
  EXPECT_EQ(s.goal_velocity, 44) << "10 rpm / 0.229";
  const MotorHealth h = motor_->health();
  EXPECT_EQ(h.model_number, 1020);
  EXPECT_EQ(h.sessions, 1U);
}

// Starts near the int32 end of the position register, so the count wraps during the test.
TEST_F(DynamixelPtyTest, ReadingsFollowTheEmulatedShaftAtThePollingRate) {
  serve({.initial_position = std::numeric_limits<std::int32_t>::max() - 300});
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  ASSERT_TRUE(collect(3));
  const TruthSample a = truth();
  ASSERT_TRUE(collect(50));  // about a second at 50 Hz
  const TruthSample b = truth();
  drain();

  const double v = (b.ticks - a.ticks) / ((b.before_ns - a.before_ns) / 1e9);
  EXPECT_NEAR(v, kCommandedTicksPerSecond, 0.02 * kCommandedTicksPerSecond);
  EXPECT_GT(b.ticks, std::numeric_limits<std::int32_t>::max()) << "the register wrapped";
  EXPECT_GE(expect_on_truth(a, b), 40U);

  std::vector<double> periods_ms;
  for (std::size_t i = 1; i < readings_.size(); ++i) {
    const MotorReading& p = readings_[i - 1];
    const MotorReading& r = readings_[i];
    EXPECT_EQ(r.sequence, p.sequence + 1);
    EXPECT_LT(r.host_send_ns, r.host_receive_ns);
    EXPECT_GE(r.angle_rad, p.angle_rad);  // two polls can fall within a tick
    EXPECT_GE(r.motor_time_ms, p.motor_time_ms);
    EXPECT_NEAR(r.velocity_rad_s, 44 * kRadPerSecondPerVelocityUnit, 1e-9);
    periods_ms.push_back((r.host_send_ns - p.host_send_ns) / 1e6);
  }
  // The polling rate: the median period is the configured 20 ms (sleeps only overshoot).
  std::nth_element(periods_ms.begin(), periods_ms.begin() + periods_ms.size() / 2,
                   periods_ms.end());
  EXPECT_NEAR(periods_ms[periods_ms.size() / 2], 20.0, 5.0);
  // The motor's own tick advances with host time (both in ms, within a poll period).
  const MotorReading& first = readings_.front();
  const MotorReading& last = readings_.back();
  EXPECT_NEAR(static_cast<double>(last.motor_time_ms - first.motor_time_ms),
              (last.host_receive_ns - first.host_receive_ns) / 1e6, 25.0);
}

TEST_F(DynamixelPtyTest, DroppedRepliesAreCountedAndPollingContinues) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  ASSERT_TRUE(collect(5));
  server_->drop_replies(5);
  ASSERT_TRUE(wait_for([&] { return server_->counters().dropped.load() >= 5; }));
  ASSERT_TRUE(collect(20));
  const MotorHealth h = motor_->health();
  EXPECT_GE(h.timeouts, 5U);
  EXPECT_GE(h.retries, 3U);  // each timed-out poll is resent once
  EXPECT_EQ(h.sessions, 1U) << "a few lost replies do not reopen the link";
  EXPECT_EQ(h.state, MotorState::Running);
}

TEST_F(DynamixelPtyTest, BadCrcRepliesAreCountedAndSkipped) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  ASSERT_TRUE(collect(5));
  server_->corrupt_replies(3);
  ASSERT_TRUE(wait_for([&] { return server_->counters().corrupted.load() >= 3; }));
  ASSERT_TRUE(collect(20));
  const MotorHealth h = motor_->health();
  EXPECT_EQ(h.bad_crc, 3U);
  EXPECT_EQ(h.sessions, 1U);
  const TruthSample a = truth();
  ASSERT_TRUE(collect(10));
  EXPECT_GE(expect_on_truth(a, truth()), 5U) << "no corrupted value was taken for a reading";
}

TEST_F(DynamixelPtyTest, StallIsDetectedAndClears) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  server_->set_blocked(true);
  ASSERT_TRUE(wait_state(MotorState::Stalled));
  EXPECT_EQ(motor_->health().stalls, 1U);
  server_->set_blocked(false);
  ASSERT_TRUE(wait_state(MotorState::Running));
  EXPECT_EQ(motor_->health().stalls, 1U);
}

TEST_F(DynamixelPtyTest, UnplugReconnectsAndTheAngleStaysContinuous) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  ASSERT_TRUE(collect(5));
  const TruthSample a = truth();
  ASSERT_TRUE(collect(10));
  EXPECT_GE(expect_on_truth(a, truth()), 5U);

  server_->unplug(300ms);
  ASSERT_TRUE(wait_for([&] { return motor_->health().sessions >= 2; }));
  EXPECT_GE(motor_->health().reconnects, 1U);
  EXPECT_EQ(server_->counters().ptys.load(), 2U) << "a new pty behind the same symlink";
  drain();
  const std::size_t before = readings_.size();
  const TruthSample c = truth();
  ASSERT_TRUE(collect(15));
  EXPECT_GE(expect_on_truth(c, truth()), 10U) << "re-anchored on the shaft angle";
  // Readings from the new session, continuing the old angle.
  EXPECT_EQ(readings_.back().session, readings_.front().session + 1);
  for (std::size_t i = std::max<std::size_t>(before, 1); i < readings_.size(); ++i)
    EXPECT_GE(readings_[i].angle_rad, readings_[i - 1].angle_rad);
  const emu::Xm430State s = server_->state();
  EXPECT_TRUE(s.torque_enabled);
  EXPECT_EQ(s.bus_watchdog, 100);
}

TEST_F(DynamixelPtyTest, ExpiredBusWatchdogIsNoticedAndTheRotationRestarted) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  server_->expire_watchdog();
  ASSERT_TRUE(wait_for([&] { return motor_->health().watchdog_expiries >= 1; }));
  ASSERT_TRUE(wait_for([&] { return motor_->health().sessions >= 2; }));  // restarted
  const emu::Xm430State s = server_->state();
  EXPECT_TRUE(s.moving);
  EXPECT_EQ(s.bus_watchdog, 100);
  EXPECT_EQ(s.goal_velocity, 44);
}

TEST_F(DynamixelPtyTest, OverTemperatureSwitchesTorqueOffUntilItCools) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  server_->set_temperature(75);  // limit 70
  ASSERT_TRUE(wait_state(MotorState::OverTemperature));
  EXPECT_FALSE(server_->state().torque_enabled);
  EXPECT_EQ(motor_->health().over_temperature, 1U);
  EXPECT_EQ(motor_->health().temperature_c, 75);
  server_->set_temperature(68);  // above limit - hysteresis: stays off
  ASSERT_TRUE(wait_for([&] { return motor_->health().temperature_c == 68; }));
  EXPECT_EQ(motor_->health().state, MotorState::OverTemperature);
  server_->set_temperature(50);
  ASSERT_TRUE(wait_state(MotorState::Running));
  EXPECT_TRUE(server_->state().torque_enabled);
}

TEST_F(DynamixelPtyTest, HardwareErrorAlertIsReadRebootedAndRotationResumes) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  server_->set_hardware_error(hardware_error::kOverload);
  ASSERT_TRUE(
      wait_for([&] { return motor_->health().hardware_error == hardware_error::kOverload; }));
  EXPECT_GE(motor_->health().alerts, 1U);
  ASSERT_TRUE(wait_for([&] { return server_->state().reboots >= 1; }));
  ASSERT_TRUE(wait_state(MotorState::Running));
  EXPECT_TRUE(server_->state().torque_enabled);
  // The rebooted servo counts from within one turn; the driver's angle still follows the shaft.
  drain();
  const TruthSample a = truth();
  ASSERT_TRUE(collect(10));
  EXPECT_GE(expect_on_truth(a, truth()), 5U);
}

TEST_F(DynamixelPtyTest, StopLeavesTorqueOffAndGoalZero) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  motor_->stop();
  EXPECT_EQ(motor_->health().state, MotorState::Stopped);
  const emu::Xm430State s = server_->state();
  EXPECT_FALSE(s.torque_enabled);
  EXPECT_EQ(s.goal_velocity, 0);
  const double at_stop = s.position_ticks;
  std::this_thread::sleep_for(100ms);
  EXPECT_DOUBLE_EQ(server_->state().position_ticks, at_stop);
  // Started again, it rotates again.
  motor_->start(10.0);
  ASSERT_TRUE(wait_state(MotorState::Running));
  EXPECT_TRUE(server_->state().torque_enabled);
}

TEST_F(DynamixelPtyTest, DestructorLeavesTorqueOff) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  motor_.reset();
  const emu::Xm430State s = server_->state();
  EXPECT_FALSE(s.torque_enabled);
  EXPECT_EQ(s.goal_velocity, 0);
}

TEST_F(DynamixelPtyTest, ChangingTheRpmWritesTheNewGoal) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  motor_->start(-5.0);
  ASSERT_TRUE(wait_for([&] { return server_->state().goal_velocity == -22; }));  // -5 / 0.229
  EXPECT_EQ(motor_->health().sessions, 1U);
}

TEST_F(DynamixelPtyTest, WrongModelIsRefusedAndTorqueStaysOff) {
  serve({.model_number = 1120});  // XM540-W270: not in the accepted list
  start();
  ASSERT_TRUE(wait_for([&] { return motor_->health().start_failures >= 2; }));
  EXPECT_NE(motor_->health().state, MotorState::Running);
  EXPECT_EQ(motor_->health().model_number, 1120);
  EXPECT_FALSE(server_->state().torque_enabled);
}

TEST_F(DynamixelPtyTest, NoDeviceKeepsRetryingWithoutReadings) {
  DynamixelOptions o = options();
  o.device = dir_ + "/absent";
  start(o);
  ASSERT_TRUE(wait_for([&] { return motor_->health().open_failures >= 2; }));
  EXPECT_EQ(motor_->health().state, MotorState::Connecting);
  motor_->stop();
  EXPECT_EQ(motor_->health().state, MotorState::Stopped);
}

TEST_F(DynamixelPtyTest, PortIsOpenedExclusively) {
  serve();
  start();
  ASSERT_TRUE(wait_state(MotorState::Running));
  const int fd = ::open(link_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  const int err = errno;
  if (::geteuid() != 0) {
    if (fd >= 0) ::close(fd);
    EXPECT_LT(fd, 0);
    EXPECT_EQ(err, EBUSY);
    return;
  }
  // Root may open an exclusive tty anyway; the flag is still readable.
  ASSERT_GE(fd, 0);
  int exclusive = 0;
  EXPECT_EQ(::ioctl(fd, TIOCGEXCL, &exclusive), 0);
  ::close(fd);
  EXPECT_EQ(exclusive, 1);
}

// The refmap-sim process serves the motor (--motor-pty) with its scheduled faults and the
// driver runs through them: dropped replies, bad CRCs, a stall, an unplug and re-plug.
TEST_F(DynamixelPtyTest, RefmapSimServesTheMotorOnAPty) {
  const std::string sim = std::string(REFMAP_BIN_DIR) + "/refmap-sim";
  const std::string scene = std::string(REFMAP_SOURCE_DIR) + "/config/scenes/office-mirror.yaml";
  if (::access(sim.c_str(), X_OK) != 0) GTEST_SKIP() << "refmap-sim not built: " << sim;
  if (::access(scene.c_str(), R_OK) != 0) GTEST_SKIP() << "scene missing: " << scene;
  std::vector<std::string> args{sim,
                                "--scene",
                                scene,
                                "--listen",
                                "127.0.0.1:0",
                                "-q",
                                "--motor-pty",
                                link_,
                                "--motor-drop-every",
                                "7",
                                "--motor-bad-crc-every",
                                "11",
                                "--motor-stall-after",
                                "0.3",
                                "--motor-stall-seconds",
                                "1.7",
                                "--motor-unplug-after",
                                "2.5",
                                "--motor-replug-seconds",
                                "0.3"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(::posix_spawn(&pid, sim.c_str(), nullptr, nullptr, argv.data(), environ), 0);
  ASSERT_TRUE(wait_for([&] { return ::access(link_.c_str(), F_OK) == 0; }));
  start();
  const bool running = wait_state(MotorState::Running);
  const bool stalled = running && wait_for([&] { return motor_->health().stalls >= 1; });
  const bool reconnected = running && wait_for([&] { return motor_->health().sessions >= 2; });
  drain();
  const bool got = running && collect(10);
  const MotorHealth h = motor_->health();
  motor_->stop();
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(running);
  EXPECT_TRUE(stalled);
  EXPECT_TRUE(reconnected);
  ASSERT_TRUE(got);
  EXPECT_GE(h.timeouts, 1U);
  EXPECT_GE(h.bad_crc, 1U);
  EXPECT_GE(h.reconnects, 1U);
  EXPECT_GT(readings_.back().angle_rad, readings_.front().angle_rad);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_NE(::access(link_.c_str(), F_OK), 0) << "the symlink is removed at exit";
}

}  // namespace
}  // namespace refmap::motor
