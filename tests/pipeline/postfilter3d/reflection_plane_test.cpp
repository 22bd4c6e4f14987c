// The plane mirrored echoes are folded back across (reflection_plane.hpp) and its use in the map
// update, on constructed inputs: a wall seen directly, the same wall seen in a mirror whose true
// plane is known, and a mirror plane estimate with a known error.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/postfilter3d/postfilter3d.hpp"
#include "pipeline/postfilter3d/reflection_plane.hpp"
#include "slam/map3d/occupancy_map3d.hpp"

namespace refmap::pipeline::postfilter3d {
namespace {

using prefilter3d::PlaneRect;
using prefilter3d::reflect_across;

constexpr float kDeg = 3.14159265f / 180.0f;

// A 60 x 40 cm mirror about `centre` facing -x, leaning back `tilt` (room-mirror-3d's: 7.9 deg),
// turned by `yaw` about the vertical.
PlaneRect mirror(const Eigen::Vector3f& centre, float tilt, float yaw = 0.0f) {
  PlaneRect r;
  r.centre = centre;
  const Eigen::Vector3f n(-std::cos(tilt), 0.0f, std::sin(tilt));
  const Eigen::Matrix3f turn = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  r.normal = turn * n;
  r.u = turn * Eigen::Vector3f(0.0f, -1.0f, 0.0f);
  r.v = r.normal.cross(r.u);
  r.width_m = 0.6f;
  r.height_m = 0.4f;
  return r;
}

// The wall x = `x` seen directly, as the valid grid keeps it: one point per 5 cm cell.
std::vector<Eigen::Vector3f> wall(float x, float y_lo, float y_hi, float z_lo, float z_hi) {
  std::vector<Eigen::Vector3f> out;
  for (float y = y_lo; y <= y_hi + 1e-4f; y += 0.05f)
    for (float z = z_lo; z <= z_hi + 1e-4f; z += 0.05f) out.emplace_back(x, y, z);
  return out;
}

// What the true mirror shows of that wall: each wall point's echo down the folded path (behind
// the mirror, where the scanner measures it), 2 cm apart.
std::vector<Eigen::Vector3f> folded(const PlaneRect& truth, float x, float y_lo, float y_hi, float z_lo, float z_hi) {
  std::vector<Eigen::Vector3f> out;
  for (float y = y_lo; y <= y_hi + 1e-4f; y += 0.02f)
    for (float z = z_lo; z <= z_hi + 1e-4f; z += 0.02f) out.push_back(reflect_across(truth, {x, y, z}));
  return out;
}

float max_off_wall(const PlaneRect& fold, const std::vector<Eigen::Vector3f>& echoes, float x) {
  float worst = 0.0f;
  for (const auto& e : echoes) worst = std::max(worst, std::abs(reflect_across(fold, e).x() - x));
  return worst;
}

TEST(ReflectionPlane, AFoldedWallGoesBackOntoTheWallSeenDirectly) {
  // room-mirror-3d's geometry: the mirror ~6 m from the wall it shows. The estimate is off as the
  // daemon's was (1.4 deg in yaw, 0.6 deg in tilt, 1.5 cm along the normal).
  const PlaneRect truth = mirror({6.0f, 0.0f, 0.2f}, 7.9f * kDeg);
  PlaneRect estimate = mirror({6.0f, 0.0f, 0.2f}, 8.5f * kDeg, 1.4f * kDeg);
  estimate.centre += 0.015f * estimate.normal;
  const auto direct = wall(0.0f, -2.0f, 2.0f, 0.0f, 2.4f);
  const auto echoes = folded(truth, 0.0f, -1.1f, 1.1f, 0.4f, 2.0f);
  // Folded across the estimate, the wall lands up to ~8 cm off itself (3 voxels).
  ASSERT_GT(max_off_wall(estimate, echoes, 0.0f), 0.05f);

  const ReflectionFit fit = fit_reflection_plane(estimate, echoes, direct);
  ASSERT_TRUE(fit.refined);
  EXPECT_LT(max_off_wall(fit.rect, echoes, 0.0f), 0.005f);
  EXPECT_LT(std::acos(std::min(1.0f, fit.rect.normal.dot(truth.normal))), 0.05f * kDeg);
  EXPECT_NEAR(truth.signed_distance(fit.rect.centre), 0.0f, 0.002f);
  EXPECT_NEAR(fit.angle_rad, std::acos(estimate.normal.dot(truth.normal)), 0.05f * kDeg);
  EXPECT_LT(fit.rms_after_m, 0.002f);
  EXPECT_GT(fit.rms_before_m, 0.02f);
  // The extent and axes stay the mirror's own.
  EXPECT_FLOAT_EQ(fit.rect.width_m, 0.6f);
  EXPECT_FLOAT_EQ(fit.rect.height_m, 0.4f);
  EXPECT_NEAR(fit.rect.u.dot(fit.rect.normal), 0.0f, 1e-5f);
  EXPECT_NEAR(fit.rect.v.dot(fit.rect.u), 0.0f, 1e-5f);
  EXPECT_GT(fit.rect.v.z(), 0.9f);
}

TEST(ReflectionPlane, KeepsTheMirrorsPlaneWhereNothingWasSeenDirectlyOrTheFitWouldGoTooFar) {
  const PlaneRect truth = mirror({6.0f, 0.0f, 0.2f}, 7.9f * kDeg);
  const auto echoes = folded(truth, 0.0f, -1.1f, 1.1f, 0.4f, 2.0f);
  // What the mirror shows was never seen directly (the valid points are elsewhere).
  const ReflectionFit unseen = fit_reflection_plane(truth, echoes, wall(-3.0f, -2.0f, 2.0f, 0.0f, 2.4f));
  EXPECT_FALSE(unseen.refined);
  EXPECT_EQ(unseen.rect.normal, truth.normal);
  EXPECT_EQ(unseen.rect.centre, truth.centre);
  // Too few echoes.
  const std::vector<Eigen::Vector3f> few(echoes.begin(), echoes.begin() + 20);
  EXPECT_FALSE(fit_reflection_plane(truth, few, wall(0.0f, -2.0f, 2.0f, 0.0f, 2.4f)).refined);
  // The echoes would need the plane moved farther than allowed (4 cm, 2 cm at most here).
  PlaneRect shifted = truth;
  shifted.centre += 0.04f * truth.normal;
  ReflectionFitOptions tight;
  tight.max_offset_m = 0.02f;
  const ReflectionFit far = fit_reflection_plane(shifted, echoes, wall(0.0f, -2.0f, 2.0f, 0.0f, 2.4f), tight);
  EXPECT_FALSE(far.refined);
  EXPECT_EQ(far.rect.centre, shifted.centre);
  // Allowed: it moves back onto the truth.
  const ReflectionFit near = fit_reflection_plane(shifted, echoes, wall(0.0f, -2.0f, 2.0f, 0.0f, 2.4f));
  ASSERT_TRUE(near.refined);
  EXPECT_NEAR(near.offset_m, -0.04f, 0.002f);
}

// One sweep of one line from `origin`: the wall seen directly (valid) and the mirror's folded
// echoes (affected, of its object 0).
struct OneSweep {
  sweep::Sweep sweep;
  prefilter3d::Prefilter3dResult result;
};

OneSweep make_sweep(const Eigen::Vector3f& origin, const std::vector<Eigen::Vector3f>& valid,
                    const std::vector<Eigen::Vector3f>& affected, const PlaneRect& object) {
  OneSweep s;
  s.sweep.index = 1;
  s.sweep.end_ns = 3'000'000'000LL;
  s.sweep.origin = origin.cast<double>();
  s.sweep.lines = 1;
  s.sweep.beams = static_cast<int>(valid.size() + affected.size());
  s.sweep.points.resize(static_cast<std::size_t>(s.sweep.beams) * kMaxEchoesPerBeam);
  s.result.labels.assign(s.sweep.points.size(), EchoLabel::kInvalid);
  s.result.object.assign(s.sweep.points.size(), -1);
  std::size_t beam = 0;
  const auto put = [&](const Eigen::Vector3f& p, EchoLabel label, int obj) {
    const std::size_t i = beam * kMaxEchoesPerBeam;
    s.sweep.points[i].x = p.x();
    s.sweep.points[i].y = p.y();
    s.sweep.points[i].z = p.z();
    s.sweep.points[i].range = (p - origin).norm();
    s.sweep.points[i].intensity = 1000.0f;
    s.sweep.points[i].beam = static_cast<std::uint16_t>(beam);
    s.result.labels[i] = label;
    s.result.object[i] = static_cast<std::int16_t>(obj);
    ++beam;
  };
  for (const auto& p : valid) put(p, EchoLabel::kValid, -1);
  for (const auto& p : affected) put(p, EchoLabel::kAffected, 0);
  prefilter3d::Object3d o;
  o.rect = object;
  o.corners = object.corners();
  s.result.objects.push_back(o);
  return s;
}

Classified3d classified_mirror(const PlaneRect& r) {
  Classified3d c;
  c.id = 1;
  c.kind = ObjectKind::kMirror;
  c.rect = r;
  c.corners = r.corners();
  c.width_m = r.width_m;
  c.height_m = r.height_m;
  return c;
}

// Occupied voxels farther than `tolerance` from the wall x = `x`, in the mirror's view of it.
std::size_t off_wall_voxels(const slam3d::OccupancyMap3d& map, float x, float tolerance) {
  std::size_t n = 0;
  for (const Eigen::Vector3f& v : map.occupied_voxel_centres()) {
    if (v.x() < 3.0f && v.z() > 0.2f && std::abs(v.x() - x) > tolerance) ++n;
  }
  return n;
}

TEST(MapUpdate3d, FoldedEchoesLandOnTheWallSeenDirectlyAndTheRobotSeenInTheMirrorIsNotMapped) {
  // The robot 5 m in front of a vertical mirror at x = 5 (facing it); the wall x = -1.0125 (a
  // voxel centre) behind the robot, seen directly and, 11 m down the folded path, in the mirror.
  const Eigen::Vector3f origin(0.0f, 0.0f, 0.5f);
  const float wall_x = -1.0125f;
  const PlaneRect truth = mirror({5.0f, 0.0f, 0.5f}, 0.0f);
  PlaneRect estimate = mirror({5.0f, 0.0f, 0.5f}, 0.0f, 2.0f * kDeg);  // 2 deg off, 2 cm out
  estimate.centre += 0.02f * estimate.normal;
  std::vector<Eigen::Vector3f> echoes = folded(truth, wall_x, -0.6f, 0.6f, 0.15f, 0.85f);
  // The robot itself (the simulator's sphere around the optical centre, 0.1 m towards the mirror)
  // seen in the mirror: 9.9 m down the folded path.
  const Eigen::Vector3f self = reflect_across(truth, origin + Eigen::Vector3f(0.1f, 0.0f, 0.0f));
  echoes.push_back(self);
  const OneSweep s = make_sweep(origin, wall(wall_x, -1.5f, 1.5f, 0.0f, 1.2f), echoes, truth);

  const auto run = [&](bool fit, MapUpdate3dStats& stats) {
    SweepHistory3d history;
    history.add(s.sweep, s.result);
    slam3d::OccupancyMap3d map;
    PostFilter3dOptions options;
    options.reflect_fit = fit;
    stats = apply_map_update({classified_mirror(estimate)}, history, map, options);
    return map;
  };
  MapUpdate3dStats fitted{}, unfitted{};
  const slam3d::OccupancyMap3d with_fit = run(true, fitted);
  const slam3d::OccupancyMap3d without_fit = run(false, unfitted);

  // Across the estimate the folded wall lies up to 2 x 0.6 m x tan(2 deg) + 4 cm = 8 cm off.
  EXPECT_GT(off_wall_voxels(without_fit, wall_x, 0.05f), 0u);
  EXPECT_EQ(unfitted.refitted_mirrors, 0u);
  // Across the fitted plane every folded echo is in the wall's voxel or its neighbour.
  EXPECT_EQ(fitted.refitted_mirrors, 1u);
  EXPECT_EQ(off_wall_voxels(with_fit, wall_x, 0.026f), 0u);
  EXPECT_TRUE(with_fit.occupied(Eigen::Vector3d(wall_x, 0.0, 0.5)));
  // The robot seen in the mirror is not mapped (across the estimate it would land 0.35 m off the
  // robot: 2 x 4.9 m x tan(2 deg)).
  EXPECT_EQ(fitted.self_points, 1u);
  EXPECT_EQ(fitted.reflected_points, echoes.size() - 1);
  EXPECT_FALSE(with_fit.occupied(Eigen::Vector3d(0.1, 0.0, 0.5)));
}

}  // namespace
}  // namespace refmap::pipeline::postfilter3d
