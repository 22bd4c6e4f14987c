// The Post-Filter on simulated data: bundled scenes rendered by refmap-sim's ray tracer, masked
// by the real Pre-Filter, with the true poses of the scene's trajectory. Expected values come
// from the scene files (the objects' end points), not from the code under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "pipeline/postfilter/postfilter2d.hpp"
#include "tests/pipeline/postfilter/scene_history.hpp"

namespace refmap::pipeline::postfilter {
namespace {

using testing::scene_file;
using testing::SceneHistory;

void print(const char* scene, const PostFilter2d& filter) {
  for (const ReflectiveObject& o : filter.objects()) {
    const Votes& v = o.votes;
    std::printf(
        "[%s] #%u %s (%.4f %.4f)-(%.4f %.4f) length %.4f m, confidence %.2f, %d scans, %d on, "
        "%d behind | f %.3f -> %s | back-projection t %.3f m r %.4f rad fitness %.2f -> %s | "
        "variation %.2f -> %s\n",
        scene, o.id, to_string(o.kind), o.a.x(), o.a.y(), o.b.x(), o.b.y(), o.length_m,
        o.confidence, o.supporting_scans, o.surface_points, o.behind_points,
        v.intensity_factor.value, to_string(v.intensity_factor.vote),
        v.backprojection.translation_m, v.backprojection.rotation_rad, v.backprojection.fitness,
        to_string(v.backprojection.vote), v.variation.value, to_string(v.variation.vote));
  }
}

void print_memory(const char* scene, const PostFilter2d& filter, double duration_s) {
  const HistoryMemory m = filter.history().memory();
  // Growth per hour: the summaries and the full scans grow with time (at this scene's share of
  // full scans); the valid grid grows with the explored area only and is given on its own.
  const double growing = static_cast<double>(m.scans * sizeof(ScanSummary) + m.full_bytes);
  std::printf(
      "[%s] history of %.0f s: %zu scans (%zu full, %zu points), %zu valid cells; bytes: "
      "summaries %zu (allocated), full scans %zu, grid %zu; growth %.1f MB per hour at 40 Hz "
      "(+ grid %.2f MB for this area)\n",
      scene, duration_s, m.scans, m.full_scans, m.points, m.valid_cells, m.summary_bytes,
      m.full_bytes, m.grid_bytes, growing / duration_s * 3600.0 / 1e6,
      static_cast<double>(m.grid_bytes) / 1e6);
}

// Every scan of the scene in order, then one run.
PostFilter2d& filter_scene(PostFilter2d& filter, SceneHistory& scene) {
  slam::Pose2 pose;
  for (int k = 0; k < scene.scan_count(); ++k) filter.add(scene.masked(k, pose), pose);
  const auto start = std::chrono::steady_clock::now();
  filter.run();
  std::printf(
      "run() over %zu scans: %.0f ms (a figure, not a check)\n", filter.history().size(),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  return filter;
}

float distance_to(const Eigen::Vector2f& p, const Eigen::Vector2f& q) { return (p - q).norm(); }

// Found end points against the truth, in either order.
float end_error(const ReflectiveObject& o, Eigen::Vector2f a, Eigen::Vector2f b) {
  return std::min(std::max(distance_to(o.a, a), distance_to(o.b, b)),
                  std::max(distance_to(o.a, b), distance_to(o.b, a)));
}

TEST(PostFilterScenes, OfficeMirrorIsFoundAsAMirrorOfTheRightLength) {
  SceneHistory scene(sim::load_scene(scene_file("office-mirror.yaml")));
  PostFilter2d filter;
  filter_scene(filter, scene);
  print("office-mirror", filter);
  print_memory("office-mirror", filter, scene.duration_s());

  const Eigen::Vector2f a(5.42f, 3.175f), b(5.68f, 3.625f);  // the scene's mirror
  ASSERT_EQ(filter.objects().size(), 1u);
  const ReflectiveObject& mirror = filter.objects().front();
  EXPECT_EQ(mirror.kind, ObjectKind::kMirror);
  EXPECT_NEAR(mirror.length_m, (b - a).norm(), 0.02f);
  EXPECT_NEAR(mirror.length_m, (b - a).norm(), 0.01f) << "the issue's aim";
  EXPECT_LT(end_error(mirror, a, b), 0.02f);
  // All three votes agree on this one, each for its own reason.
  EXPECT_EQ(mirror.votes.intensity_factor.vote, Vote::kMirror);
  EXPECT_LT(mirror.votes.intensity_factor.value, 1.0f);
  EXPECT_EQ(mirror.votes.backprojection.vote, Vote::kMirror);
  EXPECT_LE(mirror.votes.backprojection.translation_m, 0.1f);
  EXPECT_EQ(mirror.votes.variation.vote, Vote::kMirror);
  EXPECT_FLOAT_EQ(mirror.confidence, 1.0f);
  EXPECT_GT(mirror.supporting_scans, 10);
  EXPECT_LT(mirror.first_seen.sequence, mirror.last_seen.sequence);
  // The points behind it, for the map update: all behind the mirror's line as seen from the
  // scan they came from, and with their scan's pose.
  const auto behind = filter.behind_points(mirror.id);
  EXPECT_EQ(static_cast<int>(behind.size()), mirror.behind_points);
  ASSERT_GT(behind.size(), 100u);
  for (const BehindPoint& p : behind) {
    const Eigen::Vector2f sensor = p.scan_pose.translation().cast<float>();
    EXPECT_LT(mirror.line.signed_distance(sensor) * mirror.line.signed_distance(p.world), 0.0f);
  }
  EXPECT_TRUE(filter.behind_points(mirror.id + 1).empty());
}

TEST(PostFilterScenes, AFreeStandingMirrorInAHallEndsWhereItsReflectionsEnd) {
  // Seen from every side, the hall's walls just past the mirror's ends are behind its line
  // from some poses, and their images across it are the phantoms the Pre-Filter let through:
  // those walls, seen directly from elsewhere, must not stretch the mirror (30 cm before).
  SceneHistory scene(sim::load_scene(scene_file("hall-mirror.yaml")));
  PostFilter2d filter;
  filter_scene(filter, scene);
  print("hall-mirror", filter);
  const Eigen::Vector2f a(6.530f, 4.829f), b(7.470f, 5.171f);  // the scene's mirror
  ASSERT_EQ(filter.objects().size(), 1u);
  const ReflectiveObject& mirror = filter.objects().front();
  EXPECT_EQ(mirror.kind, ObjectKind::kMirror);
  EXPECT_NEAR(mirror.length_m, (b - a).norm(), 0.02f);
  EXPECT_LT(end_error(mirror, a, b), 0.03f);
}

TEST(PostFilterScenes, CorridorGlassFacadeIsGlassAndItsMirrorAMirror) {
  SceneHistory scene(sim::load_scene(scene_file("corridor-glass.yaml")));
  PostFilter2d filter;
  filter_scene(filter, scene);
  print("corridor-glass", filter);
  print_memory("corridor-glass", filter, scene.duration_s());

  // The facade: four panes from x 2.05 to 7.95 on y = 2 with 5 cm mullions between them, one
  // object (the mullions leave gaps far below corner_gap_m). The mirror: x = 11.77,
  // y -2.76..-2.24, 3 cm in front of a cabinet face.
  ASSERT_EQ(filter.objects().size(), 2u);
  const auto is_facade = [](const ReflectiveObject& o) { return std::abs(o.a.y() - 2.0f) < 0.05f; };
  const auto facade = std::find_if(filter.objects().begin(), filter.objects().end(), is_facade);
  const auto mirror = std::find_if_not(filter.objects().begin(), filter.objects().end(), is_facade);
  ASSERT_NE(facade, filter.objects().end());
  ASSERT_NE(mirror, filter.objects().end());
  EXPECT_EQ(facade->kind, ObjectKind::kGlass);
  EXPECT_LT(end_error(*facade, {2.05f, 2.0f}, {7.95f, 2.0f}), 0.05f);
  EXPECT_EQ(facade->votes.intensity_factor.vote, Vote::kGlass);
  EXPECT_GT(facade->votes.intensity_factor.value, 1.0f);
  EXPECT_EQ(facade->votes.backprojection.vote, Vote::kGlass);
  EXPECT_EQ(facade->votes.variation.vote, Vote::kGlass);

  EXPECT_EQ(mirror->kind, ObjectKind::kMirror);
  EXPECT_NEAR(mirror->length_m, 0.52f, 0.02f);
  EXPECT_LT(end_error(*mirror, {11.77f, -2.76f}, {11.77f, -2.24f}), 0.02f);
}

TEST(PostFilterScenes, SceneWithoutMirrorOrGlassGivesNoObjects) {
  SceneHistory scene(sim::load_scene(scene_file("plain-office.yaml")));
  PostFilter2d filter;
  filter_scene(filter, scene);
  print("plain-office", filter);
  print_memory("plain-office", filter, scene.duration_s());
  EXPECT_TRUE(filter.objects().empty());
}

// The same history, fed in reverse order with a trigger every 400 scans, gives the same objects
// as one run over the history fed in order.
TEST(PostFilterScenes, ResultDoesNotDependOnTheOrderOfScansAndTriggers) {
  SceneHistory scene(sim::load_scene(scene_file("office-mirror.yaml")));
  PostFilter2d in_order;
  filter_scene(in_order, scene);

  PostFilter2d reversed;
  slam::Pose2 pose;
  for (int k = scene.scan_count() - 1, fed = 0; k >= 0; --k) {
    reversed.add(scene.masked(k, pose), pose);
    if (++fed % 400 == 0) reversed.run();
  }
  reversed.run();
  print("office-mirror reversed", reversed);

  ASSERT_EQ(in_order.objects().size(), reversed.objects().size());
  for (std::size_t i = 0; i < in_order.objects().size(); ++i) {
    const ReflectiveObject& x = in_order.objects()[i];
    const ReflectiveObject& y = reversed.objects()[i];
    EXPECT_EQ(x.kind, y.kind);
    EXPECT_EQ(x.a, y.a);
    EXPECT_EQ(x.b, y.b);
    EXPECT_EQ(x.supporting_scans, y.supporting_scans);
    EXPECT_LE(x.behind_points, y.behind_points);  // later scans kept for the known mirror
    EXPECT_EQ(x.votes.intensity_factor.value, y.votes.intensity_factor.value);
    EXPECT_EQ(x.votes.backprojection.fitness, y.votes.backprojection.fitness);
    EXPECT_EQ(x.votes.variation.value, y.votes.variation.value);
    EXPECT_EQ(x.first_seen.sequence, y.first_seen.sequence);
    EXPECT_EQ(x.last_seen.sequence, y.last_seen.sequence);
  }
}

TEST(PostFilterScenes, DriveByEachSampleAtEachBackgroundDistance) {
  SceneHistory scene(sim::load_scene(scene_file("drive-by.yaml")));
  PostFilter2d filter;
  filter_scene(filter, scene);
  print("drive-by", filter);
  print_memory("drive-by", filter, scene.duration_s());
  const HistoryMemory m = filter.history().memory();
  EXPECT_EQ(m.scans, static_cast<std::size_t>(scene.scan_count()));
  EXPECT_LT(m.full_scans, m.scans);
  // Nine 52 cm samples 3 m apart at y = 1 (centres x = 1.5, 4.5, ..., 25.5): glass at three
  // background distances, then mirror, then aluminium (a specular reflector: "mirror").
  ASSERT_EQ(filter.objects().size(), 9u);
  std::vector<ReflectiveObject> samples = filter.objects();
  std::sort(samples.begin(), samples.end(),
            [](const auto& x, const auto& y) { return x.a.x() + x.b.x() < y.a.x() + y.b.x(); });
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const float centre = 1.5f + 3.0f * static_cast<float>(i);
    EXPECT_EQ(samples[i].kind, i < 3 ? ObjectKind::kGlass : ObjectKind::kMirror) << "sample " << i;
    EXPECT_LT(end_error(samples[i], {centre - 0.26f, 1.0f}, {centre + 0.26f, 1.0f}), 0.02f)
        << "sample " << i;
  }
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
