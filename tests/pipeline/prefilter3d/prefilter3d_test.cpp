// The 3D Pre-Filter on constructed sweeps with known answers (constructed_sweep.hpp: an
// analytic tracer with notes/physics.md's effects and the truth of every echo).
#include "pipeline/prefilter3d/prefilter3d.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "tests/pipeline/prefilter3d/constructed_sweep.hpp"

namespace refmap::pipeline::prefilter3d {
namespace {

using test3d::Truth;

const sweep::FixedPose kRobotAtOrigin(slam::Pose2{0.0, 0.0, 0.0});

// Rendered once per test binary (each takes a while on a loaded machine).
const test3d::ConstructedSweep& mirror_sweep() {
  static const test3d::ConstructedSweep sweep = test3d::render(test3d::mirror_scene());
  return sweep;
}
const test3d::ConstructedSweep& glass_sweep() {
  static const test3d::ConstructedSweep sweep = test3d::render(test3d::glass_scene());
  return sweep;
}
const test3d::ConstructedSweep& room_sweep() {
  static const test3d::ConstructedSweep sweep = test3d::render(test3d::room_scene());
  return sweep;
}

// Share of the echoes with truth `truth` that got `label`.
double share(const test3d::ConstructedSweep& s, const Prefilter3dResult& r, Truth truth, EchoLabel label) {
  int all = 0, hit = 0;
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    if (s.truth[i] != truth) continue;
    ++all;
    hit += r.labels[i] == label;
  }
  return all > 0 ? static_cast<double>(hit) / all : 0.0;
}

void print(const Object3d& o) {
  const auto& v = o.votes;
  std::printf(
      "object %d: %s (%.2f) %.3f x %.3f m, inliers %d surface %d behind %d; factor %s %.3f; "
      "backprojection %s seen %.2f conv %d fit %.5f share %.2f t %.3f rot %.4f (%d->%d); variation %s %.2f\n",
      o.id, postfilter::to_string(o.kind), o.confidence, o.rect.width_m, o.rect.height_m, o.plane_inliers,
      o.surface_points, o.behind_points, postfilter::to_string(v.intensity_factor.vote), v.intensity_factor.value,
      postfilter::to_string(v.backprojection.vote), v.backprojection.observed_share, v.backprojection.converged, v.backprojection.fitness,
      v.backprojection.matched_share, v.backprojection.translation_m, v.backprojection.rotation_rad,
      v.backprojection.source_points, v.backprojection.target_points, postfilter::to_string(v.variation.vote),
      v.variation.value);
}

// Each true corner has a found corner within `tolerance`.
void expect_corners_near(const std::array<Eigen::Vector3f, 4>& found, const test3d::Rect& truth, float tolerance) {
  for (const Eigen::Vector3d& c : truth.corners()) {
    float best = std::numeric_limits<float>::infinity();
    for (const Eigen::Vector3f& f : found) best = std::min(best, (f - c.cast<float>()).norm());
    EXPECT_LE(best, tolerance) << "true corner " << c.transpose();
  }
}

// --- Options ----------------------------------------------------------------------------------

TEST(PreFilter3dOptions, DefaultsAreTheThesisValuesAndValid) {
  const PreFilter3dOptions o;
  EXPECT_FALSE(o.validate().has_value());
  // Appendix A.6.1.
  EXPECT_FLOAT_EQ(o.range_min_m, 0.3f);
  EXPECT_FLOAT_EQ(o.range_max_m, 30.0f);
  EXPECT_FLOAT_EQ(o.box_min_z_m, -0.1f);
  EXPECT_EQ(o.outlier_min_neighbours, 30);
  EXPECT_FLOAT_EQ(o.outlier_radius_m, 0.1f);
  EXPECT_FLOAT_EQ(o.echo_difference_m, 0.05f);
  EXPECT_FLOAT_EQ(o.plane_threshold_m, 0.05f);
  EXPECT_EQ(o.plane_min_points, 100);
  EXPECT_FLOAT_EQ(o.icp_max_translation_m, 0.6f);
  EXPECT_FLOAT_EQ(o.icp_max_rotation_rad, 0.175f);
  EXPECT_FLOAT_EQ(o.icp_max_fitness, 0.1f);
  EXPECT_FLOAT_EQ(o.variation_band, 0.2f);
  EXPECT_FLOAT_EQ(o.variation_threshold, 0.4f);
}

TEST(PreFilter3dOptions, ValidateNamesTheBadField) {
  PreFilter3dOptions o;
  o.plane_threshold_m = -1.0f;
  EXPECT_EQ(o.validate().value_or(""), "prefilter3d.plane_threshold_m = -1: must be in (0, 1]");
  o = {};
  o.box_min_x_m = 0.5f;
  EXPECT_EQ(o.validate().value_or(""),
            "prefilter3d.box_min_x_m = 0.5: must be less than prefilter3d.box_max_x_m (0.3)");
  o = {};
  o.variation_threshold = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(o.validate().value_or("").starts_with("prefilter3d.variation_threshold = nan"));
}

// --- Geometry ---------------------------------------------------------------------------------

PlaneRect tilted_rect() {
  // A 1.0 x 0.5 rectangle about (3, 1, 2), normal turned 30 deg from -x about z.
  const Eigen::Vector3f n(-std::cos(0.5236f), std::sin(0.5236f), 0.0f);
  const Eigen::Vector3f v = Eigen::Vector3f::UnitZ();
  const Eigen::Vector3f u = v.cross(n);
  return rectangle_from_extent({3.0f, 1.0f, 2.0f}, u, v, {-0.5f, -0.25f}, {0.5f, 0.25f}, {0.0f, 0.0f, 0.0f});
}

TEST(PlaneGeometry, RectangleNamesHeightAlongTheVerticalAndFacesTheSensor) {
  const PlaneRect r = tilted_rect();
  EXPECT_NEAR(r.width_m, 1.0f, 1e-5f);
  EXPECT_NEAR(r.height_m, 0.5f, 1e-5f);
  EXPECT_GT(r.normal.dot(Eigen::Vector3f(0.0f, 0.0f, 0.0f) - r.centre), 0.0f);
  EXPECT_NEAR(r.v.z(), 1.0f, 1e-5f);
  EXPECT_NEAR(r.u.cross(r.v).dot(r.normal), 1.0f, 1e-5f);
}

TEST(PlaneGeometry, VisionConeMembershipFromAnArbitrarySensor) {
  const PlaneRect r = tilted_rect();
  const Eigen::Vector3f sensor(-0.7f, -1.3f, 0.4f);
  const VisionCone cone(sensor, r);
  const auto corners = r.corners();
  // Points along rays through the rectangle (barycentric mix of its corners), in front of it,
  // on it and behind it: inside; the plane range is where the ray meets the rectangle.
  for (const float a : {0.05f, 0.5f, 0.95f}) {
    for (const float b : {0.05f, 0.5f, 0.95f}) {
      const Eigen::Vector3f on = corners[0] + a * (corners[1] - corners[0]) + b * (corners[3] - corners[0]);
      const Eigen::Vector3f dir = (on - sensor).normalized();
      const float range = (on - sensor).norm();
      for (const float t : {0.3f, 1.0f, 2.5f}) {
        EXPECT_TRUE(cone.contains(sensor + t * range * dir)) << a << ' ' << b << ' ' << t;
      }
      EXPECT_NEAR(cone.plane_range(sensor + 2.0f * range * dir), range, 1e-4f);
    }
  }
  // Rays just outside each edge, and the opposite direction: outside.
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector3f mid = 0.5f * (corners[i] + corners[(i + 1) % 4]);
    const Eigen::Vector3f out = mid + 0.02f * (mid - r.centre).normalized();
    EXPECT_FALSE(cone.contains(sensor + 1.5f * (out - sensor))) << "edge " << i;
    const Eigen::Vector3f in = mid - 0.02f * (mid - r.centre).normalized();
    EXPECT_TRUE(cone.contains(sensor + 1.5f * (in - sensor))) << "edge " << i;
  }
  EXPECT_FALSE(cone.contains(sensor - (r.centre - sensor)));
}

