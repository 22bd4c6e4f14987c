#include "tools/sim/raytracer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim_test_util.hpp"
#include "tools/sim/rng.hpp"

namespace refmap::sim {
namespace {

using testing::add_object;
using testing::tiny_scene;

constexpr int kFront = 540;  // step along scanner +x

TEST(Raytracer, DiffuseWallGivesItsRangeAndPaperIntensity) {
  Scene s = tiny_scene();
  add_object(s, "wall", "paper", {{2.0, -5.0}, {2.0, 5.0}});
  const Simulator sim(s);
  const RenderedBeam b = sim.render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 1);
  EXPECT_EQ(b.echoes[0].range_mm, 2000U);
  EXPECT_EQ(b.echoes[0].label, EchoLabel::real_surface);
  EXPECT_EQ(b.echoes[0].object, 0U);
  // Thesis eq. 7.5: reference 4000 at 1 m -> 1000 at 2 m.
  EXPECT_EQ(b.echoes[0].intensity, 1000U);
  EXPECT_NEAR(b.echoes[0].true_point.x, 2.0, 1e-9);
}

TEST(Raytracer, IntensityFallsAsInverseSquareOfRange) {
  double previous = 0.0;
  for (double d : {1.0, 2.0, 4.0}) {
    Scene s = tiny_scene();
    add_object(s, "wall", "paper", {{d, -50.0}, {d, 50.0}});
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    ASSERT_EQ(b.echo_count, 1);
    const double i = b.echoes[0].intensity;
    EXPECT_NEAR(i, 4000.0 / (d * d), 0.5);
    if (previous > 0.0) {
      EXPECT_NEAR(previous / i, 4.0, 0.01);
    }
    previous = i;
  }
}

TEST(Raytracer, AngleDependencyFollowsCosPowerN) {
  Scene s = tiny_scene();
  // Wall tilted 60 degrees against the beam: cos^0.5(60 deg) of paper.
  const double a = std::numbers::pi / 3.0;
  add_object(s, "wall", "paper",
             {{2.0 - std::sin(a), -std::cos(a)}, {2.0 + std::sin(a), std::cos(a)}});
  const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 1);
  EXPECT_NEAR(b.echoes[0].intensity, 1000.0 * std::sqrt(0.5), 1.0);
}

// Mirror at 45 degrees through (2, 0) folds the +x beam to +y; a wall at y = 3 is hit at (2, 3).
Scene folded_scene() {
  Scene s = tiny_scene();
  add_object(s, "mirror", "mirror", {{1.7, -0.3}, {2.3, 0.3}});
  add_object(s, "wall", "paper", {{-5.0, 3.0}, {5.0, 3.0}});
  return s;
}

TEST(Raytracer, MirrorReportsTheTotalFoldedPath) {
  const RenderedBeam b = Simulator(folded_scene()).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 1);  // 45 degrees is outside the mirror's echo window
  EXPECT_EQ(b.echoes[0].range_mm, 5000U);
  EXPECT_EQ(b.echoes[0].label, EchoLabel::mirrored_phantom);
  EXPECT_EQ(b.echoes[0].object, 1U);
  EXPECT_NEAR(b.echoes[0].true_point.x, 2.0, 1e-9);
  EXPECT_NEAR(b.echoes[0].true_point.y, 3.0, 1e-9);
  // Paper behind a mirror of reflectance 0.9 (round trip 0.81) at 5 m.
  EXPECT_NEAR(b.echoes[0].intensity, 4000.0 * 0.81 / 25.0, 0.5);
}

TEST(Raytracer, PhantomLiesAtTheMirrorImageOfTheTruePoint) {
  const Scene s = folded_scene();
  const Simulator sim(s);
  const Segment& mirror = sim.grid().segments()[0];
  RenderedScan scan;
  sim.render_scan(0.0, scan);
  int phantoms = 0;
  for (int step = scan.first_step; step <= scan.last_step; ++step) {
    const RenderedBeam& b = scan.at_step(step);
    for (int k = 0; k < b.echo_count; ++k) {
      const Echo& e = b.echoes[static_cast<std::size_t>(k)];
      if (e.label != EchoLabel::mirrored_phantom) continue;
      ++phantoms;
      const double angle = s.scanner.step_angle(step);
      const Vec2 apparent = (e.range_mm / 1000.0) * Vec2{std::cos(angle), std::sin(angle)};
      const Vec2 image = mirror_point(e.true_point, mirror.a, mirror.normal);
      EXPECT_NEAR(image.x, apparent.x, 1e-3) << "step " << step;
      EXPECT_NEAR(image.y, apparent.y, 1e-3) << "step " << step;
    }
  }
  EXPECT_GT(phantoms, 10);
}

