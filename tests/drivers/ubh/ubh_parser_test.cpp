// The UrgBenri parser on Hokuyo's real 52-scan recording and on small damaged inputs.
#include "drivers/ubh/ubh_parser.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "drivers/ubh/ubh_file.hpp"
#include "tests/drivers/ubh/real_recording.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::ubh {
namespace {

using testing::kRecording;
using testing::recording_path;

// A header with a 4-step range (steps 10..13), as UrgBenri writes it.
std::string header() {
  return "[appName]\nUrgBenri Standard\n[appVersion]\n1.8.1\n[model]\nUTM-30LX-EW\n"
         "[frontStep]\n540\n[minDistance]\n23\n[maxDistance]\n60000\n[totalSteps]\n1440\n"
         "[startStep]\n10\n[endStep]\n13\n[grouping]\n1\n[serialNumber]\nH0000001\n";
}

std::string scan(long t, const std::string& values) {
  return "[timestamp]\n" + std::to_string(t) + "\n[logtime]\n2016-05-31 21:24:36.614\n[scan]\n" +
         values + "\n";
}

TEST(UbhParser, ReadsHokuyosRecording) {
  REFMAP_REQUIRE_SHARED(kRecording);
  std::string error;
  const auto rec = read_ubh_file(recording_path(), &error);
  ASSERT_TRUE(rec) << error;
  EXPECT_EQ(rec->corrupt_lines, 0u);
  EXPECT_EQ(rec->skipped_scans, 0u);
  EXPECT_EQ(rec->header.model, "UTM-30LX-EW");
  EXPECT_EQ(rec->header.serial, "H1420945");
  EXPECT_EQ(rec->header.capture_mode, "ME_Capture_mode");
  EXPECT_EQ(rec->header.total_steps, 1440);
  EXPECT_EQ(rec->header.front_step, 540);
  EXPECT_EQ(rec->header.min_distance_mm, 23);
  ASSERT_EQ(rec->scans.size(), 52u);
  // Values read off the file with a text editor: the first scan's first pairs, its last pair,
  // and the 100 ms spacing of [timestamp] (every 4th scan of a 25 ms sensor).
  const UbhScan& first = rec->scans.front();
  EXPECT_EQ(first.timestamp_ms, 1445694);
  EXPECT_EQ(first.logtime, "2016-05-31 21:24:36.614");
  ASSERT_EQ(first.steps.size(), 1078u);  // startStep 0 .. endStep 1077
  EXPECT_EQ(first.steps[0].count, 1);
  EXPECT_EQ(first.steps[0].echo[0], (scip::Echo{435, 2383}));
  EXPECT_EQ(first.steps[2].echo[0], (scip::Echo{436, 2416}));
  for (std::size_t i = 1; i < rec->scans.size(); ++i) {
    EXPECT_EQ(rec->scans[i].timestamp_ms - rec->scans[i - 1].timestamp_ms, 100);
    EXPECT_EQ(rec->scans[i].steps.size(), 1078u);
  }
  EXPECT_EQ(rec->scans.back().steps.back().echo[0], (scip::Echo{641, 4468}));
}

TEST(UbhParser, ParsesASmallRecording) {
  const auto rec = parse_ubh(header() + scan(100, "1000|2000;1001|2001;23|0;2|0") +
                             scan(125, "900|1500;901|1501;902|1502;903|1503;"));
  EXPECT_EQ(rec.corrupt_lines, 0u);
  EXPECT_EQ(rec.header.start_step, 10);
  EXPECT_EQ(rec.header.expected_steps(), 4);
  EXPECT_EQ(rec.header.app, "UrgBenri Standard 1.8.1");
  ASSERT_EQ(rec.scans.size(), 2u);
  EXPECT_EQ(rec.scans[0].steps[3].echo[0], (scip::Echo{2, 0}));  // an error code, kept as sent
  EXPECT_EQ(rec.scans[1].timestamp_ms, 125);
  EXPECT_EQ(rec.scans[1].steps[3].echo[0], (scip::Echo{903, 1503}));
}

TEST(UbhParser, WindowsLineEndingsReadTheSame) {
  std::string text = header() + scan(100, "1|2;3|4;5|6;7|8");
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const auto rec = parse_ubh(crlf);
  EXPECT_EQ(rec.corrupt_lines, 0u);
  ASSERT_EQ(rec.scans.size(), 1u);
  EXPECT_EQ(rec.scans[0].steps[3].echo[0], (scip::Echo{7, 8}));
}

// Each damaged scan is skipped and counted; the good ones around it are kept.
TEST(UbhParser, DamagedLinesAreCountedAndTheirScansSkipped) {
  const std::string good = "1|2;3|4;5|6;7|8";
  const std::string text = header() + scan(1, good) + scan(2, "1|2;3|x;5|6;7|8") +  // not a number
                           scan(3, "1|2;3;5|6;7|8") +                               // no intensity
                           scan(4, "1|2;3|4;5|6") +                                 // a step short
                           scan(5, "1|2;;5|6;7|8") +             // an empty pair inside
                           scan(6, "1|2;3|4;5|6;7|999999999") +  // beyond 18 bits
                           "[timestamp]\nsoon\n[logtime]\nx\n[scan]\n" + good + "\n" +
                           "[timestamp]\n7\n[logtime]\nx\n[scan]\n[timestamp]\n8\n[scan]\n" + good +
                           "\n" + "stray text\n" + scan(9, good) + "[timestamp]\n10\n";
  const auto rec = parse_ubh(text);
  ASSERT_EQ(rec.scans.size(), 3u);
  EXPECT_EQ(rec.scans[0].timestamp_ms, 1);
  EXPECT_EQ(rec.scans[1].timestamp_ms, 8);
  EXPECT_EQ(rec.scans[2].timestamp_ms, 9);
  // Five bad [scan] values, a bad [timestamp], a [scan] without value, a stray line, the cut end.
  EXPECT_EQ(rec.corrupt_lines, 9u);
  EXPECT_EQ(rec.skipped_scans, 8u);
  ASSERT_FALSE(rec.issues.empty());
  EXPECT_NE(rec.issues[0].message.find("3|x"), std::string::npos) << rec.issues[0].message;
  EXPECT_EQ(rec.issues[0].line, 34u);  // header 22 lines, first scan 6, the second's 6th
}

TEST(UbhParser, GarbageNeverCrashes) {
  std::string junk;
  for (int i = 0; i < 4000; ++i) junk += static_cast<char>((i * 7919 + 13) % 251);
  const auto rec = parse_ubh(junk + "\n[scan]\n\n[\n]\n[]\n[timestamp]\n-5\n[scan]\n1|2\n");
  EXPECT_TRUE(rec.scans.empty());
  EXPECT_GT(rec.corrupt_lines, 0u);
  EXPECT_LE(rec.issues.size(), UbhRecording::kMaxIssues);
}

TEST(UbhParser, ScanValues) {
  std::string why;
  EXPECT_FALSE(parse_scan_values("", &why));
  EXPECT_FALSE(parse_scan_values("12|", &why));
  EXPECT_FALSE(parse_scan_values("|12", &why));
  EXPECT_FALSE(parse_scan_values("1|2|3", &why));
  EXPECT_FALSE(parse_scan_values("-1|2", &why));
  EXPECT_FALSE(parse_scan_values("262144|2", &why));
  const auto steps = parse_scan_values("262143|0;0|262143");
  ASSERT_TRUE(steps);
  EXPECT_EQ((*steps)[0].echo[0], (scip::Echo{262143, 0}));
  EXPECT_EQ((*steps)[1].echo[0], (scip::Echo{0, 262143}));
}

}  // namespace
}  // namespace refmap::ubh