TEST(PlaneGeometry, SamePlaneNeedsParallelCoplanarAndNear) {
  const PlaneRect a = tilted_rect();
  PlaneRect b = a;
  b.centre = a.centre + 1.05f * a.u;  // 5 cm gap beside it
  const MergeRule rule;               // 5 deg, 5 cm, 10 cm
  EXPECT_TRUE(same_plane(a, b, rule));
  b.centre = a.centre + 1.2f * a.u;  // 20 cm gap
  EXPECT_FALSE(same_plane(a, b, rule));
  b = a;
  b.centre = a.centre + 0.08f * a.normal;  // parallel, 8 cm in front
  EXPECT_FALSE(same_plane(a, b, rule));
  b = a;
  const Eigen::AngleAxisf turn(0.2f, a.v);  // 11 deg
  b.normal = turn * a.normal;
  b.u = turn * a.u;
  EXPECT_FALSE(same_plane(a, b, rule));
}

// --- Votes, each on its own -----------------------------------------------------------------

TEST(Votes3d, IntensityFactorCorrectsRangeAndReadsHighAsGlass) {
  PreFilter3dOptions o;
  o.intensity_range_exponent = 2.0f;  // the thesis' eq. 7.5 (the default; the real sensor: 0)
  // A pane: weak surface echoes at 1.5 m, the diffuse wall at 2 m behind it brighter.
  std::vector<IntensitySample3> surface(20, {800.0f, 1.5f}), behind(20, {2500.0f, 2.0f});
  IntensityFactorVote3 v = intensity_factor_vote(surface, behind, o);
  EXPECT_EQ(v.vote, Vote::kGlass);
  EXPECT_NEAR(v.value, (2500.0f * 4.0f) / (800.0f * 2.25f), 1e-3f);
  // A mirror: its specular peak at 2 m; what it shows at 5 m, raw 1000 (corrected 25000 < 50000).
  surface.assign(20, {12500.0f, 2.0f});
  behind.assign(20, {1000.0f, 5.0f});
  v = intensity_factor_vote(surface, behind, o);
  EXPECT_EQ(v.vote, Vote::kMirror);
  EXPECT_NEAR(v.value, 0.5f, 1e-4f);
  behind.resize(5);  // below min_vote_points
  EXPECT_EQ(intensity_factor_vote(surface, behind, o).vote, Vote::kAbstain);
}

