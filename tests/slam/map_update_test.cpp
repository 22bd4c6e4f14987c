#include "slam/map_update.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <vector>

#include "occupancy_probe.hpp"
#include "segment_trace.hpp"
#include "slam/occupancy_export.hpp"
#include "slam/raycast.hpp"
#include "slam/reflection.hpp"

namespace refmap::slam {
namespace {

// A scene of straight segments, ray-traced here independently of slam/reflection: walls stop a
// beam; a mirror reflects it (one bounce); glass lets it through.
using testing::Hit;
using testing::occupied_in_box;
using testing::Segment;
using testing::trace;

float distance_to_segment(const Eigen::Vector2f& p, const Segment& s) {
  const Eigen::Vector2f e = s.b - s.a;
  const float t = std::clamp((p - s.a).dot(e) / e.squaredNorm(), 0.0f, 1.0f);
  return (p - (s.a + t * e)).norm();
}

float median(std::vector<float> v) {
  if (v.empty()) return std::numeric_limits<float>::infinity();
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// One scan: what a naive mapper pushes (echo 1: the object where it returns an echo, what lies
// behind it elsewhere) and the points behind the object, both in the sensor frame, beam order.
struct Scan {
  Pose2 pose;
  std::vector<Eigen::Vector2f> first;
  std::vector<Eigen::Vector2f> behind;
};

// The object returns an echo only within `visible_deg` of normal incidence (thesis: a mirror
// or pane is visible only from some angles); range noise sigma 1 cm, fixed seed.
Scan render(const std::vector<Segment>& walls, const Segment& object, bool mirror,
            const Pose2& pose, const BeamGeometry& beams, std::mt19937& rng,
            float visible_deg = 10.0f) {
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<Segment> all = walls;
  all.push_back(object);
  const int obj = static_cast<int>(all.size()) - 1;
  const Eigen::Vector2f o(static_cast<float>(pose.x), static_cast<float>(pose.y));
  const Eigen::Vector2f ou = (object.b - object.a).normalized();
  const Eigen::Vector2f on(-ou.y(), ou.x());
  Scan scan{pose, {}, {}};
  for (int i = 0; i < beams.count; ++i) {
    const float alpha = beams.angle(i);
    const Eigen::Vector2f ds(std::cos(alpha), std::sin(alpha));
    const double wa = pose.yaw + alpha;
    const Eigen::Vector2f d(static_cast<float>(std::cos(wa)), static_cast<float>(std::sin(wa)));
    const auto hit = trace(all, o, d);
    if (!hit || hit->t > beams.max_range) continue;
    if (hit->index != obj) {
      scan.first.push_back((hit->t + noise(rng)) * ds);
      continue;
    }
    const bool echo = std::abs(d.dot(on)) > std::cos(visible_deg * std::numbers::pi_v<float> / 180);
    if (echo) scan.first.push_back((hit->t + noise(rng)) * ds);
    const Eigen::Vector2f m = o + hit->t * d;
    const Eigen::Vector2f d2 = mirror ? Eigen::Vector2f(d - 2.0f * d.dot(on) * on) : d;
    const auto second = trace(walls, m, d2);
    if (!second || hit->t + second->t > beams.max_range) continue;
    const Eigen::Vector2f p = (hit->t + second->t + noise(rng)) * ds;
    scan.behind.push_back(p);
    if (!echo) scan.first.push_back(p);
  }
  return scan;
}

// Every ray's hit, however close to its neighbour's.
RaycastOptions every_ray() {
  RaycastOptions o;
  o.min_point_spacing = 0.0f;
  return o;
}

// Positive-to-non-positive transitions of the known cells along a ray, half a cell a step.
int crossings(const TsdGrid& g, Eigen::Vector2f from, Eigen::Vector2f dir, float length) {
  int n = 0;
  float prev = std::nanf("");
  for (float t = 0.0f; t < length; t += 0.5f * g.cell_size()) {
    const Eigen::Vector2f c = g.to_grid(from + t * dir);
    const TsdCell* cell = g.cell(floor_to_int(c.x()), floor_to_int(c.y()));
    if (cell == nullptr || cell->weight <= 0.0f) {
      prev = std::nanf("");
      continue;
    }
    if (prev > 0.0f && cell->tsd <= 0.0f) ++n;
    prev = cell->tsd;
  }
  return n;
}

bool occupied_at(const OccupancyGrid& occ, const Eigen::Vector2f& w) {
  const int x = static_cast<int>(std::floor((w.x() - occ.origin.x()) / occ.resolution));
  const int y = static_cast<int>(std::floor((w.y() - occ.origin.y()) / occ.resolution));
  if (x < 0 || y < 0 || x >= occ.width || y >= occ.height) return false;
  return occ.at(x, y) == Occupancy::kOccupied;
}

// Share of the cells along a -> b with an occupied cell within one cell across the line.
float coverage(const OccupancyGrid& occ, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  const Eigen::Vector2f u = (b - a).normalized();
  const Eigen::Vector2f n(-u.y(), u.x());
  const int steps = static_cast<int>((b - a).norm() / occ.resolution);
  int covered = 0;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector2f p = a + (static_cast<float>(k) + 0.5f) * occ.resolution * u;
    bool any = false;
    for (const float s : {-1.0f, 0.0f, 1.0f})
      any = any || occupied_at(occ, p + s * occ.resolution * n);
    covered += any ? 1 : 0;
  }
  return steps > 0 ? static_cast<float>(covered) / static_cast<float>(steps) : 0.0f;
}

using testing::kDeg;
// 160 degrees about the heading at 0.25 degree steps: what lies behind the poses is unseen.
const BeamGeometry kForward{-80.0f * kDeg, 0.25f * kDeg, 641, 30.0f};

// Poses in front of x = 6 facing it, spread over the room.
std::vector<Pose2> poses_facing_plus_x() {
  std::vector<Pose2> poses;
  for (int k = 0; k < 24; ++k) {
    poses.push_back({1.5 + 0.1 * k, 1.6 + 0.8 * ((k * 7) % 11) / 10.0, 0.25 * std::sin(0.9 * k)});
  }
  return poses;
}

// The room x in [0, 6], y in [0, 4] with a mirror flush in the wall x = 6 from y = 1 to 3.
struct MirrorRoom {
  std::vector<Segment> walls{
      {{0, 0}, {6, 0}}, {{6, 0}, {6, 1}}, {{6, 3}, {6, 4}}, {{6, 4}, {0, 4}}, {{0, 4}, {0, 0}}};
  Segment mirror{{6, 1}, {6, 3}};
};

TEST(MapUpdate, MirrorErasesThePhantomRoomAndPutsItsPointsBack) {
  const MirrorRoom room;
  TsdGrid grid;
  std::mt19937 rng(6);
  std::vector<ObjectObservation> observations;
  for (const Pose2& pose : poses_facing_plus_x()) {
    const Scan s = render(room.walls, room.mirror, true, pose, kForward, rng);
    grid.push(s.first, pose, kForward.angle_increment);
    observations.push_back({pose, s.behind, kForward.angle_increment});
  }
  const OccupancyGrid before = to_occupancy(grid);
  const Eigen::Vector2f phantom_lo(6.3f, -1.0f), phantom_hi(13.0f, 5.0f);
  Model model;
  const int phantom_before = occupied_in_box(before, phantom_lo, phantom_hi);
  const float mirror_before = coverage(before, room.mirror.a, room.mirror.b);
  const int front_before = occupied_in_box(before, {0.5f, -0.2f}, {5.5f, 4.2f});
  ASSERT_GT(phantom_before, 200) << "the baseline must map the phantom room";
  raycast(grid, {3.0, 2.0, 0.0}, {-15.0f * kDeg, 0.5f * kDeg, 61, 20.0f}, every_ray(), model);
  int behind_before = 0;  // rays that find their first surface behind the mirror
  for (const auto& p : model.points) behind_before += p.x() > 6.1f ? 1 : 0;
  raycast(grid, {3.0, 2.0, std::numbers::pi}, {-30.0f * kDeg, 1.0f * kDeg, 61, 10.0f}, every_ray(),
          model);
  ASSERT_TRUE(model.points.empty()) << "the wall behind the poses is seen only in the mirror";

  // (c) The back-projection alone: phantoms put back on the true walls.
  std::vector<float> err;
  for (const auto& obs : observations) {
    for (const auto& p : obs.behind) {
      const auto bp = back_project(obs.world_from_sensor, p, room.mirror.a, room.mirror.b, 0.02f);
      ASSERT_TRUE(bp);
      float best = std::numeric_limits<float>::infinity();
      for (const auto& w : room.walls)
        best = std::min(best, distance_to_segment(bp->true_point, w));
      err.push_back(best);
    }
  }
  EXPECT_LT(median(err), 0.02f);

  MapUpdateOptions rays;
  rays.mirror_shadow = MirrorShadow::kRays;
  const MapUpdateReport report =
      apply_object_update(grid, {room.mirror.a, room.mirror.b, ObjectKind::kMirror}, observations, rays);
  ASSERT_TRUE(report.error.empty()) << report.error;
  EXPECT_EQ(report.observations_used, 24);
  EXPECT_EQ(report.points_rejected, 0);
  EXPECT_EQ(static_cast<std::size_t>(report.points_integrated), err.size());
  EXPECT_GT(report.cells_erased, 1000U);
  EXPECT_EQ(report.shadow.through_rays, err.size());  // every behind point's beam crossed it

  const OccupancyGrid after = to_occupancy(grid);
  // (a) The mirror is in the map along its length.
  const float mirror_after = coverage(after, room.mirror.a, room.mirror.b);
  std::printf(
      "[ figures  ] mirror coverage %.3f (baseline %.3f), phantom cells %d (baseline %d), "
      "back-projection median %.4f m, cells erased %zu, rays through the mirror into the phantom "
      "before %d of 61\n",
      mirror_after, mirror_before, occupied_in_box(after, phantom_lo, phantom_hi), phantom_before,
      median(err), report.cells_erased, behind_before);
  EXPECT_GE(mirror_after, 0.95f) << "baseline " << mirror_before;
  // (b) The phantom room is gone; nothing in front of the mirror was lost.
  EXPECT_EQ(occupied_in_box(after, phantom_lo, phantom_hi), 0) << "baseline " << phantom_before;
  EXPECT_GE(occupied_in_box(after, {0.5f, -0.2f}, {5.5f, 4.2f}), front_before);
  // (c) In the grid: the wall x = 0, never seen directly, is now where it really is.
  raycast(grid, {3.0, 2.0, std::numbers::pi}, {-30.0f * kDeg, 1.0f * kDeg, 61, 10.0f}, every_ray(),
          model);
  ASSERT_GE(model.points.size(), 55U);
  err.clear();
  for (const auto& p : model.points) err.push_back(std::abs(p.x()));
  EXPECT_LT(median(err), 0.05f);
  std::printf(
      "[ figures  ] wall seen only in the mirror: %zu of 61 rays hit it, median error %.4f m\n",
      model.points.size(), median(err));
  // (d) From in front, through the mirror's position: one surface, at the mirror.
  raycast(grid, {3.0, 2.0, 0.0}, {-15.0f * kDeg, 0.5f * kDeg, 61, 20.0f}, every_ray(), model);
  ASSERT_EQ(model.points.size(), 61U);
  for (const auto& p : model.points) EXPECT_NEAR(p.x(), 6.0f, 0.025f);
  for (const float y : {1.1f, 1.5f, 2.0f, 2.37f, 2.9f}) {
    EXPECT_EQ(crossings(grid, {3.0f, y}, {1.0f, 0.0f}, 10.0f), 1) << "y " << y;
    EXPECT_EQ(crossings(grid, {3.0f, 2.0f}, Eigen::Vector2f(3.0f, y - 2.0f).normalized(), 10.0f),
              1);
  }
}

// A mirror hung 1 cm proud of a wall and seen from its front: the wall's band goes on beside its
// ends, so it is forced in one-sided (why:
// TsdEdit.AOneSidedSurfaceBeforeAWallDrawsNothingIntoTheWallBesideItsEnds), and the map keeps
// the mirror and the wall beside it, one surface from in front and nothing behind the wall.
TEST(MapUpdate, AMirrorOnAWallSeenFromItsFrontDrawsNothingIntoTheWall) {
  const std::vector<Segment> walls{
      {{0, 0}, {6, 0}}, {{6, 0}, {6, 4}}, {{6, 4}, {0, 4}}, {{0, 4}, {0, 0}}};
  const Segment mirror{{5.99f, 1.0f}, {5.99f, 3.0f}};
  TsdGrid grid;
  std::mt19937 rng(11);
  std::vector<ObjectObservation> observations;
  // What the history would give: the wall beside the mirror hit directly from many poses.
  std::map<std::pair<int, int>, std::set<std::size_t>> hit_from;
  const std::vector<Pose2> poses = poses_facing_plus_x();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Scan s = render(walls, mirror, true, poses[k], kForward, rng);
    grid.push(s.first, poses[k], kForward.angle_increment);
    observations.push_back({poses[k], s.behind, kForward.angle_increment});
    for (const Eigen::Vector2f& p : s.first) {
      const Eigen::Vector2f w = poses[k] * p;
      if (w.x() > 5.95f && w.x() < 6.05f && std::abs(w.y() - 2.0f) > 1.05f)
        hit_from[{floor_to_int(w.x() / 0.05f), floor_to_int(w.y() / 0.05f)}].insert(k);
    }
  }
  DirectEvidence direct;
  for (const auto& [cell, from] : hit_from) {
    if (from.size() >= 2)
      direct.surfaces.emplace_back((static_cast<float>(cell.first) + 0.5f) * 0.05f,
                                   (static_cast<float>(cell.second) + 0.5f) * 0.05f);
  }
  ASSERT_GT(direct.surfaces.size(), 20U);
  MapUpdateOptions rays;
  rays.mirror_shadow = MirrorShadow::kRays;
  const MapUpdateReport report = apply_object_update(grid, {mirror.a, mirror.b, ObjectKind::kMirror},
                                                     observations, rays, {{}, &direct, {}});
  ASSERT_TRUE(report.error.empty()) << report.error;
  EXPECT_FALSE(report.surface.options.back_face) << "the wall goes on beside the mirror";

