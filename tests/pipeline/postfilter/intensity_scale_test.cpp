// Classification does not depend on the intensity unit: the simulator's intensities multiplied
// by 0.2 and by 5 (scanner.intensity_scale; the real sensors differ from the fitted model by
// about 1.6x either way, docs/simulator.md) give the same objects, the same kinds and the same
// votes, since every intensity rule is a ratio (vote 1: behind / surface means; vote 3: the share
// within a band around each scan's median).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "pipeline/postfilter/postfilter2d.hpp"
#include "tests/pipeline/postfilter/scene_history.hpp"

namespace refmap::pipeline::postfilter {
namespace {

using testing::scene_file;
using testing::SceneHistory;

struct Found {
  ObjectKind kind;
  float x, y;  // the object's midpoint, to pair objects across runs
  Vote intensity_vote, variation_vote;
  float factor;
};

std::vector<Found> classify(const char* scene_name, double scale) {
  sim::Scene scene = sim::load_scene(scene_file(scene_name));
  scene.scanner.intensity_scale = scale;
  SceneHistory history(std::move(scene));
  PostFilter2d filter;
  slam::Pose2 pose;
  for (int k = 0; k < history.scan_count(); ++k) filter.add(history.masked(k, pose), pose);
  filter.run();
  std::vector<Found> out;
  for (const ReflectiveObject& o : filter.objects()) {
    const Eigen::Vector2f mid = 0.5f * (o.a + o.b);
    out.push_back({o.kind, mid.x(), mid.y(), o.votes.intensity_factor.vote, o.votes.variation.vote,
                   o.votes.intensity_factor.value});
    std::printf("[%s x%.1f] %s at (%.2f %.2f): f %.3f -> %s, variation %.2f -> %s\n", scene_name,
                scale, to_string(o.kind), mid.x(), mid.y(), o.votes.intensity_factor.value,
                to_string(o.votes.intensity_factor.vote), o.votes.variation.value,
                to_string(o.votes.variation.vote));
  }
  std::sort(out.begin(), out.end(), [](const Found& a, const Found& b) { return a.x < b.x; });
  return out;
}

void expect_same(const char* scene, const std::vector<ObjectKind>& truth) {
  const auto reference = classify(scene, 1.0);
  ASSERT_EQ(reference.size(), truth.size()) << scene;
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_EQ(reference[i].kind, truth[i]) << scene;
  for (const double scale : {0.2, 5.0}) {
    const auto scaled = classify(scene, scale);
    ASSERT_EQ(scaled.size(), reference.size()) << scene << " x" << scale;
    for (std::size_t i = 0; i < scaled.size(); ++i) {
      EXPECT_EQ(scaled[i].kind, reference[i].kind) << scene << " x" << scale;
      EXPECT_NEAR(scaled[i].x, reference[i].x, 0.02f);
      EXPECT_NEAR(scaled[i].y, reference[i].y, 0.02f);
      EXPECT_EQ(scaled[i].intensity_vote, reference[i].intensity_vote) << scene << " x" << scale;
      EXPECT_EQ(scaled[i].variation_vote, reference[i].variation_vote) << scene << " x" << scale;
      // A ratio of means: the same up to the sensor's rounding to whole units.
      EXPECT_NEAR(scaled[i].factor, reference[i].factor, 0.05f * reference[i].factor);
    }
  }
}

// The scene files' truth: office-mirror one mirror; corridor-glass the facade (x 2.05-7.95, glass)
// and the mirror at x = 11.77.
TEST(IntensityScale, OfficeMirrorClassifiedAlikeAtAnyScale) {
  expect_same("office-mirror.yaml", {ObjectKind::kMirror});
}

TEST(IntensityScale, CorridorGlassClassifiedAlikeAtAnyScale) {
  expect_same("corridor-glass.yaml", {ObjectKind::kGlass, ObjectKind::kMirror});
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
