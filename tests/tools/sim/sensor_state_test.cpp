// The simulated sensor's SCIP state machine without sockets: request line in, reply bytes out,
// decoded with the lead's ReplyParser (which verifies every check character).
#include "tools/sim/sensor_state.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <iterator>

#include "drivers/scip/encoding.hpp"
#include "tests/tools/sim/sim_server_support.hpp"
#include "tools/sim/rng.hpp"

namespace refmap::sim {
namespace {

using testing::decode;
using testing::Decoded;
using testing::FakeRenderer;

class SensorStateTest : public ::testing::Test {
 protected:
  std::string raw(std::string_view line) {
    std::string out;
    state.handle_request(line, out);
    return out;
  }
  Decoded one(std::string_view line) {
    const auto replies = decode(raw(line));
    EXPECT_EQ(replies.size(), 1u) << line;
    return replies.empty() ? Decoded{} : replies.front();
  }
  std::string status(std::string_view line) { return one(line).status; }
  std::vector<Decoded> periods(int n) {
    std::string out;
    for (int i = 0; i < n; ++i) state.scan_period(out);
    return decode(out);
  }

  FakeRenderer renderer;
  SensorState state{renderer};
};

std::string field(const Decoded& d, const std::string& key) {
  for (const auto& [k, v] : d.fields)
    if (k == key) return v;
  return "<missing " + key + ">";
}

TEST_F(SensorStateTest, VersionParametersAndStateLikeTheUtm30lxEw) {
  const Decoded vv = one("VV");
  EXPECT_EQ(vv.status, "00");
  EXPECT_EQ(field(vv, "VEND"), "Hokuyo Automatic Co.,Ltd.");
  EXPECT_EQ(field(vv, "PROD"), "SOKUIKI Sensor TOP-URG UTM-30LX-EW");
  EXPECT_EQ(field(vv, "PROT"), "SCIP 2.0");
  ASSERT_EQ(vv.fields.size(), 5u);
  const Decoded pp = one("PP");
  EXPECT_EQ(field(pp, "MODL"), "UTM-30LX-EW");
  EXPECT_EQ(field(pp, "DMIN"), "23");
  EXPECT_EQ(field(pp, "DMAX"), "60000");
  EXPECT_EQ(field(pp, "ARES"), "1440");
  EXPECT_EQ(field(pp, "AMIN"), "0");
  EXPECT_EQ(field(pp, "AMAX"), "1080");
  EXPECT_EQ(field(pp, "AFRT"), "540");
  EXPECT_EQ(field(pp, "SCAN"), "2400");
  const Decoded ii = one("II");
  ASSERT_EQ(ii.fields.size(), 7u);
  for (const char* key : {"MODL", "LASR", "SCSP", "MESM", "SBPS", "TIME", "STAT"})
    EXPECT_NE(field(ii, key).rfind("<missing", 0), 0u) << key;
  EXPECT_EQ(field(ii, "LASR"), "OFF");
  EXPECT_EQ(field(ii, "TIME"), "000000");  // 6 hex digits on UTM models
  EXPECT_EQ(field(ii, "MESM"), "000 Idle");
}

TEST_F(SensorStateTest, ReplyLinesMatchTheRealSensorBytes) {
  // Lines a UTM-30LX sent in /work/shared/captures (same keys and values, same checks).
  std::ifstream in(std::string(REFMAP_SOURCE_DIR) + "/../shared/captures/utm-30lx-session.raw",
                   std::ios::binary);
  if (!in) GTEST_SKIP() << "../shared/captures not present";
  const std::string capture((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string pp = raw("PP");
  for (const char* line : {"PP\n00P\n", "DMIN:23;7\n", "DMAX:60000;J\n", "ARES:1440;^\n",
                           "AMIN:0;?\n", "AMAX:1080;Z\n", "AFRT:540;0\n", "SCAN:2400;U\n"}) {
    EXPECT_NE(pp.find(line), std::string::npos) << line;
    EXPECT_NE(capture.find(line), std::string::npos) << line;
  }
  EXPECT_NE(raw("VV").find("VEND:Hokuyo Automatic Co.,Ltd.;[\nPROD:"), std::string::npos);
  EXPECT_EQ(raw("BM"), "BM\n00P\n\n");
  EXPECT_EQ(raw("BM"), "BM\n02R\n\n");  // as in the capture
  EXPECT_EQ(pp.find('\r'), std::string::npos);
  EXPECT_EQ(pp.substr(pp.size() - 2), "\n\n");
}

TEST_F(SensorStateTest, UnknownShortAndLongCommands) {
  EXPECT_EQ(status("XX"), "0E");
  EXPECT_EQ(raw("V"), "V\n0Ee\n\n");  // echoes the parser does not take as replies
  EXPECT_EQ(raw("vv"), "vv\n0Ee\n\n");
  EXPECT_EQ(status("%XY"), "0E");
  EXPECT_EQ(status("VVX"), "0D");
  EXPECT_EQ(status("QT1"), "0D");
  EXPECT_EQ(status("TM"), "0C");
  EXPECT_EQ(status("TM01"), "0D");
  EXPECT_EQ(status("MD000010800100"), "0C");
  EXPECT_EQ(status("MD00001080010000"), "0D");
  ASSERT_EQ(status("BM"), "00");
  EXPECT_EQ(status("GD000010800"), "0C");
  EXPECT_EQ(status("GD00001080010"), "0D");
  EXPECT_EQ(raw(""), "");  // a bare terminator gets no reply
}

TEST_F(SensorStateTest, StateDenialComesBeforeLengthAndParameters) {
  // Spec 3.3.2: priority 7 (denied) before 10-12 (length, parameters).
  EXPECT_EQ(status("GD0000108001"), "10");  // laser off
  EXPECT_EQ(status("GD00"), "10");
  EXPECT_EQ(status("HE0000108001;bad#"), "10");
}

TEST_F(SensorStateTest, ParameterErrors01To07) {
  EXPECT_EQ(status("MDx000108001000"), "01");
  EXPECT_EQ(status("MD0000x08001000"), "02");
  EXPECT_EQ(status("MD00001080x1000"), "03");
  EXPECT_EQ(status("MD00001081010100"), "0D");
  EXPECT_EQ(status("MD0000108101000"), "04");
  EXPECT_EQ(status("MD0100005001000"), "05");
  EXPECT_EQ(status("MD0000108001x00"), "06");
  EXPECT_EQ(status("MD00001080010x0"), "07");
  EXPECT_EQ(status("NE0000108101000"), "04");
  ASSERT_EQ(status("BM"), "00");
  EXPECT_EQ(status("GSx000108001"), "01");
  EXPECT_EQ(status("GS0000-08001"), "02");
  EXPECT_EQ(status("GS000010800 "), "03");
  EXPECT_EQ(status("GS0000200001"), "04");
  EXPECT_EQ(status("GS0500040001"), "05");
}

TEST_F(SensorStateTest, UserStrings) {
  const Decoded ok = one("VV;id_1.a+b-c@d e");
  EXPECT_EQ(ok.status, "00");
  EXPECT_EQ(ok.echo, "VV;id_1.a+b-c@d e");
  EXPECT_EQ(status("VV;12345678901234567"), "0G");  // 17 characters
  EXPECT_EQ(status("VV;1234567890123456"), "00");   // 16
  EXPECT_EQ(status("BM;a#b"), "0H");
  EXPECT_EQ(status("BM;a;b"), "0H");
  EXPECT_EQ(status("MD0000108001000;x*"), "0H");
  const Decoded md = one("MD0000108001002;run7");
  EXPECT_EQ(md.echo, "MD0000108001002;run7");
  const auto scans = periods(2);
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0].echo, "MD0000108001001;run7");
  EXPECT_EQ(scans[1].echo, "MD0000108001000;run7");
}

TEST_F(SensorStateTest, LaserAndSingleShots) {
  EXPECT_EQ(status("BM"), "00");
  EXPECT_EQ(status("BM"), "02");
  EXPECT_EQ(field(one("II"), "LASR"), "ON");
  const Decoded gd = one("GD0000108001");
  EXPECT_EQ(gd.status, "00");
  ASSERT_TRUE(gd.scan);
  ASSERT_EQ(gd.scan->steps.size(), 1081u);
  EXPECT_EQ(gd.scan->steps[10].echo[0].range_mm, 1010u);
  EXPECT_EQ(gd.scan->steps[10].count, 1);  // GD: first echo only
  const Decoded he = one("HE0100010203");
  ASSERT_TRUE(he.scan);
  ASSERT_EQ(he.scan->steps.size(), 1u);   // steps 100-102 in one group
  EXPECT_EQ(he.scan->steps[0].count, 2);  // step 100 has 1 + 100 % 3 = 2 echoes
  EXPECT_EQ(he.scan->steps[0].echo[1].range_mm, 1000u + 100 + 100 + 1);
  EXPECT_EQ(he.scan->steps[0].echo[0].intensity, 600u);
  EXPECT_EQ(he.scan->timestamp_ms, 25u);  // second scan of the laser-on state
  EXPECT_EQ(status("QT"), "00");
  EXPECT_EQ(status("GE0000108001"), "10");
  EXPECT_EQ(field(one("II"), "LASR"), "OFF");
}

TEST_F(SensorStateTest, TimeAdjustStatuses) {
  EXPECT_EQ(status("TM1"), "04");
  EXPECT_EQ(status("TM2"), "03");
  EXPECT_EQ(status("TM3"), "01");
  EXPECT_EQ(status("TMx"), "01");
  EXPECT_EQ(status("TM0"), "00");
  EXPECT_EQ(status("TM0"), "02");
  const Decoded t = one("TM1;q1");
  EXPECT_EQ(t.status, "00");
  ASSERT_TRUE(t.time_ms);
  EXPECT_EQ(*t.time_ms, 0u);
  EXPECT_EQ(status("PP"), "10");  // spec 3.22: not in time adjustment
  EXPECT_EQ(status("VV"), "00");
  EXPECT_EQ(status("II"), "00");
  EXPECT_EQ(status("BM"), "10");
  EXPECT_EQ(status("MD0000108001000"), "10");
  EXPECT_EQ(status("TM2"), "00");
  EXPECT_EQ(status("TM2"), "03");
  // QT also leaves time adjustment.
  EXPECT_EQ(status("TM0"), "00");
  EXPECT_EQ(status("QT"), "00");
  EXPECT_EQ(status("TM1"), "04");
  // TM0 is denied while streaming.
  EXPECT_EQ(status("MD0000108001000"), "00");
  EXPECT_EQ(status("TM0"), "10");
}

TEST_F(SensorStateTest, BootingTm0FailsWithStatus10) {
  state.set_tm0_blocked(true);
  EXPECT_EQ(status("TM0"), "10");
  state.set_tm0_blocked(false);
  EXPECT_EQ(status("TM0"), "00");
}

TEST_F(SensorStateTest, ClockRunsWithScanPeriodsAndResets) {
  ASSERT_EQ(status("MD0000108001000"), "00");
  const auto scans = periods(4);
  ASSERT_EQ(scans.size(), 4u);
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].status, "99");
    EXPECT_EQ(scans[i].scan->timestamp_ms, 25u * i);
    EXPECT_EQ(scans[i].echo, "MD0000108001000");  // unlimited: remaining 00
  }
  EXPECT_EQ(status("QT"), "00");
  EXPECT_EQ(field(one("II"), "TIME"), "000064");  // 100 ms
  for (const char* reset : {"RS", "RT"}) {
    ASSERT_EQ(status("MD0000108001000"), "00");
    periods(3);
    EXPECT_EQ(status(reset), "00");
    EXPECT_FALSE(state.streaming());
    EXPECT_EQ(status("TM0"), "00");
    EXPECT_EQ(*one("TM1").time_ms, 0u) << reset;
    EXPECT_EQ(status("TM2"), "00");
  }
}

