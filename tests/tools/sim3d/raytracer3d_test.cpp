// The 3D tracer against geometry worked out by hand: known ranges from known rig angles, the
// rig's extrinsics, a mirror bounce, glass, the rig seeing itself in a mirror, determinism.
#include "tools/sim/world3d/raytracer3d.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "tests/tools/sim3d/sim3d_test_util.hpp"
#include "tools/sim/world3d/renderer3d.hpp"

namespace refmap::sim3d {
namespace {

using testing::add_polygon;
using testing::rect_x;
using testing::rect_y;
using testing::rect_z;
using testing::tiny_scene3d;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr int kForward = 540;  // AFRT: along the scanner's +x
constexpr int kLeft = 900;     // +90 degrees: the scanner's +y
constexpr int kRight = 180;    // -90 degrees

// A closed 20 x 20 m room, floor z = 0, ceiling z = 3, with a paper wall at x = 4.
Scene3d room_with_wall(double height = 1.0) {
  Scene3d s = tiny_scene3d(height);
  add_polygon(s, "floor", "paper", rect_z(0.0, -10, 10, -10, 10));
  add_polygon(s, "ceiling", "paper", rect_z(3.0, -10, 10, -10, 10));
  add_polygon(s, "wall", "paper", rect_x(4.0, -10, 10, 0, 3));
  add_polygon(s, "west", "paper", rect_x(-10.0, -10, 10, 0, 3));
  add_polygon(s, "north", "paper", rect_y(10.0, -10, 10, 0, 3));
  add_polygon(s, "south", "paper", rect_y(-10.0, -10, 10, 0, 3));
  return s;
}

TEST(Raytracer3d, FixedRigAngleGivesTheRangesOfTheVerticalScanPlane) {
  const Simulator3d sim(room_with_wall(1.0));
  const ConstantRateRig vertical(0.0, 90.0 * kDeg);  // scan plane vertical, left side up
  const RenderedBeam3 up = sim.render_beam(0.0, vertical, kLeft);
  ASSERT_EQ(up.echo_count, 1);
  EXPECT_EQ(up.echoes[0].range_mm, 2000u);  // ceiling 3 m, axis 1 m
  EXPECT_NEAR(up.echoes[0].true_point.z, 3.0, 1e-9);
  EXPECT_NEAR(up.echoes[0].true_point.x, 0.0, 1e-9);
  const RenderedBeam3 down = sim.render_beam(0.0, vertical, kRight);
  ASSERT_EQ(down.echo_count, 1);
  EXPECT_EQ(down.echoes[0].range_mm, 1000u);  // floor
  const RenderedBeam3 ahead = sim.render_beam(0.0, vertical, kForward);
  ASSERT_EQ(ahead.echo_count, 1);
  EXPECT_EQ(ahead.echoes[0].range_mm, 4000u);  // the axis beam does not move with the rig
  EXPECT_EQ(sim.scene().objects[ahead.echoes[0].object].id, "wall");
  // Rig angle 0: the 2D scanner, the left beam ends on the north wall 10 m away.
  const RenderedBeam3 flat = sim.render_beam(0.0, ConstantRateRig(0.0, 0.0), kLeft);
  ASSERT_EQ(flat.echo_count, 1);
  EXPECT_EQ(flat.echoes[0].range_mm, 10000u);
}

TEST(Raytracer3d, SpinningRigUsesTheAngleAtEachBeamsOwnTime) {
  const Simulator3d sim(room_with_wall(1.0));
  const ConstantRateRig rig(10.0, 0.0);  // 10 rpm = 60 deg/s
  const double scan_start = 0.5;
  RenderedScan3 scan;
  sim.render_scan(scan_start, rig, scan);
  for (int step : {kLeft, 1000, 1080}) {
    // Beam time: 25 ms per 1440 steps; angle 60 deg/s; the beam (0, cos th, sin th) rotated about
    // x by phi rises at sin(th) sin(phi) and meets the ceiling 2 m above the axis.
    const double t = scan_start + step * 0.025 / 1440.0;
    const double phi = 60.0 * kDeg * t;
    const double theta = (step - 540) * 0.25 * kDeg;
    const double rise = std::sin(theta) * std::sin(phi);
    const double expected_m = 2.0 / rise;
    const Echo3& e = scan.at_step(step).echoes[0];
    EXPECT_EQ(e.range_mm, static_cast<std::uint32_t>(std::llround(expected_m * 1000.0))) << step;
    EXPECT_NEAR(e.true_point.z, 3.0, 1e-9);
    EXPECT_NEAR(e.true_point.y, expected_m * std::sin(theta) * std::cos(phi), 1e-9);
  }
  EXPECT_NEAR(scan.start_rig_angle, 60.0 * kDeg * scan_start, 1e-12);
  EXPECT_NEAR(scan.end_rig_angle, 60.0 * kDeg * (scan_start + 1080 * 0.025 / 1440.0), 1e-12);
}

TEST(Raytracer3d, ExtrinsicsOffsetAndTiltTheBeam) {
  Scene3d s = room_with_wall(1.0);
  s.rig.optical_offset = {0.1, 0.0, 0.05};
  s.rig.tilt = 5.0 * kDeg;
  const Simulator3d sim(s);
  // Rig angle 0: optical centre (0.1, 0, 1.05), forward beam pitched up 5 degrees.
  const RenderedBeam3 flat = sim.render_beam(0.0, ConstantRateRig(0.0, 0.0), kForward);
  ASSERT_EQ(flat.echo_count, 1);
  EXPECT_EQ(flat.echoes[0].range_mm, std::llround(3.9 / std::cos(5 * kDeg) * 1000.0));
  EXPECT_NEAR(flat.echoes[0].true_point.z, 1.05 + 3.9 * std::tan(5 * kDeg), 1e-9);
  // Rig angle +90 (turns +y to +z, +z to -y): centre (0.1, -0.05, 1.0), the pitch now to -y.
  const RenderedBeam3 turned = sim.render_beam(0.0, ConstantRateRig(0.0, 90 * kDeg), kForward);
  ASSERT_EQ(turned.echo_count, 1);
  EXPECT_EQ(turned.echoes[0].range_mm, std::llround(3.9 / std::cos(5 * kDeg) * 1000.0));
  EXPECT_NEAR(turned.echoes[0].true_point.y, -0.05 - 3.9 * std::tan(5 * kDeg), 1e-9);
  EXPECT_NEAR(turned.echoes[0].true_point.z, 1.0, 1e-9);
}

TEST(Raytracer3d, RobotPoseMovesAndTurnsTheRig) {
  // Robot at (1, 2) facing +y (yaw 90): the forward beam runs along world +y to the north wall.
  Scene3d s = room_with_wall(1.0);
  s.trajectory = Trajectory(std::vector<sim::TimedPose>{{0.0, {1.0, 2.0, 90 * kDeg}}});
  const Simulator3d sim(s);
  const RenderedBeam3 b = sim.render_beam(0.0, ConstantRateRig(0.0, 0.0), kForward);
  ASSERT_EQ(b.echo_count, 1);
  EXPECT_EQ(b.echoes[0].range_mm, 8000u);
  EXPECT_NEAR(b.echoes[0].true_point.x, 1.0, 1e-9);
  // The scanner's right (-90) now looks along world +x: the wall at x = 4, 3 m away.
  const RenderedBeam3 r = sim.render_beam(0.0, ConstantRateRig(0.0, 0.0), kRight);
  ASSERT_EQ(r.echo_count, 1);
  EXPECT_EQ(r.echoes[0].range_mm, 3000u);
}

TEST(Raytracer3d, MirrorBounceLandsWhereGeometrySays) {
  // Mirror in x = 2 (y 0.5..2), paper wall y = 3. The 30-degree beam (step 660) meets the mirror
  // at y = 2 tan 30, reflects to (-cos 30, sin 30, 0) and ends on the wall at
  // x = 2 - (3 - 2 tan 30) / tan 30 = -1.1962: total path 2 / cos 30 + (3 - 2 tan 30) / sin 30 = 6.
  Scene3d s = tiny_scene3d(1.0);
  add_polygon(s, "mirror", "mirror", rect_x(2.0, 0.5, 2.0, 0.5, 1.5));
  add_polygon(s, "wall", "paper", rect_y(3.0, -5, 5, 0, 3));
  const Simulator3d sim(s);
  const RenderedBeam3 b = sim.render_beam(0.0, ConstantRateRig(0.0, 0.0), 660);
  ASSERT_EQ(b.echo_count, 1);  // 30 degrees is outside the mirror's 8-degree echo window
  const Echo3& e = b.echoes[0];
  EXPECT_EQ(e.label, EchoLabel::mirrored_phantom);
  EXPECT_EQ(e.range_mm, 6000u);
  EXPECT_EQ(sim.scene().objects[e.object].id, "wall");
  const double tan30 = std::tan(30 * kDeg);
  EXPECT_NEAR(e.true_point.x, 2.0 - (3.0 - 2.0 * tan30) / tan30, 1e-9);
  EXPECT_NEAR(e.true_point.y, 3.0, 1e-9);
  EXPECT_NEAR(e.true_point.z, 1.0, 1e-9);
  // The phantom (measured point along the original beam) is the true point mirrored in x = 2.
  const Vec3 phantom{6.0 * std::cos(30 * kDeg), 6.0 * std::sin(30 * kDeg), 1.0};
  const Vec3 mirrored = mirror_point(e.true_point, {2, 0, 0}, {1, 0, 0});
  EXPECT_NEAR(mirrored.x, phantom.x, 1e-9);
  EXPECT_NEAR(mirrored.y, phantom.y, 1e-9);
}

TEST(Raytracer3d, PhantomsOfATiltedMirrorAreMirrorImagesOfTheirTruePoints) {
  // A mirror tilted out of every axis plane in a closed room, scanned over half a turn.
  Scene3d s = room_with_wall(1.0);
  const Vec3 c{2.5, 0.4, 1.1};
  const Vec3 n = normalized({-1.0, 0.25, 0.35});
  const Vec3 a = normalized(cross(n, {0, 0, 1}));
  const Vec3 b = cross(n, a);
  add_polygon(
      s, "mirror", "mirror",
      {c - 0.4 * a - 0.3 * b, c + 0.4 * a - 0.3 * b, c + 0.4 * a + 0.3 * b, c - 0.4 * a + 0.3 * b});
  s.scanner.self_radius_m = 0.0;  // only reflections off the room
  const Simulator3d sim(s);
  const ConstantRateRig rig(10.0, 0.0);
  RenderedScan3 scan;
  int phantoms = 0;
  for (int k = 0; k < 120; k += 3) {
    const double t0 = k * 0.025;
    sim.render_scan(t0, rig, scan);
    for (int step = scan.first_step; step <= scan.last_step; ++step) {
      const RenderedBeam3& beam = scan.at_step(step);
      for (int i = 0; i < beam.echo_count; ++i) {
        const Echo3& e = beam.echoes[static_cast<std::size_t>(i)];
        if (e.label != EchoLabel::mirrored_phantom) continue;
        ++phantoms;
        const double t = t0 + step * 0.025 / 1440.0;
        const Ray3 ray = sim.beam_ray(t, rig.angle_at(t), step);
        const Vec3 measured = ray.origin + (e.range_mm / 1000.0) * ray.direction;
        const Vec3 image = mirror_point(e.true_point, c, n);
        ASSERT_LT(norm(measured - image), 1e-3) << "scan " << k << " step " << step;
      }
    }
  }
  EXPECT_GT(phantoms, 100);
}

TEST(Raytracer3d, MirrorFacedSquarelyEchoesAndShowsTheRigItself) {
  Scene3d s = tiny_scene3d(1.0);
  add_polygon(s, "mirror", "mirror", rect_x(2.0, -0.5, 0.5, 0.5, 1.5));
  const Simulator3d sim(s);
  const RenderedBeam3 b = sim.render_beam(0.0, ConstantRateRig(0.0, 30 * kDeg), kForward);
  ASSERT_EQ(b.echo_count, 2);
  EXPECT_EQ(b.echoes[0].label, EchoLabel::mirror_surface);
  EXPECT_EQ(b.echoes[0].range_mm, 2000u);
  // Back at the rig: a sphere of self_radius 0.15 m around the optical centre, 4 - 0.15 m away.
  EXPECT_EQ(b.echoes[1].label, EchoLabel::mirrored_phantom);
  EXPECT_EQ(b.echoes[1].object, kSelfObject);
  EXPECT_EQ(b.echoes[1].range_mm, 3850u);
  // Intensity of the mirror's echo, eq. 7.4/7.5: 4000 * 2.3 * cos^150(0) / 2^2.
  EXPECT_EQ(b.echoes[0].intensity, 2300u);
}

TEST(Raytracer3d, GlassGivesASurfaceEchoAndTheWallBehind) {
  Scene3d s = tiny_scene3d(1.0);
  add_polygon(s, "pane", "glass", rect_x(2.0, -1, 1, 0, 2));
  add_polygon(s, "wall", "paper", rect_x(5.0, -10, 10, 0, 3));
  const Simulator3d sim(s);
  for (double phi : {0.0, 45 * kDeg, 90 * kDeg}) {
    const RenderedBeam3 b = sim.render_beam(0.0, ConstantRateRig(0.0, phi), kForward);
    ASSERT_EQ(b.echo_count, 2);
    EXPECT_EQ(b.echoes[0].label, EchoLabel::glass_surface);
    EXPECT_EQ(b.echoes[0].range_mm, 2000u);
    EXPECT_EQ(b.echoes[0].intensity, 30u);  // 4000 * 0.03 / 2^2
    EXPECT_EQ(b.echoes[1].label, EchoLabel::through_glass);
    EXPECT_EQ(b.echoes[1].range_mm, 5000u);
    EXPECT_EQ(b.echoes[1].intensity, 135u);  // 4000 * 0.92^2 / 5^2 = 135.4
    EXPECT_EQ(sim.scene().objects[b.echoes[1].object].id, "wall");
  }
  // 15 degrees off the normal, outside glass's 3-degree window: only the wall behind.
  const RenderedBeam3 oblique = sim.render_beam(0.0, ConstantRateRig(0.0, 0.0), 600);
  ASSERT_EQ(oblique.echo_count, 1);
  EXPECT_EQ(oblique.echoes[0].label, EchoLabel::through_glass);
  EXPECT_EQ(oblique.echoes[0].range_mm, std::llround(5.0 / std::cos(15 * kDeg) * 1000.0));
}

TEST(Raytracer3d, NothingInRangeReportsNoObject) {
  const Simulator3d sim(tiny_scene3d(1.0));
  const RenderedBeam3 b = sim.render_beam(0.0, ConstantRateRig(10.0, 0.0), kForward);
  EXPECT_EQ(b.echo_count, 0);
  EXPECT_EQ(b.error, kErrorNoObject);
}

using testing::bundled;

std::vector<scip::StepEchoes> steps_of(const RenderedScan3& scan) {
  std::vector<scip::StepEchoes> steps(scan.beams.size());
  to_scip_steps(scan, steps);
  return steps;
}

TEST(Raytracer3d, SameSeedSameScansAndSubRangesRenderTheSameBeams) {
  const Simulator3d a(bundled("room-mirror-3d.yaml"));
  const Simulator3d b(bundled("room-mirror-3d.yaml"));
  ASSERT_TRUE(a.scene().noise);
  const ConstantRateRig rig(a.scene().rig);
  RenderedScan3 sa, sb, part;
  for (double t : {0.0, 0.725, 1.5, 5.0}) {
    a.render_scan(t, rig, sa);
    b.render_scan(t, rig, sb);
    EXPECT_EQ(steps_of(sa), steps_of(sb)) << t;
    b.render_scan(t, rig, ScanOptions{300, 700}, part);
    for (int s = 300; s <= 700; ++s) {
      ASSERT_EQ(part.at_step(s).echo_count, sa.at_step(s).echo_count);
      for (int k = 0; k < part.at_step(s).echo_count; ++k) {
        EXPECT_EQ(part.at_step(s).echoes[k].range_mm, sa.at_step(s).echoes[k].range_mm);
        EXPECT_EQ(part.at_step(s).echoes[k].intensity, sa.at_step(s).echoes[k].intensity);
      }
    }
  }
  Scene3d reseeded = bundled("room-mirror-3d.yaml");
  reseeded.seed += 1;
  const Simulator3d c(reseeded);
  RenderedScan3 sc;
  a.render_scan(1.5, rig, sa);
  c.render_scan(1.5, rig, sc);
  EXPECT_NE(steps_of(sa), steps_of(sc));
}

TEST(Raytracer3d, BadStepRangesThrow) {
  const Simulator3d sim(tiny_scene3d());
  const ConstantRateRig rig(10.0, 0.0);
  RenderedScan3 scan;
  EXPECT_THROW(sim.render_scan(0.0, rig, ScanOptions{500, 1081}, scan), std::out_of_range);
  EXPECT_THROW(sim.render_scan(0.0, rig, ScanOptions{600, 500}, scan), std::out_of_range);
  EXPECT_THROW(sim.render_beam(0.0, rig, 1081), std::out_of_range);
}

}  // namespace
}  // namespace refmap::sim3d
