#include "pipeline/prefilter2d.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "tests/support/synthetic_scan.hpp"
// gcc 12 reports a false -Wmismatched-new-delete where the replaced operator delete is inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include "tools/bench/allocation_counter.hpp"
#pragma GCC diagnostic pop

namespace refmap::pipeline {
namespace {

using testing::kDegree;
using testing::on_beam;
using testing::render;
using testing::World;

constexpr int kMirrorFirstBeam = 483;  // -14.25 degrees
constexpr int kMirrorLastBeam = 597;   // +14.25 degrees

// The mirror on x = 2 m spanning exactly beams 483..597 (ends 0.1 mm beyond them), in a room.
World mirror_room() {
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  const float y0 = on_beam(kMirrorFirstBeam, 1.0f).y() / on_beam(kMirrorFirstBeam, 1.0f).x() * 2;
  const float y1 = on_beam(kMirrorLastBeam, 1.0f).y() / on_beam(kMirrorLastBeam, 1.0f).x() * 2;
  world.mirror({2.0f, y0 - 1e-4f}, {2.0f, y1 + 1e-4f});
  return world;
}

PrefilterOptions no_margin() {
  PrefilterOptions options;
  options.sector_margin_rad = 0.0f;
  return options;
}

struct Fixture {
  explicit Fixture(const PrefilterOptions& options = {})
      : filter(std::make_unique<Prefilter2D>(options)), out(std::make_unique<MaskedScan>()) {}
  const MaskedScan& run(const LaserScan& scan) {
    filter->filter(scan, *out);
    return *out;
  }
  std::unique_ptr<Prefilter2D> filter;
  std::unique_ptr<MaskedScan> out;
};

EchoLabel label(const MaskedScan& scan, int beam, int echo) {
  return scan.echoes[static_cast<std::size_t>(beam)][static_cast<std::size_t>(echo)].label;
}

TEST(PrefilterOptions, DefaultsAreAppendixA) {
  const PrefilterOptions options;
  EXPECT_FALSE(options.validate());
  EXPECT_FLOAT_EQ(options.echo_difference_m, 0.05f);
  EXPECT_FLOAT_EQ(options.ransac_threshold_m, 0.04f);
  EXPECT_EQ(options.ransac_iterations, 100);
  EXPECT_EQ(options.min_surface_points, 30);
  EXPECT_FLOAT_EQ(options.range_min_m, 0.3f);
  EXPECT_FLOAT_EQ(options.range_max_m, 60.0f);
  EXPECT_FLOAT_EQ(options.plane_epsilon_m, 0.05f);
  EXPECT_NEAR(options.sector_margin_rad, 2.5f * kDegree, 1e-7f);
}

TEST(PrefilterOptions, ValidateNamesFieldValueAndRange) {
  PrefilterOptions options;
  options.ransac_threshold_m = -1.0f;
  EXPECT_EQ(options.validate().value_or(""),
            "prefilter2d.ransac_threshold_m = -1: must be in (0, 1]");
  options = {};
  options.range_max_m = 0.2f;
  EXPECT_EQ(options.validate().value_or(""),
            "prefilter2d.range_max_m = 0.2: must be in (0.3, 100]");
  options = {};
  options.echo_difference_m = NAN;
  ASSERT_TRUE(options.validate());
  EXPECT_NE(options.validate()->find("echo_difference_m"), std::string::npos);
  options = {};
  options.max_objects = 0;
  options.min_object_points = 1;  // also wrong, but later in the list: the first one is reported
  EXPECT_NE(options.validate()->find("min_object_points"), std::string::npos);
}

TEST(Prefilter2D, SortsEchoesAndDropsOutOfRange) {
  LaserScan scan = render(World{});  // nothing to hit: every beam empty
  for (int b = 500; b < 520; ++b) {  // a patch with echoes reported farther first
    auto& beam = scan.echoes[static_cast<std::size_t>(b)];
    beam[0] = {3.02f, 10.0f};
    beam[1] = {3.0f, 20.0f};
    beam[2] = {70.0f, 30.0f};  // beyond range_max_m
    scan.echo_count[static_cast<std::size_t>(b)] = 3;
  }
  scan.echoes[600][0] = {0.1f, 1.0f};  // below range_min_m
  scan.echo_count[600] = 1;
  Fixture fixture;
  const MaskedScan& out = fixture.run(scan);
  EXPECT_EQ(out.echo_count[505], 2);
  EXPECT_FLOAT_EQ(out.echoes[505][0].range_m, 3.0f);
  EXPECT_EQ(out.echoes[505][0].source_echo, 1);
  EXPECT_FLOAT_EQ(out.echoes[505][0].intensity, 20.0f);
  EXPECT_EQ(out.echoes[505][1].source_echo, 0);
  EXPECT_EQ(label(out, 505, 0), EchoLabel::kValid);  // 2 cm apart: within the echo difference
  EXPECT_EQ(label(out, 505, 1), EchoLabel::kValid);
  EXPECT_EQ(out.echo_count[600], 0);
  EXPECT_EQ(out.point_count, 40);
}

TEST(Prefilter2D, SingleEchoesOnlyAreAllValidWithoutObjects) {
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  Fixture fixture;
  const MaskedScan& out = fixture.run(render(world));
  EXPECT_EQ(out.object_count, 0);
  EXPECT_EQ(out.held_back_count, 0);
  EXPECT_EQ(out.point_count, kMaxBeams);
  for (const ScanPoint& p : out.mapping_points()) EXPECT_EQ(p.label, EchoLabel::kValid);
}

TEST(Prefilter2D, MirrorInFrontOfAWall) {
  Fixture fixture(no_margin());
  const MaskedScan& out = fixture.run(render(mirror_room()));

  ASSERT_EQ(out.object_count, 1);
  const LineSegment& mirror = out.objects[0];
  const Eigen::Vector2f true_first =
      on_beam(kMirrorFirstBeam, 1.0f) * (2.0f / on_beam(kMirrorFirstBeam, 1.0f).x());
  const Eigen::Vector2f true_last =
      on_beam(kMirrorLastBeam, 1.0f) * (2.0f / on_beam(kMirrorLastBeam, 1.0f).x());
  const bool flipped = mirror.first.y() > mirror.last.y();
  EXPECT_LT(((flipped ? mirror.last : mirror.first) - true_first).norm(), 0.003f);
  EXPECT_LT(((flipped ? mirror.first : mirror.last) - true_last).norm(), 0.003f);
  EXPECT_NEAR(mirror.line.normal.x(), -1.0f, 1e-4f);  // faces the sensor
  EXPECT_EQ(mirror.inlier_count, kMirrorLastBeam - kMirrorFirstBeam + 1);
  EXPECT_LT(mirror.mean_residual_m, 1e-4f);

  for (int b = 0; b < kMaxBeams; ++b) {
    const bool on_mirror = b >= kMirrorFirstBeam && b <= kMirrorLastBeam;
    ASSERT_EQ(out.echo_count[static_cast<std::size_t>(b)], on_mirror ? 2 : 1) << "beam " << b;
    EXPECT_EQ(label(out, b, 0), on_mirror ? EchoLabel::kSurface : EchoLabel::kValid)
        << "beam " << b;
    if (on_mirror) {
      EXPECT_EQ(label(out, b, 1), EchoLabel::kAffected) << "beam " << b;
    }
  }
  const int mirror_beams = kMirrorLastBeam - kMirrorFirstBeam + 1;
  EXPECT_EQ(out.point_count, kMaxBeams);
  ASSERT_EQ(out.held_back_count, mirror_beams);
  for (const ScanPoint& p : out.affected_points()) {
    EXPECT_EQ(p.label, EchoLabel::kAffected);
    EXPECT_EQ(p.echo, 1);
    EXPECT_GT(p.intensity, 0.0f);
    EXPECT_GT(std::hypot(p.x_m, p.y_m), 8.9f);  // mirrored back wall x = -5, seen "behind" x = 2
  }
}

TEST(Prefilter2D, SectorMarginMasksTheBeamsBesideTheMirror) {
  Fixture fixture;  // appendix A: 2.5 degrees = 10 beams each side
  const MaskedScan& out = fixture.run(render(mirror_room()));
  ASSERT_EQ(out.object_count, 1);
  for (int b = kMirrorFirstBeam - 12; b < kMirrorFirstBeam; ++b) {
    const bool inside = b >= kMirrorFirstBeam - 9;  // 10th beam sits on the boundary: skip it
    if (b == kMirrorFirstBeam - 10) continue;
    EXPECT_EQ(label(out, b, 0), inside ? EchoLabel::kAffected : EchoLabel::kValid) << "beam " << b;
  }
  for (int b = kMirrorLastBeam + 1; b <= kMirrorLastBeam + 12; ++b) {
    const bool inside = b <= kMirrorLastBeam + 9;
    if (b == kMirrorLastBeam + 10) continue;
    EXPECT_EQ(label(out, b, 0), inside ? EchoLabel::kAffected : EchoLabel::kValid) << "beam " << b;
  }
}

TEST(Prefilter2D, OneEchoBehindTheMirrorLineInsideTheSectorIsAffected) {
  // Algorithm 9 lines 14-19: the re-mask catches reflections the echo comparison missed.
  LaserScan scan = render(mirror_room());
  scan.echo_count[540] = 1;
  scan.echoes[540][0] = scan.echoes[540][1];  // only the mirrored echo came back
  scan.echo_count[541] = 1;
  scan.echoes[541][0].range_m = 1.5f;    // something in front of the mirror
  scan.echoes[542][0].range_m += 0.03f;  // mirror surface seen 3 cm off: still surface
  scan.echo_count[542] = 1;
  Fixture fixture(no_margin());
  const MaskedScan& out = fixture.run(scan);
  ASSERT_EQ(out.object_count, 1);
  EXPECT_EQ(label(out, 540, 0), EchoLabel::kAffected);
  EXPECT_EQ(label(out, 541, 0), EchoLabel::kInvalid);  // 1.5 m with no neighbour: sparse
  EXPECT_EQ(label(out, 542, 0), EchoLabel::kSurface);
}

TEST(Prefilter2D, InFrontOfTheMirrorIsValid) {
  World world = mirror_room();
  world.wall({1.0f, -0.05f}, {1.0f, 0.05f});  // a post in front: its shadow on the mirror is
                                              // 0.2 m, below object_max_gap_m
  Fixture fixture(no_margin());
  const MaskedScan& out = fixture.run(render(world));
  ASSERT_EQ(out.object_count, 1);
  EXPECT_GT(out.objects[0].line.signed_distance(on_beam(540, 1.0f)), 0.9f);  // post's beams
  EXPECT_EQ(out.echo_count[540], 1);                                         // are in the sector
  EXPECT_EQ(label(out, 540, 0), EchoLabel::kValid);
}

TEST(Prefilter2D, AnOccluderWiderThanTheGapSplitsTheMirror) {
  World world = mirror_room();
  world.wall({1.0f, -0.1f}, {1.0f, 0.1f});  // shadow 0.4 m > object_max_gap_m
  Fixture fixture(no_margin());
  const MaskedScan& out = fixture.run(render(world));
  EXPECT_EQ(out.object_count, 2);
  EXPECT_EQ(label(out, 540, 0), EchoLabel::kValid);
}

TEST(Prefilter2D, TwoSeparateMirrorsGiveTwoObjects) {
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  world.mirror({2.0f, -1.0f}, {2.0f, -0.4f});  // ahead-right
  world.mirror({-1.0f, 3.0f}, {1.0f, 3.0f});   // left
  world.mirror({-2.0f, 2.3f}, {-2.0f, 3.5f});  // behind-left (second quadrant)
  Fixture fixture(no_margin());
  const MaskedScan& out = fixture.run(render(world));
  ASSERT_EQ(out.object_count, 3);
  int found = 0;
  for (const LineSegment& object : out.object_view()) {
    const Eigen::Vector2f mid = 0.5f * (object.first + object.last);
    found += (mid - Eigen::Vector2f(2.0f, -0.7f)).norm() < 0.02f;
    found += (mid - Eigen::Vector2f(0.0f, 3.0f)).norm() < 0.02f;
    found += (mid - Eigen::Vector2f(-2.0f, 2.9f)).norm() < 0.02f;
    EXPECT_GT(object.line.signed_distance(Eigen::Vector2f::Zero()), 0.0f);
  }
  EXPECT_EQ(found, 3);
}

TEST(Prefilter2D, CollinearMirrorsWithAGapAreTwoObjects) {
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  world.mirror({2.0f, -1.2f}, {2.0f, -0.5f});
  world.mirror({2.0f, 0.5f}, {2.0f, 1.2f});
  Fixture fixture(no_margin());
  const MaskedScan& out = fixture.run(render(world));
  ASSERT_EQ(out.object_count, 2);
  EXPECT_NEAR(out.objects[0].length_m(), 0.7f, 0.02f);
  EXPECT_NEAR(out.objects[1].length_m(), 0.7f, 0.02f);
  EXPECT_EQ(label(out, 540, 0), EchoLabel::kValid);  // the wall seen through the gap
}

TEST(Prefilter2D, JumpingEdgePointsAreRemoved) {
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  world.wall({2.0f, -0.3f}, {2.0f, 0.3f});  // a box face 4 m in front of the back wall
  LaserScan scan = render(world);
  int last_on_box = 540;
  while (scan.echoes[static_cast<std::size_t>(last_on_box + 1)][0].range_m < 3.0f) ++last_on_box;
  const int mixed = last_on_box + 1;  // grazes the edge: a range between box and wall
  scan.echoes[static_cast<std::size_t>(mixed)][0].range_m = 4.0f;
  scan.echoes[300][0].range_m = 1.0f;  // an isolated speck
  Fixture fixture;
  const MaskedScan& out = fixture.run(scan);
  EXPECT_EQ(label(out, mixed, 0), EchoLabel::kInvalid);
  EXPECT_EQ(label(out, 300, 0), EchoLabel::kInvalid);
  EXPECT_EQ(label(out, last_on_box, 0), EchoLabel::kValid);  // the real edges stay
  EXPECT_EQ(label(out, mixed + 1, 0), EchoLabel::kValid);
  EXPECT_EQ(out.point_count, kMaxBeams - 2);
  EXPECT_EQ(out.held_back_count, 0);
}

TEST(Prefilter2D, MixedPixelsNearOneSurfaceAreRemovedGrazingWallsAndCornersStay) {
  // A box face 2 m out (x = 2, |y| <= 0.3) 4 m in front of the back wall x = 6. The beam past
  // the box's edge returns a mix 8 cm behind the box: within the sparse-point step's reach of the
  // box (eps_jump ~ 8.6 cm at 2.1 m), but on neither surface.
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  world.wall({2.0f, -0.3f}, {2.0f, 0.3f});
  LaserScan scan = render(world);
  int last_on_box = 540;
  while (scan.echoes[static_cast<std::size_t>(last_on_box + 1)][0].range_m < 3.0f) ++last_on_box;
  const int mixed = last_on_box + 1;
  const float box_range = scan.echoes[static_cast<std::size_t>(last_on_box)][0].range_m;
  scan.echoes[static_cast<std::size_t>(mixed)][0].range_m = box_range + 0.08f;

  PrefilterOptions thesis_only;
  thesis_only.mixed_pixel_m = 0.0f;
  Fixture without(thesis_only);
  EXPECT_EQ(label(without.run(scan), mixed, 0), EchoLabel::kValid);  // the sparse step keeps it

  Fixture fixture;
  const MaskedScan& out = fixture.run(scan);
  EXPECT_EQ(label(out, mixed, 0), EchoLabel::kInvalid);
  EXPECT_EQ(label(out, last_on_box, 0), EchoLabel::kValid);  // the box's edge stays
  EXPECT_EQ(label(out, mixed + 1, 0), EchoLabel::kValid);    // and the wall beside it
  // Every echo of the room's walls stays: its side walls are seen at up to 89 degrees'
  // incidence (steps of many cm between beams, but on a straight line), and its corners lie
  // on both walls.
  EXPECT_EQ(out.point_count, kMaxBeams - 1);
}

TEST(Prefilter2D, UnfilteredBaselineKeepsEchoOneOnly) {
  const LaserScan scan = render(mirror_room());
  auto out = std::make_unique<MaskedScan>();
  mask_unfiltered(scan, 0.3f, 60.0f, *out);
  EXPECT_EQ(out->object_count, 0);
  EXPECT_EQ(out->held_back_count, 0);
  EXPECT_EQ(out->point_count, kMaxBeams);
  for (int b = 0; b < kMaxBeams; ++b) {
    ASSERT_EQ(out->echo_count[static_cast<std::size_t>(b)], 1);
    EXPECT_EQ(label(*out, b, 0), EchoLabel::kValid);
    EXPECT_FLOAT_EQ(out->echoes[static_cast<std::size_t>(b)][0].range_m,
                    scan.echoes[static_cast<std::size_t>(b)][0].range_m);
  }
}

TEST(Prefilter2D, DeterministicPerScanWhateverCameBefore) {
  LaserScan scan = render(mirror_room(), 77);
  World other;
  other.room(-3.0f, 3.0f, -2.0f, 2.0f);
  other.mirror({1.0f, -1.0f}, {1.0f, 1.0f});
  Fixture fresh, used;
  for (std::uint64_t s = 0; s < 5; ++s) used.run(render(other, s));
  const MaskedScan& a = fresh.run(scan);
  const MaskedScan& b = used.run(scan);
  ASSERT_EQ(a.object_count, b.object_count);
  for (int o = 0; o < a.object_count; ++o) {
    const auto i = static_cast<std::size_t>(o);
    EXPECT_EQ(a.objects[i].first, b.objects[i].first);
    EXPECT_EQ(a.objects[i].last, b.objects[i].last);
  }
  for (int b2 = 0; b2 < kMaxBeams; ++b2) {
    for (int e = 0; e < a.echo_count[static_cast<std::size_t>(b2)]; ++e) {
      EXPECT_EQ(label(a, b2, e), label(b, b2, e));
    }
  }
}

TEST(Prefilter2D, NoAllocationPerScanOnceWarm) {
  Fixture fixture;
  const LaserScan mirror = render(mirror_room(), 1);
  World world;
  world.room(-5.0f, 6.0f, -4.0f, 4.0f);
  const LaserScan plain = render(world, 2);
  fixture.run(mirror);
  const void* points = fixture.out->points.data();
  const std::size_t before = bench::g_allocations.load();
  for (int i = 0; i < 20; ++i) {
    fixture.run(i % 2 ? mirror : plain);
    mask_unfiltered(plain, 0.3f, 60.0f, *fixture.out);
  }
  EXPECT_EQ(bench::g_allocations.load(), before);
  EXPECT_EQ(fixture.out->points.data(), points);
}

}  // namespace
}  // namespace refmap::pipeline
