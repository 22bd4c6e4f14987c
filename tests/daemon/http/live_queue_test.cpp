#include "daemon/http/live_queue.hpp"

#include <gtest/gtest.h>

#include "daemon/http/rate_limiter.hpp"

namespace refmap::daemon::http {
namespace {

LiveQueue::Frame frame(const std::string& s) { return std::make_shared<const std::string>(s); }

TEST(LiveQueue, EventsBeyondTheBoundAreDroppedAndReportedOnCatchUp) {
  LiveQueue q(2, 10);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("a")), LiveQueue::Push::kQueued);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("b")), LiveQueue::Push::kQueued);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("c")), LiveQueue::Push::kDropped);
  EXPECT_EQ(q.push(FrameKind::kControl, frame("hello")), LiveQueue::Push::kQueued);
  EXPECT_EQ(q.drops_unreported(), 1u);
  ASSERT_NE(q.next(), nullptr);
  EXPECT_EQ(q.next(), nullptr);  // one write at a time
  EXPECT_EQ(q.written(), 0u);
  EXPECT_EQ(**q.next(), "b");
  EXPECT_EQ(q.written(), 0u);
  EXPECT_EQ(**q.next(), "hello");
  EXPECT_EQ(q.written(), 1u);  // ran empty: one frame to report
  EXPECT_EQ(q.drops_unreported(), 0u);
  EXPECT_EQ(q.drops_total(), 1u);
}

TEST(LiveQueue, StateFramesReplaceTheWaitingOneButNotTheOneInFlight) {
  LiveQueue q(1, 10);
  q.push(FrameKind::kMap, frame("map1"));
  ASSERT_EQ(**q.next(), "map1");  // in flight
  q.push(FrameKind::kMap, frame("map2"));
  q.push(FrameKind::kEvent, frame("pose"));
  q.push(FrameKind::kMap, frame("map3"));  // replaces map2, keeps its place
  q.push(FrameKind::kObjects, frame("obj"));
  EXPECT_EQ(q.written(), 0u);
  EXPECT_EQ(**q.next(), "map3");
  q.written();
  EXPECT_EQ(**q.next(), "pose");
  q.written();
  EXPECT_EQ(**q.next(), "obj");
  q.written();
  EXPECT_TRUE(q.empty());
}

TEST(LiveQueue, TooManyDropsWithoutCatchingUpIsTooSlow) {
  LiveQueue q(2, 3);  // the frame in flight counts
  q.push(FrameKind::kEvent, frame("e"));
  q.next();  // stuck in flight
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("e")), LiveQueue::Push::kQueued);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("e")), LiveQueue::Push::kDropped);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("e")), LiveQueue::Push::kDropped);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("e")), LiveQueue::Push::kDropped);
  EXPECT_EQ(q.push(FrameKind::kEvent, frame("e")), LiveQueue::Push::kTooSlow);
  q.clear_waiting();
  EXPECT_TRUE(q.in_flight());
  EXPECT_EQ(q.waiting_events(), 1u);  // only the one in flight
  EXPECT_EQ(q.drops_unreported(), 4u);
}

TEST(RateLimiter, BurstThenRefillPerAddress) {
  RateLimiter limiter(2.0, 3.0);
  const auto a = boost::asio::ip::make_address("10.0.0.1");
  const auto b = boost::asio::ip::make_address("::1");
  const auto t0 = RateLimiter::Clock::time_point{} + std::chrono::hours(1);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(limiter.take(a, t0).allowed);
  const auto refused = limiter.take(a, t0);
  EXPECT_FALSE(refused.allowed);
  EXPECT_EQ(refused.retry_after_s, 1);        // 1 token at 2/s: 0.5 s, rounded up
  EXPECT_TRUE(limiter.take(b, t0).allowed);   // another client has its own bucket
  EXPECT_TRUE(limiter.take(a, t0 + std::chrono::milliseconds(500)).allowed);
  EXPECT_FALSE(limiter.take(a, t0 + std::chrono::milliseconds(500)).allowed);
  // Long quiet: back to the full burst, not more.
  const auto t1 = t0 + std::chrono::seconds(100);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(limiter.take(a, t1).allowed);
  EXPECT_FALSE(limiter.take(a, t1).allowed);
}

TEST(RateLimiter, TableStaysBounded) {
  RateLimiter limiter(1.0, 1.0, 16);
  const auto t0 = RateLimiter::Clock::time_point{} + std::chrono::hours(1);
  for (unsigned i = 0; i < 1000; ++i) {
    limiter.take(boost::asio::ip::address_v4(i + 1), t0 + std::chrono::seconds(i));
  }
  EXPECT_LE(limiter.clients(), 16u);
}

TEST(RateLimiter, ZeroRateIsOff) {
  RateLimiter limiter(0.0, 1.0);
  const auto a = boost::asio::ip::make_address("127.0.0.1");
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(limiter.take(a).allowed);
}

}  // namespace
}  // namespace refmap::daemon::http
