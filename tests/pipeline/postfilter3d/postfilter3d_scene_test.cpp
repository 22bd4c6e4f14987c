// The 3D path on the bundled 3D scenes, against the scenes' truth (config/scenes/*-3d.yaml):
// sweeps rendered by the real simulator (noise on, the scene's seed) and assembled by the real
// SweepAssembler with the truth trajectory as pose source, then the 3D Pre-Filter, the history,
// the 3D Post-Filter and the map update into an OccupancyMap3d (scene_pipeline.hpp).
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "tests/pipeline/postfilter3d/scene_pipeline.hpp"

namespace refmap::pipeline::postfilter3d {
namespace {

using testing::ScenePipeline;

const eval3d::TruthObjectScore3d* score_of(const eval3d::Map3dScore& s, const std::string& id) {
  for (const auto& o : s.objects)
    if (o.id == id) return &o;
  return nullptr;
}

void print(const char* name, const ScenePipeline& r) {
  for (std::size_t i = 0; i < r.pre.size(); ++i) {
    for (const auto& o : r.pre[i].objects) {
      std::printf("[%s] Pre-Filter sweep %zu: %s %.1f x %.1f cm (factor %.2f %s, back-projection %s, variation %.2f %s)\n",
                  name, i, postfilter::to_string(o.kind), o.rect.width_m * 100, o.rect.height_m * 100,
                  o.votes.intensity_factor.value, to_string(o.votes.intensity_factor.vote),
                  to_string(o.votes.backprojection.vote), o.votes.variation.value, to_string(o.votes.variation.vote));
    }
  }
  for (const auto& o : r.objects) {
    std::printf("[%s] Post-Filter object %u: %s (%.2f) %.1f x %.1f cm over %d sweeps (factor %.2f %s, back-projection %s, variation %.2f %s)\n",
                name, o.id, postfilter::to_string(o.kind), o.confidence, o.width_m * 100, o.height_m * 100, o.sweeps,
                o.votes.intensity_factor.value, to_string(o.votes.intensity_factor.vote),
                to_string(o.votes.backprojection.vote), o.votes.variation.value, to_string(o.votes.variation.vote));
  }
  std::printf("[%s] map: phantoms before update %zu / %zu, after %zu / %zu (%.4f %%); "
              "behind glass kept %.3f -> %.3f; update: %zu surface voxels, %zu cleared, %zu reflected "
              "(%zu mirrors folded across a fitted plane, %zu echoes of the robot dropped), %zu glass\n",
              name, r.before.phantom_voxels, r.before.occupied_voxels,
              r.after.phantom_voxels, r.after.occupied_voxels, 100.0 * r.after.phantom_fraction,
              r.before.behind_glass_kept, r.after.behind_glass_kept, r.update.surface_voxels, r.update.cleared_voxels,
              r.update.reflected_points, r.update.refitted_mirrors, r.update.self_points, r.update.glass_points);
}

void expect_mirror_like_truth(const ScenePipeline& r, const std::string& id) {
  const auto* s = score_of(r.after, id);
  ASSERT_NE(s, nullptr);
  ASSERT_GE(s->found_index, 0) << id << " not found";
  EXPECT_EQ(s->found_kind, "mirror") << id;
  // Issue 7: within 2 cm of 60 x 40 cm on each side after the Post-Filter.
  EXPECT_NEAR(s->found_width_m, 0.60, 0.02) << id;
  EXPECT_NEAR(s->found_height_m, 0.40, 0.02) << id;
  // Corners: within the sides' tolerance plus a line spacing's share of slope error.
  EXPECT_LT(s->max_corner_error_m, 0.03) << id;
}

TEST(PostFilter3dScene, RoomMirrorsAreTwoMirrorsOfTrueSizeAndTheirPhantomsGo) {
  const ScenePipeline r = testing::run_pipeline(testing::render_scene_sweeps("room-mirror-3d"), {}, true);
  print("room-mirror-3d", r);
  std::printf("[room-mirror-3d] every echo mapped: phantoms %zu / %zu (%.2f %%), after the update %zu / %zu (%.3f %%)\n",
              r.naive.phantom_voxels, r.naive.occupied_voxels, 100.0 * r.naive.phantom_fraction,
              r.naive_after.phantom_voxels, r.naive_after.occupied_voxels, 100.0 * r.naive_after.phantom_fraction);
  ASSERT_GE(r.pre.size(), 4u);
  // Table 7.1: the thesis' Pre-Filter classified the mirror from one sweep; so does this one
  // (the robot's first standing sweep, 3 m in front of it).
  ASSERT_FALSE(r.pre[0].objects.empty());
  EXPECT_EQ(r.pre[0].objects[0].kind, ObjectKind::kMirror);
  EXPECT_NEAR(r.pre[0].objects[0].rect.width_m, 0.60f, 0.03f);
  EXPECT_NEAR(r.pre[0].objects[0].rect.height_m, 0.40f, 0.03f);

  expect_mirror_like_truth(r, "mirror-1");
  // The second mirror, beside the robot's path, only at the ends of two sweeps: the Pre-Filter
  // finds its plane but cannot vote (what it shows is outlier-filtered), the Post-Filter can.
  expect_mirror_like_truth(r, "mirror-2");
  // Two mirrors are two objects.
  ASSERT_EQ(r.objects.size(), 2u);
  EXPECT_NE(score_of(r.after, "mirror-1")->found_index, score_of(r.after, "mirror-2")->found_index);
  for (const auto& o : r.objects) EXPECT_EQ(o.kind, ObjectKind::kMirror);
  EXPECT_EQ(r.after.false_objects, 0);
  // Phantoms below 1 % of the occupied voxels after the update: in the 3D stage's map (affected
  // echoes held back), and in a map of every echo (what sweeps mapped before the mirror was
  // known), where the mirrors' phantoms are cleared.
  EXPECT_LT(r.after.phantom_fraction, 0.01);
  EXPECT_GT(r.naive.phantom_fraction, 0.02);
  EXPECT_LT(r.naive_after.phantom_fraction, 0.01);
  EXPECT_GT(r.update.cleared_voxels, 0u);
  EXPECT_GT(r.update.reflected_points, 0u);
  EXPECT_GE(score_of(r.after, "mirror-1")->coverage, 0.9);
}

TEST(PostFilter3dScene, StairwayGlassIsGlassAndWhatIsBehindItStays) {
  const ScenePipeline r = testing::run_scene_pipeline("stairway-glass-3d");
  print("stairway-glass-3d", r);
  // Table 7.2: glass from one sweep, in every whole sweep here (the last one, cut by the end of
  // the trajectory after 39 of 120 lines, sees too thin a strip of the pane for a plane).
  ASSERT_GE(r.pre.size(), 4u);
  for (std::size_t i = 0; i < r.pre.size(); ++i) {
    if (r.rendered.sweeps[i].lines < 100) continue;
    ASSERT_EQ(r.pre[i].objects.size(), 1u) << "sweep " << i;
    EXPECT_EQ(r.pre[i].objects[0].kind, ObjectKind::kGlass);
  }
  ASSERT_EQ(r.objects.size(), 1u);  // the two coplanar, touching doors: one facade
  EXPECT_EQ(r.objects[0].kind, ObjectKind::kGlass);
  for (const char* door : {"glass-door-1", "glass-door-2"}) {
    const auto* s = score_of(r.after, door);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->found_kind, "glass") << door;
  }
  EXPECT_EQ(r.after.false_objects, 0);
  // Nothing is cleared behind glass; what was held back is inserted.
  EXPECT_EQ(r.update.cleared_voxels, 0u);
  EXPECT_GT(r.update.glass_points, 0u);
  // Before: what the Pre-Filter's outlier filter let through (0.21 with the thesis' fixed rule,
  // 0.85 with the range-aware one); the held-back echoes fill in at least 40 % of the rest
  // (52 % and 79 %).
  EXPECT_GT(r.after.behind_glass_kept, r.before.behind_glass_kept);
  EXPECT_GT(r.after.behind_glass_kept - r.before.behind_glass_kept, 0.4 * (1.0 - r.before.behind_glass_kept));
  EXPECT_LT(r.after.phantom_fraction, 0.01);
}

TEST(PostFilter3dScene, OrderOfSweepsDoesNotChangeTheResult) {
  // The first three sweeps: the mirror from three places.
  const testing::Prefiltered p = testing::prefilter(testing::render_scene_sweeps("room-mirror-3d", 9.0));
  std::vector<std::size_t> reversed;
  for (std::size_t i = p.rendered.sweeps.size(); i-- > 0;) reversed.push_back(i);
  std::vector<std::size_t> shuffled = reversed;
  std::rotate(shuffled.begin(), shuffled.begin() + 2, shuffled.end());
  SweepHistory3d in_time;
  const auto a = testing::classify(p, in_time);
  ASSERT_FALSE(a.empty());
  ASSERT_GE(p.rendered.sweeps.size(), 3u);
  for (const auto& order : {reversed, shuffled}) {
    SweepHistory3d h;
    const auto b = testing::classify(p, h, order);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].kind, b[i].kind);
      EXPECT_EQ(a[i].width_m, b[i].width_m);
      EXPECT_EQ(a[i].height_m, b[i].height_m);
      for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(a[i].corners[k], b[i].corners[k]);
      EXPECT_EQ(a[i].sweep_indices, b[i].sweep_indices);
      EXPECT_EQ(a[i].behind_points, b[i].behind_points);
    }
  }
}

TEST(PostFilter3dScene, RoomWithoutReflectorsGivesNoObjects) {
  sim3d::Scene3d scene = sim3d::load_scene3d(testing::bundled_scene("room-mirror-3d"));
  std::erase_if(scene.objects, [](const sim3d::Object3& o) { return o.id.rfind("mirror", 0) == 0; });
  const ScenePipeline r = testing::run_pipeline(testing::render_sweeps(scene, 6.0));
  ASSERT_GE(r.pre.size(), 1u);
  for (const auto& pre : r.pre) EXPECT_TRUE(pre.objects.empty());
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(r.update.cleared_voxels + r.update.surface_voxels + r.update.reflected_points, 0u);
  EXPECT_LT(r.after.phantom_fraction, 0.01);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter3d
