// Issue 6, robustness: two mirrors in one room are two objects. office-two-mirrors rendered by
// refmap-sim's ray tracer, masked by the real Pre-Filter, with the true poses of its trajectory
// (scene_history.hpp). The expected objects are the scene file's mirror segments.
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

struct TruthMirror {
  std::string id;
  Eigen::Vector2f a, b;
  float length() const { return (b - a).norm(); }
};

// Every mirror segment of the scene, from the scene file itself.
std::vector<TruthMirror> truth_mirrors(const sim::Scene& scene) {
  std::vector<TruthMirror> mirrors;
  for (const sim::Object& o : scene.objects) {
    if (scene.materials[o.material].kind != sim::MaterialKind::mirror) continue;
    for (std::size_t i = 0; i + 1 < o.points.size(); ++i) {
      mirrors.push_back({o.id,
                         {static_cast<float>(o.points[i].x), static_cast<float>(o.points[i].y)},
                         {static_cast<float>(o.points[i + 1].x), static_cast<float>(o.points[i + 1].y)}});
    }
  }
  return mirrors;
}

// Found end points against the truth, in either order: the larger of the two end distances.
float end_error(const ReflectiveObject& o, const TruthMirror& t) {
  return std::min(std::max((o.a - t.a).norm(), (o.b - t.b).norm()),
                  std::max((o.a - t.b).norm(), (o.b - t.a).norm()));
}

void print(const char* label, const std::vector<ReflectiveObject>& objects) {
  for (const ReflectiveObject& o : objects) {
    std::printf("[%s] #%u %s (%.4f %.4f)-(%.4f %.4f) length %.4f m, confidence %.2f, %d scans, "
                "decided in run %d\n",
                label, o.id, to_string(o.kind), o.a.x(), o.a.y(), o.b.x(), o.b.y(), o.length_m,
                o.confidence, o.supporting_scans, o.decided_in_run);
  }
}

// Each truth mirror has exactly one found object on it (ends within 2 cm), a mirror of its
// length within 2 cm, and nothing else was found.
void expect_two_mirrors(const PostFilter2d& filter, const std::vector<TruthMirror>& truth) {
  ASSERT_EQ(truth.size(), 2u) << "the scene has two mirrors";
  ASSERT_EQ(filter.objects().size(), 2u);
  for (const TruthMirror& t : truth) {
    SCOPED_TRACE(t.id);
    const auto on_it = [&](const ReflectiveObject& o) { return end_error(o, t) < 0.02f; };
    ASSERT_EQ(std::count_if(filter.objects().begin(), filter.objects().end(), on_it), 1);
    const ReflectiveObject& o = *std::find_if(filter.objects().begin(), filter.objects().end(), on_it);
    EXPECT_EQ(o.kind, ObjectKind::kMirror);
    EXPECT_NEAR(o.length_m, t.length(), 0.02f);
    EXPECT_GT(o.confidence, 0.0f);
    EXPECT_GE(o.supporting_scans, 3);
    // Its points behind are its own: behind its line as seen from their scan's pose, and not
    // behind the other mirror's segment.
    const auto behind = filter.behind_points(o.id);
    EXPECT_GT(behind.size(), 100u);
    for (const BehindPoint& p : behind) {
      const Eigen::Vector2f sensor = p.scan_pose.translation().cast<float>();
      EXPECT_LT(o.line.signed_distance(sensor) * o.line.signed_distance(p.world), 0.0f);
    }
  }
  EXPECT_NE(filter.objects()[0].id, filter.objects()[1].id);
}

TEST(PostFilterTwoMirrors, TwoMirrorsInOneRoomAreTwoMirrorObjects) {
  SceneHistory scene(sim::load_scene(scene_file("office-two-mirrors.yaml")));
  const std::vector<TruthMirror> truth = truth_mirrors(scene.scene());

  // One filter fed in order and run once at the end; another fed the same scans with a trigger
  // every 400 scans (the first ones while only the east mirror has been seen).
  PostFilter2d once, incremental;
  slam::Pose2 pose;
  int runs = 0;
  for (int k = 0; k < scene.scan_count(); ++k) {
    const MaskedScan& scan = scene.masked(k, pose);
    once.add(scan, pose);
    incremental.add(scan, pose);
    if ((k + 1) % 400 == 0) {
      std::printf("[office-two-mirrors] run %d after %d scans: %zu object(s)\n", ++runs, k + 1,
                  incremental.run().size());
      print("  ", incremental.objects());
    }
  }
  once.run();
  incremental.run();
  print("office-two-mirrors", once.objects());
  print("office-two-mirrors, triggered every 400 scans", incremental.objects());
  ASSERT_GE(runs, 5);

  {
    SCOPED_TRACE("one run at the end");
    expect_two_mirrors(once, truth);
  }
  {
    SCOPED_TRACE("a run every 400 scans");
    expect_two_mirrors(incremental, truth);
  }
  // The triggers change neither the kinds nor the geometry (ends within 1 cm).
  for (const ReflectiveObject& x : once.objects()) {
    const auto same = std::find_if(incremental.objects().begin(), incremental.objects().end(),
                                   [&](const ReflectiveObject& y) {
                                     return end_error(y, TruthMirror{"", x.a, x.b}) < 0.01f;
                                   });
    ASSERT_NE(same, incremental.objects().end()) << "object #" << x.id;
    EXPECT_EQ(same->kind, x.kind);
  }
}

TEST(PostFilterTwoMirrors, FacingMirrorsAreTwoMirrorsAndTheirImagesNoObjects) {
  // Across a 2 m corridor each mirror shows the other: its echoes, seen in the first mirror,
  // fit a line 2 m behind it. That line is the image of a mirror, not an object.
  SceneHistory scene(sim::load_scene(scene_file("corridor-facing-mirrors.yaml")));
  const std::vector<TruthMirror> truth = truth_mirrors(scene.scene());
  PostFilter2d filter;
  slam::Pose2 pose;
  for (int k = 0; k < scene.scan_count(); ++k) filter.add(scene.masked(k, pose), pose);
  filter.run();
  print("corridor-facing-mirrors", filter.objects());
  EXPECT_GE(filter.last_run().mirror_images, 1u);
  expect_two_mirrors(filter, truth);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