  const OccupancyGrid after = to_occupancy(grid);
  // The wall's band lies behind x = 6; a surface cell is at most a cell and a half beyond it.
  // Behind the wall beside the mirror's ends, and behind the mirror: nothing.
  EXPECT_EQ(occupied_in_box(after, {6.05f, 0.5f}, {6.5f, 3.5f}), 0);
  // The mirror is there along its length, and the wall beside it.
  EXPECT_GE(coverage(after, mirror.a, mirror.b), 0.95f);
  EXPECT_GE(coverage(after, {6.0f, 0.2f}, {6.0f, 0.95f}), 0.95f);
  EXPECT_GE(coverage(after, {6.0f, 3.05f}, {6.0f, 3.8f}), 0.95f);
  // From in front: one surface, at the mirror.
  for (const float y : {1.1f, 1.5f, 2.0f, 2.9f})
    EXPECT_EQ(crossings(grid, {3.0f, y}, {1.0f, 0.0f}, 10.0f), 1) << "y " << y;
}

// A glass facade at x = 5 seen through from x < 5: the grid with what the Pre-Filter maps (the
// pane where it returns an echo) and the observations with what it holds back behind the pane.
struct SeenThroughGlass {
  TsdGrid grid;
  std::vector<ObjectObservation> observations;
  std::size_t behind = 0;
};
SeenThroughGlass see_through_facade(const std::vector<Segment>& walls, const Segment& glass,
                                    unsigned seed) {
  SeenThroughGlass seen;
  std::mt19937 rng(seed);
  for (Pose2 pose : poses_facing_plus_x()) {
    pose.x -= 0.5;
    const Scan s = render(walls, glass, false, pose, kForward, rng);
    std::vector<Eigen::Vector2f> mapped;
    for (const auto& p : s.first) {
      if ((pose * p).x() < 5.02f) mapped.push_back(p);
    }
    seen.grid.push(mapped, pose, kForward.angle_increment);
    seen.observations.push_back({pose, s.behind, kForward.angle_increment});
    seen.behind += s.behind.size();
  }
  return seen;
}

TEST(MapUpdate, GlassInsertsThePaneAndWhatLiesBehindIt) {
  // Two rooms, x in [0, 5] and [5, 10], y in [0, 4], parted by a glass facade at x = 5.
  const std::vector<Segment> walls{
      {{0, 0}, {10, 0}}, {{10, 0}, {10, 4}}, {{10, 4}, {0, 4}}, {{0, 4}, {0, 0}}};
  const Segment glass{{5, 0}, {5, 4}};
  SeenThroughGlass seen = see_through_facade(walls, glass, 7);
  TsdGrid& grid = seen.grid;
  const std::vector<ObjectObservation>& observations = seen.observations;
  const std::size_t behind = seen.behind;
  const OccupancyGrid before = to_occupancy(grid);
  const Eigen::Vector2f far_a(10.0f, 0.3f), far_b(10.0f, 3.7f);
  const float glass_before = coverage(before, {5.0f, 0.1f}, {5.0f, 3.9f});
  ASSERT_LT(coverage(before, far_a, far_b), 0.05f) << "the far room is held back";

  const MapUpdateReport report =
      apply_object_update(grid, {glass.a, glass.b, ObjectKind::kGlass}, observations);
  ASSERT_TRUE(report.error.empty()) << report.error;
  // A few beams graze the corners where the pane meets the side walls: with range noise
  // their end points fall in front of the pane and are rejected.
  EXPECT_EQ(static_cast<std::size_t>(report.points_integrated + report.points_rejected), behind);
  EXPECT_LE(static_cast<std::size_t>(report.points_rejected), behind / 200);
  EXPECT_EQ(report.cells_erased, 0U);

  const OccupancyGrid after = to_occupancy(grid);
  EXPECT_GE(coverage(after, {5.0f, 0.1f}, {5.0f, 3.9f}), 0.95f) << "baseline " << glass_before;
  EXPECT_GE(coverage(after, far_a, far_b), 0.9f);
  EXPECT_GE(coverage(after, {6.0f, 0.0f}, {9.5f, 0.0f}), 0.8f);  // side walls behind the pane
  // From in front: the pane first, once; then the far wall, once.
  Model model;
  raycast(grid, {3.0, 2.0, 0.0}, {-20.0f * kDeg, 0.5f * kDeg, 81, 20.0f}, every_ray(), model);
  ASSERT_EQ(model.points.size(), 81U);
  for (const auto& p : model.points) EXPECT_NEAR(p.x(), 5.0f, 0.025f);
  for (const float y : {0.5f, 1.3f, 2.0f, 2.61f, 3.5f}) {
    EXPECT_EQ(crossings(grid, {3.0f, y}, {1.0f, 0.0f}, 2.5f), 1) << "pane, y " << y;
    EXPECT_EQ(crossings(grid, {3.0f, y}, {1.0f, 0.0f}, 7.5f), 2) << "pane + far wall, y " << y;
  }
  // From behind the pane (where no scan was taken): its back face, also once.
  raycast(grid, {8.0, 2.0, std::numbers::pi}, {-20.0f * kDeg, 0.5f * kDeg, 81, 20.0f}, every_ray(),
          model);
  ASSERT_EQ(model.points.size(), 81U);
  for (const auto& p : model.points) EXPECT_NEAR(p.x(), 5.0f, 0.05f);
}

TEST(MapUpdate, GlassKeepsWhatStandsJustBehindThePane) {
  // A cabinet 10 cm behind the facade, within the truncation band (25 cm) behind the pane: what
  // the beams through the pane measured there is real, and the pane's surface must not take it.
  const std::vector<Segment> walls{{{0, 0}, {10, 0}}, {{10, 0}, {10, 4}}, {{10, 4}, {0, 4}},
                                   {{0, 4}, {0, 0}},  {{5.1f, 1}, {5.1f, 3}}};
  const Segment glass{{5, 0}, {5, 4}};
  SeenThroughGlass seen = see_through_facade(walls, glass, 11);
  TsdGrid& grid = seen.grid;
  const std::vector<ObjectObservation>& observations = seen.observations;
  const MapUpdateReport report =
      apply_object_update(grid, {glass.a, glass.b, ObjectKind::kGlass}, observations);
  ASSERT_TRUE(report.error.empty()) << report.error;
  const OccupancyGrid after = to_occupancy(grid);
  EXPECT_GE(coverage(after, {5.0f, 0.1f}, {5.0f, 0.9f}), 0.95f) << "the pane";
  EXPECT_GE(coverage(after, {5.0f, 1.1f}, {5.0f, 2.9f}), 0.95f) << "the pane before the cabinet";
  EXPECT_GE(coverage(after, {5.1f, 1.1f}, {5.1f, 2.9f}), 0.9f) << "the cabinet behind it";
  for (const float y : {1.3f, 2.0f, 2.61f}) {
    EXPECT_EQ(crossings(grid, {3.0f, y}, {1.0f, 0.0f}, 2.5f), 2) << "pane + cabinet, y " << y;
  }
}

TEST(MapUpdate, PointsThatMissTheObjectAreRejected) {
  TsdGrid grid;
  const Pose2 pose{0.0, 0.0, 0.0};
  // Mirror x = 2, |y| <= 0.5. Only the first point's beam passes through it.
  const std::vector<Eigen::Vector2f> behind{{4.0f, 0.21f}, {4.0f, 3.0f}, {1.0f, 0.0f}};
  const ObjectObservation obs{pose, behind, 0.0f};
  const MapUpdateReport r = apply_object_update(
      grid, {{2.0f, -0.5f}, {2.0f, 0.5f}, ObjectKind::kMirror}, std::span(&obs, 1));
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.points_integrated, 1);
  EXPECT_EQ(r.points_rejected, 2);
  // The one back-projected point lands at (0, 0.21), its reflection across x = 2: the surface
  // crosses the cell just in front of it, x in [0, 2.5 cm].
  const Eigen::Vector2f g = grid.to_grid({0.01f, 0.21f});
  const TsdCell* c = grid.cell(floor_to_int(g.x()), floor_to_int(g.y()));
  ASSERT_NE(c, nullptr);
  EXPECT_GT(c->weight, 0.0f);
  EXPECT_LT(std::abs(c->tsd), 0.2f);
}