TEST_F(SensorStateTest, ClockIs24BitsAndWraps) {
  FakeRenderer r;
  SensorConfig c;
  c.clock_start_ms = 0xFFFFFF - 10;
  SensorState s(r, c);
  std::string out;
  s.handle_request("MD0000000101002", out);
  s.scan_period(out);
  s.scan_period(out);
  const auto replies = decode(out);
  ASSERT_EQ(replies.size(), 3u);
  EXPECT_EQ(replies[1].scan->timestamp_ms, 0xFFFFFFu - 10);
  EXPECT_EQ(replies[2].scan->timestamp_ms, 14u);  // wrapped
}

TEST_F(SensorStateTest, RemainingScansInTheEchoAndTheEnd) {
  const Decoded start = one("ME0000108001103");
  EXPECT_EQ(start.status, "00");
  EXPECT_FALSE(start.scan);
  const auto scans = periods(3 * 2 + 3);
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(scans[0].echo, "ME0000108001102");
  EXPECT_EQ(scans[1].echo, "ME0000108001101");
  EXPECT_EQ(scans[2].echo, "ME0000108001100");
  EXPECT_FALSE(state.streaming());  // back to standby after the last scan
  EXPECT_EQ(field(one("II"), "LASR"), "OFF");
}

TEST_F(SensorStateTest, ScanIntervalSkipsScans) {
  ASSERT_EQ(status("MD0000108001200"), "00");  // two scans skipped after each
  const auto scans = periods(9);
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(scans[0].scan->timestamp_ms, 0u);
  EXPECT_EQ(scans[1].scan->timestamp_ms, 75u);
  EXPECT_EQ(scans[2].scan->timestamp_ms, 150u);
}

