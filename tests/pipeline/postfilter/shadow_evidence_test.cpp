// The history's sight lines for a mirror's update (pipeline/postfilter/shadow_evidence.hpp;
// issue 15, "Do no harm"): viewpoints per valid-point cell, sorted into direct ones and ones
// through a mirror by plain geometry.
#include "pipeline/postfilter/shadow_evidence.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "pipeline/postfilter/scan_history.hpp"

namespace refmap::pipeline::postfilter {
namespace {

// A scan with one valid point at the world position `world`, seen from `pose`.
std::unique_ptr<MaskedScan> one_point(std::uint64_t sequence, const slam::Pose2& pose,
                                      const Eigen::Vector2f& world) {
  auto scan = std::make_unique<MaskedScan>();
  scan->sequence = sequence;
  const Eigen::Vector2f p = pose.inverse() * world;
  scan->points[static_cast<std::size_t>(scan->point_count++)] =
      ScanPoint{p.x(), p.y(), 1000.0f, 540, 0, EchoLabel::kValid};
  return scan;
}

TEST(ShadowEvidence, DirectSightLinesFromTwoViewpointsMakeASurfaceLinesThroughTheMirrorItsShadow) {
  ScanHistory history;  // valid_cell_m 0.05
  const Eigen::Vector2f wall(3.01f, 0.01f), phantom(3.01f, -0.99f);
  history.add(*one_point(1, {0.0, 0.0, 0.0}, wall), {0.0, 0.0, 0.0});
  history.add(*one_point(2, {0.01, 0.0, 0.0}, wall),
              {0.01, 0.0, 0.0});  // 1 cm on: the same viewpoint
  history.add(*one_point(3, {0.0, 0.2, 0.0}, wall), {0.0, 0.2, 0.0});
  history.add(*one_point(4, {0.0, -1.0, 0.0}, phantom), {0.0, -1.0, 0.0});  // through the mirror

  const std::vector<ValidCellViews> cells = history.valid_cell_views();
  ASSERT_EQ(cells.size(), 2U);
  const ValidCellViews& w = cells[0].centroid.y() > -0.5f ? cells[0] : cells[1];
  const ValidCellViews& p = cells[0].centroid.y() > -0.5f ? cells[1] : cells[0];
  EXPECT_EQ(w.view_count, 2);
  EXPECT_EQ(p.view_count, 1);
  EXPECT_NEAR(w.centroid.x(), 3.01f, 1e-5f);

  ReflectiveObject mirror;
  mirror.kind = ObjectKind::kMirror;
  mirror.a = {1.5f, -1.5f};
  mirror.b = {1.5f, -0.5f};
  const std::vector<ReflectiveObject> objects{mirror};
  const ShadowEvidenceOptions options;
  const auto direct = direct_evidence(cells, objects, options);
  ASSERT_EQ(direct->surfaces.size(), 1U);  // the wall's cell, not the phantom's: its hits
  EXPECT_NEAR(direct->surfaces[0].x(), 3.01f, 1e-5f);
  EXPECT_NEAR(direct->surfaces[0].y(), 0.01f, 1e-5f);
  EXPECT_EQ(direct->free.size(), 2U);
  const std::vector<slam::SightLine> through = through_sight_lines(cells, mirror, options);
  ASSERT_EQ(through.size(), 1U);
  EXPECT_NEAR(through[0].from.y(), -1.0f, 1e-5f);
  EXPECT_NEAR(through[0].to.x(), 3.01f, 1e-5f);
  EXPECT_NEAR(through[0].end_radius_m, 0.025f, 1e-6f);

  // An object not yet decided is no known reflective object: its sight line counts as direct.
  std::vector<ReflectiveObject> undecided = objects;
  undecided[0].kind = ObjectKind::kUnknown;
  EXPECT_EQ(direct_evidence(cells, undecided, options)->free.size(), 3U);
  // Nor is a pane: glass lets the light through, so what its beams measured was seen.
  std::vector<ReflectiveObject> pane = objects;
  pane[0].kind = ObjectKind::kGlass;
  EXPECT_EQ(direct_evidence(cells, pane, options)->free.size(), 3U);
  // A point on the mirror's line is a hit on it, not a beam through it.
  ScanHistory on_line;
  on_line.add(*one_point(1, {0.0, -1.0, 0.0}, {1.52f, -1.0f}), {0.0, -1.0, 0.0});
  EXPECT_TRUE(through_sight_lines(on_line.valid_cell_views(), mirror, options).empty());
}

TEST(ShadowEvidence, ACellKeepsAtMostEightViewpoints) {
  ScanHistory history;
  for (int k = 0; k < 12; ++k) {
    const slam::Pose2 pose{0.0, 0.1 * k, 0.0};
    history.add(*one_point(static_cast<std::uint64_t>(k + 1), pose, {3.01f, 0.01f}), pose);
  }
  const std::vector<ValidCellViews> cells = history.valid_cell_views();
  ASSERT_EQ(cells.size(), 1U);
  EXPECT_EQ(cells[0].view_count, ValidCellViews::kMaxViews);
  EXPECT_NEAR(cells[0].views[7].y(), 0.7f, 1e-5f);  // the first eight, in the order added
}

TEST(ShadowEvidence, AFullCellTakesAViewpointFromANewDirection) {
  // Eight viewpoints west of the cell (bearings 180 +- 13 degrees: one sector of 45), then one
  // from the south-east (bearing -45 degrees) and one more from the west.
  ScanHistory history;
  std::uint64_t sequence = 1;
  const auto add = [&](const slam::Pose2& pose) {
    history.add(*one_point(sequence++, pose, {3.01f, 0.01f}), pose);
  };
  for (int k = 0; k < 8; ++k) add({0.0, 0.1 * k, 0.0});
  add({5.0, -2.0, 0.0});
  add({0.0, -0.5, 0.0});
  const std::vector<ValidCellViews> cells = history.valid_cell_views();
  ASSERT_EQ(cells.size(), 1U);
  ASSERT_EQ(cells[0].view_count, ValidCellViews::kMaxViews);
  int east = 0, west = 0;
  for (int k = 0; k < cells[0].view_count; ++k) {
    const Eigen::Vector2f& v = cells[0].views[static_cast<std::size_t>(k)];
    east += v.x() > 4.0f ? 1 : 0;
    west += v.x() < 1.0f ? 1 : 0;
    EXPECT_FALSE(v.x() < 1.0f && v.y() < -0.4f) << "a view from a direction already held";
  }
  EXPECT_EQ(east, 1);
  EXPECT_EQ(west, 7);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