TEST(Votes3d, VariationReadsNearlyConstantAsGlass) {
  const PreFilter3dOptions o;
  std::vector<float> constant{1000, 1050, 980, 1010, 995, 1100, 900, 1020, 1003, 990, 1500, 400};
  VariationVote3 v = variation_vote(constant, o);
  EXPECT_EQ(v.vote, Vote::kGlass);
  EXPECT_NEAR(v.value, 10.0f / 12.0f, 1e-5f);
  EXPECT_NEAR(v.median, 0.5f * (1000.0f + 1003.0f), 1e-3f);  // even count: the two middle ones
  std::vector<float> varied{100, 300, 900, 2700, 8100, 13000, 500, 1500, 4500, 250, 6000};
  v = variation_vote(varied, o);
  EXPECT_EQ(v.vote, Vote::kMirror);
  EXPECT_FLOAT_EQ(v.median, 1500.0f);
  EXPECT_NEAR(v.value, 1.0f / 11.0f, 1e-5f);
}

// A room corner seen directly (valid) and, through a mirror plane x = 2, its mirror image.
struct CornerScene {
  PlaneRect plane;
  std::vector<Eigen::Vector3f> valid, mirrored;
};

CornerScene corner_scene() {
  CornerScene s;
  s.plane = rectangle_from_extent({2.0f, 0.0f, 1.0f}, Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ(),
                                  {-0.3f, -0.2f}, {0.3f, 0.2f}, {0.0f, 0.0f, 1.0f});
  // Two walls and the floor of a corner near (0.5, 1.5, 0).
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) {
      const float a = 0.03f * static_cast<float>(i), b = 0.03f * static_cast<float>(j);
      s.valid.emplace_back(0.5f + a, 1.5f, b);          // wall y = 1.5
      s.valid.emplace_back(0.5f, 1.5f - a, b);          // wall x = 0.5
      s.valid.emplace_back(0.5f + a, 1.5f - b, 0.0f);   // floor
    }
  }
  for (const Eigen::Vector3f& p : s.valid) s.mirrored.push_back(reflect_across(s.plane, p));
  return s;
}