TEST_F(SensorStateTest, NewContinuousCommandReplacesTheStream) {
  ASSERT_EQ(status("MD0000108001000"), "00");
  periods(2);
  ASSERT_EQ(status("NE0000000501001"), "00");
  const auto scans = periods(3);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0].echo, "NE0000000501000");
  ASSERT_EQ(scans[0].scan->steps.size(), 6u);
  EXPECT_EQ(scans[0].scan->steps[2].count, 3);  // step 2: three echoes
}

TEST_F(SensorStateTest, ClusteringReportsTheSmallestDistanceOverTcpFormats) {
  renderer.step = [](int s, double) {
    scip::StepEchoes e;
    e.count = 1;
    e.echo[0] = {static_cast<std::uint32_t>(s % 4 == 1 ? 500 + s : 3000 - s), 7};
    return e;
  };
  ASSERT_EQ(status("MS0000001204001"), "00");
  const auto scans = periods(1);
  ASSERT_EQ(scans.size(), 1u);
  const auto& steps = scans[0].scan->steps;
  ASSERT_EQ(steps.size(), 4u);  // 0-3, 4-7, 8-11, 12
  EXPECT_EQ(steps[0].echo[0].range_mm, 501u);
  EXPECT_EQ(steps[1].echo[0].range_mm, 505u);
  EXPECT_EQ(steps[2].echo[0].range_mm, 509u);
  EXPECT_EQ(steps[3].echo[0].range_mm, 2988u);
}

