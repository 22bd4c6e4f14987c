// Sweep insertion, both ways (Map3dInsertion::fast and OctoMap's own insertPointCloud), against
// known answers: the voxels a beam passes, the sensor model's values, clamping; and the fast
// insertion against OctoMap's leaf for leaf, byte for byte of the full .ot file, over a
// constructed room seen from several places.
#include <gtest/gtest.h>

#include <octomap/OcTree.h>

#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "slam/map3d/occupancy_map3d.hpp"
#include "tests/slam/map3d/voxel_grid.hpp"

namespace refmap::slam3d {
namespace {

using testing::kVoxel;
Eigen::Vector3d centre_of_voxel(int i, int j, int k) { return {(i + 0.5) * kVoxel, (j + 0.5) * kVoxel, (k + 0.5) * kVoxel}; }

Map3dOptions with(Map3dInsertion insertion) {
  Map3dOptions o;
  o.insertion = insertion;
  return o;
}

// Every leaf of the map at the finest resolution: voxel index -> probability (a pruned leaf
// counts as all the voxels it covers).
std::map<std::tuple<int, int, int>, double> known_voxels(const OccupancyMap3d& map) {
  std::istringstream in(map.to_ot());
  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(in));
  const auto* tree = dynamic_cast<const octomap::OcTree*>(read.get());
  std::map<std::tuple<int, int, int>, double> out;
  if (!tree) return out;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it) {
    const double size = it.getSize();
    const int n = static_cast<int>(std::lround(size / kVoxel));
    const int i0 = static_cast<int>(std::floor((it.getX() - size / 2) / kVoxel + 0.5));
    const int j0 = static_cast<int>(std::floor((it.getY() - size / 2) / kVoxel + 0.5));
    const int k0 = static_cast<int>(std::floor((it.getZ() - size / 2) / kVoxel + 0.5));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) out[{i0 + i, j0 + j, k0 + k}] = it->getOccupancy();
  }
  return out;
}

class SweepInsertion : public ::testing::TestWithParam<Map3dInsertion> {};

INSTANTIATE_TEST_SUITE_P(BothWays, SweepInsertion, ::testing::Values(Map3dInsertion::fast, Map3dInsertion::octomap),
                         [](const ::testing::TestParamInfo<Map3dInsertion>& p) { return p.param == Map3dInsertion::fast ? "fast" : "octomap"; });

// A beam in the xy plane from the centre of voxel (0, 0) to the centre of (4, 8): it crosses
// x = 1..4 at t = 1/8, 3/8, 5/8, 7/8 and y = 1..8 at t = 1/16, 3/16, ..., 15/16 (never both at
// once), so it passes exactly these 12 voxels and ends in the 13th.
TEST_P(SweepInsertion, ABeamMissesExactlyTheVoxelsItPassesAndHitsTheOneItEndsIn) {
  OccupancyMap3d map(with(GetParam()));
  const std::vector<Eigen::Vector3f> points{centre_of_voxel(4, 8, 0).cast<float>()};
  map.insert_sweep(points, centre_of_voxel(0, 0, 0));
  const std::map<std::tuple<int, int, int>, double> expected_free{
      {{0, 0, 0}, 0.31}, {{0, 1, 0}, 0.31}, {{1, 1, 0}, 0.31}, {{1, 2, 0}, 0.31}, {{1, 3, 0}, 0.31}, {{2, 3, 0}, 0.31},
      {{2, 4, 0}, 0.31}, {{2, 5, 0}, 0.31}, {{3, 5, 0}, 0.31}, {{3, 6, 0}, 0.31}, {{3, 7, 0}, 0.31}, {{4, 7, 0}, 0.31}};
  const auto known = known_voxels(map);
  ASSERT_EQ(known.size(), 13u);
  for (const auto& [voxel, p] : expected_free) {
    ASSERT_TRUE(known.contains(voxel)) << std::get<0>(voxel) << "," << std::get<1>(voxel);
    EXPECT_NEAR(known.at(voxel), p, 1e-5);
  }
  EXPECT_NEAR(known.at({4, 8, 0}), 0.8, 1e-5);
}

TEST_P(SweepInsertion, ManyBeamsEndingInOneVoxelUpdateItOnceAndHitsWinOverMisses) {
  OccupancyMap3d map(with(GetParam()));
  // Three beams end in voxel (40, 0, 0) (one update, not three); a fourth beam ends in (20, 0, 0),
  // which the first three pass: it stays a hit of this sweep, not a miss.
  const std::vector<Eigen::Vector3f> points{centre_of_voxel(40, 0, 0).cast<float>(),
                                            (centre_of_voxel(40, 0, 0) + Eigen::Vector3d(0.01, 0.01, 0)).cast<float>(),
                                            (centre_of_voxel(40, 0, 0) - Eigen::Vector3d(0.01, 0, 0.01)).cast<float>(),
                                            centre_of_voxel(20, 0, 0).cast<float>()};
  map.insert_sweep(points, centre_of_voxel(0, 0, 0));
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(40, 0, 0)), 0.8, 1e-5);
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(20, 0, 0)), 0.8, 1e-5);
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(30, 0, 0)), 0.31, 1e-5);
  EXPECT_EQ(map.occupied_voxels(), 2u);
}