// A wall segment pushed by beams from `sensor` (world) to the points of a -> b, 1 cm apart.
void push_wall(TsdGrid& grid, const Eigen::Vector2f& sensor, const Eigen::Vector2f& a,
               const Eigen::Vector2f& b, int times) {
  const Pose2 pose{sensor.x(), sensor.y(), 0.0};
  std::vector<Eigen::Vector2f> pts;
  const int n = static_cast<int>((b - a).norm() / 0.01f);
  for (int i = 0; i <= n; ++i) pts.push_back(a + (b - a) * (static_cast<float>(i) / n) - sensor);
  for (int k = 0; k < times; ++k) grid.push(pts, pose, 0.00436f);
}

// Occupied cells with their centre inside the open box (x0, x1) x (y0, y1).
int occupied_near(const OccupancyGrid& map, float x0, float x1, float y0, float y1) {
  int n = 0;
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      const Eigen::Vector2f c = map.origin + Eigen::Vector2f(x + 0.5f, y + 0.5f) * map.resolution;
      n += map.at(x, y) == Occupancy::kOccupied && c.x() > x0 && c.x() < x1 && c.y() > y0 && c.y() < y1;
    }
  }
  return n;
}

bool known_at(const TsdGrid& grid, float x, float y) {
  const Eigen::Vector2f g = grid.to_grid({x, y});
  const TsdCell* c = grid.cell(floor_to_int(g.x()), floor_to_int(g.y()));
  return c != nullptr && c->weight > 0.0f;
}

