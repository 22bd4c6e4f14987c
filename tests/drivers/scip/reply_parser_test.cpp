#include "drivers/scip/reply_parser.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "drivers/scip/encoding.hpp"
#include "drivers/scip/reply_encoder.hpp"
#include "tests/support/shared_data.hpp"

namespace refmap::scip {
namespace {

// A copy of everything the parser delivered, comparable across runs.
struct Recorded {
  std::string echo, status;
  int body_index = 0;
  std::uint32_t timestamp = 0;
  std::vector<StepEchoes> steps;
  KeyValues fields;
  bool operator==(const Recorded&) const = default;
};

struct RecordingSink : ReplySink {
  std::vector<Recorded> replies;
  std::vector<ParseError> errors;
  void on_reply(const Reply& r) override {
    Recorded rec{std::string(r.echo), std::string(r.status), static_cast<int>(r.body.index()), 0,
                 {}, r.fields};
    if (const Scan* s = r.scan()) {
      rec.timestamp = s->timestamp_ms;
      rec.steps = s->steps;
    }
    if (auto t = std::get_if<TimeInfo>(&r.body)) rec.timestamp = t->timestamp_ms;
    replies.push_back(std::move(rec));
  }
  void on_error(const ParseError& e) override { errors.push_back(e); }
};

RecordingSink parse_all(std::string_view bytes, ReplyParser& parser) {
  RecordingSink sink;
  parser.feed(bytes, sink);
  return sink;
}

RecordingSink parse_all(std::string_view bytes) {
  ReplyParser parser;
  return parse_all(bytes, parser);
}

std::string scan_reply(const MeasurementRequest& req, std::string_view status, std::uint32_t stamp,
                       const std::vector<StepEchoes>& steps) {
  std::string out, scratch;
  append_scan_reply(out, echo_text(req), status, stamp, traits(req.kind), steps, scratch);
  return out;
}

std::vector<StepEchoes> sample_steps(int n, int echoes) {
  std::vector<StepEchoes> steps(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    auto& s = steps[static_cast<std::size_t>(i)];
    s.count = static_cast<std::uint8_t>(1 + (i % echoes));
    for (int e = 0; e < s.count; ++e) {
      s.echo[static_cast<std::size_t>(e)] = Echo{static_cast<std::uint32_t>(500 + 37 * i + 900 * e),
                                                 static_cast<std::uint32_t>(1000 + 11 * i + e)};
    }
  }
  return steps;
}

TEST(ReplyParser, DecodesTheRealUtm30lxSession) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const std::string bytes = testing::read_file(testing::shared_path("captures/utm-30lx-session.raw"));
  ReplyParser parser;
  RecordingSink sink = parse_all(bytes, parser);
  EXPECT_TRUE(sink.errors.empty()) << sink.errors.front().message;
  EXPECT_EQ(parser.counters().check_errors, 0u);