TEST(ClusterSteps, ErrorsAreIgnoredUnlessAllAreErrors) {
  std::vector<scip::StepEchoes> full(kStepCount);
  auto set = [&](int s, std::initializer_list<std::uint32_t> ranges) {
    auto& e = full[static_cast<std::size_t>(s)];
    e.count = 0;
    for (std::uint32_t r : ranges) e.echo[e.count++] = {r, r + 1};
  };
  set(0, {5});           // error code 5
  set(1, {4000, 9000});  // the group's smallest real distance, two echoes
  set(2, {1});           // error code 1
  set(3, {4500});
  set(4, {3});
  set(5, {2});
  set(6, {7});
  std::vector<scip::StepEchoes> out;
  cluster_steps(full, 0, 6, 4, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].count, 2);  // multi-echo: all echoes of the chosen step
  EXPECT_EQ(out[0].echo[0].range_mm, 4000u);
  EXPECT_EQ(out[0].echo[1].range_mm, 9000u);
  EXPECT_EQ(out[1].echo[0].range_mm, 2u);  // all errors: the smallest error code
  cluster_steps(full, 2, 3, 0, out);       // cluster 0 means 1
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].echo[0].range_mm, 1u);
}

TEST_F(SensorStateTest, TwoCharacterDistancesAreClampedTo4095) {
  renderer.step = [](int, double) {
    scip::StepEchoes e;
    e.count = 1;
    e.echo[0] = {30000, 1};
    return e;
  };
  ASSERT_EQ(status("BM"), "00");
  const Decoded gs = one("GS0000001001");
  ASSERT_TRUE(gs.scan);
  EXPECT_EQ(gs.scan->steps[0].echo[0].range_mm, 4095u);
  EXPECT_EQ(one("GD0000001001").scan->steps[0].echo[0].range_mm, 30000u);
}

// Past the trajectory's end (hold, the default) scene time goes on: the renderer's trajectory
// holds the last pose, while each scan gets its own noise and a constant-rate rig keeps turning.
TEST_F(SensorStateTest, SceneTimeStartsAtTheSessionsFirstMeasurementAndGoesOnPastTheTrajectory) {
  renderer.duration = 0.05;
  periods(0);
  ASSERT_EQ(status("BM"), "00");
  one("GD0000000101");  // virtual 0 -> scene 0
  ASSERT_EQ(status("MD0000000101000"), "00");
  periods(4);
  EXPECT_EQ(renderer.times, (std::vector<double>{0.0, 0.025, 0.05, 0.075, 0.1}));
  EXPECT_EQ(renderer.stamps, (std::vector<std::uint32_t>{0, 25, 50, 75, 100}));
  state.begin_session();  // a new client: scene time restarts, the clock does not
  ASSERT_EQ(status("MD0000000101000"), "00");
  periods(1);
  EXPECT_EQ(renderer.times.back(), 0.0);
  EXPECT_EQ(renderer.stamps.back(), 125u);
}

