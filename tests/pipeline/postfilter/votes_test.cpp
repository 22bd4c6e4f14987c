// Each vote on constructed inputs whose answer is known, and the majority.
#include "pipeline/postfilter/votes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pipeline/postfilter/history_geometry.hpp"

namespace refmap::pipeline::postfilter {
namespace {

std::vector<IntensitySample> constant(float intensity, float range_m, int count, int scans = 1) {
  std::vector<IntensitySample> out;
  for (int i = 0; i < count; ++i) {
    out.push_back({intensity, range_m, static_cast<std::uint32_t>(i % scans)});
  }
  return out;
}

TEST(IntensityFactorVote, RatioOfRangeCorrectedMeans) {
  PostFilterOptions options;
  options.intensity_range_exponent = 2.0f;  // the thesis' eq. 7.5 fall-off
  // Surface 1000 at 2 m (corrected 4000), behind 250 at 4 m (corrected 4000): f = 1 exactly.
  const auto surface = constant(1000.0f, 2.0f, 20);
  const auto behind = constant(250.0f, 4.0f, 30);
  const IntensityFactorVote v = intensity_factor_vote(surface, behind, options);
  EXPECT_FLOAT_EQ(v.value, 1.0f);
  EXPECT_FLOAT_EQ(v.mean_surface, 4000.0f);
  EXPECT_EQ(v.surface_points, 20);
  EXPECT_EQ(v.behind_points, 30);
  EXPECT_EQ(v.vote, Vote::kMirror);  // f > 1 is needed for glass
  // The thesis' raw means: 250 / 1000.
  options.range_corrected_factor = false;
  EXPECT_FLOAT_EQ(intensity_factor_vote(surface, behind, options).value, 0.25f);
}

TEST(IntensityFactorVote, MirrorSurfaceBrightGlassSurfaceDark) {
  PostFilterOptions options;
  options.intensity_range_exponent = 2.0f;  // inputs built with eq. 7.5's 1/d^2
  // A mirror's specular peak (2.3 x paper) against a wall it shows (0.8 x 0.9^2, further away).
  const IntensityFactorVote mirror = intensity_factor_vote(
      constant(9200.0f, 1.0f, 40), constant(0.65f * 4000.0f / 9.0f, 3.0f, 60), options);
  EXPECT_EQ(mirror.vote, Vote::kMirror);
  EXPECT_NEAR(mirror.value, 0.65f * 4000.0f / 9200.0f, 1e-4f);
  // A pane's weak echo (0.03 x paper) against the diffuse wall behind it (0.8 x 0.92^2).
  const IntensityFactorVote glass = intensity_factor_vote(
      constant(120.0f, 1.0f, 40), constant(0.68f * 4000.0f / 16.0f, 4.0f, 60), options);
  EXPECT_EQ(glass.vote, Vote::kGlass);
  EXPECT_GT(glass.value, 10.0f);
}

// The real UTM-30LX's intensities do not fall with range over 0.3-3.4 m (the fit in
// docs/simulator.md): with p = 0 nothing is undone and f compares materials at any distance.
// Built with that model (reference 5000, k cos^0.5): the vote and its value do not depend on
// the intensity unit (x 0.2, x 5).
TEST(IntensityFactorVote, FittedSensorModelAndAnyIntensityUnit) {
  PostFilterOptions options;
  options.intensity_range_exponent = 0.0f;
  for (const float unit : {0.2f, 1.0f, 5.0f}) {
    const float ref = 5000.0f * unit;
    // Mirror (peak 2.3) at 1.5 m; the wall it shows (0.8 x 0.9^2, cos 0.8) at a 4 m path.
    const auto mirror = intensity_factor_vote(constant(2.3f * ref, 1.5f, 40),
                                              constant(0.8f * 0.81f * std::sqrt(0.8f) * ref, 4.0f, 60),
                                              options);
    EXPECT_EQ(mirror.vote, Vote::kMirror) << "unit " << unit;
    EXPECT_NEAR(mirror.value, 0.8f * 0.81f * std::sqrt(0.8f) / 2.3f, 1e-4f);
    // A pane (0.03) at 1 m; the wall behind it (0.8 x 0.92^2) at 3 m.
    const auto glass = intensity_factor_vote(constant(0.03f * ref, 1.0f, 40),
                                             constant(0.8f * 0.8464f * ref, 3.0f, 60), options);
    EXPECT_EQ(glass.vote, Vote::kGlass) << "unit " << unit;
    EXPECT_NEAR(glass.value, 0.8f * 0.8464f / 0.03f, 1e-2f);
  }
}

TEST(IntensityFactorVote, AbstainsWithTooFewPoints) {
  const PostFilterOptions options;  // min_vote_points = 10
  EXPECT_EQ(
      intensity_factor_vote(constant(100.0f, 1.0f, 9), constant(900.0f, 2.0f, 50), options).vote,
      Vote::kAbstain);
  EXPECT_EQ(intensity_factor_vote(constant(100.0f, 1.0f, 50), {}, options).vote, Vote::kAbstain);
}

// The walls of a 6 x 5 m room, a point every 2 cm, with a mirror on the line x = 4.
std::vector<Eigen::Vector2f> room_points() {
  std::vector<Eigen::Vector2f> out;
  const auto wall = [&](Eigen::Vector2f a, Eigen::Vector2f b) {
    const int n = static_cast<int>((b - a).norm() / 0.02f);
    for (int i = 0; i <= n; ++i) out.push_back(a + (b - a) * (static_cast<float>(i) / n));
  };
  wall({0, 0}, {4, 0});
  wall({0, 5}, {4, 5});
  wall({0, 0}, {0, 5});
  wall({1.0f, 2.0f}, {2.0f, 3.0f});  // a cabinet, diagonal
  return out;
}

TEST(BackprojectionVote, PerfectMirrorBehindPointsAreMirroredCopiesOfValidPoints) {
  const PostFilterOptions options;
  const Line2 mirror = *line_through({4.0f, 1.0f}, {4.0f, 4.0f});
  const std::vector<Eigen::Vector2f> valid = room_points();
  std::vector<Eigen::Vector2f> behind;
  for (std::size_t i = 0; i < valid.size(); i += 2)
    behind.push_back(reflect_across(mirror, valid[i]));
  ASSERT_GE(behind.size(), 100u);
  const BackprojectionVote v = backprojection_vote(mirror, behind, valid, options);
  EXPECT_EQ(v.vote, Vote::kMirror);
  EXPECT_TRUE(v.converged);
  EXPECT_LT(v.translation_m, 1e-3f);
  EXPECT_LT(v.rotation_rad, 1e-3f);
  EXPECT_FLOAT_EQ(v.fitness, 1.0f);
  EXPECT_EQ(v.points, static_cast<int>(behind.size()));
}

TEST(BackprojectionVote, MirrorSlightlyOffStillConvergesToASmallTransform) {
  const PostFilterOptions options;
  // The fitted line 2 cm off the true mirror at x = 4: the images land 4 cm off, ICP moves them.
  const Line2 truth = *line_through({4.0f, 1.0f}, {4.0f, 4.0f});
  const Line2 fitted = *line_through({4.02f, 1.0f}, {4.02f, 4.0f});
  const std::vector<Eigen::Vector2f> valid = room_points();
  std::vector<Eigen::Vector2f> behind;
  for (std::size_t i = 0; i < valid.size(); i += 3)
    behind.push_back(reflect_across(truth, valid[i]));
  const BackprojectionVote v = backprojection_vote(fitted, behind, valid, options);
  EXPECT_EQ(v.vote, Vote::kMirror);
  EXPECT_GT(v.translation_m, 0.01f);  // it did move them
  EXPECT_LE(v.translation_m, 0.05f);
}

TEST(BackprojectionVote, GlassBehindPointsAreRealWallsThatMirrorOntoNothing) {
  const PostFilterOptions options;
  const Line2 pane = *line_through({4.0f, 1.0f}, {4.0f, 4.0f});
  const std::vector<Eigen::Vector2f> valid = room_points();
  // The room behind the glass: walls at x = 7 and y = 0.5, really there.
  std::vector<Eigen::Vector2f> behind;
  for (int i = 0; i < 200; ++i) behind.push_back({7.0f, 0.5f + 0.02f * static_cast<float>(i)});
  for (int i = 0; i < 100; ++i) behind.push_back({4.2f + 0.02f * static_cast<float>(i), 0.5f});
  const BackprojectionVote v = backprojection_vote(pane, behind, valid, options);
  EXPECT_EQ(v.vote, Vote::kGlass);
  EXPECT_LT(v.fitness, options.icp_min_fitness);
}

TEST(BackprojectionVote, AbstainsBelowTheIcpMinimum) {
  const PostFilterOptions options;  // icp_min_points = 100
  const Line2 mirror = *line_through({4.0f, 1.0f}, {4.0f, 4.0f});
  const std::vector<Eigen::Vector2f> valid = room_points();
  std::vector<Eigen::Vector2f> behind;
  for (int i = 0; i < 99; ++i)
    behind.push_back(reflect_across(mirror, valid[static_cast<std::size_t>(i)]));
  EXPECT_EQ(backprojection_vote(mirror, behind, valid, options).vote, Vote::kAbstain);
  EXPECT_EQ(
      backprojection_vote(mirror, std::vector<Eigen::Vector2f>(200, {5, 1}), {}, options).vote,
      Vote::kAbstain);
}

// A column's steel face on x = 4 (1 <= y <= 4) faces a steel panel on the wall x = 0 (the
// same span) across the room. Near perpendicular incidence the light the face sends west ends
// on the panel's own surface echo; what the face shows lies on the panel, where no valid point
// is (the panel is an object, not a valid surface), and only a little on the north wall.
TEST(BackprojectionVote, LightThatEndsOnAnotherObjectsSurfaceCameThroughAMirror) {
  const PostFilterOptions options;
  std::vector<Eigen::Vector2f> valid;  // the west wall beside the panel and the north wall
  for (int i = 0; i <= 50; ++i) valid.push_back({0.0f, 0.02f * static_cast<float>(i)});
  for (int i = 200; i <= 250; ++i) valid.push_back({0.0f, 0.02f * static_cast<float>(i)});
  for (int i = 1; i <= 200; ++i) valid.push_back({0.02f * static_cast<float>(i), 5.0f});
  const Line2 face = *line_through({4.0f, 1.0f}, {4.0f, 4.0f});
  std::vector<Eigen::Vector2f> behind;
  for (int i = 0; i < 240; ++i)  // the panel's image, 8 m behind the face...
    behind.push_back(reflect_across(face, {0.0f, 1.0f + 0.0125f * static_cast<float>(i)}));
  for (int i = 0; i < 60; ++i)  // ...and the north wall's, seen at a slant
    behind.push_back(reflect_across(face, {1.0f + 0.02f * static_cast<float>(i), 5.0f}));
  const BackprojectionVote against_valid = backprojection_vote(face, behind, valid, options);
  EXPECT_LT(against_valid.fitness, options.icp_min_fitness);
  EXPECT_EQ(against_valid.vote, Vote::kGlass);

  LineSegment column_face, panel;
  column_face.first = {4.0f, 1.0f};
  column_face.last = {4.0f, 4.0f};
  panel.first = {0.0f, 1.0f};
  panel.last = {0.0f, 4.0f};
  const std::vector<LineSegment> segments{column_face, panel};
  const std::vector<Eigen::Vector2f> targets =
      reflection_targets(valid, segments, /*except=*/0, options.valid_cell_m);
  // The panel sampled every 5 cm, the face itself left out.
  ASSERT_EQ(targets.size(), valid.size() + 61u);
  EXPECT_EQ(targets[valid.size()], panel.first);
  EXPECT_EQ(targets.back(), panel.last);
  const BackprojectionVote against_surfaces = backprojection_vote(face, behind, targets, options);
  EXPECT_EQ(against_surfaces.vote, Vote::kMirror);
  EXPECT_GT(against_surfaces.fitness, 0.95f);
  EXPECT_LT(against_surfaces.translation_m, 0.01f);
}

TEST(VariationVote, ShareNearTheScanMedianIsKnown) {
  const PostFilterOptions options;  // band 0.2, threshold 0.4
  // Two scans. Scan 0: median 100; 90, 100, 100, 110, 119 are within 20 %, 50 and 200 are not.
  // Scan 1: median 1000; 1000, 1000, 850 within, 3000 and 100 not. Share 8 / 12.
  std::vector<IntensitySample> behind;
  for (float v : {100.0f, 90.0f, 110.0f, 119.0f, 50.0f, 200.0f, 100.0f})
    behind.push_back({v, 3.0f, 0});
  for (float v : {1000.0f, 1000.0f, 850.0f, 3000.0f, 100.0f}) behind.push_back({v, 1.0f, 1});
  const VariationVote v = variation_vote(behind, options);
  EXPECT_EQ(v.points, 12);
  EXPECT_FLOAT_EQ(v.value, 8.0f / 12.0f);
  EXPECT_EQ(v.vote, Vote::kGlass);
}

TEST(VariationVote, ConstantBehindGlassVaryingBehindAMirror) {
  const PostFilterOptions options;
  // Glass: one diffuse wall, +-5 %.
  std::vector<IntensitySample> glass, mirror;
  for (int i = 0; i < 60; ++i) {
    glass.push_back({2000.0f * (1.0f + 0.05f * std::sin(1.3f * static_cast<float>(i))), 2.0f,
                     static_cast<std::uint32_t>(i / 20)});
    // Mirror: whatever it shows, a factor 0.3..3 from beam to beam.
    mirror.push_back({2000.0f * std::pow(10.0f, 0.5f * std::sin(2.1f * static_cast<float>(i))),
                      2.0f, static_cast<std::uint32_t>(i / 20)});
  }
  const VariationVote g = variation_vote(glass, options);
  EXPECT_EQ(g.vote, Vote::kGlass);
  EXPECT_FLOAT_EQ(g.value, 1.0f);
  const VariationVote m = variation_vote(mirror, options);
  EXPECT_EQ(m.vote, Vote::kMirror);
  EXPECT_LT(m.value, 0.4f);
}

TEST(VariationVote, ScansWithFewerThanThreePointsDoNotCount) {
  const PostFilterOptions options;
  std::vector<IntensitySample> behind;
  for (std::uint32_t s = 0; s < 20; ++s) {
    behind.push_back({100.0f, 1.0f, s});
    behind.push_back({900.0f, 1.0f, s});
  }
  const VariationVote v = variation_vote(behind, options);
  EXPECT_EQ(v.points, 0);
  EXPECT_EQ(v.vote, Vote::kAbstain);
}

Votes votes_of(Vote a, Vote b, Vote c) {
  Votes v;
  v.intensity_factor.vote = a;
  v.backprojection.vote = b;
  v.variation.vote = c;
  return v;
}

TEST(Decide, MajorityOfThree) {
  using enum Vote;
  EXPECT_EQ(decide(votes_of(kMirror, kMirror, kMirror)).kind, ObjectKind::kMirror);
  EXPECT_FLOAT_EQ(decide(votes_of(kMirror, kMirror, kMirror)).confidence, 1.0f);
  EXPECT_EQ(decide(votes_of(kMirror, kGlass, kMirror)).kind, ObjectKind::kMirror);
  EXPECT_FLOAT_EQ(decide(votes_of(kMirror, kGlass, kMirror)).confidence, 1.0f / 3.0f);
  EXPECT_EQ(decide(votes_of(kGlass, kGlass, kMirror)).kind, ObjectKind::kGlass);
  EXPECT_EQ(decide(votes_of(kGlass, kAbstain, kGlass)).kind, ObjectKind::kGlass);
  EXPECT_FLOAT_EQ(decide(votes_of(kGlass, kAbstain, kGlass)).confidence, 2.0f / 3.0f);
  // One vote, or two that disagree, decide nothing.
  EXPECT_EQ(decide(votes_of(kGlass, kAbstain, kAbstain)).kind, ObjectKind::kUnknown);
  EXPECT_EQ(decide(votes_of(kGlass, kMirror, kAbstain)).kind, ObjectKind::kUnknown);
  EXPECT_FLOAT_EQ(decide(votes_of(kGlass, kMirror, kAbstain)).confidence, 0.0f);
  EXPECT_EQ(decide(votes_of(kAbstain, kAbstain, kAbstain)).kind, ObjectKind::kUnknown);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
