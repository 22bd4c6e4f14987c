#include "daemon/systemd/heartbeat_watchdog.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "pipeline/pipeline2d.hpp"
#include "tests/daemon/systemd/notify_socket.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/scip_steps.hpp"
#include "tests/support/scene_scans.hpp"

namespace refmap::systemd {
namespace {

using namespace std::chrono_literals;
using testing::NotifySocket;
using testing::ScopedEnv;

constexpr auto kPatience = std::chrono::milliseconds(30'000);  // a loaded 2-core CI machine

bool is_ping(const std::string& m) { return m == "WATCHDOG=1"; }
bool is_status(const std::string& m) { return m.rfind("STATUS=", 0) == 0; }

using refmap::test_support::office_scans;

// A Post-Filter stand-in that can be made to hang on a scan: wedge(), and the SLAM stage's next
// on_scan() blocks until release(), the way a deadlocked observer or stage would.
class WedgeableObserver : public pipeline::ScanObserver {
 public:
  void on_scan(const pipeline::MaskedScan&, const slam::ScanResult&) override {
    std::unique_lock lock(mutex_);
    seen_.fetch_add(1);
    if (!wedged_) return;
    blocked_ = true;
    changed_.notify_all();
    changed_.wait(lock, [this] { return !wedged_; });
    blocked_ = false;
  }
  void wedge() {
    const std::lock_guard lock(mutex_);
    wedged_ = true;
  }
  void release() {
    {
      const std::lock_guard lock(mutex_);
      wedged_ = false;
    }
    changed_.notify_all();
  }
  bool wait_blocked(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [this] { return blocked_; });
  }
  std::uint64_t seen() const { return seen_.load(); }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool wedged_ = false, blocked_ = false;
  std::atomic<std::uint64_t> seen_{0};
};

// Feeds scans at the sensor's 40 Hz, back and forth along the first second of the scene, until
// stopped: a live scanner that never goes away.
class LiveFeeder {
 public:
  LiveFeeder(pipeline::Pipeline2d& pipe, const std::vector<scip::Scan>& scans)
      : thread_([this, &pipe, &scans] {
          std::int64_t k = 0;
          const auto n = static_cast<std::int64_t>(scans.size());
          while (!stop_.load()) {
            const std::int64_t phase = k % (2 * n - 2);
            const auto& scan = scans[static_cast<std::size_t>(phase < n ? phase : 2 * n - 2 - phase)];
            pipe.on_scan(scip::TimedScan{scan, k * 25'000'000, static_cast<std::uint64_t>(k) * 25,
                                         static_cast<std::uint32_t>(k * 25)});
            ++k;
            std::this_thread::sleep_for(25ms);
          }
        }) {}
  ~LiveFeeder() {
    stop_.store(true);
    thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(HeartbeatWatchdog, PingsFollowThePipelineAndStopWhileAStageIsWedged) {
  NotifySocket socket;
  ScopedEnv usec("WATCHDOG_USEC", "400000"), pid("WATCHDOG_PID", std::to_string(::getpid()));
  const auto scans = office_scans(40);

  WedgeableObserver observer;
  pipeline::Pipeline2dOptions options;
  options.overload = pipeline::OverloadPolicy::DropOldest;  // live: the driver never waits
  pipeline::Pipeline2d pipe(options, &observer);

  ServiceNotifier notifier;
  WatchdogOptions watchdog_options;
  watchdog_options.stall_limit = 2s;  // far above a scan's time, even on a loaded machine
  watchdog_options.status_period = 200ms;
  HeartbeatWatchdog watchdog(
      notifier, watchdog_options, [&pipe] { return pipe.stalled_for(); },
      [&pipe] { return "mapped " + std::to_string(pipe.stats().slam.processed) + " scans"; });
  ASSERT_TRUE(watchdog.start());
  EXPECT_EQ(watchdog.ping_period(), 200ms);  // half of WatchdogSec

  {
    LiveFeeder feeder(pipe, scans);
    // Healthy: pings and status while scans are mapped.
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(socket.receive_until(is_ping, kPatience));
    const auto deadline = std::chrono::steady_clock::now() + kPatience;
    while (observer.seen() < 20 && std::chrono::steady_clock::now() < deadline) {
      ASSERT_TRUE(socket.receive_until(is_ping, kPatience));
    }
    ASSERT_GE(observer.seen(), 20u);
    const auto status = socket.receive_until(is_status, kPatience);
    ASSERT_TRUE(status);
    EXPECT_EQ(status->rfind("STATUS=mapped ", 0), 0u) << *status;
    EXPECT_FALSE(watchdog.stalled());

    // Wedge the SLAM stage on one scan: its heartbeat grows past the limit, pings stop.
    observer.wedge();
    ASSERT_TRUE(observer.wait_blocked(kPatience));
    const auto stall_deadline = std::chrono::steady_clock::now() + kPatience;
    while (!watchdog.stalled() && std::chrono::steady_clock::now() < stall_deadline) {
      socket.receive(10ms);  // keep reading, as systemd does: a full socket queue blocks senders
    }
    ASSERT_TRUE(watchdog.stalled());
    EXPECT_GE(pipe.stalled_for(), 2s);
    // A ping sent before the stall was seen is already queued: drop it, then listen for ten
    // ping periods (two and a half WatchdogSec) while the stage stays wedged.
    socket.drain();
    const std::uint64_t pings_before = watchdog.pings();
    int statuses = 0;
    const auto window_end = std::chrono::steady_clock::now() + 10 * watchdog.ping_period();
    while (std::chrono::steady_clock::now() < window_end) {
      const auto message = socket.receive(20ms);
      if (!message) continue;
      EXPECT_FALSE(is_ping(*message)) << "pinged while the pipeline was wedged";
      if (is_status(*message)) {
        ++statuses;
        EXPECT_EQ(message->rfind("STATUS=stalled ", 0), 0u) << *message;
      }
    }
    EXPECT_GT(statuses, 0);
    EXPECT_TRUE(watchdog.stalled());
    EXPECT_EQ(watchdog.pings(), pings_before);

    // Unwedge: the stage finishes its scan, the heartbeat drops, pings resume.
    observer.release();
    ASSERT_TRUE(socket.receive_until(is_ping, kPatience));
    EXPECT_FALSE(watchdog.stalled());
    const std::uint64_t seen = observer.seen();
    const auto resume_deadline = std::chrono::steady_clock::now() + kPatience;
    while (observer.seen() < seen + 5 && std::chrono::steady_clock::now() < resume_deadline) {
      socket.receive(10ms);
    }
    EXPECT_GE(observer.seen(), seen + 5);  // the pipeline maps again
  }
  watchdog.stop();
  pipe.finish();
  EXPECT_EQ(watchdog.stalls(), 1u);
  EXPECT_GT(watchdog.status_updates(), 0u);
}

TEST(HeartbeatWatchdog, AnIdlePipelineKeepsPinging) {
  // No scanner: every stage waits for input, which is not a stall.
  NotifySocket socket;
  pipeline::Pipeline2d pipe(pipeline::Pipeline2dOptions{});
  ServiceNotifier notifier;
  WatchdogOptions options;
  options.period = 50ms;
  HeartbeatWatchdog watchdog(notifier, options, [&pipe] { return pipe.stalled_for(); });
  ASSERT_TRUE(watchdog.start());
  EXPECT_EQ(watchdog.ping_period(), 50ms);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(socket.receive(kPatience), "WATCHDOG=1");
  watchdog.stop();
  EXPECT_GE(watchdog.pings(), 3u);
  EXPECT_EQ(pipe.stalled_for(), std::chrono::nanoseconds::zero());
  pipe.finish();
}

TEST(HeartbeatWatchdog, AProbeThatFailsIsNoProofOfLife) {
  NotifySocket socket;
  ServiceNotifier notifier;
  WatchdogOptions options;
  options.period = 20ms;
  options.status_period = 100ms;
  std::atomic<bool> fail{true};
  HeartbeatWatchdog watchdog(
      notifier, options,
      [&fail]() -> std::chrono::nanoseconds {
        if (fail.load()) throw std::runtime_error("heartbeat unreadable");
        return 0ns;
      },
      [] { return std::string("probe test"); });
  ASSERT_TRUE(watchdog.start());
  const auto status = socket.receive_until(is_status, kPatience);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->rfind("STATUS=stalled ", 0), 0u) << *status;
  EXPECT_EQ(watchdog.pings(), 0u);
  fail.store(false);
  EXPECT_TRUE(socket.receive_until(is_ping, kPatience));
  watchdog.stop();
  EXPECT_EQ(watchdog.stalls(), 1u);
}

TEST(HeartbeatWatchdog, APeriodNotBelowWatchdogSecIsHalvedInstead) {
  NotifySocket socket;
  ScopedEnv usec("WATCHDOG_USEC", "1000000"), pid("WATCHDOG_PID");
  pid.unset();
  ServiceNotifier notifier;
  WatchdogOptions options;
  options.period = 1500ms;
  HeartbeatWatchdog watchdog(notifier, options, [] { return 0ns; });
  ASSERT_TRUE(watchdog.start());
  EXPECT_EQ(watchdog.ping_period(), 500ms);
  EXPECT_EQ(socket.receive(kPatience), "WATCHDOG=1");  // the first ping goes out at once
}

TEST(HeartbeatWatchdog, DoesNotRunOutsideSystemd) {
  ScopedEnv notify_socket("NOTIFY_SOCKET");
  notify_socket.unset();
  ServiceNotifier notifier;
  HeartbeatWatchdog watchdog(notifier, WatchdogOptions{}, [] { return 0ns; },
                             [] { return std::string("x"); });
  EXPECT_FALSE(watchdog.start());
  watchdog.stop();  // harmless
}

TEST(HeartbeatWatchdog, WithoutWatchdogOnlyStatusIsSent) {
  NotifySocket socket;
  ScopedEnv usec("WATCHDOG_USEC");
  usec.unset();
  ServiceNotifier notifier;
  WatchdogOptions options;
  options.status_period = 100ms;
  HeartbeatWatchdog silent(notifier, options, [] { return 0ns; });
  EXPECT_FALSE(silent.start());  // nothing to send at all
  HeartbeatWatchdog watchdog(notifier, options, [] { return 0ns; },
                             [] { return std::string("replaying, 12 scans"); });
  ASSERT_TRUE(watchdog.start());
  EXPECT_EQ(watchdog.ping_period(), 0ns);
  EXPECT_EQ(socket.receive(kPatience), "STATUS=replaying, 12 scans");
  EXPECT_EQ(socket.receive(kPatience), "STATUS=replaying, 12 scans");
  watchdog.stop();
  EXPECT_EQ(watchdog.pings(), 0u);
  EXPECT_GE(watchdog.status_updates(), 2u);
}

TEST(WatchdogOptions, ValidateNamesTheFieldAndTheRange) {
  EXPECT_EQ(WatchdogOptions{}.validate(), "");
  WatchdogOptions o;
  o.period = 5ms;
  EXPECT_EQ(o.validate(), "period = 5 ms: must be 0 (WatchdogSec / 2) or in [10, 3600000] ms");
  o = {};
  o.stall_limit = 0ms;
  EXPECT_EQ(o.validate(), "stall_limit = 0 ms: must be in [100, 3600000] ms");
  o = {};
  o.status_period = std::chrono::hours(2);
  EXPECT_EQ(o.validate(), "status_period = 7200000 ms: must be in [100, 3600000] ms");
  o = {};
  o.period = 10ms;
  o.stall_limit = 100ms;
  o.status_period = 3'600'000ms;
  EXPECT_EQ(o.validate(), "");
}

}  // namespace
}  // namespace refmap::systemd
