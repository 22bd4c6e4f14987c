#include "drivers/scip/time_sync.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace refmap::scip {
namespace {

constexpr std::int64_t kMs = 1'000'000;  // ns

// A TM1 query answered by a sensor whose clock reads host/1e6 - offset, with the given one-way
// delays (ns). The sensor reads its clock when the request arrives.
SyncSample query(std::int64_t send_ns, std::int64_t offset_ns, std::int64_t up_ns,
                 std::int64_t down_ns) {
  const std::int64_t at_sensor = send_ns + up_ns;
  const auto sensor_ms = static_cast<std::uint64_t>((at_sensor - offset_ns) / kMs);
  return SyncSample{send_ns, static_cast<std::uint32_t>(sensor_ms % kStampModulus),
                    at_sensor + down_ns};
}

TEST(StampUnwrapper, ContinuesAcrossThe24BitWrap) {
  StampUnwrapper u;
  EXPECT_EQ(u.unwrap(0xFFFFF0), 0xFFFFF0u);
  EXPECT_EQ(u.unwrap(0xFFFFFF), 0xFFFFFFu);
  EXPECT_EQ(u.unwrap(0x000009), kStampModulus + 9);  // 25 ms after 0xFFFFF0
  EXPECT_EQ(u.unwrap(0x000022), kStampModulus + 0x22);
  // A second wrap.
  EXPECT_EQ(u.unwrap(0x800000), kStampModulus + 0x800000);
  EXPECT_EQ(u.unwrap(0xFFFFFE), kStampModulus + 0xFFFFFE);
  EXPECT_EQ(u.unwrap(0x000003), 2 * kStampModulus + 3);
}

TEST(StampUnwrapper, SmallStepBackIsNotAWrap) {
  StampUnwrapper u;
  u.unwrap(5);
  EXPECT_EQ(u.unwrap(0xFFFFFE), 0xFFFFFEu) << "before the first wrap there is no way back";
  EXPECT_EQ(u.unwrap(0x000001), kStampModulus + 1);
  EXPECT_EQ(u.unwrap(0xFFFFFF), kStampModulus - 1) << "2 ms back across the wrap";
}

TEST(StampUnwrapper, UnwrapNearPicksTheNearestLap) {
  StampUnwrapper u;
  EXPECT_EQ(u.unwrap_near(10, 3 * kStampModulus - 5), 3 * kStampModulus + 10);
  EXPECT_EQ(u.unwrap_near(0xFFFFF0, 3 * kStampModulus + 5), 3 * kStampModulus - 16);
  EXPECT_EQ(u.unwrap(0x000000), 3 * kStampModulus);
}

TEST(ClockEstimator, RecoversAKnownOffsetFromSymmetricQueries) {
  for (const std::int64_t offset : {std::int64_t{0}, 12'345 * kMs, -987'654 * kMs + 250'000}) {
    ClockEstimator clock;
    const std::int64_t t0 = 5'000'000 * kMs;  // host steady clock
    std::vector<SyncSample> batch;
    for (int i = 0; i < 10; ++i) batch.push_back(query(t0 + i * 3 * kMs, offset, 400'000, 400'000));
    const auto result = clock.add_sync_batch(batch);
    ASSERT_TRUE(result);
    // ms quantisation of the sensor clock: within 1 ms.
    EXPECT_NEAR(static_cast<double>(result->offset_ns), static_cast<double>(offset), 1.0 * kMs);
    EXPECT_NEAR(static_cast<double>(clock.offset_ns()), static_cast<double>(offset), 1.0 * kMs);
    EXPECT_TRUE(clock.synchronised());
    const std::uint64_t s = result->sensor_ms + 1000;
    EXPECT_NEAR(static_cast<double>(clock.host_time_ns(s)),
                static_cast<double>(static_cast<std::int64_t>(s) * kMs + offset), 1.0 * kMs);
  }
}

TEST(ClockEstimator, ChoosesTheShortestRoundTrip) {
  const std::int64_t offset = 777 * kMs;
  const std::int64_t t0 = 1'000'000 * kMs;
  std::vector<SyncSample> batch = {
      query(t0, offset, 9 * kMs, 1 * kMs),            // asymmetric, long: biased by 4 ms
      query(t0 + 20 * kMs, offset, 1 * kMs, 12 * kMs),  // biased by -5.5 ms
      query(t0 + 40 * kMs, offset, 200'000, 200'000),   // the good one
      query(t0 + 60 * kMs, offset, 6 * kMs, 3 * kMs),
  };
  ClockEstimator clock;
  const auto result = clock.add_sync_batch(batch);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->chosen, 2u);
  EXPECT_EQ(result->round_trip_ns, 400'000);
  EXPECT_NEAR(static_cast<double>(result->offset_ns), static_cast<double>(offset), 1.0 * kMs);
  EXPECT_FALSE(clock.add_sync_batch({}));
}

TEST(ClockEstimator, SyncSamplesAcrossTheWrapUnwrapConsistently) {
  const std::int64_t t0 = 40'000'000 * kMs;
  // Choose the offset so that the sensor clock wraps in the middle of the batch.
  const std::int64_t offset = t0 + 10 * kMs - static_cast<std::int64_t>(kStampModulus) * kMs;
  std::vector<SyncSample> batch;
  for (int i = 0; i < 10; ++i) batch.push_back(query(t0 + i * 3 * kMs, offset, 100'000, 100'000));
  ASSERT_GT(batch.front().sensor_ms, batch.back().sensor_ms) << "the batch must straddle the wrap";
  ClockEstimator clock;
  const auto result = clock.add_sync_batch(batch);
  ASSERT_TRUE(result);
  // Scans after the wrap map to host times continuing the host clock.
  const std::uint64_t s = clock.add_scan(batch.back().sensor_ms + 25, t0 + 60 * kMs);
  EXPECT_GT(s, kStampModulus - 1);
  EXPECT_NEAR(static_cast<double>(clock.host_time_ns(s)),
              static_cast<double>(static_cast<std::int64_t>(s) * kMs) +
                  static_cast<double>(result->offset_ns),
              1.0);
}

// A sensor clock running fast by `ppm`, scans every 25 ms received after a latency >= 2 ms.
TEST(ClockEstimator, TracksDriftFromTheLowerEnvelopeOfReceiveTimes) {
  const double ppm = 40.0;
  const std::int64_t offset0 = 3'000 * kMs;
  ClockEstimator clock;
  std::uint32_t lcg = 12345;
  for (int k = 0; k < 120 * 40; ++k) {  // 120 s of scans
    const std::uint64_t sensor_ms = 16'700'000 + static_cast<std::uint64_t>(k) * 25;  // wraps
    // host = sensor + offset0 - ppm * sensor-time since start (a fast sensor clock).
    const double since_ms = static_cast<double>(k) * 25.0;
    const auto true_host = static_cast<std::int64_t>(sensor_ms) * kMs + offset0 -
                           static_cast<std::int64_t>(ppm * since_ms);
    lcg = lcg * 1664525u + 1013904223u;
    const std::int64_t latency = 2 * kMs + (lcg >> 8) % (6 * kMs);  // 2..8 ms
    clock.add_scan(static_cast<std::uint32_t>(sensor_ms % kStampModulus), true_host + latency);
  }
  EXPECT_NEAR(clock.drift_ppm(), -ppm, 3.0);
  EXPECT_FALSE(clock.synchronised());
  EXPECT_TRUE(clock.has_estimate());
  // The receive-time estimate is late by the shortest latency (about 2 ms), never early.
  const std::uint64_t last = clock.latest_sensor_ms();
  ASSERT_GT(last, kStampModulus);
  const double since_ms = static_cast<double>(last - 16'700'000);
  const double expected =
      static_cast<double>(offset0) - ppm * since_ms;
  EXPECT_NEAR(static_cast<double>(clock.offset_ns()) - expected, 2.0 * kMs, 0.5 * kMs);
}

TEST(ClockEstimator, TracksDriftFromSuccessiveSyncBatches) {
  const double ppm = -25.0;  // sensor clock slow
  const std::int64_t offset0 = -50 * kMs;
  ClockEstimator clock;
  for (int b = 0; b < 6; ++b) {
    const std::int64_t t = 100'000 * kMs + b * 60'000 * kMs;  // one batch a minute
    const std::int64_t offset = offset0 + static_cast<std::int64_t>(-ppm * (b * 60'000.0));
    std::vector<SyncSample> batch;
    for (int i = 0; i < 10; ++i) batch.push_back(query(t + i * 2 * kMs, offset, 300'000, 300'000));
    if (b > 0) clock.begin_session();  // a reconnect between batches
    ASSERT_TRUE(clock.add_sync_batch(batch));
  }
  EXPECT_NEAR(clock.drift_ppm(), -ppm, 5.0);
}

TEST(ClockEstimator, SensorClockRestartResetsTheEstimate) {
  ClockEstimator clock;
  const std::int64_t t0 = 10'000'000 * kMs;
  std::vector<SyncSample> batch;
  for (int i = 0; i < 5; ++i) batch.push_back(query(t0 + i * kMs, 100 * kMs, 100'000, 100'000));
  ASSERT_TRUE(clock.add_sync_batch(batch));
  // Reconnect: the sensor was power-cycled, its clock restarted near 0.
  clock.begin_session();
  const std::int64_t t1 = t0 + 30'000 * kMs;
  const std::int64_t offset1 = t1 - 500 * kMs;  // sensor reads 500 ms at t1
  batch.clear();
  for (int i = 0; i < 5; ++i) batch.push_back(query(t1 + i * kMs, offset1, 100'000, 100'000));
  const auto result = clock.add_sync_batch(batch);
  ASSERT_TRUE(result);
  EXPECT_NEAR(static_cast<double>(result->offset_ns), static_cast<double>(offset1), 1.0 * kMs);
  EXPECT_LT(result->sensor_ms, 1000u);
  EXPECT_EQ(clock.drift_ppm(), 0.0);
}

TEST(ClockEstimator, ReconnectWithoutRestartKeepsTheTimeBase) {
  ClockEstimator clock;
  const std::int64_t offset = 123 * kMs;
  const std::int64_t t0 = 2'000'000 * kMs;
  std::vector<SyncSample> batch;
  for (int i = 0; i < 5; ++i) batch.push_back(query(t0 + i * kMs, offset, 100'000, 100'000));
  const auto first = clock.add_sync_batch(batch);
  ASSERT_TRUE(first);
  // Away for longer than half a wrap (2.3 h): plain unwrapping would guess the wrong lap.
  clock.begin_session();
  const std::int64_t t1 = t0 + 3 * 3600 * 1000 * kMs;
  const auto expected_ms = static_cast<std::uint64_t>((t1 - offset) / kMs);
  const std::uint64_t s = clock.add_scan(static_cast<std::uint32_t>(expected_ms % kStampModulus),
                                         t1 + 3 * kMs);
  EXPECT_EQ(s, expected_ms);
}

}  // namespace
}  // namespace refmap::scip