TEST(MapUpdate, GlassKeepsTheFarFaceOfACabinetThatReachesPastItsBand) {
  // A cabinet 10 cm behind the facade and 40 cm deep: its near face in the truncation band
  // behind the pane, its far face 50 cm behind it, seen directly from the far room. The cells
  // between are the cabinet's inside, not the remnant of an old crossing the pane's band replaced
  // (glass-room's sideboard behind its north pane).
  const std::vector<Segment> walls{{{0, 0}, {10, 0}},      {{10, 0}, {10, 4}},
                                   {{10, 4}, {0, 4}},      {{0, 4}, {0, 0}},
                                   {{5.1f, 1}, {5.1f, 3}}, {{5.5f, 1}, {5.5f, 3}},
                                   {{5.1f, 1}, {5.5f, 1}}, {{5.1f, 3}, {5.5f, 3}}};
  const Segment glass{{5, 0}, {5, 4}};
  SeenThroughGlass seen = see_through_facade(walls, glass, 13);
  push_wall(seen.grid, {8.0f, 2.0f}, {5.5f, 1.1f}, {5.5f, 2.9f}, 10);
  const float far_before = coverage(to_occupancy(seen.grid), {5.5f, 1.1f}, {5.5f, 2.9f});
  ASSERT_GE(far_before, 0.95f);
  const MapUpdateReport report =
      apply_object_update(seen.grid, {glass.a, glass.b, ObjectKind::kGlass}, seen.observations);
  ASSERT_TRUE(report.error.empty()) << report.error;
  const OccupancyGrid after = to_occupancy(seen.grid);
  EXPECT_GE(coverage(after, {5.0f, 1.1f}, {5.0f, 2.9f}), 0.95f) << "the pane before the cabinet";
  EXPECT_GE(coverage(after, {5.1f, 1.1f}, {5.1f, 2.9f}), 0.9f) << "the cabinet's near face";
  EXPECT_GE(coverage(after, {5.5f, 1.1f}, {5.5f, 2.9f}), 0.95f) << "its far face";
  for (const float y : {1.3f, 2.0f, 2.61f}) {
    EXPECT_EQ(crossings(seen.grid, {3.0f, y}, {1.0f, 0.0f}, 2.5f), 2)
        << "pane + near face, y " << y;
    EXPECT_EQ(crossings(seen.grid, {7.0f, y}, {-1.0f, 0.0f}, 1.6f), 1) << "far face, y " << y;
  }
}