TEST(Raytracer, MirrorSurfaceEchoesOnlyInsideItsWindow) {
  // Mirror facing the scanner at 2 m; the reflected beam returns past the scanner to a wall at
  // x = -3, so the phantom is at 2 + 5 = 7 m.
  for (double tilt_deg : {0.0, 5.0, 20.0}) {
    Scene s = tiny_scene();
    const double t = deg_to_rad(tilt_deg);
    add_object(s, "mirror", "mirror",
               {{2.0 + 0.26 * std::sin(t), -0.26 * std::cos(t)},
                {2.0 - 0.26 * std::sin(t), 0.26 * std::cos(t)}});
    add_object(s, "back", "paper", {{-3.0, -50.0}, {-3.0, 50.0}});
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    if (tilt_deg < 8.0) {
      ASSERT_EQ(b.echo_count, 2) << tilt_deg;
      EXPECT_EQ(b.echoes[0].label, EchoLabel::mirror_surface);
      EXPECT_EQ(b.echoes[0].range_mm, 2000U);
      EXPECT_EQ(b.echoes[1].label, EchoLabel::mirrored_phantom);
    } else {
      ASSERT_EQ(b.echo_count, 1) << tilt_deg;
      EXPECT_EQ(b.echoes[0].label, EchoLabel::mirrored_phantom);
    }
  }
}

TEST(Raytracer, AMirrorFacedSquarelyShowsTheRobotItself) {
  Scene s = tiny_scene();
  add_object(s, "mirror", "mirror", {{2.0, -0.26}, {2.0, 0.26}});
  add_object(s, "back", "paper", {{-3.0, -50.0}, {-3.0, 50.0}});
  RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 2);
  EXPECT_EQ(b.echoes[1].range_mm, 3850U);  // 2 m out, 2 m back, minus the 0.15 m body radius
  EXPECT_EQ(b.echoes[1].object, kSelfObject);
  EXPECT_EQ(b.echoes[1].label, EchoLabel::mirrored_phantom);
  s.scanner.self_radius_m = 0.0;
  b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 2);
  EXPECT_EQ(b.echoes[1].range_mm, 7000U);
  EXPECT_EQ(b.echoes[1].object, 1U);
}

TEST(Raytracer, MirrorAndMetalPeakAboutTwoAndAHalfTimesPaper) {
  for (const char* material : {"mirror", "metal"}) {
    Scene s = tiny_scene();
    add_object(s, "sample", material, {{1.0, -0.26}, {1.0, 0.26}});
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    ASSERT_GE(b.echo_count, 1);
    const double ratio = b.echoes[0].intensity / 4000.0;
    EXPECT_GT(ratio, 2.0) << material;
    EXPECT_LT(ratio, 3.0) << material;
  }
}

TEST(Raytracer, GlassGivesTwoEchoesInsideItsWindowAndOneOutside) {
  Scene s = tiny_scene();
  add_object(s, "pane", "glass", {{1.0, -3.0}, {1.0, 3.0}});
  add_object(s, "wall", "paper", {{2.5, -50.0}, {2.5, 50.0}});
  const Simulator sim(s);

  const RenderedBeam normal = sim.render_beam(0.0, kFront);
  ASSERT_EQ(normal.echo_count, 2);
  EXPECT_EQ(normal.echoes[0].label, EchoLabel::glass_surface);
  EXPECT_EQ(normal.echoes[0].range_mm, 1000U);
  EXPECT_EQ(normal.echoes[1].label, EchoLabel::through_glass);
  EXPECT_EQ(normal.echoes[1].range_mm, 2500U);
  // Behind glass the diffuse echo is brighter than the glass echo (physics.md).
  EXPECT_GT(normal.echoes[1].intensity, normal.echoes[0].intensity);

  const int ten_degrees = kFront + 40;  // 0.25 degrees a step
  const RenderedBeam oblique = sim.render_beam(0.0, ten_degrees);
  ASSERT_EQ(oblique.echo_count, 1);
  EXPECT_EQ(oblique.echoes[0].label, EchoLabel::through_glass);
  EXPECT_NEAR(oblique.echoes[0].range_mm, 2500.0 / std::cos(deg_to_rad(10.0)), 1.0);
}

