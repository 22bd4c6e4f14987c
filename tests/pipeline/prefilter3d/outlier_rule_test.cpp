// The outlier filter's range-aware rule (outlier_rule.hpp) and the filter over a constructed
// sweep: lattice counts against Gauss's circle problem, the thesis' rule where the lattice is
// dense, a far wall at the density the rig gives at 8 m kept, isolated specks dropped at every
// range.
#include "pipeline/prefilter3d/outlier_rule.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "pipeline/prefilter3d/prefilter3d.hpp"
#include "tests/pipeline/prefilter3d/constructed_sweep.hpp"

namespace refmap::pipeline::prefilter3d {
namespace {

constexpr float kBeamStep = 2.0f * std::numbers::pi_v<float> / 1440.0f;  // UTM-30LX-EW, 0.25 deg
constexpr float kLineStep = std::numbers::pi_v<float> / 120.0f;          // 10 rpm at 40 Hz

OutlierRule rule_10rpm() {
  OutlierRule rule;
  rule.line_step_rad = kLineStep;
  return rule;
}

TEST(OutlierRule, LatticeCountIsGausssCircleProblem) {
  // Integer points within radius r of the origin (OEIS A000328): 1, 5, 13, 29, 49, 81 for r = 0..5.
  EXPECT_EQ(lattice_neighbours(1.0f, 1.0f, 1.0f), 5 - 1);
  EXPECT_EQ(lattice_neighbours(2.0f, 1.0f, 1.0f), 13 - 1);
  EXPECT_EQ(lattice_neighbours(5.0f, 1.0f, 1.0f), 81 - 1);
  // Scaled: spacings 2 cm in a 10 cm disc, as r = 5.
  EXPECT_EQ(lattice_neighbours(0.1f, 0.02f, 0.02f), 80);
  // Lines farther apart than the radius: the echo's own line only, 2 floor(R / a) points.
  EXPECT_EQ(lattice_neighbours(0.1f, 0.03f, 0.2f), 6);
  // Nothing within the radius, or no lattice.
  EXPECT_EQ(lattice_neighbours(0.1f, 0.2f, 0.2f), 0);
  EXPECT_EQ(lattice_neighbours(0.0f, 0.01f, 0.01f), 0);
  // A dense lattice (near the rig axis): the area estimate pi R^2 / (a b), within a percent.
  EXPECT_NEAR(lattice_neighbours(0.1f, 0.001f, 0.0001f), std::numbers::pi * 0.01 / 1e-7,
              0.01 * 314159.0);
}

TEST(OutlierRule, IsTheThesisRuleWhereTheLatticeIsDense) {
  const OutlierRule rule = rule_10rpm();
  // 1 m from the sensor beside the axis: a = 4.4 mm, b = 2.6 cm: ~270 lattice points in 0.1 m,
  // a quarter of them is far more than 30: the thesis' 30 in 0.1 m.
  const OutlierNeed near = rule.need(1.0f, 1.0f);
  EXPECT_FLOAT_EQ(near.radius_m, 0.1f);
  EXPECT_EQ(near.min_neighbours, 30);
  // 3 m out, 0.2 m from the axis (the lines converge there): still the thesis' rule.
  EXPECT_EQ(rule.need(3.0f, 0.2f).min_neighbours, 30);
  // The fixed rule everywhere when asked for.
  OutlierRule fixed = rule;
  fixed.range_aware = false;
  for (const float range : {0.5f, 3.0f, 8.0f, 25.0f}) {
    EXPECT_FLOAT_EQ(fixed.need(range, range).radius_m, 0.1f);
    EXPECT_EQ(fixed.need(range, range).min_neighbours, 30);
  }
  // outlier_min_neighbours 0: the filter is off.
  OutlierRule off = rule;
  off.min_neighbours = 0;
  EXPECT_EQ(off.need(1.0f, 1.0f).min_neighbours, 0);
}

TEST(OutlierRule, AsksForWhatTheLatticeHoldsFarAway) {
  const OutlierRule rule = rule_10rpm();
  // 8 m beside the axis: a = 3.49 cm, b = 20.9 cm; the radius grows to 4 a = 13.96 cm, which
  // holds the 4 nearest beams each side on the echo's own line only (8 points); a quarter is 2,
  // the floor asks for 3.
  const OutlierNeed far = rule.need(8.0f, 8.0f);
  EXPECT_NEAR(far.radius_m, 4.0f * 8.0f * kBeamStep, 1e-5f);
  EXPECT_EQ(far.min_neighbours, 3);
  // Never more than the thesis' count, never less than the floor, at any range.
  for (float range = 0.3f; range <= 30.0f; range *= 1.3f) {
    for (const float share : {0.0f, 0.5f, 1.0f}) {
      const OutlierNeed n = rule.need(range, share * range);
      EXPECT_GE(n.min_neighbours, 3) << range;
      EXPECT_LE(n.min_neighbours, 30) << range;
      EXPECT_GE(n.radius_m, 0.1f);
    }
  }
}

TEST(OutlierRule, DenseShortcutGivesTheExactCountsAnswer) {
  // need() skips the exact lattice sum where a lower bound already reaches the cap: the same
  // answer as the formula with the exact count, everywhere.
  const OutlierRule rule = rule_10rpm();
  for (float range = 0.3f; range <= 30.0f; range *= 1.07f) {
    for (float sine = 0.0f; sine <= 1.0f; sine += 0.05f) {
      const float a = range * kBeamStep, b = std::max(range * sine * kLineStep, 1e-6f);
      const float radius = std::max(0.1f, 4.0f * a);
      const int exact = std::min(
          30, std::max(3, static_cast<int>(std::floor(0.25f * lattice_neighbours(radius, a, b)))));
      EXPECT_EQ(rule.need(range, range * sine).min_neighbours, exact)
          << range << " m, sin " << sine;
    }
  }
}

// A 4 x 2 m wall 8 m beside the rig axis (the world's x through the sensor in constructed
// sweeps): beams meet it nearly square, 3.5 cm apart along a line, lines 21 cm apart.
test3d::Scene far_wall_scene() {
  test3d::Scene scene;
  scene.rects.push_back({{0.0, 8.0, 1.0},
                         {1.0, 0.0, 0.0},
                         {0.0, 0.0, 1.0},
                         2.0,
                         1.0,
                         test3d::Material::kDiffuse,
                         0.7});
  return scene;
}

// Echoes put into empty slots of `s`: alone in free space, at least 1 m from the wall.
struct Speck {
  std::size_t slot;
  double range;
};

std::vector<Speck> add_specks(test3d::ConstructedSweep& s, const test3d::Scene& scene,
                              const std::vector<double>& ranges, int echoes_each) {
  std::vector<Speck> specks;
  std::size_t next = 0;
  for (int line = 5; line < scene.lines && next < ranges.size(); line += 11) {
    for (int beam = 60; beam + echoes_each < scene.beams && next < ranges.size(); beam += 97) {
      const double r = ranges[next];
      bool clear = true;
      for (int k = 0; k < echoes_each; ++k) {
        const std::size_t slot =
            (static_cast<std::size_t>(line) * static_cast<std::size_t>(scene.beams) +
             static_cast<std::size_t>(beam + k)) *
            3u;
        const Eigen::Vector3d p = scene.sensor + r * test3d::beam_direction(scene, line, beam + k);
        const bool near_wall =
            std::abs(p.y() - 8.0) < 1.0 && std::abs(p.x()) < 3.0 && p.z() > -1.0 && p.z() < 3.0;
        clear = clear && s.sweep.points[slot].range == 0.0f && !near_wall;
      }
      if (!clear) continue;
      for (int k = 0; k < echoes_each; ++k) {
        const std::size_t slot =
            (static_cast<std::size_t>(line) * static_cast<std::size_t>(scene.beams) +
             static_cast<std::size_t>(beam + k)) *
            3u;
        const Eigen::Vector3d p = scene.sensor + r * test3d::beam_direction(scene, line, beam + k);
        sweep::SweepPoint& q = s.sweep.points[slot];
        q.x = static_cast<float>(p.x());
        q.y = static_cast<float>(p.y());
        q.z = static_cast<float>(p.z());
        q.range = static_cast<float>(r);
        q.intensity = 100.0f;
        q.line = static_cast<std::uint16_t>(line);
        q.beam = static_cast<std::uint16_t>(beam + k);
        q.time_ns = static_cast<std::int64_t>(line) * 25'000'000;
        specks.push_back({slot, r});
      }
      ++next;
    }
  }
  return specks;
}

double kept_share(const test3d::ConstructedSweep& s, const Prefilter3dResult& r,
                  test3d::Truth truth) {
  int all = 0, kept = 0;
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    if (s.truth[i] != truth) continue;
    ++all;
    kept += r.labels[i] == EchoLabel::kValid;
  }
  return all == 0 ? 0.0 : static_cast<double>(kept) / all;
}

TEST(OutlierFilter, KeepsAFarWallAndDropsIsolatedSpecksAtEveryRange) {
  const test3d::Scene scene = far_wall_scene();
  test3d::ConstructedSweep s = test3d::render(scene);
  const std::vector<double> ranges{0.5, 1.0, 2.0, 4.0, 8.0, 12.0, 16.0, 20.0, 25.0, 29.0};
  const std::vector<Speck> single = add_specks(s, scene, ranges, 1);
  ASSERT_EQ(single.size(), ranges.size());
  const sweep::FixedPose robot(slam::Pose2{0.0, 0.0, 0.0});

  Prefilter3d filter(PreFilter3dOptions{});
  Prefilter3dResult result;
  filter.filter(s.sweep, robot, result);
  const double wall_kept = kept_share(s, result, test3d::Truth::kReal);
  std::printf("far wall kept %.3f of %d echoes\n", wall_kept,
              static_cast<int>(result.counters.echoes - single.size()));
  EXPECT_GE(wall_kept, 0.99);
  for (const Speck& speck : single) {
    EXPECT_EQ(result.labels[speck.slot], EchoLabel::kInvalid) << "speck at " << speck.range << " m";
  }

  // The thesis' fixed rule: 0.1 m holds 4 lattice points at 8 m, not 30: the wall goes.
  PreFilter3dOptions thesis;
  thesis.outlier_range_aware = false;
  Prefilter3d fixed(thesis);
  fixed.filter(s.sweep, robot, result);
  EXPECT_LE(kept_share(s, result, test3d::Truth::kReal), 0.05);
  for (const Speck& speck : single) EXPECT_EQ(result.labels[speck.slot], EchoLabel::kInvalid);
}

TEST(OutlierFilter, DropsSpecksOfUpToTheFloorsEchoes) {
  const test3d::Scene scene = far_wall_scene();
  test3d::ConstructedSweep s = test3d::render(scene);
  // Three echoes on neighbouring beams: each has two neighbours, the floor asks for three.
  const std::vector<double> ranges{1.0, 4.0, 8.0, 20.0, 29.0};
  const std::vector<Speck> triples = add_specks(s, scene, ranges, 3);
  ASSERT_EQ(triples.size(), 3 * ranges.size());
  Prefilter3d filter(PreFilter3dOptions{});
  Prefilter3dResult result;
  filter.filter(s.sweep, sweep::FixedPose(slam::Pose2{0.0, 0.0, 0.0}), result);
  for (const Speck& speck : triples) {
    EXPECT_EQ(result.labels[speck.slot], EchoLabel::kInvalid) << "speck at " << speck.range << " m";
  }
  EXPECT_GE(kept_share(s, result, test3d::Truth::kReal), 0.99);
}

TEST(OutlierFilter, OptionsValidateTheNewFields) {
  PreFilter3dOptions o;
  EXPECT_TRUE(o.outlier_range_aware);
  o.outlier_expected_share = 0.0f;
  EXPECT_EQ(o.validate().value_or(""), "prefilter3d.outlier_expected_share = 0: must be in (0, 1]");
  o = {};
  o.outlier_floor_neighbours = -1;
  EXPECT_EQ(o.validate().value_or(""),
            "prefilter3d.outlier_floor_neighbours = -1: must be in [0, 10000]");
  o = {};
  o.beam_step_rad = 0.0f;
  EXPECT_EQ(o.validate().value_or(""), "prefilter3d.beam_step_rad = 0: must be in (0, 0.1]");
}

}  // namespace
}  // namespace refmap::pipeline::prefilter3d