// The tests of the region shadow (MirrorShadow::kRegion, before issue 15) and its heuristics;
// the rays shadow has its own, in mirror_shadow_test.cpp.
const MapUpdateOptions kRegion = [] {
  MapUpdateOptions o;
  o.mirror_shadow = MirrorShadow::kRegion;
  return o;
}();

TEST(MapUpdate, MirroredSurfacesBeyondTheBehindPointsAreErasedRealOnesStay) {
  // Mirror x = 3, |y| <= 1, seen from (2, 0). The real wall x = 0 (|y| <= 0.5) shows through it
  // as a phantom wall at x = 6, 3 m behind the line, mapped by a scan whose points the
  // Post-Filter did not keep: the one behind point given lies 0.5 m behind the line, so the
  // erase depth is 1 m. A real wall at x = 8, y in [2.6, 3.4], inside the shadow but mapped
  // from its own side (from (10, 3)), mirrors onto x = -2 where the map knows nothing.
  const auto build = [] {
    TsdGrid grid;
    push_wall(grid, {2.0f, 0.0f}, {0.0f, -0.5f}, {0.0f, 0.5f}, 20);  // real, seen directly
    push_wall(grid, {2.0f, 0.0f}, {6.0f, -0.3f}, {6.0f, 0.3f}, 20);  // phantom, via the mirror
    push_wall(grid, {10.0f, 3.0f}, {8.0f, 2.6f}, {8.0f, 3.4f}, 20);  // real, behind
    return grid;
  };
  const ReflectiveObject mirror{{3.0f, -1.0f}, {3.0f, 1.0f}, ObjectKind::kMirror};
  const ObjectObservation obs{{2.0, 0.0, 0.0}, {{1.5f, 0.0f}}, 0.00436f};

  TsdGrid grid = build();
  ASSERT_TRUE(known_at(grid, 6.0f, 0.0f));
  ASSERT_TRUE(known_at(grid, 7.99f, 3.0f));
  const MapUpdateReport r = apply_object_update(grid, mirror, std::span(&obs, 1), kRegion);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_NEAR(r.erase_depth_m, 1.0f, 0.01f);
  EXPECT_GT(r.far_cells_erased, 0U);
  for (float y = -0.25f; y <= 0.25f; y += 0.05f) {
    for (float x = 5.8f; x <= 6.2f; x += 0.025f) EXPECT_FALSE(known_at(grid, x, y)) << x << ", " << y;
  }
  // The real wall behind, its face and the free space in front of it, and the real wall in front.
  for (float y = 2.7f; y <= 3.3f; y += 0.1f) {
    EXPECT_TRUE(known_at(grid, 7.99f, y)) << y;
    EXPECT_TRUE(known_at(grid, 8.1f, y)) << y;
  }
  EXPECT_TRUE(known_at(grid, 0.01f, 0.0f));
  const OccupancyGrid map = to_occupancy(grid);
  int wall_behind = 0;
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      const Eigen::Vector2f c = map.origin + Eigen::Vector2f(x + 0.5f, y + 0.5f) * map.resolution;
      if (map.at(x, y) != Occupancy::kOccupied) continue;
      EXPECT_FALSE(c.x() > 4.0f && c.x() < 7.0f) << "phantom left at " << c.transpose();
      if (c.x() > 7.9f && c.x() < 8.1f) ++wall_behind;
    }
  }
  EXPECT_GE(wall_behind, 25);  // 0.8 m of wall, 2.5 cm cells

  // Off: only the 1 m behind the line is erased, the phantom wall stays.
  TsdGrid old_grid = build();
  MapUpdateOptions off = kRegion;
  off.erase_far_mirrored_surfaces = false;
  const MapUpdateReport r_off = apply_object_update(old_grid, mirror, std::span(&obs, 1), off);
  EXPECT_EQ(r_off.far_cells_erased, 0U);
  EXPECT_TRUE(known_at(old_grid, 6.0f, 0.0f));
}