TEST(Raytracer, GlassWindowIsNarrowerThanMirrorWindow) {
  const Material g = default_material(MaterialKind::glass);
  const Material m = default_material(MaterialKind::mirror);
  EXPECT_LT(g.echo_window_deg, m.echo_window_deg);
  EXPECT_LT(g.peak, default_material(MaterialKind::diffuse).peak);
}

TEST(Raytracer, EchoesCloserThanTheSeparationMerge) {
  Scene s = tiny_scene();
  add_object(s, "pane", "glass", {{2.0, -3.0}, {2.0, 3.0}});
  add_object(s, "wall", "paper", {{2.05, -3.0}, {2.05, 3.0}});
  const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 1);
  EXPECT_GT(b.echoes[0].range_mm, 2000U);
  EXPECT_LT(b.echoes[0].range_mm, 2050U);
  EXPECT_EQ(b.echoes[0].label, EchoLabel::through_glass);  // the stronger return names it
}

TEST(Raytracer, AtMostThreeEchoesSortedByRange) {
  Scene s = tiny_scene();
  for (int i = 0; i < 5; ++i) {
    const double x = 1.0 + 0.5 * i;
    add_object(s, "pane" + std::to_string(i), "glass", {{x, -3.0}, {x, 3.0}});
  }
  add_object(s, "wall", "paper", {{6.0, -50.0}, {6.0, 50.0}});
  const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 3);
  EXPECT_EQ(b.echoes[0].range_mm, 1000U);
  EXPECT_EQ(b.echoes[1].range_mm, 1500U);
  EXPECT_EQ(b.echoes[2].range_mm, 2000U);
}

TEST(Raytracer, RangeLimitsGiveScipErrorCodes) {
  {
    Scene s = tiny_scene();
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    EXPECT_EQ(b.echo_count, 0);
    EXPECT_EQ(b.error, kErrorNoObject);
  }
  {
    Scene s = tiny_scene();
    add_object(s, "near", "paper", {{0.05, -1.0}, {0.05, 1.0}});
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    EXPECT_EQ(b.echo_count, 0);
    EXPECT_EQ(b.error, kErrorTooNear);
  }
  {
    Scene s = tiny_scene();
    add_object(s, "far", "paper", {{70.0, -10.0}, {70.0, 10.0}});
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    EXPECT_EQ(b.echo_count, 0);
    EXPECT_EQ(b.error, kErrorNoObject);
  }
  {  // glass 5 cm in front: its echo is too near, the wall behind still counts
    Scene s = tiny_scene();
    add_object(s, "pane", "glass", {{0.05, -1.0}, {0.05, 1.0}});
    add_object(s, "wall", "paper", {{3.0, -10.0}, {3.0, 10.0}});
    const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
    ASSERT_EQ(b.echo_count, 1);
    EXPECT_EQ(b.echoes[0].range_mm, 3000U);
  }
}

TEST(Raytracer, IntensityClampsTo18Bits) {
  Scene s = tiny_scene();
  add_object(s, "sample", "metal", {{0.11, -0.2}, {0.11, 0.2}});
  const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_GE(b.echo_count, 1);
  EXPECT_EQ(b.echoes[0].intensity, kMaxIntensity);
}

