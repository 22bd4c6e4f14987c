// The progress line's text from known inputs (issue 17): amounts, percent, rate, time left.
#include "daemon/progress/progress_meter.hpp"

#include <gtest/gtest.h>

namespace refmap::daemon::progress {
namespace {

TEST(ProgressMeter, BytesOfACaptureWithRateAndTimeLeft) {
  ProgressMeter m("replay", ProgressUnit::Bytes, 16e6, 10.0);
  // 4 of 16 MB and 100 scans after 0.5 s: 200 scans/s, 12 MB left at 8 MB/s is 1.5 s.
  EXPECT_EQ(m.line({4e6, 100}, 10.5), "replay: 4.0/16.0 MB 25% 200 scans/s ETA 0:02");
}

TEST(ProgressMeter, ScansOfALogWithATotal) {
  ProgressMeter m("carmen", ProgressUnit::Scans, 5000, 0.0);
  // 1234 scans in 35 s: 35.26 scans/s; 3766 left take 106.8 s.
  EXPECT_EQ(m.line({1234, 1234}, 35.0), "carmen: 1234/5000 scans 24% 35.3 scans/s ETA 1:47");
}

TEST(ProgressMeter, SmallAndLargeTotalsPickTheirPrefix) {
  EXPECT_EQ(ProgressMeter("r", ProgressUnit::Bytes, 508e3, 0.0).line({254e3, 26}, 1.0),
            "r: 254.0/508.0 kB 50% 26.0 scans/s ETA 0:01");
  EXPECT_EQ(ProgressMeter("r", ProgressUnit::Bytes, 2.5e9, 0.0).line({1e9, 40000}, 100.0),
            "r: 1.0/2.5 GB 40% 400 scans/s ETA 2:30");
}

TEST(ProgressMeter, UnknownTotalShowsCountAndRateOnly) {
  ProgressMeter bytes("replay", ProgressUnit::Bytes, 0.0, 0.0);
  EXPECT_EQ(bytes.line({2.5e6, 300}, 2.0), "replay: 2.5 MB 150 scans/s");
  ProgressMeter scans("replay", ProgressUnit::Scans, 0.0, 0.0);
  EXPECT_EQ(scans.line({300, 300}, 2.0), "replay: 300 scans 150 scans/s");
}

TEST(ProgressMeter, NoRateOrTimeLeftBeforeAnythingIsDone) {
  ProgressMeter m("carmen", ProgressUnit::Scans, 200, 5.0);
  EXPECT_EQ(m.line({0, 0}, 5.0), "carmen: 0/200 scans 0% - scans/s ETA -:--");
  EXPECT_EQ(m.line({0, 0}, 6.0), "carmen: 0/200 scans 0% 0.0 scans/s ETA -:--");
}

TEST(ProgressMeter, DoneBeyondTheTotalIsShownAsTheTotal) {
  // A file that grew while it was replayed: never more than 100 %, no negative time left.
  ProgressMeter m("replay", ProgressUnit::Bytes, 1e6, 0.0);
  EXPECT_EQ(m.line({1.2e6, 50}, 1.0), "replay: 1.0/1.0 MB 100% 50.0 scans/s ETA 0:00");
}

TEST(ProgressMeter, AtMostOneLinePerInterval) {
  ProgressMeter m("carmen", ProgressUnit::Scans, 100, 0.0, 0.5);
  EXPECT_FALSE(m.update({1, 1}, 0.1));
  EXPECT_FALSE(m.update({4, 4}, 0.49));
  const auto first = m.update({5, 5}, 0.5);
  ASSERT_TRUE(first);
  EXPECT_EQ(*first, "carmen: 5/100 scans 5% 10.0 scans/s ETA 0:10");
  EXPECT_FALSE(m.update({8, 8}, 0.9));
  EXPECT_TRUE(m.update({10, 10}, 1.0));
}

TEST(ProgressMeter, FinalLineHasTheMeanRateAndTheTimeTaken) {
  ProgressMeter m("carmen", ProgressUnit::Scans, 200, 2.0);
  EXPECT_EQ(m.final_line({200, 200}, 10.0), "carmen: 200/200 scans 100% 25.0 scans/s in 0:08");
}

TEST(FormatDuration, MinutesAndHours) {
  EXPECT_EQ(format_duration(0.0), "0:00");
  EXPECT_EQ(format_duration(59.6), "1:00");
  EXPECT_EQ(format_duration(725.0), "12:05");
  EXPECT_EQ(format_duration(3723.0), "1:02:03");
  EXPECT_EQ(format_duration(-3.0), "0:00");
}

}  // namespace
}  // namespace refmap::daemon::progress
