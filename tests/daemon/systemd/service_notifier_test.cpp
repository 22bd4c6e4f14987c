#include "daemon/systemd/service_notifier.hpp"

#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <cstdint>
#include <string>

#include "tests/daemon/systemd/notify_socket.hpp"

namespace refmap::systemd {
namespace {

using testing::NotifySocket;
using testing::ScopedEnv;

std::uint64_t monotonic_usec() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000u +
         static_cast<std::uint64_t>(now.tv_nsec) / 1'000u;
}

TEST(ServiceNotifier, SendsTheExactDatagramsSystemdReads) {
  NotifySocket socket;
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.enabled());

  EXPECT_TRUE(notifier.ready());
  EXPECT_EQ(socket.receive(), "READY=1");
  EXPECT_TRUE(notifier.status("streaming 40.0 scans/s, link up"));
  EXPECT_EQ(socket.receive(), "STATUS=streaming 40.0 scans/s, link up");
  EXPECT_TRUE(notifier.watchdog());
  EXPECT_EQ(socket.receive(), "WATCHDOG=1");
  EXPECT_TRUE(notifier.stopping());
  EXPECT_EQ(socket.receive(), "STOPPING=1");
  EXPECT_TRUE(notifier.notify("READY=1\nSTATUS=resumed"));
  EXPECT_EQ(socket.receive(), "READY=1\nSTATUS=resumed");
}

TEST(ServiceNotifier, ReloadingCarriesTheMonotonicClock) {
  NotifySocket socket;
  ServiceNotifier notifier;
  const std::uint64_t before = monotonic_usec();
  ASSERT_TRUE(notifier.reloading());
  const std::uint64_t after = monotonic_usec();
  const auto message = socket.receive();
  ASSERT_TRUE(message);
  const std::string prefix = "RELOADING=1\nMONOTONIC_USEC=";
  ASSERT_EQ(message->substr(0, prefix.size()), prefix) << *message;
  const std::uint64_t stamp = std::stoull(message->substr(prefix.size()));
  EXPECT_GE(stamp, before);
  EXPECT_LE(stamp, after);
}

TEST(ServiceNotifier, AStatusTextCannotForgeOtherAssignments) {
  EXPECT_EQ(status_message("link down\nREADY=1"), "STATUS=link down READY=1");
  EXPECT_EQ(status_message("a\r\nb"), "STATUS=a  b");
  EXPECT_EQ(reloading_message(1234567), "RELOADING=1\nMONOTONIC_USEC=1234567");
  NotifySocket socket;
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.status("scanner lost\nWATCHDOG=1"));
  EXPECT_EQ(socket.receive(), "STATUS=scanner lost WATCHDOG=1");
}

TEST(ServiceNotifier, IsANoOpOutsideSystemd) {
  ScopedEnv notify_socket("NOTIFY_SOCKET");
  notify_socket.unset();
  ServiceNotifier notifier;
  EXPECT_FALSE(notifier.enabled());
  EXPECT_FALSE(notifier.ready());
  EXPECT_FALSE(notifier.status("x"));
  EXPECT_FALSE(notifier.watchdog());
  EXPECT_FALSE(notifier.reloading());
  EXPECT_FALSE(notifier.stopping());
  notify_socket.set("");
  EXPECT_FALSE(notifier.enabled());
  EXPECT_FALSE(notifier.ready());
}

TEST(ServiceNotifier, AVanishedManagerIsReportedNotFatal) {
  std::string path;
  {
    NotifySocket socket;
    path = socket.path();
  }
  ScopedEnv notify_socket("NOTIFY_SOCKET", path);  // nobody listens there any more
  ServiceNotifier notifier;
  EXPECT_TRUE(notifier.enabled());
  EXPECT_FALSE(notifier.ready());
}

TEST(ServiceNotifier, WatchdogIntervalComesFromTheEnvironment) {
  ScopedEnv usec("WATCHDOG_USEC"), pid("WATCHDOG_PID");
  ServiceNotifier notifier;
  usec.unset();
  pid.unset();
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);

  usec.set("10000000");  // WatchdogSec=10
  EXPECT_EQ(notifier.watchdog_interval(), std::chrono::seconds(10));
  pid.set(std::to_string(::getpid()));
  EXPECT_EQ(notifier.watchdog_interval(), std::chrono::seconds(10));
  // Meant for another process (e.g. our parent): not ours to ping.
  pid.set(std::to_string(::getppid()));
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);
  pid.unset();
  usec.set("250000");
  EXPECT_EQ(notifier.watchdog_interval(), std::chrono::milliseconds(250));
  usec.set("ten seconds");
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);
  usec.set("0");
  EXPECT_EQ(notifier.watchdog_interval(), std::nullopt);
}

}  // namespace
}  // namespace refmap::systemd
