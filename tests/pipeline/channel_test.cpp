#include "pipeline/channel.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "pipeline/buffer_pool.hpp"
#include "pipeline/latency_histogram.hpp"

namespace refmap::pipeline {
namespace {

TEST(Channel, BackpressureDeliversEveryItemInOrder) {
  Channel<int> channel(4);  // much smaller than the stream: the producer must wait
  constexpr int kItems = 20000;
  std::thread producer([&] {
    for (int i = 0; i < kItems; ++i) ASSERT_TRUE(channel.push_wait(i));
    channel.close();
  });
  std::vector<int> received;
  while (auto item = channel.pop_wait()) received.push_back(*item);
  producer.join();
  ASSERT_EQ(received.size(), static_cast<std::size_t>(kItems));
  for (int i = 0; i < kItems; ++i) ASSERT_EQ(received[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(channel.dropped(), 0u);
  EXPECT_EQ(channel.refused(), 0u);
}

TEST(Channel, LiveConsumerDropsTheOldestAndCountsThem) {
  Channel<int> channel(16);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(channel.push(i));  // a stage fell behind by 10
  std::vector<int> released;
  const auto item = channel.pop_newest(2, [&](int stale) { released.push_back(stale); });
  ASSERT_TRUE(item);
  // Kept: the newest three (one taken now, two still waiting); dropped: the seven oldest.
  EXPECT_EQ(*item, 7);
  EXPECT_EQ(released, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(channel.dropped(), 7u);
  EXPECT_EQ(channel.depth(), 2u);
}

TEST(Channel, LiveProducerNeverBlocksAndCountsRefusals) {
  Channel<int> channel(3);
  int accepted = 0;
  for (int i = 0; i < 10; ++i) accepted += channel.push(i) ? 1 : 0;
  EXPECT_EQ(accepted, 3);
  EXPECT_EQ(channel.refused(), 7u);
}

TEST(Channel, CloseWakesASleepingConsumer) {
  Channel<int> channel(2);
  std::thread closer([&] { channel.close(); });
  EXPECT_FALSE(channel.pop_wait());
  closer.join();
}

TEST(BufferPool, HandsOutEachBufferOnceUntilReleased) {
  BufferPool<std::vector<int>> pool(3);
  auto* a = pool.acquire();
  auto* b = pool.acquire();
  auto* c = pool.acquire();
  ASSERT_TRUE(a && b && c);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
  EXPECT_EQ(pool.acquire(), nullptr);  // all in flight
  pool.release(b);
  EXPECT_EQ(pool.acquire(), b);
}

TEST(LatencyHistogram, SummarisesKnownDistributions) {
  LatencyHistogram h;
  for (int i = 1; i <= 100; ++i) h.record(i * 10.0);  // 10 us .. 1000 us, uniform
  const LatencySummary s = h.summary();
  EXPECT_EQ(s.count, 100u);
  EXPECT_NEAR(s.median_us, 500.0, 500.0 * 0.13);  // within one bucket (12 %)
  EXPECT_NEAR(s.p99_us, 990.0, 990.0 * 0.13);
  EXPECT_DOUBLE_EQ(s.max_us, 1000.0);
  EXPECT_NEAR(s.mean_us, 505.0, 0.01);
}

}  // namespace
}  // namespace refmap::pipeline