// A sweep that saw every direction from `sensor` (points on a sphere, every degree).
ViewedDirections seen_everywhere(const Eigen::Vector3f& sensor) {
  ViewedDirections viewed;
  viewed.clear(sensor);
  for (int a = 0; a < 360; ++a) {
    for (int e = -89; e <= 89; ++e) {
      const float az = static_cast<float>(a) * 0.0174533f, el = static_cast<float>(e) * 0.0174533f;
      viewed.add(sensor + Eigen::Vector3f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)));
    }
  }
  return viewed;
}

TEST(Votes3d, ViewedDirectionsKnowWhereTheSweepLooked) {
  const Eigen::Vector3f sensor(1.0f, 2.0f, 0.5f);
  ViewedDirections viewed;
  viewed.clear(sensor);
  viewed.add(sensor + Eigen::Vector3f(3.0f, 0.0f, 0.0f));  // one echo straight ahead (+x)
  EXPECT_TRUE(viewed.seen(sensor + Eigen::Vector3f(7.0f, 0.1f, 0.1f)));   // ~1 deg off, any range
  EXPECT_FALSE(viewed.seen(sensor + Eigen::Vector3f(3.0f, 0.5f, 0.0f)));  // 9.5 deg off
  EXPECT_FALSE(viewed.seen(sensor + Eigen::Vector3f(-3.0f, 0.0f, 0.0f))); // behind
  viewed.add(sensor + Eigen::Vector3f(-2.0f, -0.01f, 0.0f));  // azimuth -179.7 deg
  EXPECT_TRUE(viewed.seen(sensor + Eigen::Vector3f(-2.0f, 0.02f, 0.0f)));  // +179.4 deg: wraps
}

TEST(Votes3d, BackprojectionOfAMirrorsImageConvergesOnTheRealSurfaces) {
  const CornerScene s = corner_scene();
  // What a mirror shows: the mirror image of the real corner, 1 cm of noise-free offset.
  std::vector<Eigen::Vector3f> behind;
  for (const auto& p : s.mirrored) behind.push_back(p + Eigen::Vector3f(0.0f, 0.01f, 0.0f));
  BackprojectionCheck check{PreFilter3dOptions{}};
  const BackprojectionVote3 v = check.run(s.plane, behind, s.valid, seen_everywhere({0.0f, 0.0f, 1.0f}));
  EXPECT_EQ(v.vote, Vote::kMirror);
  EXPECT_FLOAT_EQ(v.observed_share, 1.0f);
  EXPECT_TRUE(v.converged);
  EXPECT_LT(v.rotation_rad, 0.01f);
  EXPECT_NEAR(v.translation_m, 0.01f, 0.005f);
  EXPECT_GT(v.matched_share, 0.9f);
  EXPECT_LT(v.fitness, 1e-4f);
}

TEST(Votes3d, BackprojectionOfWhatLiesBehindGlassMatchesNothing) {
  const CornerScene s = corner_scene();
  // Behind a pane: a real wall at x = 2.5, 0.5 m behind the plane; mirrored it lands at x = 1.5
  // where nothing is.
  std::vector<Eigen::Vector3f> behind;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) behind.emplace_back(2.5f, -0.5f + 0.03f * i, 0.5f + 0.03f * j);
  }
  BackprojectionCheck check{PreFilter3dOptions{}};
  const ViewedDirections viewed = seen_everywhere({0.0f, 0.0f, 1.0f});
  const BackprojectionVote3 v = check.run(s.plane, behind, s.valid, viewed);
  EXPECT_EQ(v.vote, Vote::kGlass);
  // Too few points: abstain.
  behind.resize(50);
  EXPECT_EQ(check.run(s.plane, behind, s.valid, viewed).vote, Vote::kAbstain);
}