TEST(MapUpdate, ARealWallBehindAFreeStandingMirrorStaysItsPhantomGoes) {
  // Mirror x = 3, |y| <= 0.5, seen from (2, 0); it shows the wall x = 0 as a phantom at x = 6.
  // A real wall 0.5 m behind the mirror (x = 3.5, |y| <= 1) was mapped from (3.2, 3), where no
  // sight line crosses the mirror; from (2, 0) it lies in the mirror's shadow, inside the erase
  // depth (3.5 m): the shadow alone cannot tell it from a phantom, its mirror image can (x = 2.5,
  // where the map knows nothing).
  const auto build = [] {
    TsdGrid grid;
    push_wall(grid, {2.0f, 0.0f}, {0.0f, -0.5f}, {0.0f, 0.5f}, 20);   // real, seen directly
    push_wall(grid, {2.0f, 0.0f}, {6.0f, -0.3f}, {6.0f, 0.3f}, 20);   // phantom, via the mirror
    push_wall(grid, {3.2f, 3.0f}, {3.5f, -1.0f}, {3.5f, 1.0f}, 20);   // real, behind the mirror
    return grid;
  };
  const ReflectiveObject mirror{{3.0f, -0.5f}, {3.0f, 0.5f}, ObjectKind::kMirror};
  std::vector<Eigen::Vector2f> behind;  // the phantom wall, sensor frame
  for (float y = -0.3f; y <= 0.3f; y += 0.01f) behind.emplace_back(4.0f, y);
  const ObjectObservation obs{{2.0, 0.0, 0.0}, behind, 0.00436f};

  TsdGrid grid = build();
  const int wall_before = occupied_near(to_occupancy(grid), 3.4f, 3.6f, -0.4f, 0.4f);
  ASSERT_GE(wall_before, 15);  // 0.8 m of wall seen at a grazing angle
  const MapUpdateReport r = apply_object_update(grid, mirror, std::span(&obs, 1), kRegion);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.surface.options.back_face) << "free-standing: nothing measured beside its ends";
  EXPECT_NEAR(r.erase_depth_m, 3.5f, 0.02f);
  const OccupancyGrid map = to_occupancy(grid);
  EXPECT_GE(occupied_near(map, 3.4f, 3.6f, -0.4f, 0.4f), wall_before);  // the real wall kept
  EXPECT_EQ(occupied_near(map, 3.6f, 7.0f, -1.0f, 1.0f), 0);    // the phantom and nothing else
  EXPECT_EQ(occupied_near(map, 3.05f, 3.4f, -0.4f, 0.4f), 0);   // no double wall in front of it

  // Without the rule the shadow takes the real wall too.
  TsdGrid plain = build();
  MapUpdateOptions off = kRegion;
  off.keep_real_behind_mirror = false;
  ASSERT_TRUE(apply_object_update(plain, mirror, std::span(&obs, 1), off).error.empty());
  EXPECT_LT(occupied_near(to_occupancy(plain), 3.4f, 3.6f, -0.4f, 0.4f), wall_before / 4);
}

