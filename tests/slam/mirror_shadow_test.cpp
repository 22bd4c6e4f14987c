// The rays shadow of a mirror's update (slam/mirror_shadow.hpp, MirrorShadow::kRays; issue 15,
// "Do no harm"): a free-standing mirror in a hall, ray-traced here, with the evidence of what
// each beam really did taken from the tracer itself (reflected or not), so the answers are known
// independently of the code under test.
#include "slam/mirror_shadow.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "slam/map_delta.hpp"
#include "slam/map_update.hpp"
#include "occupancy_probe.hpp"
#include "segment_trace.hpp"
#include "slam/occupancy_export.hpp"

namespace refmap::slam {
namespace {

using testing::Hit;
using testing::occupied_in_box;
using testing::Segment;
using testing::trace;

using testing::kDeg;
constexpr float kIncrement = 0.25f * kDeg;
constexpr float kHistoryCell = 0.05f;  // the Post-Filter's valid-point grid

// Hall x 0..12, y 0..8. A double-sided 1 m mirror at x = 4 (y 3.5..4.5), a real wall W 20 cm
// thick at x = 6..6.2 (y 2.5..5.5) behind it, a short real panel P at x = 3 (y 4.6..5.2) that the
// west poses see directly and in the mirror. From the west (x = 2, facing +x) the mirror shows the
// hall's west wall as a phantom wall at x = 8 (2 x 4 - 0), its beams carving through W, and P as
// a phantom panel at x = 5; from the east (x = 10, facing -x) W hides the mirror, and W's east
// face (x = 6.2) and the free space x 6.2..10 are seen directly. W's west face behind the
// mirror is seen by no pose directly.
struct Hall {
  std::vector<Segment> segs{{{0, 0}, {12, 0}},         {{12, 0}, {12, 8}},
                            {{12, 8}, {0, 8}},         {{0, 8}, {0, 0}},
                            {{6, 2.5f}, {6, 5.5f}},    {{6.2f, 2.5f}, {6.2f, 5.5f}},
                            {{6, 2.5f}, {6.2f, 2.5f}}, {{6, 5.5f}, {6.2f, 5.5f}},
                            {{3, 4.6f}, {3, 5.2f}},    {{4, 3.5f}, {4, 4.5f}, true}};
  ReflectiveObject mirror{{4.0f, 3.5f}, {4.0f, 4.5f}, ObjectKind::kMirror};
};

// What a naive mapper pushes and what each beam did: its sight line, reflected or not.
struct Scene {
  TsdGrid grid;
  std::vector<SightLine> through, direct;
  std::map<std::pair<int, int>, std::vector<Eigen::Vector2f>> hit_from;  // history cell -> poses
  std::vector<ObjectObservation> observations;
};

void scan(Scene& scene, const Hall& hall, const Pose2& pose, std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const Eigen::Vector2f o(static_cast<float>(pose.x), static_cast<float>(pose.y));
  std::vector<Eigen::Vector2f> points, behind;
  for (int i = 0; i <= 480; ++i) {  // +-60 degrees
    const float alpha = -60.0f * kDeg + static_cast<float>(i) * kIncrement;
    const double wa = pose.yaw + alpha;
    const Eigen::Vector2f d(static_cast<float>(std::cos(wa)), static_cast<float>(std::sin(wa)));
    const auto hit = trace(hall.segs, o, d, -1);
    if (!hit) continue;
    float range = hit->t;
    const bool reflected = hall.segs[hit->index].mirror;
    if (reflected) {
      const Eigen::Vector2f n(1.0f, 0.0f);
      const Eigen::Vector2f d2 = d - 2.0f * d.dot(n) * n;
      const auto second = trace(hall.segs, o + hit->t * d, d2, hit->index);
      if (!second) continue;
      range += second->t;
    }
    range += noise(rng);
    const Eigen::Vector2f p_sensor = range * Eigen::Vector2f(std::cos(alpha), std::sin(alpha));
    const Eigen::Vector2f w = o + range * d;
    points.push_back(p_sensor);
    if (reflected) {
      scene.through.push_back({o, w, 0.0f});
      behind.push_back(p_sensor);
    } else {
      scene.direct.push_back({o, w, 0.0f});
      auto& poses = scene.hit_from[{static_cast<int>(std::floor(w.x() / kHistoryCell)),
                                    static_cast<int>(std::floor(w.y() / kHistoryCell))}];
      if (std::find(poses.begin(), poses.end(), o) == poses.end()) poses.push_back(o);
    }
  }
  scene.grid.push(points, pose, kIncrement);
  scene.observations.push_back({pose, behind, kIncrement});
}

Scene build(const Hall& hall) {
  Scene scene;
  std::mt19937 rng(15);
  // First the mirror from the west, then W from the east, where the robot lingers (four scans
  // per pose; poses 10 cm apart: distinct viewpoints).
  for (int k = 0; k < 5; ++k) scan(scene, hall, {2.0, 3.8 + 0.1 * k, 0.0}, rng);
  for (int k = 0; k < 20; ++k)
    scan(scene, hall, {10.0, 3.8 + 0.1 * (k / 4), std::numbers::pi}, rng);
  return scene;
}

const MapUpdateOptions kRays = [] {
  MapUpdateOptions o;
  o.mirror_shadow = MirrorShadow::kRays;
  return o;
}();

DirectEvidence evidence_of(const Scene& scene) {
  DirectEvidence e;
  e.surface_cell_m = kHistoryCell;
  e.free = scene.direct;
  for (const auto& [cell, poses] : scene.hit_from) {
    if (poses.size() >= 2) {
      e.surfaces.emplace_back((static_cast<float>(cell.first) + 0.5f) * kHistoryCell,
                              (static_cast<float>(cell.second) + 0.5f) * kHistoryCell);
    }
  }
  return e;
}

const TsdCell* cell_at(const TsdGrid& g, float x, float y) {
  const Eigen::Vector2f c = g.to_grid({x, y});
  const TsdCell* t = g.cell(floor_to_int(c.x()), floor_to_int(c.y()));
  return t != nullptr && t->weight > 0.0f ? t : nullptr;
}

// Rows (one per cell along y) with an occupied cell within 5 cm of W's east face (x = 6.2).
int wall_rows(const OccupancyGrid& occ, float y0, float y1) {
  int rows = 0;
  for (float y = y0; y < y1; y += occ.resolution) {
    rows += occupied_in_box(occ, {6.15f, y}, {6.25f, y + occ.resolution * 0.99f}) > 0 ? 1 : 0;
  }
  return rows;
}

TEST(MirrorShadow, AWallSeenDirectlyBehindAFreeStandingMirrorStaysThePhantomRoomGoes) {
  const Hall hall;
  Scene scene = build(hall);
  const DirectEvidence direct = evidence_of(scene);
  const OccupancyGrid before = to_occupancy(scene.grid);
  // The baseline: W mapped, the phantoms mapped, W's middle carved by the phantom beams.
  const int rows_before = wall_rows(before, 2.6f, 5.4f);
  ASSERT_GE(rows_before, 90) << "W's east face mapped (2.8 m at 2.5 cm: 112 rows)";
  ASSERT_GT(occupied_in_box(before, {7.9f, 3.0f}, {8.1f, 5.0f}), 0)
      << "phantom wall at x = 8 (mostly carved by the east poses)";
  ASSERT_GT(occupied_in_box(before, {4.9f, 4.5f}, {5.1f, 5.3f}), 5) << "phantom panel at x = 5";
  ASSERT_NE(cell_at(scene.grid, 5.5f, 4.0f), nullptr) << "phantom free space between mirror and W";
  // Free space seen directly from the east, before: known and free.
  std::vector<Eigen::Vector2f> seen_free;
  for (float x = 6.5f; x < 9.5f; x += 0.05f)
    for (float y = 3.3f; y < 4.7f; y += 0.05f)
      if (const TsdCell* c = cell_at(scene.grid, x, y); c != nullptr && c->tsd > 0.0f)
        seen_free.emplace_back(x, y);
  ASSERT_GT(seen_free.size(), 1000U);

  TsdGrid without = scene.grid;  // the same update without the direct evidence
  const MapUpdateReport r = apply_object_update(scene.grid, hall.mirror, scene.observations, kRays,
                                                MirrorEvidence{scene.through, &direct, {}});
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.shadow.through_rays,
            2 * scene.through.size());  // given twice: evidence and behind points
  const OccupancyGrid after = to_occupancy(scene.grid);
  std::printf(
      "[ figures  ] W rows %d -> %d of 112, shadow cells %zu: erased %zu, freed %zu, kept surface "
      "%zu, kept free %zu\n",
      rows_before, wall_rows(after, 2.6f, 5.4f), r.shadow.shadow_cells, r.shadow.erased,
      r.shadow.freed, r.shadow.kept_surface, r.shadow.kept_free);