TEST(Votes3d, BackprojectionAbstainsWhereTheSweepWasBlind) {
  // The mirror's image of the corner, but the sweep saw only the +x half-space (the corner
  // and its image lie at x < 2 seen from a sensor at x = 4): nothing can confirm or refute.
  const CornerScene s = corner_scene();
  const Eigen::Vector3f sensor(4.0f, 0.0f, 1.0f);
  ViewedDirections viewed;
  viewed.clear(sensor);
  for (int a = -80; a <= 80; ++a) {
    for (int e = -80; e <= 80; ++e) {
      const float az = static_cast<float>(a) * 0.0174533f, el = static_cast<float>(e) * 0.0174533f;
      viewed.add(sensor + Eigen::Vector3f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)));
    }
  }
  BackprojectionCheck check{PreFilter3dOptions{}};
  const BackprojectionVote3 v = check.run(s.plane, s.mirrored, s.valid, viewed);
  EXPECT_EQ(v.vote, Vote::kAbstain);
  EXPECT_LT(v.observed_share, 0.5f);
}

TEST(Votes3d, MajorityDecidesWithConfidence) {
  Votes3 v;
  v.intensity_factor.vote = Vote::kMirror;
  v.backprojection.vote = Vote::kMirror;
  v.variation.vote = Vote::kGlass;
  Decision d = decide(v);
  EXPECT_EQ(d.kind, ObjectKind::kMirror);
  EXPECT_NEAR(d.confidence, 1.0f / 3.0f, 1e-6f);
  v.variation.vote = Vote::kAbstain;
  EXPECT_NEAR(decide(v).confidence, 2.0f / 3.0f, 1e-6f);
  v.backprojection.vote = Vote::kGlass;
  EXPECT_EQ(decide(v).kind, ObjectKind::kUnknown);
}

TEST(Votes3d, ABlindBackprojectionLeavesTheSplitToAClearIntensityFactor) {
  // A mirror facing the rig shows its blind cone: the back-projection abstains (behind echoes
  // there, none checkable), the factor says mirror, the variation glass (one uniform wall).
  Votes3 v;
  v.intensity_factor.vote = Vote::kMirror;
  v.intensity_factor.value = 0.43f;
  v.backprojection.vote = Vote::kAbstain;
  v.backprojection.source_points = 1500;
  v.variation.vote = Vote::kGlass;
  PreFilter3dOptions o;  // threshold 1.0, ratio 2.0
  EXPECT_EQ(decide(v, o).kind, ObjectKind::kMirror);
  EXPECT_NEAR(decide(v, o).confidence, 1.0f / 3.0f, 1e-6f);
  EXPECT_EQ(decide(v).kind, ObjectKind::kUnknown);  // the plain majority
  v.intensity_factor.value = 0.7f;                   // not clear by a factor of 2
  EXPECT_EQ(decide(v, o).kind, ObjectKind::kUnknown);
  // A pane the same way round: clear glass.
  v.intensity_factor = {};
  v.intensity_factor.vote = Vote::kGlass;
  v.intensity_factor.value = 23.0f;
  v.variation.vote = Vote::kMirror;
  EXPECT_EQ(decide(v, o).kind, ObjectKind::kGlass);
  // Not blind (too few behind echoes to register: nothing seen behind it): no tie-break.
  v.backprojection.source_points = 0;
  EXPECT_EQ(decide(v, o).kind, ObjectKind::kUnknown);
  o.blind_factor_ratio = 0.0f;  // off
  v.backprojection.source_points = 1500;
  EXPECT_EQ(decide(v, o).kind, ObjectKind::kUnknown);
}

// --- Whole sweeps -------------------------------------------------------------------------------