  // Requests in utm-30lx-session.cmds: VV VV PP II BM CR00 VV PP II ME0000108001101.
  std::vector<std::string> echoes;
  for (const auto& r : sink.replies) echoes.push_back(r.echo);
  EXPECT_EQ(echoes, (std::vector<std::string>{"VV", "VV", "PP", "II", "BM", "CR00", "VV", "PP",
                                              "II", "ME0000108001101", "ME0000108001100"}));
  ASSERT_EQ(sink.replies.size(), 11u);
  EXPECT_EQ(sink.replies[4].status, "02");   // BM: laser already on
  EXPECT_EQ(sink.replies[5].status, "04");   // CR00 rejected
  EXPECT_EQ(sink.replies[9].status, "00");   // ME start acknowledgement
  EXPECT_EQ(sink.replies[10].status, "99");  // the scan
  EXPECT_EQ(sink.replies[10].steps.size(), 1081u);
  for (const auto& step : sink.replies[10].steps) EXPECT_EQ(step.count, 1);
  EXPECT_EQ(parser.counters().scans, 1u);
}

TEST(ReplyParser, TypesTheInformationReplies) {
  REFMAP_REQUIRE_SHARED("captures/utm-30lx-session.raw");
  const std::string bytes = testing::read_file(testing::shared_path("captures/utm-30lx-session.raw"));
  struct Typed : ReplySink {
    std::vector<VersionInfo> vv;
    std::vector<SensorParams> pp;
    std::vector<StateInfo> ii;
    void on_reply(const Reply& r) override {
      if (auto v = std::get_if<VersionInfo>(&r.body)) vv.push_back(*v);
      if (auto p = std::get_if<SensorParams>(&r.body)) pp.push_back(*p);
      if (auto s = std::get_if<StateInfo>(&r.body)) ii.push_back(*s);
    }
  } sink;
  ReplyParser parser;
  parser.feed(bytes, sink);
  ASSERT_EQ(sink.vv.size(), 3u);
  EXPECT_EQ(sink.vv[0].vendor, "Hokuyo Automatic Co.,Ltd.");
  EXPECT_EQ(sink.vv[0].product, "SOKUIKI Sensor TOP-URG UTM-30LX");
  EXPECT_EQ(sink.vv[0].firmware, "P.1.05(17/Apr./2009)");
  EXPECT_EQ(sink.vv[0].protocol, "SCIP 2.0");
  EXPECT_EQ(sink.vv[0].serial, "00903971");
  ASSERT_EQ(sink.pp.size(), 2u);
  EXPECT_EQ(sink.pp[0].model, "UTM-30LX(Hokuyo Automatic Co.,Ltd.)");
  EXPECT_EQ(sink.pp[0].dmin_mm, 23);
  EXPECT_EQ(sink.pp[0].dmax_mm, 60000);
  EXPECT_EQ(sink.pp[0].angular_resolution, 1440);
  EXPECT_EQ(sink.pp[0].first_step, 0);
  EXPECT_EQ(sink.pp[0].last_step, 1080);
  EXPECT_EQ(sink.pp[0].front_step, 540);
  EXPECT_EQ(sink.pp[0].scan_rpm, 2400);
  ASSERT_EQ(sink.ii.size(), 2u);
  EXPECT_EQ(sink.ii[0].laser, "ON");
  EXPECT_EQ(sink.ii[0].measurement_mode, "CLASSIC");
  EXPECT_EQ(sink.ii[0].time_ms, 0x4991D0u);
  EXPECT_EQ(sink.ii[0].status, "Sensor works well.");
}

TEST(ReplyParser, DecodesTheUxmSessionWithTimeQueriesAndGd) {
  REFMAP_REQUIRE_SHARED("captures/uxm-30lx-e-session.raw");
  const std::string bytes =
      testing::read_file(testing::shared_path("captures/uxm-30lx-e-session.raw"));
  ReplyParser parser;
  RecordingSink sink = parse_all(bytes, parser);
  EXPECT_TRUE(sink.errors.empty()) << sink.errors.front().message;
  int tm1 = 0;
  std::uint32_t last_time = 0;
  const Recorded* gd = nullptr;
  for (const auto& r : sink.replies) {
    if (r.echo == "TM1") {
      ++tm1;
      EXPECT_GE(r.timestamp, last_time);  // the sensor clock never runs backwards
      last_time = r.timestamp;
    }
    if (r.echo.starts_with("GD")) gd = &r;
  }
  EXPECT_EQ(tm1, 10);
  ASSERT_NE(gd, nullptr);
  EXPECT_EQ(gd->echo, "GD0000076001");
  EXPECT_EQ(gd->steps.size(), 761u);
}

TEST(ReplyParser, DecodesMultiEchoScansWithIntensities) {
  const MeasurementRequest req{Measurement::NE, 0, 1080, 1, 0, 0, ""};
  const auto steps = sample_steps(1081, 3);
  const RecordingSink sink = parse_all(scan_reply(req, "99", 123456, steps));
  ASSERT_EQ(sink.replies.size(), 1u);
  EXPECT_EQ(sink.replies[0].timestamp, 123456u);
  EXPECT_EQ(sink.replies[0].steps, steps);
}

TEST(ReplyParser, DecodesEveryMeasurementFormat) {
  for (auto kind : {Measurement::GD, Measurement::GE, Measurement::GS, Measurement::HD,
                    Measurement::HE, Measurement::MD, Measurement::ME, Measurement::MS,
                    Measurement::ND, Measurement::NE}) {
    const MeasurementTraits t = traits(kind);
    const MeasurementRequest req{kind, 100, 300, 2, 0, 0, ""};
    auto steps = sample_steps(req.step_count(), t.multi_echo ? 3 : 1);
    for (auto& s : steps) {
      for (auto& e : s.echo) {
        if (t.distance_width == 2) e.range_mm %= 4096;
        if (!t.has_intensity) e.intensity = 0;
      }
    }
    const RecordingSink sink = parse_all(scan_reply(req, t.continuous ? "99" : "00", 77, steps));
    ASSERT_EQ(sink.replies.size(), 1u) << code(kind);
    EXPECT_EQ(sink.replies[0].steps, steps) << code(kind);
  }
}

TEST(ReplyParser, EncodedValueMaySpanLinesAndAmpersandMayStartALine) {
  // 64-character blocks cut values and '&' wherever they fall; with varying echo counts
  // every alignment appears somewhere in this scan.
  const MeasurementRequest req{Measurement::NE, 0, 200, 1, 0, 0, ""};
  const auto steps = sample_steps(201, 3);
  const std::string bytes = scan_reply(req, "99", 1, steps);
  bool ampersand_starts_line = bytes.find("\n&") != std::string::npos;
  EXPECT_TRUE(ampersand_starts_line);
  EXPECT_EQ(parse_all(bytes).replies.at(0).steps, steps);
}

TEST(ReplyParser, SplittingAtEveryByteBoundaryGivesIdenticalReplies) {
  std::string stream;
  append_status_reply(stream, "QT", "00");
  stream += scan_reply({Measurement::NE, 0, 1080, 1, 0, 0, ""}, "99", 5, sample_steps(1081, 2));
  append_status_reply(stream, "BM", "02");
  stream += scan_reply({Measurement::GS, 0, 40, 1, 0, 0, ""}, "00", 9, sample_steps(41, 1));
  if (std::filesystem::exists(testing::shared_path("captures/utm-30lx-session.raw"))) {
    stream += testing::read_file(testing::shared_path("captures/utm-30lx-session.raw"));
  }
  const RecordingSink whole = parse_all(stream);
  ASSERT_GE(whole.replies.size(), 4u);
  for (std::size_t cut = 1; cut < stream.size(); ++cut) {
    ReplyParser parser;
    RecordingSink sink;
    parser.feed(std::string_view(stream).substr(0, cut), sink);
    parser.feed(std::string_view(stream).substr(cut), sink);
    ASSERT_EQ(sink.replies, whole.replies) << "split at byte " << cut;
  }
  // And one byte at a time.
  ReplyParser parser;
  RecordingSink sink;
  for (char c : stream) parser.feed(std::string_view(&c, 1), sink);
  EXPECT_EQ(sink.replies, whole.replies);
}

TEST(ReplyParser, BadCheckCharacterIsCountedAndTheStreamContinues) {
  const MeasurementRequest req{Measurement::NE, 0, 1080, 1, 0, 0, ""};
  std::string first = scan_reply(req, "99", 100, sample_steps(1081, 2));
  const std::string second = scan_reply(req, "99", 125, sample_steps(1081, 2));
  // Corrupt the check character of the third data line of the first scan.
  std::size_t pos = 0;
  for (int line = 0; line < 6; ++line) pos = first.find('\n', pos) + 1;
  first[pos - 2] = first[pos - 2] == '0' ? '1' : '0';
  ReplyParser parser;
  const RecordingSink sink = parse_all(first + second + first + second, parser);
  EXPECT_EQ(parser.counters().check_errors, 2u);
  EXPECT_EQ(parser.counters().scans, 2u);
  ASSERT_EQ(sink.errors.size(), 2u);
  EXPECT_EQ(sink.errors[0].kind, ParseErrorKind::CheckCharacter);
  EXPECT_EQ(sink.errors[0].offset, 0u);
  EXPECT_EQ(sink.errors[1].offset, first.size() + second.size());
  ASSERT_EQ(sink.replies.size(), 2u);
  EXPECT_EQ(sink.replies[0].timestamp, 125u);
}

TEST(ReplyParser, ResynchronisesAfterGarbage) {
  std::string stream = "\x01\x02garbage\xff\nmore junk\n";
  append_status_reply(stream, "BM", "00");
  stream += "noise without end";
  stream += std::string(70000, 'x');  // beyond the reply limit: skipped up to an empty line
  stream += "\n\n";
  append_status_reply(stream, "QT", "00");
  ReplyParser parser;
  const RecordingSink sink = parse_all(stream, parser);
  ASSERT_EQ(sink.replies.size(), 2u);
  EXPECT_EQ(sink.replies[0].echo, "BM");
  EXPECT_EQ(sink.replies[1].echo, "QT");
  EXPECT_EQ(parser.counters().garbage, 1u);
  EXPECT_EQ(parser.counters().oversized, 1u);
  EXPECT_GE(parser.counters().resyncs, 2u);
}

// Issue 16: resyncs counts bursts of skipping, skipped_blocks every block skipped. Three junk
// blocks in a row, a good reply, two more junk blocks, a good reply: 2 bursts, 5 blocks.
TEST(ReplyParser, ResyncsCountBurstsAndSkippedBlocksCountBlocks) {
  std::string stream;
  for (int i = 0; i < 3; ++i) stream += "junk " + std::to_string(i) + "\n\n";
  append_status_reply(stream, "BM", "00");
  for (int i = 0; i < 2; ++i) stream += "noise\n\n";
  append_status_reply(stream, "QT", "00");
  ReplyParser parser;
  const RecordingSink sink = parse_all(stream, parser);
  ASSERT_EQ(sink.replies.size(), 2u);
  EXPECT_EQ(parser.counters().skipped_blocks, 5u);
  EXPECT_EQ(parser.counters().resyncs, 2u);
}

// Found by the fuzz target: a PP field too large for an int (with a valid check character)
// overflowed the decimal conversion. It reads as absent (0); the other fields are unaffected.
TEST(ReplyParser, APpFieldTooLargeForAnIntReadsAsAbsent) {
  const auto line = [](const std::string& payload) {
    return payload + check_character(payload) + "\n";
  };
  const std::string stream = "PP\n00P\n" + line("MODL:UTM-30LX;") + line("DMIN:23;") +
                             line("DMAX:120000900397;") + line("ARES:1440;") + "\n";
  ReplyParser parser;
  std::vector<SensorParams> pp;
  struct Sink : ReplySink {
    std::vector<SensorParams>* out;
    void on_reply(const Reply& r) override {
      if (auto p = std::get_if<SensorParams>(&r.body)) out->push_back(*p);
    }
    void on_error(const ParseError&) override {}
  } sink;
  sink.out = &pp;
  parser.feed(stream, sink);
  ASSERT_EQ(pp.size(), 1u);
  EXPECT_EQ(pp[0].dmin_mm, 23);
  EXPECT_EQ(pp[0].dmax_mm, 0);
  EXPECT_EQ(pp[0].angular_resolution, 1440);
}

TEST(ReplyParser, ReportsErrorStatusesAsRepliesWithoutData) {
  std::string stream;
  append_status_reply(stream, "NE0100005001000", "05");
  ReplyParser parser;
  const RecordingSink sink = parse_all(stream, parser);
  ASSERT_EQ(sink.replies.size(), 1u);
  EXPECT_EQ(sink.replies[0].status, "05");
  EXPECT_EQ(parser.counters().error_status, 1u);
}

TEST(ReplyParser, RejectsScansWithTheWrongNumberOfSteps) {
  const MeasurementRequest req{Measurement::MD, 0, 10, 1, 0, 0, ""};
  std::string stream = scan_reply(req, "99", 1, sample_steps(10, 1));  // one step short
  ReplyParser parser;
  const RecordingSink sink = parse_all(stream, parser);
  EXPECT_TRUE(sink.replies.empty());
  EXPECT_EQ(parser.counters().malformed, 1u);
}

TEST(ReplyParser, ScanRepliesDoNotAllocateOnceWarm) {
  const MeasurementRequest req{Measurement::NE, 0, 1080, 1, 0, 0, ""};
  const std::string bytes = scan_reply(req, "99", 1, sample_steps(1081, 3));
  ReplyParser parser;
  RecordingSink warm;
  parser.feed(bytes, warm);
  struct Counting : ReplySink {
    const Scan* last = nullptr;
    void on_reply(const Reply& r) override { last = r.scan(); }
  } sink;
  parser.feed(bytes, sink);
  const Scan* first = sink.last;
  const auto* data = first->steps.data();
  parser.feed(bytes, sink);
  EXPECT_EQ(sink.last, first);              // the same reused scan object
  EXPECT_EQ(sink.last->steps.data(), data); // and the same step storage
}

}  // namespace
}  // namespace refmap::scip
