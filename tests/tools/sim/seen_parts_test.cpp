// What the scanner saw (SeenPartsRecorder, the truth file's `seen_parts`) in small worlds whose
// visible parts follow from plain geometry (noise off, scanner at the origin looking along +x).
#include "tools/sim/seen_parts.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "sim_test_util.hpp"
#include "tools/sim/truth.hpp"

namespace refmap::sim {
namespace {

using testing::add_object;
using testing::tiny_scene;

double total(const std::vector<SeenInterval>& parts) {
  double sum = 0.0;
  for (const SeenInterval& p : parts) sum += p.to - p.from;
  return sum;
}

SeenPartsRecorder record_one_scan(const Scene& scene) {
  const Simulator sim(scene);
  SeenPartsRecorder recorder(sim.scene());
  RenderedScan scan;
  sim.render_scan(0.0, scan);
  recorder.add(scan);
  return recorder;
}

TEST(SeenParts, MergesOverlappingAndTouchingIntervals) {
  const auto merged = merge_intervals({{3.0, 4.0}, {0.0, 1.0}, {0.5, 2.0}, {2.0, 2.5}});
  ASSERT_EQ(merged.size(), 2U);
  EXPECT_DOUBLE_EQ(merged[0].from, 0.0);
  EXPECT_DOUBLE_EQ(merged[0].to, 2.5);
  EXPECT_DOUBLE_EQ(merged[1].from, 3.0);
  EXPECT_DOUBLE_EQ(merged[1].to, 4.0);
}

// A wall x = 3, y -2..2, and a box (x 1.5..2, y 0.1..1.5) whose shadow from the origin covers the
// wall from y = 3 * 0.1 / 2 = 0.15 up: the wall is seen along its first 2.15 m only.
TEST(SeenParts, ABoxHidesTheUpperPartOfAWall) {
  Scene s = tiny_scene();
  add_object(s, "wall", "paper", {{3.0, -2.0}, {3.0, 2.0}});
  add_object(s, "box", "paper", {{1.5, 0.1}, {2.0, 0.1}, {2.0, 1.5}, {1.5, 1.5}, {1.5, 0.1}});
  const SeenPartsRecorder r = record_one_scan(s);
  const auto wall = r.parts(0, SeenVia::direct);
  ASSERT_EQ(wall.size(), 1U);
  EXPECT_NEAR(wall[0].from, 0.0, 0.02);
  EXPECT_NEAR(wall[0].to, 2.15, 0.02);  // the last beam below the shadow, plus half a spacing
  EXPECT_TRUE(r.parts(0, SeenVia::through_glass).empty());
  EXPECT_TRUE(r.parts(0, SeenVia::crossed).empty());
  // The box shows its south face (arc 0..0.5) and its west face (arc 2.4..3.8) only. The south
  // face is seen at grazing incidence: its beams at 3.75 .. 3.0 degrees hit it at
  // x = 0.1 / tan(angle) = 1.527 .. 1.908 (arc 0.027 .. 0.408), and nothing is known beyond.
  const auto box = r.parts(1, SeenVia::direct);
  ASSERT_EQ(box.size(), 2U);
  EXPECT_GE(box[0].from, 0.0);
  EXPECT_LE(box[0].from, 0.027);
  EXPECT_GE(box[0].to, 0.408);
  EXPECT_LE(box[0].to, 0.43);
  EXPECT_NEAR(box[1].from, 2.4, 0.01);
  EXPECT_NEAR(box[1].to, 3.8, 0.01);
}

// A pane x = 2, y -1..1 in front of the wall x = 3, y -2..2: the beams through it reach the wall
// for |y| <= 1.5 (arc 0.5..3.5), the rest of the wall is seen directly; the pane is crossed over
// its whole length.
TEST(SeenParts, GlassSplitsAWallIntoDirectAndThroughGlassParts) {
  Scene s = tiny_scene();
  add_object(s, "wall", "paper", {{3.0, -2.0}, {3.0, 2.0}});
  add_object(s, "pane", "glass", {{2.0, -1.0}, {2.0, 1.0}});
  const SeenPartsRecorder r = record_one_scan(s);
  const auto behind = r.parts(0, SeenVia::through_glass);
  ASSERT_EQ(behind.size(), 1U);
  EXPECT_NEAR(behind[0].from, 0.5, 0.02);
  EXPECT_NEAR(behind[0].to, 3.5, 0.02);
  const auto direct = r.parts(0, SeenVia::direct);
  ASSERT_EQ(direct.size(), 2U);
  EXPECT_NEAR(direct[0].from, 0.0, 0.02);
  EXPECT_NEAR(direct[0].to, 0.5, 0.02);
  EXPECT_NEAR(direct[1].from, 3.5, 0.02);
  EXPECT_NEAR(direct[1].to, 4.0, 0.02);
  const auto pane = r.parts(1, SeenVia::crossed);
  ASSERT_EQ(pane.size(), 1U);
  EXPECT_NEAR(pane[0].from, 0.0, 0.02);
  EXPECT_NEAR(pane[0].to, 2.0, 0.02);
  for (const SeenInterval& p : r.parts(1, SeenVia::direct)) {  // its own echoes: near the normal
    EXPECT_GE(p.from, 0.8);
    EXPECT_LE(p.to, 1.2);
  }
}

// A mirror x = 2, y -0.5..0.5 facing the scanner shows the wall x = -3 behind the scanner (out
// of its field of view): the beam at angle a meets the mirror at y = 2 tan a and the wall at
// y = 7 tan a, so for |y| <= 1.75, except where the robot's own body (radius 0.15 m at the
// origin) is in the way: the reflected ray passes it at 4 tan a / sqrt(1 + tan^2 a) < 0.15, i.e.
// |y| < 0.263. Mirrored parts, never direct ones.
TEST(SeenParts, AMirrorShowsAWallOnlyAsMirrored) {
  Scene s = tiny_scene();
  s.scanner.amin = 240;  // +-60 degrees: the wall behind is out of view
  s.scanner.amax = 840;
  add_object(s, "wall", "paper", {{-3.0, -3.0}, {-3.0, 3.0}});
  add_object(s, "mirror", "mirror", {{2.0, -0.5}, {2.0, 0.5}});
  const SeenPartsRecorder r = record_one_scan(s);
  EXPECT_TRUE(r.parts(0, SeenVia::direct).empty());
  const auto mirrored = r.parts(0, SeenVia::mirrored);
  ASSERT_EQ(mirrored.size(), 2U);
  EXPECT_NEAR(mirrored[0].from, 3.0 - 1.75, 0.03);
  EXPECT_NEAR(mirrored[0].to, 3.0 - 0.263, 0.03);
  EXPECT_NEAR(mirrored[1].from, 3.0 + 0.263, 0.03);
  EXPECT_NEAR(mirrored[1].to, 3.0 + 1.75, 0.03);
  const auto mirror = r.parts(1, SeenVia::crossed);
  ASSERT_EQ(mirror.size(), 1U);
  EXPECT_NEAR(mirror[0].from, 0.0, 0.02);
  EXPECT_NEAR(mirror[0].to, 1.0, 0.02);
}

// Nothing links across a beam that missed: two walls with a gap between them stay two parts, and
// a beam's lone echo covers half a beam spacing on either side.
TEST(SeenParts, ADoorwayLeavesAGap) {
  Scene s = tiny_scene();
  add_object(s, "wall", "paper", {{3.0, -2.0}, {3.0, 2.0}});
  add_object(s, "post", "paper", {{1.0, -0.5}, {1.0, -0.49}});  // 1 cm: one or two beams
  const SeenPartsRecorder r = record_one_scan(s);
  const auto wall = r.parts(0, SeenVia::direct);
  ASSERT_EQ(wall.size(), 2U);
  // The post's shadow on the wall: y in [-1.5, -1.47].
  EXPECT_NEAR(wall[0].to, 0.5, 0.02);
  EXPECT_NEAR(wall[1].from, 0.53, 0.02);
  EXPECT_LT(total(r.parts(1, SeenVia::direct)), 0.02);
}

TEST(SeenParts, TheTruthDocumentEndsWithTheSeenParts) {
  Scene s = tiny_scene();
  add_object(s, "wall", "paper", {{3.0, -2.0}, {3.0, 2.0}});
  add_object(s, "box", "paper", {{1.5, 0.1}, {2.0, 0.1}, {2.0, 1.5}, {1.5, 1.5}, {1.5, 0.1}});
  const Simulator sim(s);
  std::ostringstream os;
  {
    TruthWriter w(os, sim.scene());
    RenderedScan scan;
    sim.render_scan(0.0, scan);
    w.append(scan);
  }  // the destructor writes seen_parts too
  const std::string text = os.str();
  const auto j = nlohmann::json::parse(text);
  ASSERT_EQ(j["seen_parts"].size(), 2U);
  EXPECT_EQ(j["seen_parts"][0]["index"], 0);
  ASSERT_EQ(j["seen_parts"][0]["direct"].size(), 1U);
  EXPECT_NEAR(j["seen_parts"][0]["direct"][0][1].get<double>(), 2.15, 0.02);
  EXPECT_TRUE(j["seen_parts"][0]["through_glass"].empty());
  EXPECT_TRUE(j["seen_parts"][1]["mirrored"].empty());
  // The scans come first, unchanged; the new key closes the document.
  EXPECT_NE(text.find("\n],\"seen_parts\":[{"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 3), "]}\n");
  ASSERT_EQ(j["scans"].size(), 1U);
}

}  // namespace
}  // namespace refmap::sim