TEST(Raytracer, ObjectsOutsideTheScanPlaneAreInvisible) {
  Scene s = tiny_scene();
  add_object(s, "low", "paper", {{1.0, -1.0}, {1.0, 1.0}});
  s.objects.back().zmin = 0.0;
  s.objects.back().zmax = 0.1;  // below the 0.30 m scan plane
  add_object(s, "wall", "paper", {{2.0, -5.0}, {2.0, 5.0}});
  const RenderedBeam b = Simulator(s).render_beam(0.0, kFront);
  ASSERT_EQ(b.echo_count, 1);
  EXPECT_EQ(b.echoes[0].range_mm, 2000U);
}

TEST(Raytracer, EachBeamIsCastFromThePoseAtItsOwnTime) {
  // 10 m/s along +x; walls ahead at x = 5 and behind at x = -5.
  Scene s = tiny_scene({{0.0, {0.0, 0.0, 0.0}}, {1.0, {10.0, 0.0, 0.0}}});
  add_object(s, "ahead", "paper", {{5.0, -50.0}, {5.0, 50.0}});
  add_object(s, "behind", "paper", {{-5.0, -50.0}, {-5.0, 50.0}});
  const Simulator sim(s);
  RenderedScan scan;
  sim.render_scan(0.0, scan);
  const double dt = 0.025 / 1440.0;
  EXPECT_NEAR(scan.start_pose.x, 0.0, 1e-12);
  EXPECT_NEAR(scan.end_pose.x, 10.0 * 1080 * dt, 1e-9);
  EXPECT_EQ(scan.at_step(kFront).echoes[0].range_mm,
            static_cast<std::uint32_t>(std::llround((5.0 - 10.0 * 540 * dt) * 1000.0)));
  // Steps 0 and 1080 look back at +-135 degrees; the robot moved 0.19 m between them.
  const double r0 = scan.at_step(0).echoes[0].range_mm / 1000.0;
  const double r1080 = scan.at_step(1080).echoes[0].range_mm / 1000.0;
  EXPECT_NEAR(r0, 5.0 * std::sqrt(2.0), 1e-3);
  EXPECT_NEAR(r1080, (5.0 + 10.0 * 1080 * dt) * std::sqrt(2.0), 1e-3);
}

TEST(Raytracer, SubRangeRendersTheSameBeamsAsTheFullScan) {
  Scene s = folded_scene();
  s.noise = true;
  const Simulator sim(s);
  RenderedScan full;
  RenderedScan part;
  sim.render_scan(1.25, full);
  sim.render_scan(1.25, ScanOptions{500, 600}, part);
  ASSERT_EQ(part.beams.size(), 101U);
  for (int step = 500; step <= 600; ++step) {
    const RenderedBeam& a = full.at_step(step);
    const RenderedBeam& b = part.at_step(step);
    ASSERT_EQ(a.echo_count, b.echo_count);
    for (int k = 0; k < a.echo_count; ++k) {
      EXPECT_EQ(a.echoes[static_cast<std::size_t>(k)].range_mm,
                b.echoes[static_cast<std::size_t>(k)].range_mm);
      EXPECT_EQ(a.echoes[static_cast<std::size_t>(k)].intensity,
                b.echoes[static_cast<std::size_t>(k)].intensity);
    }
  }
  EXPECT_THROW(sim.render_scan(0.0, ScanOptions{600, 500}, part), std::out_of_range);
  EXPECT_THROW(sim.render_scan(0.0, ScanOptions{0, 1081}, part), std::out_of_range);
}

// A box in front of a wall: the footprint straddles the box's edges.
Scene edge_scene() {
  Scene s = tiny_scene();
  s.noise = true;
  s.scanner.range_noise_m = 0.0;
  s.scanner.intensity_noise = 0.0;
  s.scanner.mixed_probability = 1.0;
  add_object(s, "box", "paper", {{2.0, -0.5}, {2.0, 0.5}});
  add_object(s, "wall", "paper", {{5.0, -50.0}, {5.0, 50.0}});
  return s;
}