// log-odds: hit +1.386, miss -0.800, clamped to [-1.992, +2.944] (0.12 / 0.95).
TEST_P(SweepInsertion, EvidenceAddsInLogOddsAndIsClamped) {
  OccupancyMap3d map(with(GetParam()));
  const std::vector<Eigen::Vector3f> points{centre_of_voxel(40, 0, 0).cast<float>()};
  const auto p_of = [](double l) { return 1.0 - 1.0 / (1.0 + std::exp(l)); };
  const double hit = std::log(0.8 / 0.2), miss = std::log(0.31 / 0.69);
  map.insert_sweep(points, centre_of_voxel(0, 0, 0));
  map.insert_sweep(points, centre_of_voxel(0, 0, 0));
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(40, 0, 0)), p_of(2 * hit), 1e-5);
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(20, 0, 0)), p_of(std::max(2 * miss, std::log(0.12 / 0.88))), 1e-5);
  for (int i = 0; i < 5; ++i) map.insert_sweep(points, centre_of_voxel(0, 0, 0));
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(40, 0, 0)), 0.95, 1e-5);
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(20, 0, 0)), 0.12, 1e-5);
  // A miss through the clamped hit takes one miss off the clamp, not off the sum of the hits.
  const std::vector<Eigen::Vector3f> beyond{centre_of_voxel(60, 0, 0).cast<float>()};
  map.insert_sweep(beyond, centre_of_voxel(0, 0, 0));
  EXPECT_NEAR(*map.occupancy(centre_of_voxel(40, 0, 0)), p_of(std::log(0.95 / 0.05) + miss), 1e-5);
}

TEST_P(SweepInsertion, BeamsPastMaxRangeCarveFreeSpaceUpToItOnly) {
  Map3dOptions o = with(GetParam());
  o.max_range_m = 1.0;
  OccupancyMap3d map(o);
  const std::vector<Eigen::Vector3f> points{centre_of_voxel(80, 0, 0).cast<float>()};
  map.insert_sweep(points, centre_of_voxel(0, 0, 0));
  const auto known = known_voxels(map);
  EXPECT_EQ(known.size(), 40u);  // voxels 0..39: the ray to 1 m, whose end voxel is not passed
  EXPECT_TRUE(known.contains({39, 0, 0}));
  EXPECT_FALSE(known.contains({40, 0, 0}));
  EXPECT_EQ(map.occupied_voxels(), 0u);
}

// A constructed room, 4 x 3 x 2.5 m with a box standing in it, seen by a spherical fan of beams
// (2 degrees apart, rays cast analytically; 5 cm voxels keep the test quick) from a few places; the box is then moved (hits inside
// pruned free space, misses through old hits). Ranges past 3.5 m are clipped by max range.
struct Room {
  Eigen::Vector3d lo{0, 0, 0}, hi{4, 3, 2.5};
  Eigen::Vector3d box_lo, box_hi;

  static double exit_range(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b) {
    double best = 1e9;
    for (int i = 0; i < 3; ++i)
      if (std::abs(d[i]) > 1e-12) best = std::min(best, ((d[i] > 0 ? b[i] : a[i]) - o[i]) / d[i]);
    return best;
  }
  static std::optional<double> entry_range(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                                           const Eigen::Vector3d& b) {
    double t0 = 0, t1 = 1e9;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(d[i]) < 1e-12) {
        if (o[i] < a[i] || o[i] > b[i]) return std::nullopt;
        continue;
      }
      double ta = (a[i] - o[i]) / d[i], tb = (b[i] - o[i]) / d[i];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 > t1) return std::nullopt;
    return t0;
  }

  std::vector<Eigen::Vector3f> sweep_from(const Eigen::Vector3d& o) const {
    std::vector<Eigen::Vector3f> points;
    constexpr double kDeg = std::numbers::pi / 180.0;
    for (int el = -89; el <= 89; el += 2)
      for (int az = 0; az < 360; az += 2) {
        const Eigen::Vector3d d(std::cos(el * kDeg) * std::cos(az * kDeg), std::cos(el * kDeg) * std::sin(az * kDeg),
                                std::sin(el * kDeg));
        double r = exit_range(o, d, lo, hi);
        if (const auto t = entry_range(o, d, box_lo, box_hi)) r = std::min(r, *t);
        points.push_back((o + r * d).cast<float>());
      }
    return points;
  }
};