  // The wall survives: every row of it that was mapped.
  EXPECT_GE(wall_rows(after, 2.6f, 5.4f), rows_before);
  // The phantom wall (in free space seen directly) and the phantom panel (seen only through the
  // mirror) are gone, and nothing else is occupied behind the mirror but W.
  EXPECT_EQ(occupied_in_box(after, {4.1f, 2.0f}, {5.9f, 6.0f}), 0);
  EXPECT_EQ(occupied_in_box(after, {6.3f, 2.0f}, {11.5f, 6.0f}), 0);
  // The room between mirror and W, seen only through the mirror, is unknown again.
  for (const float x : {4.5f, 5.0f, 5.5f})
    for (const float y : {3.8f, 4.0f, 4.2f})
      EXPECT_EQ(cell_at(scene.grid, x, y), nullptr) << x << ", " << y;
  // Free space seen directly stays known and free, the phantom wall's place too.
  int lost = 0;
  for (const Eigen::Vector2f& p : seen_free) {
    const TsdCell* c = cell_at(scene.grid, p.x(), p.y());
    lost += c == nullptr || c->tsd <= 0.0f ? 1 : 0;
  }
  EXPECT_EQ(lost, 0);
  for (float y = 3.2f; y <= 4.8f; y += 0.1f) {
    const TsdCell* c = cell_at(scene.grid, 8.0f, y);
    ASSERT_NE(c, nullptr) << y;
    EXPECT_GT(c->tsd, 0.0f) << y;
  }
  EXPECT_GT(r.shadow.freed, 0U);

