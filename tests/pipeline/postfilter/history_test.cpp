// The storage chain (bounded history), the point ICP, the options and the incremental rule.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "pipeline/postfilter/point_icp.hpp"
#include "pipeline/postfilter/postfilter2d.hpp"
#include "pipeline/postfilter/scan_history.hpp"

namespace refmap::pipeline::postfilter {
namespace {

// A masked scan with the given points (sensor frame) as mapping / held-back points.
std::unique_ptr<MaskedScan> scan_with(std::uint64_t sequence, const std::vector<ScanPoint>& mapping,
                                      const std::vector<ScanPoint>& held_back = {}) {
  auto scan = std::make_unique<MaskedScan>();
  scan->sequence = sequence;
  scan->host_time_ns = static_cast<std::int64_t>(sequence) * 25'000'000;
  for (const ScanPoint& p : mapping)
    scan->points[static_cast<std::size_t>(scan->point_count++)] = p;
  for (const ScanPoint& p : held_back) {
    scan->held_back[static_cast<std::size_t>(scan->held_back_count++)] = p;
  }
  return scan;
}

ScanPoint at(float x, float y, EchoLabel label, std::uint16_t beam, std::uint8_t echo = 0) {
  return ScanPoint{x, y, 1000.0f, beam, echo, label};
}

// A wall 2 m ahead, 41 beams, all valid.
std::vector<ScanPoint> wall_ahead() {
  std::vector<ScanPoint> out;
  for (int i = 0; i <= 40; ++i) {
    out.push_back(at(2.0f, -1.0f + 0.05f * static_cast<float>(i), EchoLabel::kValid,
                     static_cast<std::uint16_t>(500 + i)));
  }
  return out;
}

TEST(ScanHistory, PlainScansAreSummariesScansWithReflectionsKeepTheirPoints) {
  ScanHistory history;
  EXPECT_TRUE(history.add(*scan_with(1, wall_ahead()), {1.0, 2.0, 0.0}));
  auto points = wall_ahead();
  points[20] = at(2.0f, 0.0f, EchoLabel::kSurface, 520);
  EXPECT_TRUE(history.add(*scan_with(2, points, {at(3.0f, 0.0f, EchoLabel::kAffected, 520, 1)}),
                          {1.0, 2.0, 0.0}));
  ASSERT_EQ(history.size(), 2u);
  EXPECT_FALSE(history.summaries()[0].full);
  EXPECT_EQ(history.summaries()[0].valid_count, 41);
  EXPECT_TRUE(history.summaries()[1].full);
  EXPECT_EQ(history.summaries()[1].surface_count, 1);
  EXPECT_EQ(history.summaries()[1].affected_count, 1);
  ASSERT_EQ(history.full_scans().size(), 1u);
  // No Pre-Filter object in that scan: only the surface and the affected point are kept, in
  // beam order, in the world frame (pose x + 1, y + 2).
  const FullScan& full = history.full_scans()[0];
  ASSERT_EQ(full.points.size(), 2u);
  EXPECT_EQ(full.points[0].label, EchoLabel::kSurface);
  EXPECT_EQ(full.points[1].label, EchoLabel::kAffected);
  EXPECT_NEAR(full.points[1].world.x(), 4.0f, 1e-5f);
  EXPECT_NEAR(full.points[1].world.y(), 2.0f, 1e-5f);
  EXPECT_TRUE(full.saw_reflection);
  const HistoryMemory m = history.memory();
  EXPECT_EQ(m.scans, 2u);
  EXPECT_EQ(m.full_scans, 1u);
  EXPECT_EQ(m.points, 2u);
  EXPECT_GT(m.valid_cells, 0u);
}

TEST(ScanHistory, ValidPointsInTheSectorOfTheScansObjectAreKept) {
  ScanHistory history;  // keep_margin_m = 0.5
  auto points = wall_ahead();
  for (int i = 18; i <= 22; ++i) points[static_cast<std::size_t>(i)].label = EchoLabel::kSurface;
  auto scan = scan_with(7, points);
  scan->object_count = 1;
  scan->objects[0].first = {2.0f, -0.1f};
  scan->objects[0].last = {2.0f, 0.1f};
  scan->objects[0].line = *line_through({2.0f, -0.1f}, {2.0f, 0.1f});
  ASSERT_TRUE(history.add(*scan, {}));
  // The segment stretched by 0.5 m each side: y in [-0.6, 0.6] (plus one beam step), 25 points.
  ASSERT_EQ(history.full_scans().size(), 1u);
  EXPECT_EQ(history.full_scans()[0].points.size(), 25u);
  for (const HistoryPoint& p : history.full_scans()[0].points)
    EXPECT_LE(std::abs(p.world.y()), 0.61f);
}

TEST(ScanHistory, DuplicatesAreRefusedAndAnyOrderGivesTheSameHistory) {
  ScanHistory forward, backward;
  auto points = wall_ahead();
  points[3] = at(2.0f, -0.85f, EchoLabel::kSurface, 503);
  for (std::uint64_t s = 1; s <= 5; ++s) {
    ASSERT_TRUE(
        forward.add(*scan_with(s, s % 2 ? points : wall_ahead()), {0.1 * s, 0.0, 0.05 * s}));
  }
  for (std::uint64_t s = 5; s >= 1; --s) {
    ASSERT_TRUE(
        backward.add(*scan_with(s, s % 2 ? points : wall_ahead()), {0.1 * s, 0.0, 0.05 * s}));
  }
  EXPECT_FALSE(forward.add(*scan_with(3, points), {}));
  ASSERT_EQ(forward.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(forward.summaries()[i].sequence, i + 1);
    EXPECT_EQ(backward.summaries()[i].sequence, i + 1);
  }
  ASSERT_EQ(forward.full_scans().size(), 3u);
  EXPECT_EQ(backward.full_scans()[2].sequence, 5u);
  EXPECT_EQ(forward.valid_centroids(), backward.valid_centroids());  // integer sums
}

TEST(ScanHistory, AScanLookingAtAKnownObjectIsKeptButMarked) {
  ScanHistory history;
  LineSegment known;
  known.first = {2.0f, -0.2f};
  known.last = {2.0f, 0.2f};
  known.line = *line_through(known.first, known.last);
  // No surface or affected point, but the wall behind a known mirror (a phantom, say).
  auto points = wall_ahead();
  for (auto& p : points) p.x_m = 2.5f;
  ASSERT_TRUE(history.add(*scan_with(1, points), {}, std::span(&known, 1)));
  ASSERT_EQ(history.full_scans().size(), 1u);
  EXPECT_FALSE(history.full_scans()[0].saw_reflection);
  for (const HistoryPoint& p : history.full_scans()[0].points) EXPECT_EQ(p.known_only, 1);
}

// A scan that saw a reflection on every beam: all 41 points are kept.
std::unique_ptr<MaskedScan> reflecting_scan(std::uint64_t sequence) {
  auto points = wall_ahead();
  for (ScanPoint& p : points) p.label = EchoLabel::kSurface;
  return scan_with(sequence, points);
}

TEST(ScanHistory, OverItsBudgetTheOldestScansAreDecimatedFirstThenSummarised) {
  PostFilterOptions options;
  // Room for about 100 of the 400 scans in full, beside the summaries.
  const std::size_t full_scan_bytes = 41 * sizeof(HistoryPoint) + sizeof(FullScan);
  const std::size_t budget = 100 * full_scan_bytes + 512 * sizeof(ScanSummary);
  options.history_max_mb = static_cast<double>(budget) / (1024.0 * 1024.0);
  ScanHistory history(options);
  ScanHistory unbounded([] {
    PostFilterOptions o;
    o.history_max_mb = 0.0;
    return o;
  }());
  for (std::uint64_t k = 1; k <= 400; ++k) {
    ASSERT_TRUE(history.add(*reflecting_scan(k), {0.1 * static_cast<double>(k), 0.0, 0.0}));
    ASSERT_TRUE(unbounded.add(*reflecting_scan(k), {0.1 * static_cast<double>(k), 0.0, 0.0}));
    ASSERT_LE(history.memory().total_bytes(), budget) << "after scan " << k;
  }
  const HistoryMemory m = history.memory();
  EXPECT_EQ(m.budget_bytes, budget);
  EXPECT_GT(m.compactions, 0u);
  EXPECT_GT(m.decimated_scans, 0u);
  EXPECT_EQ(history.size(), 400u);  // every summary stays
  EXPECT_EQ(unbounded.memory().compactions, 0u);
  EXPECT_EQ(unbounded.full_scans().size(), 400u);
  EXPECT_GT(unbounded.memory().total_bytes(), 3 * budget);
  // Oldest first: the full scans left are the newest, and nothing newer is thinner than older.
  const auto full = history.full_scans();
  ASSERT_FALSE(full.empty());
  EXPECT_EQ(full.back().sequence, 400u);
  EXPECT_EQ(full.front().sequence, 400u - full.size() + 1);
  EXPECT_EQ(m.summarised_scans, 400u - full.size());
  for (std::size_t i = 1; i < full.size(); ++i) {
    EXPECT_GE(full[i - 1].decimation, full[i].decimation);
    EXPECT_LE(full[i].decimation, ScanHistory::kMaxDecimation);
    // Halving keeps every other point in beam order: 41 -> 21 -> 11 -> 6.
    const std::size_t expected[] = {41, 21, 11, 6};
    EXPECT_EQ(full[i].points.size(), expected[full[i].decimation]);
  }
  for (const ScanSummary& s : history.summaries()) EXPECT_EQ(s.full, s.sequence >= full.front().sequence);
}

TEST(PointIcp, RecoversAKnownRigidMotion) {
  std::vector<Eigen::Vector2f> target;
  for (int i = 0; i <= 100; ++i) {
    const float t = 0.02f * static_cast<float>(i);
    target.push_back({t, 0.0f});         // floor
    target.push_back({0.0f, t});         // wall
    target.push_back({2.0f, 0.5f * t});  // far wall
  }
  const slam::Pose2 motion{0.03, -0.02, 0.02};
  std::vector<Eigen::Vector2f> source;
  for (const auto& p : target) source.push_back(motion.inverse() * p);
  const PointIcpResult r = point_icp(source, target, PointIcpOptions{});
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.transform.x, motion.x, 2e-3);
  EXPECT_NEAR(r.transform.y, motion.y, 2e-3);
  EXPECT_NEAR(r.transform.yaw, motion.yaw, 1e-3);
  EXPECT_GT(r.fitness, 0.95f);
  EXPECT_FALSE(point_icp(source, {}, PointIcpOptions{}).converged);
}

TEST(PostFilterOptions, DefaultsAreValidAndBadValuesNamed) {
  EXPECT_FALSE(PostFilterOptions{}.validate());
  PostFilterOptions bad;
  bad.variation_threshold = 1.5f;
  ASSERT_TRUE(bad.validate());
  EXPECT_NE(bad.validate()->find("postfilter2d.variation_threshold"), std::string::npos);
  bad = {};
  bad.icp_inlier_m = 0.5f;  // above the correspondence gate
  EXPECT_TRUE(bad.validate());
  bad = {};
  bad.plane_epsilon_m = std::nanf("");
  EXPECT_TRUE(bad.validate());
}

ReflectiveObject object(std::uint32_t id, ObjectKind kind, int scans, std::uint64_t first) {
  ReflectiveObject o;
  o.id = id;
  o.kind = kind;
  o.supporting_scans = scans;
  o.first_seen.sequence = first;
  o.surface_points = 10 * scans;
  return o;
}

TEST(Reconcile, ABetterSupportedEarlierDecisionStays) {
  const ReflectiveObject earlier = object(4, ObjectKind::kMirror, 200, 10);
  const ReflectiveObject worse = object(0, ObjectKind::kGlass, 50, 300);
  const ReflectiveObject kept = reconcile(earlier, worse, true);
  EXPECT_EQ(kept.id, 4u);
  EXPECT_EQ(kept.kind, ObjectKind::kMirror);
  EXPECT_EQ(kept.supporting_scans, 200);
  EXPECT_EQ(kept.surface_points, worse.surface_points);  // counts refreshed
  // Missed by the later fit altogether: kept as well.
  EXPECT_EQ(reconcile(earlier, worse, false).kind, ObjectKind::kMirror);
}

TEST(Reconcile, AtLeastAsWellSupportedLaterRunWinsAndKeepsTheId) {
  const ReflectiveObject earlier = object(4, ObjectKind::kMirror, 200, 10);
  const ReflectiveObject better = object(0, ObjectKind::kGlass, 300, 5);
  const ReflectiveObject r = reconcile(earlier, better, true);
  EXPECT_EQ(r.id, 4u);
  EXPECT_EQ(r.kind, ObjectKind::kGlass);
  EXPECT_EQ(r.first_seen.sequence, 5u);
  // An earlier "unknown" never blocks a decision.
  EXPECT_EQ(reconcile(object(2, ObjectKind::kUnknown, 900, 1), better, true).kind,
            ObjectKind::kGlass);
  const ReflectiveObject later = object(0, ObjectKind::kMirror, 200, 50);
  EXPECT_EQ(reconcile(earlier, later, true).first_seen.sequence, 10u);
}

}  // namespace
}  // namespace refmap::pipeline::postfilter
