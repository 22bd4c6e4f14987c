// refmap-eval's object scores against constructed scenes with known answers.
#include <gtest/gtest.h>

#include "tools/eval/object_eval.hpp"

namespace refmap::eval {
namespace {

TruthObject object(const std::string& id, const std::string& kind,
                   std::vector<Eigen::Vector2d> points) {
  TruthObject o;
  o.id = id;
  o.kind = kind;
  o.points = std::move(points);
  return o;
}

// A room 6 x 5 m with a 52 cm mirror on the east wall and a 2 m glass pane on the north wall.
Truth room() {
  Truth t;
  t.objects.push_back(object("room", "diffuse", {{0, 0}, {6, 0}, {6, 5}, {0, 5}, {0, 0}}));
  t.objects.push_back(object("mirror", "mirror", {{5.9, 2.0}, {5.9, 2.52}}));
  t.objects.push_back(object("pane", "glass", {{1.0, 4.9}, {3.0, 4.9}}));
  return t;
}

TEST(ObjectEval, PointSegmentDistance) {
  EXPECT_DOUBLE_EQ(point_segment_distance({1, 1}, {0, 0}, {2, 0}), 1.0);
  EXPECT_DOUBLE_EQ(point_segment_distance({3, 0}, {0, 0}, {2, 0}), 1.0);  // past the end
  EXPECT_DOUBLE_EQ(point_segment_distance({-3, 4}, {0, 0}, {0, 0}), 5.0);  // degenerate
}

TEST(ObjectEval, MatchesKindsAndLengthsAndCountsFalseObjects) {
  const std::vector<FoundObject> found = {
      {"1", "mirror", {5.91, 2.01}, {5.89, 2.50}},   // 49 cm of the 52 cm mirror
      {"2", "mirror", {1.0, 4.9}, {2.0, 4.9}},        // the pane's first half, kind wrong
      {"3", "glass", {1.05, 4.88}, {2.95, 4.91}},     // the whole pane
      {"4", "glass", {3.0, 0.0}, {4.0, 0.0}},         // on the south wall: false
  };
  const nlohmann::json r = evaluate_objects(room(), found);
  ASSERT_EQ(r["objects"].size(), 2u);
  const auto& mirror = r["objects"][0];
  EXPECT_EQ(mirror["truth_id"], "mirror");
  EXPECT_EQ(mirror["found_kind"], "mirror");
  EXPECT_NEAR(mirror["length_err_m"].get<double>(), 0.52 - (Eigen::Vector2d(5.89, 2.50) - Eigen::Vector2d(5.91, 2.01)).norm(), 1e-12);
  const auto& pane = r["objects"][1];
  EXPECT_EQ(pane["found_kind"], "glass");  // the longer of the two on it
  EXPECT_EQ(pane["found_id"], "3");
  ASSERT_EQ(r["false_objects"].size(), 1u);
  EXPECT_EQ(r["false_objects"][0]["id"], "4");
}

TEST(ObjectEval, OneObjectOverAFacadeOfPanesIsMeasuredAgainstTheirSpan) {
  Truth t;
  t.objects.push_back(object("pane-1", "glass", {{0.0, 2.0}, {1.4, 2.0}}));
  t.objects.push_back(object("pane-2", "glass", {{1.45, 2.0}, {2.85, 2.0}}));  // 5 cm mullion
  t.objects.push_back(object("other", "glass", {{5.0, 2.0}, {6.0, 2.0}}));     // collinear, apart
  const nlohmann::json r = evaluate_objects(t, {{"9", "glass", {0.01, 2.01}, {2.84, 1.99}}});
  EXPECT_EQ(r["objects"][0]["found_id"], "9");
  EXPECT_EQ(r["objects"][1]["found_id"], "9");
  EXPECT_TRUE(r["objects"][2]["found_kind"].is_null());
  EXPECT_NEAR(r["objects"][0]["truth_span_m"].get<double>(), 2.85, 1e-9);
  EXPECT_NEAR(r["objects"][0]["length_err_m"].get<double>(), 2.85 - (Eigen::Vector2d(2.84, 1.99) - Eigen::Vector2d(0.01, 2.01)).norm(), 1e-9);
  EXPECT_TRUE(r["false_objects"].empty());
}

// Shiny aluminium reflects like a mirror (thesis 7.1): it is to be found, as a mirror.
TEST(ObjectEval, ShinyMetalIsExpectedAsAMirrorNotAFalseObject) {
  Truth t = room();
  t.objects.push_back(object("aluminium", "metal", {{0.1, 1.0}, {0.1, 1.52}}));
  const nlohmann::json r = evaluate_objects(
      t, {{"1", "mirror", {5.9, 2.0}, {5.9, 2.52}}, {"2", "mirror", {0.1, 1.0}, {0.1, 1.51}}});
  ASSERT_EQ(r["objects"].size(), 3u);
  EXPECT_EQ(r["objects"][0]["expected_kind"], "mirror");
  EXPECT_EQ(r["objects"][0]["correct"], true);
  EXPECT_EQ(r["objects"][1]["expected_kind"], "glass");
  EXPECT_EQ(r["objects"][1]["correct"], false);  // nothing found on the pane
  const auto& metal = r["objects"][2];
  EXPECT_EQ(metal["kind"], "metal");
  EXPECT_EQ(metal["expected_kind"], "mirror");
  EXPECT_EQ(metal["found_id"], "2");
  EXPECT_EQ(metal["correct"], true);
  EXPECT_NEAR(metal["length_err_m"].get<double>(), 0.01, 1e-9);
  EXPECT_TRUE(r["false_objects"].empty());
}

TEST(ObjectEval, NothingFoundGivesNullKinds) {
  const nlohmann::json r = evaluate_objects(room(), {});
  ASSERT_EQ(r["objects"].size(), 2u);
  EXPECT_TRUE(r["objects"][0]["found_kind"].is_null());
  EXPECT_TRUE(r["objects"][0]["length_err_m"].is_null());
  EXPECT_TRUE(r["false_objects"].empty());
}

TEST(ObjectEval, BackprojectionErrorIsTheMedianDistanceToRealSurfaces) {
  // Distances to the room's walls: 0.01, 0.02, 0.5 (the mirror and glass do not count).
  const std::vector<Eigen::Vector2d> points = {{3.0, 0.01}, {0.02, 2.0}, {3.0, 4.5}};
  EXPECT_NEAR(*backprojection_error_median(room(), points), 0.02, 1e-12);
  EXPECT_FALSE(backprojection_error_median(room(), {}).has_value());
}

}  // namespace
}  // namespace refmap::eval
