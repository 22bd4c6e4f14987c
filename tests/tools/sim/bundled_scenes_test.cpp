// The scene families of issue 15 show what they were added for, over their whole trajectories
// (every 8th scan): the double-sided mirror is seen from both faces, the facing mirrors draw
// images of images, the glass room's furniture is seen only through glass, the steel panels are
// specular reflectors (metal, not mirror), the flat has no reflector at all.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tools/sim/raytracer.hpp"

namespace refmap::sim {
namespace {

Scene bundled(const std::string& name) {
  return load_scene(std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes" / (name + ".yaml"));
}

struct EchoRecord {
  EchoLabel label;
  std::string object;  // "(self)" for the robot
  Vec2 scanner;        // scanner position at the beam's time
  Vec2 measured;       // where the echo appears (range along the original beam)
  Vec2 truth;          // the surface point that produced it
};

std::vector<EchoRecord> echoes_over_trajectory(const Simulator& sim) {
  const Scene& s = sim.scene();
  std::vector<EchoRecord> out;
  RenderedScan scan;
  const double period = s.scanner.scan_period_s;
  for (double t0 = 0.0; t0 <= sim.trajectory_duration(); t0 += 8 * period) {
    sim.render_scan(t0, scan);
    for (int step = scan.first_step; step <= scan.last_step; ++step) {
      const RenderedBeam& b = scan.at_step(step);
      const Pose2 p = s.trajectory.pose_at(t0 + s.scanner.step_time(step));
      const double a = p.yaw + s.scanner.step_angle(step);
      for (int i = 0; i < b.echo_count; ++i) {
        const Echo& e = b.echoes[static_cast<std::size_t>(i)];
        const double r = e.range_mm / 1000.0;
        out.push_back({e.label,
                       e.object == kSelfObject ? "(self)" : s.objects[e.object].id,
                       {p.x, p.y},
                       {p.x + r * std::cos(a), p.y + r * std::sin(a)},
                       e.true_point});
      }
    }
  }
  return out;
}

std::map<EchoLabel, int> label_counts(const std::vector<EchoRecord>& echoes) {
  std::map<EchoLabel, int> n;
  for (const EchoRecord& e : echoes) ++n[e.label];
  return n;
}

// Mirror image of p across the line through a and b.
Vec2 reflect(Vec2 p, Vec2 a, Vec2 b) {
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
  const double u = ((p.x - a.x) * dx + (p.y - a.y) * dy) / len2;
  const Vec2 foot{a.x + u * dx, a.y + u * dy};
  return {2 * foot.x - p.x, 2 * foot.y - p.y};
}

double dist(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

const Object& object(const Scene& s, const std::string& id) {
  for (const Object& o : s.objects)
    if (o.id == id) return o;
  throw std::runtime_error("no object " + id);
}

TEST(BundledScenes, HallMirrorIsSeenFromBothFaces) {
  const Simulator sim(bundled("hall-mirror"));
  const Object& m = object(sim.scene(), "mirror");
  const Vec2 a = m.points.front(), b = m.points.back();
  int front = 0, back = 0, phantoms = 0;
  for (const EchoRecord& e : echoes_over_trajectory(sim)) {
    if (e.label == EchoLabel::mirrored_phantom) ++phantoms;
    if (e.label != EchoLabel::mirror_surface) continue;
    ASSERT_EQ(e.object, "mirror");
    const double side = (b.x - a.x) * (e.scanner.y - a.y) - (b.y - a.y) * (e.scanner.x - a.x);
    (side > 0 ? front : back) += 1;
  }
  // The circle around the mirror passes both faces, each near its normal (8-degree window).
  EXPECT_GT(front, 20);
  EXPECT_GT(back, 20);
  EXPECT_GT(phantoms, 10000);
}

TEST(BundledScenes, FacingMirrorsDrawImagesOfImages) {
  const Simulator sim(bundled("corridor-facing-mirrors"));
  const Object& south = object(sim.scene(), "mirror-south");
  const Object& north = object(sim.scene(), "mirror-north");
  int single = 0, multiple = 0;
  for (const EchoRecord& e : echoes_over_trajectory(sim)) {
    if (e.label != EchoLabel::mirrored_phantom || e.object == "(self)") continue;
    // One bounce: the echo appears at the true point's image in one mirror (range noise 1 cm,
    // 6 sigma). Otherwise the beam met both mirrors: an image of an image.
    const double d = std::min(dist(e.measured, reflect(e.truth, south.points[0], south.points[1])),
                              dist(e.measured, reflect(e.truth, north.points[0], north.points[1])));
    (d < 0.06 ? single : multiple) += 1;
  }
  EXPECT_GT(single, 5000);
  EXPECT_GT(multiple, 1000);
}

TEST(BundledScenes, GlassRoomFurnitureIsSeenOnlyThroughGlass) {
  const Simulator sim(bundled("glass-room"));
  std::set<std::string> direct, through;
  const std::vector<EchoRecord> echoes = echoes_over_trajectory(sim);
  for (const EchoRecord& e : echoes) {
    if (e.label == EchoLabel::real_surface) direct.insert(e.object);
    if (e.label == EchoLabel::through_glass) through.insert(e.object);
  }
  // The robot stays outside the meeting room: its table, chairs and sideboard are behind glass.
  for (const char* id : {"table-leg-sw", "table-leg-ne", "chair-1", "chair-4", "sideboard"}) {
    EXPECT_TRUE(through.count(id)) << id;
    EXPECT_FALSE(direct.count(id)) << id;
  }
  std::map<EchoLabel, int> n = label_counts(echoes);
  EXPECT_GT(n[EchoLabel::glass_surface], 100);
  EXPECT_EQ(
      n[EchoLabel::mirror_surface] + n[EchoLabel::metal_surface] + n[EchoLabel::mirrored_phantom],
      0);
}

TEST(BundledScenes, MetalLobbyReflectsLikeAMirrorButWeaker) {
  const Simulator sim(bundled("metal-lobby"));
  std::set<std::string> metal;
  const std::vector<EchoRecord> echoes = echoes_over_trajectory(sim);
  for (const EchoRecord& e : echoes)
    if (e.label == EchoLabel::metal_surface) metal.insert(e.object);
  for (const char* id : {"elevator-door-1", "elevator-door-2", "cladding-1", "column"})
    EXPECT_TRUE(metal.count(id)) << id;
  std::map<EchoLabel, int> n = label_counts(echoes);
  EXPECT_GT(n[EchoLabel::mirrored_phantom], 5000);
  EXPECT_EQ(
      n[EchoLabel::mirror_surface] + n[EchoLabel::glass_surface] + n[EchoLabel::through_glass], 0);
  // Brushed steel: 60 % of the power goes on (a mirror: 90 %).
  const Material& steel = sim.scene().materials[object(sim.scene(), "column").material];
  EXPECT_EQ(steel.kind, MaterialKind::metal);
  EXPECT_LT(steel.reflectance, default_material(MaterialKind::mirror).reflectance);
}

TEST(BundledScenes, ApartmentHasNoReflectorAtAll) {
  const Simulator sim(bundled("apartment"));
  for (const Material& m : sim.scene().materials)
    EXPECT_EQ(m.kind, MaterialKind::diffuse) << m.name;
  std::map<EchoLabel, int> n = label_counts(echoes_over_trajectory(sim));
  EXPECT_GT(n[EchoLabel::real_surface], 100000);
  EXPECT_GT(n[EchoLabel::mixed_edge], 100);  // the legs and recesses make jumping edges
  EXPECT_EQ(n.size(), 2u);                   // nothing else
}

}  // namespace
}  // namespace refmap::sim