TEST(MapUpdate, ARealWallAPhantomOverlaysStaysWhereAPoseSawItDirectly) {
  // Mirror x = 3, |y| <= 0.5, seen from (2, 0): its phantom (behind points at x = 6, |y| <= 0.1)
  // falls exactly on a real wall x = 6, |y| <= 1, which a pose at (2, 2.5) saw directly, its
  // sight lines passing the mirror 1.4 m away and meeting the phantom beams' wedge only within
  // the wall's own truncation band. The corridor-glass scene has this: its mirror shows the
  // corridor on the corridor's own end wall. The phantom explains the wall there, so only the
  // direct sight keeps it.
  const auto build = [] {
    TsdGrid grid;
    push_wall(grid, {2.0f, 0.0f}, {0.0f, -0.5f}, {0.0f, 0.5f}, 20);   // real, in front
    push_wall(grid, {2.0f, 2.5f}, {6.0f, -1.0f}, {6.0f, 1.0f}, 20);   // real, seen directly
    push_wall(grid, {2.0f, 0.0f}, {6.0f, -0.1f}, {6.0f, 0.1f}, 20);   // the phantom on it
    return grid;
  };
  const ReflectiveObject mirror{{3.0f, -0.5f}, {3.0f, 0.5f}, ObjectKind::kMirror};
  std::vector<Eigen::Vector2f> behind;  // sensor frame of the pose at (2, 0)
  for (float y = -0.1f; y <= 0.1f; y += 0.01f) behind.emplace_back(4.0f, y);
  const std::vector<ObjectObservation> seen_both{{{2.0, 0.0, 0.0}, behind, 0.00436f},
                                                 {{2.0, 2.5, 0.0}, {}, 0.00436f}};

  TsdGrid grid = build();
  const int wall_before = occupied_near(to_occupancy(grid), 5.9f, 6.1f, -0.1f, 0.1f);
  ASSERT_GE(wall_before, 7);  // 0.2 m of wall
  const MapUpdateReport r = apply_object_update(grid, mirror, seen_both, kRegion);
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_GE(occupied_near(to_occupancy(grid), 5.9f, 6.1f, -0.1f, 0.1f), wall_before * 9 / 10);
  EXPECT_EQ(occupied_near(to_occupancy(grid), 6.1f, 8.0f, -1.0f, 1.0f), 0);  // no double wall

  // Seen only from (2, 0), through the mirror: it goes with the phantom.
  TsdGrid through_only = build();
  const std::vector<ObjectObservation> seen_through{seen_both.front()};
  ASSERT_TRUE(apply_object_update(through_only, mirror, seen_through, kRegion).error.empty());
  EXPECT_LT(occupied_near(to_occupancy(through_only), 5.9f, 6.1f, -0.1f, 0.1f), wall_before / 4);
}