TEST(Prefilter3d, FindsTheMirrorItsCornersAndClassifiesIt) {
  const test3d::ConstructedSweep& s = mirror_sweep();
  Prefilter3d filter{PreFilter3dOptions{}};
  Prefilter3dResult r;
  filter.filter(s.sweep, kRobotAtOrigin, r);
  for (const auto& o : r.objects) print(o);
  ASSERT_EQ(r.objects.size(), 1u);
  const Object3d& mirror = r.objects[0];
  expect_corners_near(mirror.corners, test3d::mirror_60x40(), 0.02f);
  EXPECT_NEAR(mirror.rect.width_m, 0.6f, 0.03f);
  EXPECT_NEAR(mirror.rect.height_m, 0.4f, 0.03f);
  EXPECT_EQ(mirror.kind, ObjectKind::kMirror);
  EXPECT_TRUE(mirror.votes.backprojection.converged);
  EXPECT_EQ(mirror.votes.backprojection.vote, Vote::kMirror);
  EXPECT_LT(mirror.votes.backprojection.rotation_rad, 0.05f);
  EXPECT_EQ(mirror.votes.intensity_factor.vote, Vote::kMirror);
  EXPECT_EQ(mirror.votes.variation.vote, Vote::kMirror);
  // The phantom room behind it is held back, the mirror's own echoes are its surface.
  // The phantom room behind it is held back (what the outlier filter left of its sparse rim),
  // none of it goes to mapping; the mirror's own echoes are its surface.
  EXPECT_GT(share(s, r, Truth::kMirrored, EchoLabel::kAffected), 0.9);
  EXPECT_LT(share(s, r, Truth::kMirrored, EchoLabel::kValid), 0.005);
  EXPECT_GT(share(s, r, Truth::kMirrorSurface, EchoLabel::kSurface), 0.95);
  EXPECT_GT(share(s, r, Truth::kReal, EchoLabel::kValid), 0.5);  // far walls: sparse at 120 lines
  EXPECT_LT(share(s, r, Truth::kReal, EchoLabel::kAffected) + share(s, r, Truth::kReal, EchoLabel::kSurface), 0.01);
}

TEST(Prefilter3d, MergesTheMirrorSplitByAPoleIntoOneObject) {
  // A 9 cm pole 1.5 m in front casts a ~13 cm shadow across the mirror: more than the cluster
  // tolerance (two clusters), less than the merge gap (one object).
  test3d::Scene scene = test3d::mirror_scene();
  scene.add_box({1.46, -0.045, 0.0}, {1.5, 0.045, 2.4}, test3d::Material::kDiffuse, 0.6);
  const test3d::ConstructedSweep s = test3d::render(scene);
  Prefilter3d filter{PreFilter3dOptions{}};
  Prefilter3dResult r;
  filter.filter(s.sweep, kRobotAtOrigin, r);
  for (const auto& o : r.objects) print(o);
  EXPECT_GE(r.counters.clusters, 2u);
  EXPECT_GE(r.counters.merged_planes, 1u);
  ASSERT_EQ(r.objects.size(), 1u);
  expect_corners_near(r.objects[0].corners, test3d::mirror_60x40(), 0.02f);
  EXPECT_EQ(r.objects[0].kind, ObjectKind::kMirror);
  // The pole stands in front of the mirror, inside its cone: valid.
  int pole = 0, pole_valid = 0;
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    const auto& p = s.sweep.points[i];
    if (s.truth[i] != Truth::kReal || !(p.x > 1.45f && p.x < 1.51f && std::abs(p.y) < 0.05f)) continue;
    if (VisionCone(s.sweep.origin.cast<float>(), r.objects[0].rect).contains({p.x, p.y, p.z})) {
      ++pole;
      pole_valid += r.labels[i] == EchoLabel::kValid;
    }
  }
  EXPECT_GT(pole, 10);
  EXPECT_EQ(pole_valid, pole);
}

