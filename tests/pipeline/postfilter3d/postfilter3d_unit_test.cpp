// The 3D Post-Filter's parts on constructed inputs whose answers are known by construction: the
// options' messages, the history's bookkeeping, the merge rule, the extent, and each map edit.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/postfilter3d/postfilter3d.hpp"
#include "slam/map3d/occupancy_map3d.hpp"

namespace refmap::pipeline::postfilter3d {
namespace {

struct Echo {
  Eigen::Vector3f point;
  EchoLabel label;
  int object = -1;
  float intensity = 1000.0f;
  std::uint16_t line = 0;
};

// One sweep of one line, one echo per beam, seen from `origin`, with the Pre-Filter's labels and
// objects given.
struct Constructed {
  sweep::Sweep sweep;
  prefilter3d::Prefilter3dResult result;
};

Constructed make_sweep(std::int64_t index, const Eigen::Vector3f& origin, const std::vector<Echo>& echoes,
                       const std::vector<prefilter3d::PlaneRect>& objects) {
  Constructed c;
  c.sweep.index = index;
  c.sweep.start_ns = index * 3'000'000'000LL;
  c.sweep.end_ns = c.sweep.start_ns + 3'000'000'000LL;
  c.sweep.origin = origin.cast<double>();
  c.sweep.lines = 1;
  c.sweep.beams = static_cast<int>(echoes.size());
  c.sweep.points.resize(echoes.size() * kMaxEchoesPerBeam);
  c.result.labels.assign(c.sweep.points.size(), EchoLabel::kInvalid);
  c.result.object.assign(c.sweep.points.size(), -1);
  for (std::size_t i = 0; i < echoes.size(); ++i) {
    sweep::SweepPoint& p = c.sweep.points[i * kMaxEchoesPerBeam];
    p.x = echoes[i].point.x();
    p.y = echoes[i].point.y();
    p.z = echoes[i].point.z();
    p.range = (echoes[i].point - origin).norm();
    p.intensity = echoes[i].intensity;
    p.beam = static_cast<std::uint16_t>(i);
    p.line = echoes[i].line;
    c.result.labels[i * kMaxEchoesPerBeam] = echoes[i].label;
    c.result.object[i * kMaxEchoesPerBeam] = static_cast<std::int16_t>(echoes[i].object);
  }
  for (std::size_t o = 0; o < objects.size(); ++o) {
    prefilter3d::Object3d obj;
    obj.id = static_cast<int>(o);
    obj.rect = objects[o];
    obj.corners = objects[o].corners();
    c.result.objects.push_back(obj);
  }
  return c;
}

// A rectangle in the plane x = `x` facing -x (towards an origin at smaller x).
prefilter3d::PlaneRect rect_at_x(float x, float y, float z, float width, float height) {
  prefilter3d::PlaneRect r;
  r.centre = {x, y, z};
  r.normal = {-1.0f, 0.0f, 0.0f};
  r.u = {0.0f, -1.0f, 0.0f};
  r.v = {0.0f, 0.0f, 1.0f};
  r.width_m = width;
  r.height_m = height;
  return r;
}

// A mirror 0.6 x 0.4 m in x = 5 about (5, 0, 0.5) seen from the origin (0, 0, 0.5): surface echoes
// on it (2 cm grid), the folded beams' echoes 3 m beyond it, and the wall x = 5.02 around it.
std::vector<Echo> mirror_echoes(const Eigen::Vector3f& origin, float y0 = 0.0f) {
  std::vector<Echo> echoes;
  for (float y = y0 - 0.59f; y <= y0 + 0.591f; y += 0.02f) {
    for (float z = 0.11f; z <= 0.891f; z += 0.02f) {
      const bool on_mirror = std::abs(y - y0) < 0.3f && std::abs(z - 0.5f) < 0.2f;
      if (on_mirror) {
        const Eigen::Vector3f hit(5.0f, y, z);
        echoes.push_back({hit, EchoLabel::kSurface, 0, 5000.0f});
        echoes.push_back({origin + (hit - origin) * 1.6f, EchoLabel::kAffected, 0, 500.0f});
      } else {
        const Eigen::Vector3f wall(5.02f, y, z);
        echoes.push_back({origin + (wall - origin), EchoLabel::kValid, -1, 800.0f});
      }
    }
  }
  return echoes;
}

TEST(PostFilter3dOptions, DefaultsAreValidAndProblemsNameTheirKey) {
  PostFilter3dOptions o;
  EXPECT_EQ(o.validate(), std::nullopt);
  o.classify.icp_max_fitness = -1.0f;
  ASSERT_TRUE(o.validate());
  EXPECT_EQ(o.validate()->rfind("postfilter3d.icp_max_fitness = -1", 0), 0u) << *o.validate();
  o = {};
  o.merge_gap_m = -0.5f;
  ASSERT_TRUE(o.validate());
  EXPECT_EQ(o.validate()->rfind("postfilter3d.merge_gap_m = -0.5", 0), 0u) << *o.validate();
  o = {};
  o.max_sweeps = 0;
  EXPECT_EQ(o.validate()->rfind("postfilter3d.max_sweeps", 0), 0u);
}

TEST(SweepHistory3d, KeepsSweepsByIndexOnceAndBoundsTheirCount) {
  PostFilter3dOptions o;
  o.max_sweeps = 2;
  SweepHistory3d h(o);
  const Eigen::Vector3f origin(0, 0, 0.5f);
  const auto a = make_sweep(7, origin, {{{3, 0, 0.5f}, EchoLabel::kValid}}, {});
  const auto b = make_sweep(5, origin, {{{3, 1, 0.5f}, EchoLabel::kValid}}, {});
  const auto c = make_sweep(9, origin, {{{3, 2, 0.5f}, EchoLabel::kValid}}, {});
  EXPECT_TRUE(h.add(a.sweep, a.result));
  EXPECT_FALSE(h.add(a.sweep, a.result));  // the same index again
  EXPECT_TRUE(h.add(b.sweep, b.result));
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h.sweeps()[0].index, 5);  // sorted, not in arrival order
  EXPECT_TRUE(h.add(c.sweep, c.result));
  ASSERT_EQ(h.size(), 2u);  // the oldest went
  EXPECT_EQ(h.sweeps()[0].index, 7);
  EXPECT_EQ(h.memory().dropped_sweeps, 1u);
  // Valid echoes away from any object feed the grid only; the grid keeps the dropped sweep's.
  EXPECT_TRUE(h.sweeps()[0].points.empty());
  EXPECT_TRUE(h.near_valid({3, 1, 0.5f}));
  EXPECT_FALSE(h.near_valid({3, 1, 1.5f}));
  EXPECT_EQ(h.valid_centroids().size(), 3u);
}

TEST(SweepHistory3d, KeepsValidEchoesOnlyWhereTheirBeamWentThroughAnObject) {
  const Eigen::Vector3f origin(0, 0, 0.5f);
  const auto mirror = rect_at_x(5, 0, 0.5f, 0.6f, 0.4f);
  const auto s = make_sweep(1, origin,
                            {{{8.0f, 0.0f, 0.5f}, EchoLabel::kValid},     // behind the mirror: kept
                             {{5.02f, 0.5f, 0.5f}, EchoLabel::kValid},    // the wall beside it: kept
                             {{5.02f, 3.0f, 0.5f}, EchoLabel::kValid},    // far aside: grid only
                             {{8.0f, 0.1f, 0.5f}, EchoLabel::kInvalid}},  // outlier behind it: kept
                            {mirror});
  SweepHistory3d h;
  h.add(s.sweep, s.result);
  ASSERT_EQ(h.sweeps().size(), 1u);
  EXPECT_EQ(h.sweeps()[0].points.size(), 3u);
  EXPECT_EQ(h.sweeps()[0].valid_points, 3u);
}

TEST(PostFilter3d, MergesTheSamePlaneAcrossSweepsAndMeasuresItFromTheFoldedBeams) {
  SweepHistory3d h;
  const Eigen::Vector3f o1(0, 0, 0.5f), o2(0.5f, 0.2f, 0.5f);
  // The Pre-Filter saw only parts of it (its echo window), a little off.
  const auto a = make_sweep(1, o1, mirror_echoes(o1), {rect_at_x(5.01f, 0.05f, 0.5f, 0.4f, 0.3f)});
  const auto b = make_sweep(2, o2, mirror_echoes(o2), {rect_at_x(4.99f, -0.05f, 0.48f, 0.45f, 0.3f)});
  h.add(a.sweep, a.result);
  h.add(b.sweep, b.result);
  PostFilter3d pf;
  const auto objects = pf.run(h);
  ASSERT_EQ(objects.size(), 1u);
  const Classified3d& m = objects[0];
  EXPECT_EQ(m.id, 1u);
  EXPECT_EQ(m.sweeps, 2);
  EXPECT_EQ(m.sweep_indices, (std::vector<std::int64_t>{1, 2}));
  // The folded beams span the whole mirror; each edge halfway to the wall's first echo beyond
  // (2 cm grid: within a centimetre).
  EXPECT_NEAR(m.width_m, 0.60f, 0.011f);
  EXPECT_NEAR(m.height_m, 0.40f, 0.011f);
  EXPECT_NEAR(m.rect.centre.x(), 5.0f, 0.005f);
  EXPECT_NEAR(m.rect.centre.y(), 0.0f, 0.01f);
  EXPECT_NEAR(m.rect.centre.z(), 0.5f, 0.01f);
  EXPECT_GT(m.rect.normal.dot(Eigen::Vector3f(-1, 0, 0)), 0.999f);
  EXPECT_GT(m.behind_points, 0);
  EXPECT_GT(m.surface_points, 0);
  // The mirror's surface echo is brighter than what it shows: the intensity factor votes mirror.
  EXPECT_EQ(m.votes.intensity_factor.vote, postfilter::Vote::kMirror);
}

TEST(PostFilter3d, OneSweepWhosePoseWasOffDoesNotTiltTheMergedPlane) {
  // Three sweeps see the mirror x = 5 where it is; a fourth, its pose off as refmapd's driving
  // sweep of room-mirror-3d was, sees everything turned 4 deg about the vertical and 4.5 cm
  // nearer. Still the same plane by the merge rule (5 deg, 5 cm), a quarter of the echoes.
  const std::vector<Eigen::Vector3f> origins{{0, 0, 0.5f}, {0.3f, 0.1f, 0.5f}, {0.6f, -0.1f, 0.5f}, {0.9f, 0, 0.5f}};
  const Eigen::Matrix3f turn = Eigen::AngleAxisf(4.0f * 3.14159265f / 180.0f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Vector3f pivot(5.0f, 0.0f, 0.5f), shift(-0.045f, 0.0f, 0.0f);
  const auto off = [&](const Eigen::Vector3f& p) -> Eigen::Vector3f { return pivot + turn * (p - pivot) + shift; };
  const auto run = [&](float refit_inlier_m) {
    PostFilter3dOptions options;
    options.refit_inlier_m = refit_inlier_m;
    SweepHistory3d h(options);
    for (std::size_t i = 0; i < origins.size(); ++i) {
      std::vector<Echo> echoes = mirror_echoes(origins[i]);
      auto rect = rect_at_x(5.0f, 0.0f, 0.5f, 0.6f, 0.4f);
      Eigen::Vector3f origin = origins[i];
      if (i == 3) {
        for (Echo& e : echoes) e.point = off(e.point);
        origin = off(origin);
        rect.centre = off(rect.centre);
        rect.normal = turn * rect.normal;
        rect.u = turn * rect.u;
      }
      const auto s = make_sweep(static_cast<std::int64_t>(i + 1), origin, echoes, {rect});
      h.add(s.sweep, s.result);
    }
    PostFilter3d pf(options);
    return pf.run(h);
  };
  const auto refitted = run(0.02f);
  ASSERT_EQ(refitted.size(), 1u);
  EXPECT_EQ(refitted[0].sweeps, 4);
  EXPECT_GT(refitted[0].rect.normal.dot(Eigen::Vector3f(-1, 0, 0)), std::cos(0.1f * 3.14159265f / 180.0f));
  EXPECT_NEAR(refitted[0].rect.centre.x(), 5.0f, 0.002f);
  // One least-squares fit over all of them is pulled off (folding a point 6 m down the path
  // 2 x 6 m x that error away).
  const auto plain = run(0.0f);
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_LT(plain[0].rect.normal.dot(Eigen::Vector3f(-1, 0, 0)), std::cos(0.5f * 3.14159265f / 180.0f));
}

TEST(PostFilter3d, AStoppedBeamOnTheEdgesOwnLineDoesNotPullTheEdgeIn) {
  // The mirror 0.6 x 0.4 m in x = 5 (z 0.3-0.7) seen from (0, 0, 0.5) by scan lines 4 cm apart
  // in z (rows at 0.28, 0.32, ..., 0.72): the truth edges lie halfway between the last folded
  // row and the first stopped one. On each edge row one beam stops on the wall just beyond the
  // folded ones (it grazed the edge), as in refmapd's run of room-mirror-3d, where mirror 2
  // came out 2.3 cm short that way. Only the next line says where between two lines the edge is.
  const Eigen::Vector3f origin(0.0f, 0.0f, 0.5f);
  std::vector<Echo> echoes;
  std::vector<std::uint16_t> lines;
  for (int row = 0; row <= 11; ++row) {
    const float z = 0.28f + 0.04f * static_cast<float>(row);
    for (float y = -0.59f; y <= 0.591f; y += 0.02f) {
      const bool on_mirror = std::abs(y) < 0.3f && z > 0.3f && z < 0.7f;
      if (on_mirror) {
        const Eigen::Vector3f hit(5.0f, y, z);
        echoes.push_back({hit, EchoLabel::kSurface, 0, 5000.0f});
        echoes.push_back({origin + (hit - origin) * 1.6f, EchoLabel::kAffected, 0, 500.0f});
        lines.insert(lines.end(), 2, static_cast<std::uint16_t>(row));
      } else {
        echoes.push_back({Eigen::Vector3f(5.02f, y, z), EchoLabel::kValid, -1, 800.0f});
        lines.push_back(static_cast<std::uint16_t>(row));
      }
    }
    if (row == 1 || row == 10) {  // the edge rows: a grazing beam stopped 5 mm beyond the edge row
      echoes.push_back({Eigen::Vector3f(5.02f, 0.01f, z + (row == 1 ? -0.005f : 0.005f)), EchoLabel::kValid, -1, 800.0f});
      lines.push_back(static_cast<std::uint16_t>(row));
    }
  }
  auto s = make_sweep(1, origin, echoes, {rect_at_x(5.0f, 0.0f, 0.5f, 0.6f, 0.4f)});
  for (std::size_t i = 0; i < lines.size(); ++i) s.sweep.points[i * kMaxEchoesPerBeam].line = lines[i];
  SweepHistory3d h;
  h.add(s.sweep, s.result);
  PostFilter3d pf;
  const auto objects = pf.run(h);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_NEAR(objects[0].height_m, 0.40f, 0.005f);  // the grazing beams counted: 0.365
  EXPECT_NEAR(objects[0].rect.centre.z(), 0.5f, 0.005f);
}

// bedroom-standing-3d's wardrobe mirror: a 0.6 x 0.4 m mirror in x = 5 about (5, 0, 0.5) on the
// front of a cabinet that ends 0.3 m beyond each of its sides (y = +-0.6); past the cabinet, the
// wall 0.6 m behind its front. The beams past the cabinet's ends cross the mirror's plane and end
// deep behind it, inside the grown rectangle, but the cabinet's front lies between them and the
// mirror: they are not the mirror's. The mirror's own surface echoes outside the Pre-Filter's
// rectangle (valid, on the plane, their beams folded too) are no such solid part. Each row of
// echoes is a scan line of its own.
TEST(PostFilter3d, BeamsPastTheEndOfWhatTheMirrorHangsOnDoNotWidenIt) {
  const Eigen::Vector3f origin(0, 0, 0.5f);
  std::vector<Echo> echoes;
  std::uint16_t line = 0;
  for (float z = 0.11f; z <= 0.891f; z += 0.02f, ++line) {
    for (float y = -0.79f; y <= 0.791f; y += 0.02f) {
      const Eigen::Vector3f hit(5.0f, y, z);
      if (std::abs(y) < 0.3f && std::abs(z - 0.5f) < 0.2f) {
        // Outside the Pre-Filter's rectangle its surface echoes are valid ones on the plane.
        const bool claimed = std::abs(y) < 0.2f && std::abs(z - 0.5f) < 0.15f;
        echoes.push_back({hit, claimed ? EchoLabel::kSurface : EchoLabel::kValid, claimed ? 0 : -1, 5000.0f, line});
        echoes.push_back({origin + (hit - origin) * 1.6f, EchoLabel::kAffected, 0, 500.0f, line});
      } else if (std::abs(y) < 0.6f) {
        echoes.push_back({hit, EchoLabel::kValid, -1, 800.0f, line});  // the cabinet's front
      } else {
        echoes.push_back({origin + (hit - origin) * (5.6f / 5.0f), EchoLabel::kValid, -1, 800.0f, line});
      }
    }
  }
  SweepHistory3d h;
  const auto a = make_sweep(1, origin, echoes, {rect_at_x(5.0f, 0.0f, 0.5f, 0.4f, 0.3f)});
  h.add(a.sweep, a.result);
  PostFilter3d pf;
  const auto objects = pf.run(h);
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_NEAR(objects[0].width_m, 0.60f, 0.011f) << "the grown rectangle reaches y = +-0.7";
  EXPECT_NEAR(objects[0].rect.centre.y(), 0.0f, 0.01f);
  EXPECT_NEAR(objects[0].height_m, 0.40f, 0.011f);
}

TEST(PostFilter3d, TwoPlanesApartAreTwoObjects) {
  SweepHistory3d h;
  const Eigen::Vector3f o(0, 0, 0.5f);
  std::vector<Echo> echoes = mirror_echoes(o, 0.0f);
  for (Echo& e : echoes) e.object = e.object >= 0 ? 0 : -1;
  std::vector<Echo> second = mirror_echoes(o, 2.0f);  // the same wall, 2 m aside: too far to merge
  for (Echo& e : second) e.object = e.object >= 0 ? 1 : -1;
  echoes.insert(echoes.end(), second.begin(), second.end());
  const auto s = make_sweep(1, o, echoes, {rect_at_x(5, 0, 0.5f, 0.6f, 0.4f), rect_at_x(5, 2.0f, 0.5f, 0.6f, 0.4f)});
  h.add(s.sweep, s.result);
  PostFilter3d pf;
  const auto objects = pf.run(h);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_NEAR(objects[0].rect.centre.y(), 0.0f, 0.02f);
  EXPECT_NEAR(objects[1].rect.centre.y(), 2.0f, 0.02f);
  EXPECT_EQ(objects[1].id, 2u);
  EXPECT_TRUE(PostFilter3d().run(SweepHistory3d()).empty());
}

Classified3d classified(ObjectKind kind, const prefilter3d::PlaneRect& r) {
  Classified3d c;
  c.id = 1;
  c.kind = kind;
  c.rect = r;
  c.corners = r.corners();
  c.width_m = r.width_m;
  c.height_m = r.height_m;
  return c;
}

TEST(MapUpdate3d, MirrorClearsBehindPutsTheFoldedEchoesBackAndInsertsItsSurface) {
  const Eigen::Vector3f origin(0, 0, 0.5f);
  const auto mirror = rect_at_x(5, 0, 0.5f, 0.6f, 0.4f);
  // A phantom 3 m behind the mirror, mapped (as a sweep before the Pre-Filter knew it would be).
  const Eigen::Vector3f hit(5.0f, 0.1f, 0.5f);
  const Eigen::Vector3f phantom = origin + (hit - origin).normalized() * 8.0f;
  const auto s = make_sweep(1, origin, {{phantom, EchoLabel::kAffected, 0}}, {mirror});
  SweepHistory3d h;
  h.add(s.sweep, s.result);
  slam3d::OccupancyMap3d map;
  const std::vector<Eigen::Vector3f> mapped{phantom, Eigen::Vector3f(3.0f, 1.5f, 0.5f)};
  map.insert_sweep(mapped, origin.cast<double>());
  ASSERT_TRUE(map.occupied(phantom.cast<double>()));

  const MapUpdate3dStats u = apply_map_update({classified(ObjectKind::kMirror, mirror)}, h, map, {});
  EXPECT_FALSE(map.occupied(phantom.cast<double>()));            // cleared
  EXPECT_TRUE(map.occupied(Eigen::Vector3d(3.0, 1.5, 0.5)));     // not behind it: untouched
  const Eigen::Vector3f real = prefilter3d::reflect_across(mirror, phantom);  // where it really is
  EXPECT_NEAR(real.x(), 2.0f, 0.01f);
  EXPECT_TRUE(map.occupied(real.cast<double>()));
  EXPECT_TRUE(map.occupied(Eigen::Vector3d(5.0, 0.0, 0.5)));     // the surface
  EXPECT_GT(u.cleared_voxels, 0u);
  EXPECT_EQ(u.reflected_points, 1u);
  EXPECT_GT(u.surface_voxels, 0u);
  EXPECT_EQ(u.glass_points, 0u);
}

TEST(MapUpdate3d, GlassKeepsWhatIsBehindItAndInsertsTheHeldBackEchoes) {
  const Eigen::Vector3f origin(0, 0, 0.5f);
  const auto pane = rect_at_x(5, 0, 0.5f, 0.6f, 0.4f);
  const Eigen::Vector3f seen_before(8.0f, 0.2f, 0.5f);   // behind it, mapped directly earlier
  const Eigen::Vector3f held_back(8.0f, -0.1f, 0.55f);   // behind it, held back by the Pre-Filter
  const auto s = make_sweep(1, origin, {{held_back, EchoLabel::kAffected, 0}}, {pane});
  SweepHistory3d h;
  h.add(s.sweep, s.result);
  slam3d::OccupancyMap3d map;
  const std::vector<Eigen::Vector3f> mapped{seen_before};
  map.insert_sweep(mapped, origin.cast<double>());
  ASSERT_FALSE(map.occupied(held_back.cast<double>()));

  const MapUpdate3dStats u = apply_map_update({classified(ObjectKind::kGlass, pane)}, h, map, {});
  EXPECT_TRUE(map.occupied(seen_before.cast<double>()));
  EXPECT_TRUE(map.occupied(held_back.cast<double>()));
  EXPECT_TRUE(map.occupied(Eigen::Vector3d(5.0, 0.0, 0.5)));
  EXPECT_EQ(u.cleared_voxels, 0u);
  EXPECT_EQ(u.glass_points, 1u);
  EXPECT_EQ(u.reflected_points, 0u);
}

TEST(MapUpdate3d, UnknownObjectsAreLeftAlone) {
  const Eigen::Vector3f origin(0, 0, 0.5f);
  const auto r = rect_at_x(5, 0, 0.5f, 0.6f, 0.4f);
  const Eigen::Vector3f behind(8.0f, 0.1f, 0.5f);
  const auto s = make_sweep(1, origin, {{behind, EchoLabel::kAffected, 0}}, {r});
  SweepHistory3d h;
  h.add(s.sweep, s.result);
  slam3d::OccupancyMap3d map;
  const std::vector<Eigen::Vector3f> mapped{behind};
  map.insert_sweep(mapped, origin.cast<double>());
  const std::size_t before = map.occupied_voxels();
  const MapUpdate3dStats u = apply_map_update({classified(ObjectKind::kUnknown, r)}, h, map, {});
  EXPECT_EQ(map.occupied_voxels(), before);
  EXPECT_EQ(u.cleared_voxels + u.surface_voxels + u.reflected_points + u.glass_points, 0u);
}

TEST(LineOrigins, StandingRobotGivesTheMountAboveItsPose) {
  sweep::Sweep s;
  s.lines = 2;
  s.beams = 1;
  s.points.resize(2 * kMaxEchoesPerBeam);
  s.points[0].range = 1.0f;
  s.points[kMaxEchoesPerBeam].range = 1.0f;
  s.end_ns = 1'000'000'000;
  s.points[kMaxEchoesPerBeam].time_ns = s.end_ns;
  const sweep::FixedPose pose(slam::Pose2{2.0, 3.0, 0.5});
  sweep::RigExtrinsics rig;
  rig.mount = {0.1, 0.0, 0.5};
  const auto origins = line_origins(s, pose, rig);
  ASSERT_EQ(origins.size(), 2u);
  for (const auto& o : origins) {
    EXPECT_NEAR(o.x(), 2.0 + 0.1 * std::cos(0.5), 1e-9);
    EXPECT_NEAR(o.y(), 3.0 + 0.1 * std::sin(0.5), 1e-9);
    EXPECT_NEAR(o.z(), 0.5, 1e-9);
  }
}

}  // namespace
}  // namespace refmap::pipeline::postfilter3d