TEST(SensorStateModes, LoopAndOnce) {
  FakeRenderer r;
  r.duration = 0.05;
  SensorConfig c;
  c.trajectory_end = TrajectoryEnd::loop;
  SensorState looped(r, c);
  std::string out;
  looped.handle_request("MD0000000101000", out);
  for (int i = 0; i < 5; ++i) looped.scan_period(out);
  const std::vector<double> expected{0.0, 0.025, 0.0, 0.025, 0.0};
  ASSERT_EQ(r.times.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(r.times[i], expected[i], 1e-9);

  FakeRenderer r2;
  r2.duration = 0.05;
  c.trajectory_end = TrajectoryEnd::once;
  SensorState once(r2, c);
  out.clear();
  once.handle_request("MD0000000101000", out);
  int sent = 0;
  for (int i = 0; i < 6; ++i) sent += once.scan_period(out) ? 1 : 0;
  EXPECT_EQ(sent, 3);  // t = 0, 0.025, 0.05
  EXPECT_TRUE(once.trajectory_ended());
}

TEST_F(SensorStateTest, StateCodeSleepAndReboot) {
  const std::string st = raw("%ST");
  EXPECT_EQ(st, "%ST\n00P\n000" + std::string(1, scip::check_character("000")) + "\n\n");
  EXPECT_EQ(status("%SL"), "00");
  EXPECT_EQ(status("BM"), "10");
  EXPECT_EQ(status("QT"), "00");
  EXPECT_EQ(status("RB"), "01");
  EXPECT_FALSE(state.reboot_requested());
  EXPECT_EQ(status("RB"), "00");
  EXPECT_TRUE(state.reboot_requested());
  EXPECT_EQ(status("CR00"), "04");  // nothing can be changed on this product (capture: 04)
  EXPECT_EQ(status("SS115200"), "04");
}

TEST_F(SensorStateTest, FuzzedRequestLinesAlwaysGetOneWellFormedReply) {
  Rng rng(42);
  const std::string alphabet = "GDSEHMNVPIBQTRS%L0123456789;&x_ .@\x01\x7f\xff";
  for (int i = 0; i < 20000; ++i) {
    std::string line;
    const std::size_t n = 1 + rng.next() % kMaxRequestLine;
    for (std::size_t k = 0; k < n; ++k) line.push_back(alphabet[rng.next() % alphabet.size()]);
    if (rng.next() % 4 == 0) line = (rng.next() % 2 ? "MD" : "GE") + line;
    std::string out;
    state.handle_request(line, out);
    while (state.streaming() && rng.next() % 2) state.scan_period(out);
    // Echo, a checked status line, checked data lines, an empty line (spec 2.4).
    ASSERT_EQ(out.compare(0, line.size() + 1, line + "\n"), 0) << line;
    std::size_t pos = line.size() + 1;
    int lines = 0;
    while (true) {
      const std::size_t lf = out.find('\n', pos);
      ASSERT_NE(lf, std::string::npos) << line;
      const std::string_view l(out.data() + pos, lf - pos);
      pos = lf + 1;
      if (l.empty()) break;
      const std::size_t semi = l.rfind(';');
      const bool key_value = semi != std::string_view::npos && semi + 2 == l.size() &&
                             scip::check_character(l.substr(0, semi)) == l.back();
      ASSERT_TRUE(scip::has_valid_check(l) || key_value) << line << " -> " << l;
      ASSERT_LE(l.size(), 65u);
      ++lines;
    }
    ASSERT_GE(lines, 1) << line;
    if (line.size() >= 2 && std::isupper(static_cast<unsigned char>(line[0]))) {
      scip::ReplyParser parser;  // plausible echoes also pass the lead's parser
      testing::Collector c;
      parser.feed(out, c);
      if (c.errors.empty()) {
        ASSERT_GE(c.replies.size(), 1u);
        EXPECT_EQ(c.replies.front().echo, line);
      }
    }
    if (rng.next() % 8 == 0) state.begin_session();
  }
}

}  // namespace
}  // namespace refmap::sim