  // Without the evidence the rays through the mirror take W's middle with them.
  ASSERT_TRUE(apply_object_update(without, hall.mirror, scene.observations, kRays,
                                  MirrorEvidence{scene.through, nullptr, {}})
                  .error.empty());
  EXPECT_LT(wall_rows(to_occupancy(without), 3.2f, 4.8f), 64 / 2);
}

TEST(MirrorShadow, OnlySightLinesThatCrossTheMirrorCastAShadow) {
  TsdGrid grid;
  // A wall at x = 3 seen from the origin, and a mirror at x = 1 off to the side (y 2..3).
  std::vector<Eigen::Vector2f> wall;
  for (float y = -1.0f; y <= 1.0f; y += 0.01f) wall.emplace_back(3.0f, y);
  grid.push(wall, {0.0, 0.0, 0.0}, kIncrement);
  const TsdGrid untouched = grid;
  std::vector<SightLine> lines;
  for (const Eigen::Vector2f& p : wall) lines.push_back({{0.0f, 0.0f}, p, 0.0f});
  const ShadowEraseCount c = erase_mirror_shadow(grid, {1.0f, 2.0f}, {1.0f, 3.0f}, lines, nullptr);
  EXPECT_EQ(c.through_rays, 0U);
  EXPECT_EQ(c.erased, 0U);
  EXPECT_EQ(diff(untouched, grid).size(), 0U);
}

}  // namespace
}  // namespace refmap::slam