TEST(Prefilter3d, GlassPaneWithTheWallBehindIsGlass) {
  const test3d::ConstructedSweep& s = glass_sweep();
  Prefilter3d filter{PreFilter3dOptions{}};
  Prefilter3dResult r;
  filter.filter(s.sweep, kRobotAtOrigin, r);
  for (const auto& o : r.objects) print(o);
  ASSERT_EQ(r.objects.size(), 1u);
  const Object3d& pane = r.objects[0];
  EXPECT_EQ(pane.kind, ObjectKind::kGlass);
  EXPECT_EQ(pane.votes.intensity_factor.vote, Vote::kGlass);
  EXPECT_EQ(pane.votes.backprojection.vote, Vote::kGlass);
  EXPECT_EQ(pane.votes.variation.vote, Vote::kGlass);
  expect_corners_near(pane.corners, test3d::glass_80x100(), 0.03f);
  EXPECT_GT(share(s, r, Truth::kBehindGlass, EchoLabel::kAffected), 0.9);
  EXPECT_LT(share(s, r, Truth::kBehindGlass, EchoLabel::kValid), 0.005);
  EXPECT_GT(share(s, r, Truth::kGlassSurface, EchoLabel::kSurface), 0.95);
}

TEST(Prefilter3d, RoomWithoutReflectorsHasNoObjects) {
  const test3d::ConstructedSweep& s = room_sweep();
  Prefilter3d filter{PreFilter3dOptions{}};
  Prefilter3dResult r;
  filter.filter(s.sweep, kRobotAtOrigin, r);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(r.counters.surface, 0u);
  EXPECT_EQ(r.counters.affected, 0u);
  EXPECT_GT(r.counters.valid, 0u);
  EXPECT_EQ(r.counters.valid + r.counters.invalid, r.counters.echoes);
}

TEST(Prefilter3d, BoxFilterRemovesTheRobotsBody) {
  const test3d::ConstructedSweep& s = room_sweep();
  ASSERT_GT(std::count(s.truth.begin(), s.truth.end(), Truth::kBody), 1000);
  Prefilter3d filter{PreFilter3dOptions{}};
  Prefilter3dResult r;
  filter.filter(s.sweep, kRobotAtOrigin, r);
  EXPECT_EQ(share(s, r, Truth::kBody, EchoLabel::kInvalid), 1.0);
  EXPECT_GT(r.counters.robot_body, 0u);
  // The robot elsewhere: its box moves with the pose, the body's echoes are kept.
  const sweep::FixedPose away(slam::Pose2{1.0, 1.0, 0.7});
  filter.filter(s.sweep, away, r);
  EXPECT_LT(share(s, r, Truth::kBody, EchoLabel::kInvalid), 0.5);
}

TEST(Prefilter3d, SameInputSameOutput) {
  const test3d::ConstructedSweep& mirror = mirror_sweep();
  const test3d::ConstructedSweep& glass = glass_sweep();
  Prefilter3d reused{PreFilter3dOptions{}};
  Prefilter3dResult first, other, again;
  // `first` from a fresh instance; `again` after the buffers held another sweep.
  reused.filter(mirror.sweep, kRobotAtOrigin, first);
  reused.filter(glass.sweep, kRobotAtOrigin, other);  // buffers now hold another sweep
  reused.filter(mirror.sweep, kRobotAtOrigin, again);
  for (const Prefilter3dResult* r : {&again}) {
    EXPECT_EQ(r->labels, first.labels);
    EXPECT_EQ(r->object, first.object);
    ASSERT_EQ(r->objects.size(), first.objects.size());
    for (std::size_t i = 0; i < first.objects.size(); ++i) {
      for (std::size_t c = 0; c < 4; ++c) EXPECT_EQ(r->objects[i].corners[c], first.objects[i].corners[c]);
      EXPECT_EQ(r->objects[i].votes.backprojection.fitness, first.objects[i].votes.backprojection.fitness);
      EXPECT_EQ(r->objects[i].votes.intensity_factor.value, first.objects[i].votes.intensity_factor.value);
    }
  }
}

}  // namespace
}  // namespace refmap::pipeline::prefilter3d
