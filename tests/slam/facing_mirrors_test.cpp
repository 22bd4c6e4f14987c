// Two mirrors facing each other across a corridor (issue 15: images of images). A beam that meets
// the south mirror, then the north one, ends on a real wall; the scanner reports it at the total
// path along its first direction, two corridor widths beyond the south mirror. Put back across
// the south mirror alone, the point lands beyond the north wall and the push along that beam
// carves through the north mirror. Ray-traced here with as many bounces as the light makes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

#include "occupancy_probe.hpp"
#include "segment_trace.hpp"
#include "slam/beam_geometry.hpp"
#include "slam/map_update.hpp"
#include "slam/occupancy_export.hpp"

namespace refmap::slam {
namespace {

using testing::kDeg;
using testing::occupied_in_box;
using testing::Segment;
using testing::trace;

// Corridor x 0..10, y 0..2; mirror A in the south wall (x 4..5.2), B in the north (x 4.2..5.4).
struct Corridor {
  Segment a{{4.0f, 0.0f}, {5.2f, 0.0f}, true};
  Segment b{{4.2f, 2.0f}, {5.4f, 2.0f}, true};
  std::vector<Segment> all{{{0, 0}, {4, 0}},
                           {{5.2f, 0}, {10, 0}},
                           {{0, 2}, {4.2f, 2}},
                           {{5.4f, 2}, {10, 2}},
                           {{0, 0}, {0, 2}},
                           {{10, 0}, {10, 2}},
                           a,
                           b};
  static constexpr int kA = 6, kB = 7;
};

const BeamGeometry kFull{-135.0f * kDeg, 0.25f * kDeg, 1081, 30.0f};

struct Rendered {
  std::vector<Eigen::Vector2f> mapped;              // what a naive mapper pushes (sensor frame)
  std::vector<Eigen::Vector2f> behind_a, behind_b;  // points whose beam met A (B) first
  int double_bounces = 0;                           // beams that met both mirrors
};

// Mirrors give no echo here; each reflects the beam on (up to 10 bounces), the point is
// reported at the total path along the first direction; range noise 1 cm, fixed seed.
Rendered render(const Corridor& c, const Pose2& pose, std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, 0.01f);
  Rendered out;
  const Eigen::Vector2f o(static_cast<float>(pose.x), static_cast<float>(pose.y));
  for (int i = 0; i < kFull.count; ++i) {
    const float alpha = kFull.angle(i);
    const double wa = pose.yaw + alpha;
    Eigen::Vector2f from = o;
    Eigen::Vector2f d(static_cast<float>(std::cos(wa)), static_cast<float>(std::sin(wa)));
    float path = 0.0f;
    int first = -1, skip = -1, bounces = 0;
    bool ended = false;
    for (int k = 0; k < 10 && !ended; ++k) {
      const auto hit = trace(c.all, from, d, skip);
      if (!hit) break;
      path += hit->t;
      if (!c.all[hit->index].mirror) {
        ended = true;
        break;
      }
      if (first < 0) first = hit->index;
      ++bounces;
      const Eigen::Vector2f n(0.0f, 1.0f);  // both mirrors lie along x
      from = from + hit->t * d;
      d = d - 2.0f * d.dot(n) * n;
      skip = hit->index;
    }
    if (!ended || path > kFull.max_range) continue;
    const Eigen::Vector2f p =
        (path + noise(rng)) * Eigen::Vector2f(std::cos(alpha), std::sin(alpha));
    out.mapped.push_back(p);
    if (first == Corridor::kA) out.behind_a.push_back(p);
    if (first == Corridor::kB) out.behind_b.push_back(p);
    if (bounces >= 2) ++out.double_bounces;
  }
  return out;
}

struct Mapped {
  TsdGrid grid;
  std::vector<ObjectObservation> seen_a, seen_b;
  int double_bounces = 0;
};

// The robot drives east along the corridor's middle: the naive map holds the images of images.
Mapped map_corridor(const Corridor& c) {
  Mapped m;
  std::mt19937 rng(15);
  for (int k = 0; k < 40; ++k) {
    const Pose2 pose{1.5 + 0.15 * k, 1.0, 0.0};
    const Rendered r = render(c, pose, rng);
    m.grid.push(r.mapped, pose, kFull.angle_increment);
    m.seen_a.push_back({pose, r.behind_a, kFull.angle_increment});
    m.seen_b.push_back({pose, r.behind_b, kFull.angle_increment});
    m.double_bounces += r.double_bounces;
  }
  return m;
}

// Both mirrors updated, each knowing the other when `facing` (the run's other mirrors). Returns
// the true points not written because they lay behind a mapped surface (points_hidden).
int update_both(Mapped& m, const Corridor& c, bool facing) {
  MapUpdateOptions options;
  options.mirror_shadow = MirrorShadow::kRays;
  const std::vector<MirrorSegment> others_of_a{{c.b.a, c.b.b}}, others_of_b{{c.a.a, c.a.b}};
  MirrorEvidence ea, eb;
  if (facing) {
    ea.mirrors = others_of_a;
    eb.mirrors = others_of_b;
  }
  const MapUpdateReport ra =
      apply_object_update(m.grid, {c.a.a, c.a.b, ObjectKind::kMirror}, m.seen_a, options, ea);
  const MapUpdateReport rb =
      apply_object_update(m.grid, {c.b.a, c.b.b, ObjectKind::kMirror}, m.seen_b, options, eb);
  EXPECT_TRUE(ra.error.empty()) << ra.error;
  EXPECT_TRUE(rb.error.empty()) << rb.error;
  if (facing) {
    EXPECT_GT(ra.points_rebounced, 0);
    EXPECT_GT(rb.points_rebounced, 0);
  } else {
    EXPECT_EQ(ra.points_rebounced + rb.points_rebounced, 0);
  }
  return ra.points_hidden + rb.points_hidden;
}

// Occupied cells beyond the corridor's sides (past the walls' 25 cm truncation band).
int outside(const TsdGrid& grid) {
  const OccupancyGrid occ = to_occupancy(grid);
  return occupied_in_box(occ, {-1.0f, -20.0f}, {11.0f, -0.3f}) +
         occupied_in_box(occ, {-1.0f, 2.3f}, {11.0f, 20.0f});
}

TEST(FacingMirrors, BeamsThatMeetBothMirrorsArePutBackInsideTheCorridor) {
  const Corridor c;
  Mapped naive = map_corridor(c);
  ASSERT_GT(naive.double_bounces, 500) << "the poses must see images of images";
  ASSERT_GT(outside(naive.grid), 300) << "the naive map holds the phantom corridors";

  Mapped single = map_corridor(c);
  const int single_hidden = update_both(single, c, /*facing=*/false);
  Mapped facing = map_corridor(c);
  const int facing_hidden = update_both(facing, c, /*facing=*/true);

  // One reflection per point puts the images of images back beyond the other mirror's wall:
  // most of those lie behind the mapped wall and are not written (points_hidden), the rest stay
  // outside. Reflected again at the other mirror they land inside, and nothing is left outside.
  std::printf("occupied outside the corridor: naive %d, one reflection %d (%d hidden), "
              "reflected again %d (%d hidden)\n",
              outside(naive.grid), outside(single.grid), single_hidden, outside(facing.grid),
              facing_hidden);
  EXPECT_GT(single_hidden, naive.double_bounces / 4);
  EXPECT_GT(outside(single.grid), outside(facing.grid));  // 6 against 0, measured
  EXPECT_LE(outside(facing.grid), 5);
  EXPECT_LT(facing_hidden, single_hidden / 10);
  // Nothing real is lost: the side walls beside the mirrors stay as the naive map had them.
  const OccupancyGrid before = to_occupancy(naive.grid), after = to_occupancy(facing.grid);
  for (const auto& [lo, hi] :
       {std::pair{Eigen::Vector2f(1.0f, -0.1f), Eigen::Vector2f(3.8f, 0.1f)},
        std::pair{Eigen::Vector2f(5.6f, 1.9f), Eigen::Vector2f(9.0f, 2.1f)}}) {
    EXPECT_GE(occupied_in_box(after, lo, hi), occupied_in_box(before, lo, hi) * 9 / 10);
    EXPECT_GT(occupied_in_box(after, lo, hi), 100);
  }
}

}  // namespace
}  // namespace refmap::slam
