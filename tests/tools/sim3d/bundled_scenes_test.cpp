// The bundled 3D scenes load, and one sweep (half a turn at 10 rpm, 120 scans) from the standing
// start shows what the thesis' scenes show (7.5): the mirrors' surfaces and the phantoms behind
// them in the room, the glass doors' surface echoes and what lies behind them in the stairway.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "tests/tools/sim3d/sim3d_test_util.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"

namespace refmap::sim3d {
namespace {

using testing::bundled;

// Counts of (label, object id) over the first sweep.
struct SweepCounts {
  std::map<EchoLabel, int> labels;
  std::map<EchoLabel, std::set<std::string>> objects;  // ids per label
  std::vector<std::pair<Vec3, Vec3>> phantoms;         // measured point, true point
  std::vector<Vec3> surface_points;                    // mirror/glass surface echoes
};

// Counts over the half turn that starts at scene time t_start (the first sweep by default).
SweepCounts first_sweep(const Simulator3d& sim, double t_start = 0.0) {
  const ConstantRateRig rig(sim.scene().rig);
  // 10 rpm: half a turn is 3 s, 120 scans of 25 ms.
  const int scans = static_cast<int>(std::lround(0.5 * 60.0 / sim.scene().rig.rpm / 0.025));
  EXPECT_EQ(scans, 120);
  SweepCounts c;
  RenderedScan3 scan;
  for (int k = 0; k < scans; ++k) {
    const double t0 = t_start + k * 0.025;
    sim.render_scan(t0, rig, scan);
    for (int step = scan.first_step; step <= scan.last_step; ++step) {
      const RenderedBeam3& b = scan.at_step(step);
      for (int i = 0; i < b.echo_count; ++i) {
        const Echo3& e = b.echoes[static_cast<std::size_t>(i)];
        ++c.labels[e.label];
        c.objects[e.label].insert(e.object == kSelfObject ? "(self)"
                                                          : sim.scene().objects[e.object].id);
        const double t = t0 + step * 0.025 / 1440.0;
        if (e.label == EchoLabel::mirrored_phantom && e.object != kSelfObject) {
          const Ray3 ray = sim.beam_ray(t, rig.angle_at(t), step);
          c.phantoms.push_back({ray.origin + (e.range_mm / 1000.0) * ray.direction, e.true_point});
        }
        if (e.label == EchoLabel::mirror_surface || e.label == EchoLabel::glass_surface)
          c.surface_points.push_back(e.true_point);
      }
    }
  }
  return c;
}

TEST(BundledScenes3d, RoomWithMirrorsShowsMirrorSurfacesAndPhantoms) {
  const Simulator3d sim(bundled("room-mirror-3d.yaml"));
  EXPECT_GT(sim.bvh().polygons().size(), 8u);
  SweepCounts c = first_sweep(sim);
  EXPECT_GT(c.labels[EchoLabel::real_surface], 50000);
  EXPECT_GT(c.labels[EchoLabel::mirror_surface], 500);
  EXPECT_GT(c.labels[EchoLabel::mirrored_phantom], 500);
  EXPECT_EQ(c.labels[EchoLabel::glass_surface], 0);
  EXPECT_EQ(c.labels[EchoLabel::through_glass], 0);
  // Mirror echoes come from the mirrors only; the door's mirror is seen from the start.
  EXPECT_TRUE(c.objects[EchoLabel::mirror_surface].count("mirror-1"));
  for (const std::string& id : c.objects[EchoLabel::mirror_surface])
    EXPECT_TRUE(id == "mirror-1" || id == "mirror-2") << id;
  // Mirror-1 is 60 x 40 cm, leaning on the door at x = 5.93..5.985, y 2.2..2.8, z up to 0.40.
  for (const Vec3& p : c.surface_points) {
    if (p.x < 5.9) continue;  // mirror-2
    EXPECT_GE(p.y, 2.2 - 1e-6);
    EXPECT_LE(p.y, 2.8 + 1e-6);
    EXPECT_LE(p.z, 0.4013);
  }
  // Every phantom lies behind a mirror: its measured point is the mirror image of its true point
  // in one of the two mirror planes (range noise 1 cm: allow 6 sigma).
  const auto plane = [&](const char* id) {
    for (const Polygon& p : sim.bvh().polygons())
      if (sim.scene().objects[p.object].id == id) return std::pair{p.corners[0], p.normal};
    return std::pair{Vec3{}, Vec3{}};
  };
  const auto [c1, n1] = plane("mirror-1");
  const auto [c2, n2] = plane("mirror-2");
  for (const auto& [measured, truth] : c.phantoms) {
    const double d1 = norm(mirror_point(truth, c1, n1) - measured);
    const double d2 = norm(mirror_point(truth, c2, n2) - measured);
    EXPECT_LT(std::min(d1, d2), 0.06);
  }
}

TEST(BundledScenes3d, StairwayShowsGlassDoorsAndWhatLiesBehind) {
  const Simulator3d sim(bundled("stairway-glass-3d.yaml"));
  SweepCounts c = first_sweep(sim);
  EXPECT_GT(c.labels[EchoLabel::real_surface], 50000);
  EXPECT_GT(c.labels[EchoLabel::glass_surface], 100);
  EXPECT_GT(c.labels[EchoLabel::through_glass], 10000);
  EXPECT_EQ(c.labels[EchoLabel::mirror_surface], 0);
  EXPECT_EQ(c.labels[EchoLabel::mirrored_phantom], 0);
  for (const std::string& id : c.objects[EchoLabel::glass_surface])
    EXPECT_TRUE(id == "glass-door-1" || id == "glass-door-2") << id;
  EXPECT_TRUE(c.objects[EchoLabel::through_glass].count("cabinet"));
  // Glass echoes only near perpendicular incidence (3-degree window): a small patch around the
  // foot of the perpendicular from the scanner (x = 4, y = 1.5, z = 0.5), 1.7 m away.
  for (const Vec3& p : c.surface_points) {
    EXPECT_NEAR(p.x, 4.0, 1e-9);
    EXPECT_LT(std::hypot(p.y - 1.5, p.z - 0.5), 1.7 * std::tan(3.01 * std::numbers::pi / 180));
  }
  // The stairs rise behind the robot: seen directly.
  EXPECT_TRUE(c.objects[EchoLabel::real_surface].count("stairs"));
}

TEST(BundledScenes3d, BedroomRobotStandsStillForTenMinutesFacingBothMirrors) {
  const Simulator3d sim(bundled("bedroom-standing-3d.yaml"));
  // The path ends at 11 s; then 10 minutes on the spot.
  const auto& path = sim.scene().trajectory;
  EXPECT_GE(path.duration(), 11.0 + 600.0);
  const auto stop = path.pose_at(11.0);
  const auto end = path.pose_at(path.duration());
  EXPECT_EQ(stop.x, end.x);
  EXPECT_EQ(stop.y, end.y);
  EXPECT_EQ(stop.yaw, end.yaw);
  // A half turn in the middle of the hold sees both mirrors and the phantoms behind them.
  SweepCounts c = first_sweep(sim, 300.0);
  EXPECT_TRUE(c.objects[EchoLabel::mirror_surface].count("mirror-wardrobe"));
  EXPECT_TRUE(c.objects[EchoLabel::mirror_surface].count("mirror-wall"));
  EXPECT_GT(c.labels[EchoLabel::mirrored_phantom], 500);
  EXPECT_EQ(c.labels[EchoLabel::glass_surface] + c.labels[EchoLabel::through_glass], 0);
}

TEST(BundledScenes3d, EveryBundledThreeDSceneLoads) {
  int found = 0;
  for (const auto& entry : std::filesystem::directory_iterator(
           std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes")) {
    const std::string name = entry.path().filename().string();
    if (name.size() < 8 || name.substr(name.size() - 8) != "-3d.yaml") continue;
    ++found;
    EXPECT_NO_THROW(Simulator3d(load_scene3d(entry.path()))) << name;
  }
  EXPECT_GE(found, 2);
}

}  // namespace
}  // namespace refmap::sim3d