TEST(SweepInsertion, FastGivesOctoMapsMapLeafForLeafOverAConstructedRoom) {
  Map3dOptions fast_options = with(Map3dInsertion::fast), octomap_options = with(Map3dInsertion::octomap);
  fast_options.max_range_m = octomap_options.max_range_m = 3.5;
  fast_options.resolution_m = octomap_options.resolution_m = 0.05;
  OccupancyMap3d fast(fast_options), reference(octomap_options);
  Room room;
  room.box_lo = {2.5, 1.0, 0.0};
  room.box_hi = {3.1, 1.8, 0.9};
  const std::vector<Eigen::Vector3d> origins{{1.0, 1.5, 0.5}, {1.0, 1.5, 0.5}, {1.0, 1.5, 0.5}, {2.0, 0.8, 1.2},
                                             {1.0, 1.5, 0.5}, {1.0, 1.5, 0.5}, {1.0, 1.5, 0.5}};
  for (std::size_t i = 0; i < origins.size(); ++i) {
    if (i == 5) {  // the box moves: its old place is carved, new hits land in clamped free space
      room.box_lo = {1.6, 0.4, 0.0};
      room.box_hi = {2.1, 0.9, 1.1};
    }
    const std::vector<Eigen::Vector3f> points = room.sweep_from(origins[i]);
    fast.insert_sweep(points, origins[i]);
    reference.insert_sweep(points, origins[i]);
    ASSERT_EQ(fast.occupied_voxels(), reference.occupied_voxels()) << "after sweep " << i;
    ASSERT_TRUE(fast.to_ot() == reference.to_ot()) << "after sweep " << i;  // same nodes, same log-odds
  }
  EXPECT_GT(fast.occupied_voxels(), 2000u);
  EXPECT_EQ(fast.memory_bytes(), reference.memory_bytes());
}

// The coarse insertion (opt-in): the same hits, free space a subset of fast's, and the last
// stretch before every end point carved along its own ray.
TEST(SweepInsertion, CoarseKeepsTheHitsAndCarvesASubsetOfTheFreeSpace) {
  constexpr double kRes = 0.05;  // 5 cm voxels keep the test quick
  Map3dOptions coarse_options = with(Map3dInsertion::coarse), fast_options = with(Map3dInsertion::fast);
  coarse_options.resolution_m = fast_options.resolution_m = kRes;
  OccupancyMap3d fast(fast_options), coarse(coarse_options);
  Room room;
  room.box_lo = {2.5, 1.0, 0.0};
  room.box_hi = {3.1, 1.8, 0.9};
  const Eigen::Vector3d origin(1.0, 1.5, 0.5);
  const std::vector<Eigen::Vector3f> points = room.sweep_from(origin);
  fast.insert_sweep(points, origin);
  coarse.insert_sweep(points, origin);
  const auto voxels = [](const std::vector<Eigen::Vector3f>& centres) {
    std::set<std::tuple<long, long, long>> out;
    for (const Eigen::Vector3f& c : centres)
      out.emplace(std::lround(c.x() / kRes - 0.5), std::lround(c.y() / kRes - 0.5), std::lround(c.z() / kRes - 0.5));
    return out;
  };
  EXPECT_EQ(voxels(coarse.occupied_voxel_centres()), voxels(fast.occupied_voxel_centres()));
  const auto free_fast = voxels(fast.free_voxel_centres()), free_coarse = voxels(coarse.free_voxel_centres());
  std::size_t extra = 0;
  for (const auto& v : free_coarse) extra += free_fast.contains(v) ? 0 : 1;
  EXPECT_LT(free_coarse.size(), free_fast.size());
  EXPECT_LT(static_cast<double>(extra), 0.005 * static_cast<double>(free_coarse.size()));  // where a ray's pieces meet
  // 10 cm before each end voxel on its own ray (to the voxel's centre): known (free, or another
  // beam's hit).
  std::size_t unknown = 0;
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3d c = ((p.cast<double>() / kRes).array().floor() + 0.5).matrix() * kRes;
    unknown += coarse.occupancy(c - 0.1 * (c - origin).normalized()).has_value() ? 0 : 1;
  }
  EXPECT_EQ(unknown, 0u);
  Map3dOptions bad = coarse_options;
  bad.coarse_cell_voxels = 3;
  EXPECT_EQ(bad.validate(), "map3d.coarse_cell_voxels = 3: must be in {2, 4, 8}");
}

}  // namespace
}  // namespace refmap::slam3d
