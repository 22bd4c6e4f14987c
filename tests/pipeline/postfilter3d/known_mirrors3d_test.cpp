// Beams of a later sweep through a decided mirror (known_mirrors3d.hpp), on a constructed sweep
// whose geometry is worked by hand: a 0.6 x 0.4 m mirror in the plane x = 5 about (5, 0, 0.5),
// seen from line origins at x = 0.
#include "pipeline/postfilter3d/known_mirrors3d.hpp"

#include <gtest/gtest.h>

#include <vector>

// A named namespace of its own: the sanitizer trees build this suite's files as one unit
// (scripts/sanitize.sh), where postfilter3d_unit_test.cpp has its own Echo and make_sweep.
namespace refmap::pipeline::postfilter3d::known_mirrors3d_test {
namespace {

prefilter3d::PlaneRect mirror_rect() {
  prefilter3d::PlaneRect r;
  r.centre = {5.0f, 0.0f, 0.5f};
  r.normal = {-1.0f, 0.0f, 0.0f};
  r.u = {0.0f, -1.0f, 0.0f};
  r.v = {0.0f, 0.0f, 1.0f};
  r.width_m = 0.6f;
  r.height_m = 0.4f;
  return r;
}

Classified3d classified(ObjectKind kind) {
  Classified3d o;
  o.kind = kind;
  o.rect = mirror_rect();
  o.corners = o.rect.corners();
  return o;
}

// Two lines of one echo per beam: line 0 from (0, 0, 0.5), line 1 from (0, 1, 0.5).
struct Echo {
  int line;
  Eigen::Vector3f point;
  EchoLabel label;
};

sweep::Sweep make_sweep(const std::vector<Echo>& echoes, std::vector<EchoLabel>& labels) {
  sweep::Sweep s;
  s.lines = 2;
  s.beams = static_cast<int>(echoes.size());
  s.origin = {0.0, 0.0, 0.5};
  s.points.resize(static_cast<std::size_t>(s.lines * s.beams) * kMaxEchoesPerBeam);
  labels.assign(s.points.size(), EchoLabel::kInvalid);
  const std::vector<Eigen::Vector3f> origins = {{0.0f, 0.0f, 0.5f}, {0.0f, 1.0f, 0.5f}};
  for (std::size_t i = 0; i < echoes.size(); ++i) {
    const Echo& e = echoes[i];
    const std::size_t slot = (static_cast<std::size_t>(e.line * s.beams) + i) * kMaxEchoesPerBeam;
    sweep::SweepPoint& p = s.points[slot];
    p.x = e.point.x();
    p.y = e.point.y();
    p.z = e.point.z();
    p.range = (e.point - origins[static_cast<std::size_t>(e.line)]).norm();
    p.line = static_cast<std::uint16_t>(e.line);
    p.beam = static_cast<std::uint16_t>(i);
    labels[slot] = e.label;
  }
  return s;
}

std::size_t slot_of(const sweep::Sweep& s, int line, std::size_t beam) {
  return (static_cast<std::size_t>(line * s.beams) + beam) * kMaxEchoesPerBeam;
}

TEST(KnownMirrors3d, OnlyMirrorsAreKnownWithTheMapUpdatesDepth) {
  PostFilter3dOptions options;
  const std::vector<Classified3d> run = {classified(ObjectKind::kGlass),
                                         classified(ObjectKind::kMirror),
                                         classified(ObjectKind::kUnknown)};
  const KnownMirrors3d known = KnownMirrors3d::of(run, options);
  ASSERT_EQ(known.mirrors.size(), 1u);
  EXPECT_FLOAT_EQ(known.behind_m, options.classify.vision_cone_threshold_m);
  EXPECT_TRUE(KnownMirrors3d::of(std::vector<Classified3d>{classified(ObjectKind::kGlass)}, options)
                  .empty());
}

TEST(KnownMirrors3d, EchoesWhoseBeamWentThroughTheMirrorAreHeldBack) {
  PostFilter3dOptions options;
  const KnownMirrors3d known =
      KnownMirrors3d::of(std::vector<Classified3d>{classified(ObjectKind::kMirror)}, options);
  const float eps = known.behind_m;
  // From (0, 0, 0.5) the beam to (8, 0.16, 0.5) crosses x = 5 at y = 0.1: inside the 0.6 m width.
  // The beam to (8, 0.5, 0.5) crosses at y = 0.3125: past its edge, a wall seen directly.
  // From line 1's origin (0, 1, 0.5), the beam to (8, -0.6, 0.5) crosses at y = 0: inside; the
  // same end point seen from line 0 would cross at y = -0.375, outside: the line's own origin
  // counts.
  const std::vector<Echo> echoes = {
      {0, {8.0f, 0.16f, 0.5f}, EchoLabel::kValid},              // 0: through, 3 m behind
      {0, {8.0f, 0.5f, 0.5f}, EchoLabel::kValid},               // 1: past the edge
      {0, {5.0f + 0.5f * eps, 0.0f, 0.5f}, EchoLabel::kValid},  // 2: the wall it hangs on
      {0, {5.0f + 2.0f * eps, 0.0f, 0.5f}, EchoLabel::kValid},  // 3: just deeper than eps
      {0, {8.0f, 0.0f, 0.5f}, EchoLabel::kSurface},             // 4: not valid: untouched
      {1, {8.0f, -0.6f, 0.5f}, EchoLabel::kValid},              // 5: through, from line 1
      {0, {8.0f, -0.6f, 0.5f}, EchoLabel::kValid},              // 6: outside from line 0
      {0, {3.0f, 0.0f, 0.5f}, EchoLabel::kValid},               // 7: before the mirror
      {0, {8.0f, 0.0f, 0.77f}, EchoLabel::kValid},              // 8: crosses at z = 0.66875: inside
      {0, {8.0f, 0.0f, 0.85f}, EchoLabel::kValid},  // 9: crosses at z = 0.71875: above it
  };
  std::vector<EchoLabel> labels;
  const sweep::Sweep s = make_sweep(echoes, labels);
  const std::vector<Eigen::Vector3d> origins = {{0.0, 0.0, 0.5}, {0.0, 1.0, 0.5}};
  const std::size_t marked = mark_through_known_mirrors(s, origins, known, labels);
  const std::vector<std::pair<int, EchoLabel>> expected = {
      {0, EchoLabel::kAffected}, {0, EchoLabel::kValid},   {0, EchoLabel::kValid},
      {0, EchoLabel::kAffected}, {0, EchoLabel::kSurface}, {1, EchoLabel::kAffected},
      {0, EchoLabel::kValid},    {0, EchoLabel::kValid},   {0, EchoLabel::kAffected},
      {0, EchoLabel::kValid}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(labels[slot_of(s, expected[i].first, i)], expected[i].second) << "echo " << i;
  }
  EXPECT_EQ(marked, 4u);

  // Without line origins every beam starts at Sweep::origin: echo 5 then crosses at y = -0.375.
  std::vector<EchoLabel> again;
  const sweep::Sweep s2 = make_sweep(echoes, again);
  mark_through_known_mirrors(s2, {}, known, again);
  EXPECT_EQ(again[slot_of(s2, 1, 5)], EchoLabel::kValid);
}

TEST(KnownMirrors3d, NoMirrorsMarkNothing) {
  std::vector<EchoLabel> labels;
  const sweep::Sweep s = make_sweep({{0, {8.0f, 0.0f, 0.5f}, EchoLabel::kValid}}, labels);
  EXPECT_EQ(mark_through_known_mirrors(s, {}, KnownMirrors3d{}, labels), 0u);
  EXPECT_EQ(labels[0], EchoLabel::kValid);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter3d::known_mirrors3d_test