TEST(Raytracer, JumpingEdgesGiveMixedRangesBetweenForegroundAndBackground) {
  const Simulator sim(edge_scene());
  RenderedScan scan;
  sim.render_scan(0.0, scan);
  int mixed = 0;
  for (const RenderedBeam& b : scan.beams)
    for (int k = 0; k < b.echo_count; ++k) {
      const Echo& e = b.echoes[static_cast<std::size_t>(k)];
      if (e.label != EchoLabel::mixed_edge) continue;
      ++mixed;
      EXPECT_GT(e.range_mm, 2000U);
      EXPECT_LT(e.range_mm, 5100U);
    }
  EXPECT_GE(mixed, 2);  // one at each end of the box
  EXPECT_LE(mixed, 4);
  // With noise off the edges are clean.
  Scene quiet = edge_scene();
  quiet.noise = false;
  Simulator(quiet).render_scan(0.0, scan);
  for (const RenderedBeam& b : scan.beams)
    for (int k = 0; k < b.echo_count; ++k)
      EXPECT_NE(b.echoes[static_cast<std::size_t>(k)].label, EchoLabel::mixed_edge);
}

double coefficient_of_variation(const std::vector<double>& v) {
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double var = 0.0;
  for (double x : v) var += (x - mean) * (x - mean);
  return std::sqrt(var / static_cast<double>(v.size())) / mean;
}

TEST(Raytracer, BehindMirrorIntensitiesVaryMoreThanBehindGlass) {
  // Same geometry twice: a pane at 1 m and, in front of the scanner, whatever lies behind it.
  std::vector<double> behind[2];
  const char* kinds[2] = {"glass", "mirror"};
  for (int i = 0; i < 2; ++i) {
    Scene s = tiny_scene();
    s.noise = true;
    add_object(s, "pane", kinds[i], {{1.0, -0.26}, {1.0, 0.26}});
    add_object(s, "front", "paper", {{2.0, -50.0}, {2.0, 50.0}});
    add_object(s, "back", "paper", {{-1.0, -50.0}, {-1.0, 50.0}});
    const Simulator sim(s);
    for (int scan = 0; scan < 200; ++scan) {
      const RenderedBeam b = sim.render_beam(scan * 0.025, kFront);
      for (int k = 0; k < b.echo_count; ++k) {
        const Echo& e = b.echoes[static_cast<std::size_t>(k)];
        if (e.label == EchoLabel::through_glass || e.label == EchoLabel::mirrored_phantom)
          behind[i].push_back(e.intensity);
      }
    }
    ASSERT_GT(behind[i].size(), 150U) << kinds[i];
  }
  EXPECT_GT(coefficient_of_variation(behind[1]), 2.0 * coefficient_of_variation(behind[0]));
}

TEST(Raytracer, SameSeedSameScanDifferentSeedDifferentNoise) {
  Scene s = edge_scene();
  s.scanner.range_noise_m = 0.01;
  s.scanner.intensity_noise = 0.05;
  RenderedScan a;
  RenderedScan b;
  RenderedScan c;
  Simulator(s).render_scan(0.5, a);
  Simulator(s).render_scan(0.5, b);
  s.seed = 8;
  Simulator(s).render_scan(0.5, c);
  int same_ab = 0;
  int same_ac = 0;
  int echoes = 0;
  for (std::size_t i = 0; i < a.beams.size(); ++i) {
    ASSERT_EQ(a.beams[i].echo_count, b.beams[i].echo_count);
    if (a.beams[i].echo_count == 0 || c.beams[i].echo_count == 0) continue;
    ++echoes;
    same_ab += a.beams[i].echoes[0].range_mm == b.beams[i].echoes[0].range_mm &&
               a.beams[i].echoes[0].intensity == b.beams[i].echoes[0].intensity;
    same_ac += a.beams[i].echoes[0].range_mm == c.beams[i].echoes[0].range_mm &&
               a.beams[i].echoes[0].intensity == c.beams[i].echoes[0].intensity;
  }
  EXPECT_EQ(same_ab, echoes);
  EXPECT_LT(same_ac, echoes / 4);
}

TEST(Rng, KnownValuesAndMoments) {
  // SplitMix64 reference output for seed 0 (first value 0xE220A8397B1DCDAF).
  Rng r(0);
  EXPECT_EQ(r.next(), 0xE220A8397B1DCDAFULL);
  Rng g(42);
  double sum = 0.0;
  double sq = 0.0;
  constexpr int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = g.normal();
    sum += x;
    sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
}

}  // namespace
}  // namespace refmap::sim