TEST(MapUpdate, FreeSpaceThatPhantomBeamsCarvedBehindARealWallLeavesNoSurfaceThere) {
  // Mirror x = 3, |y| <= 0.5, seen from (2, 0). A real wall x = 3.5, |y| <= 1, lies 0.5 m behind
  // it and was seen directly from (2, 2.5). The mirror shows the wall x = 0 as a phantom at
  // x = 4.3 (behind points), and the phantom beams carve free space through the real wall's
  // back band. office-mirror has this: the leaning mirror's beams pass the east wall. Only the
  // wall's front is a surface; the ripples the carving leaves behind it are none and go with
  // the rest of the shadow.
  TsdGrid grid;
  push_wall(grid, {2.0f, 0.0f}, {0.0f, -0.5f}, {0.0f, 0.5f}, 20);  // real, in front
  push_wall(grid, {2.0f, 2.5f}, {3.5f, -1.0f}, {3.5f, 1.0f}, 20);  // real, seen directly
  std::vector<Eigen::Vector2f> behind;                              // sensor frame of (2, 0)
  for (float y = -0.25f; y <= 0.25f; y += 0.005f) behind.emplace_back(2.3f, y);
  const Pose2 through{2.0, 0.0, 0.0};
  for (int k = 0; k < 2; ++k) grid.push(behind, through, 0.00436f);  // before the mirror was known
  const ReflectiveObject mirror{{3.0f, -0.5f}, {3.0f, 0.5f}, ObjectKind::kMirror};
  const std::vector<ObjectObservation> observations{{through, behind, 0.00436f},
                                                    {{2.0, 2.5, 0.0}, {}, 0.00436f}};
  const int wall_before = occupied_near(to_occupancy(grid), 3.45f, 3.55f, -0.2f, 0.2f);
  ASSERT_GE(wall_before, 14);  // 0.4 m of wall
  ASSERT_GT(occupied_near(to_occupancy(grid), 3.56f, 4.1f, -0.3f, 0.3f), 0);  // the carving's ripples

  const MapUpdateReport r = apply_object_update(grid, mirror, observations, kRegion);
  ASSERT_TRUE(r.error.empty()) << r.error;
  const OccupancyGrid map = to_occupancy(grid);
  EXPECT_GE(occupied_near(map, 3.45f, 3.55f, -0.2f, 0.2f), wall_before * 9 / 10);  // the wall stays
  EXPECT_EQ(occupied_near(map, 3.56f, 5.0f, -0.6f, 0.6f), 0);  // nothing behind it
}

TEST(MapUpdate, BadInputLeavesTheGridAlone) {
  TsdGrid grid;
  const ObjectObservation on_line{{2.0, 0.0, 0.0}, {{1.0f, 0.0f}}, 0.0f};
  auto r = apply_object_update(grid, {{2.0f, -1.0f}, {2.0f, 1.0f}, ObjectKind::kGlass},
                               std::span(&on_line, 1));
  EXPECT_FALSE(r.error.empty());
  r = apply_object_update(grid, {{2.0f, -1.0f}, {2.0f, -1.0f}, ObjectKind::kMirror}, {});
  EXPECT_FALSE(r.error.empty());
  MapUpdateOptions bad;
  bad.max_erase_depth_m = 0.0f;
  EXPECT_FALSE(bad.validate().empty());
  r = apply_object_update(grid, {{2.0f, -1.0f}, {2.0f, 1.0f}, ObjectKind::kMirror}, {}, bad);
  EXPECT_FALSE(r.error.empty());
  EXPECT_EQ(grid.allocated_tiles(), 0U);
  EXPECT_TRUE(MapUpdateOptions{}.validate().empty());
}

}  // namespace
}  // namespace refmap::slam
