// The 3D OctoMap against known answers: the thesis' sensor model (hit 0.8, miss 0.31, clamping
// 0.12 / 0.95, 30 m), the edits after classification, and the .bt file OctoMap itself reads.
#include <gtest/gtest.h>

#include <octomap/OcTree.h>

#include <set>
#include <sstream>
#include <tuple>

#include "slam/map3d/occupancy_map3d.hpp"
#include "tests/slam/map3d/voxel_grid.hpp"

namespace refmap::slam3d {
namespace {

using testing::kVoxel;
// The centre of the voxel holding p (voxel bounds are multiples of 2.5 cm).
Eigen::Vector3d centre_of(double x, double y, double z) {
  auto c = [](double v) { return (std::floor(v / kVoxel) + 0.5) * kVoxel; };
  return {c(x), c(y), c(z)};
}
Eigen::Vector3f point(const Eigen::Vector3d& p) { return p.cast<float>(); }

// A 60 x 40 cm mirror standing across the x axis 2 m in front of the origin.
PlanarQuad mirror_at_x2() {
  const double x = 2.0 + kVoxel / 2;
  return {{Eigen::Vector3d(x, -0.3, -0.2), Eigen::Vector3d(x, 0.3, -0.2), Eigen::Vector3d(x, 0.3, 0.2),
           Eigen::Vector3d(x, -0.3, 0.2)}};
}

TEST(Map3dOptions, DefaultsAreTheThesisSensorModelAndBadValuesAreNamed) {
  const Map3dOptions o;
  EXPECT_EQ(o.validate(), "");
  EXPECT_DOUBLE_EQ(o.resolution_m, 0.025);
  EXPECT_DOUBLE_EQ(o.prob_hit, 0.8);
  EXPECT_DOUBLE_EQ(o.prob_miss, 0.31);
  Map3dOptions bad;
  bad.prob_miss = 0.6;
  EXPECT_EQ(bad.validate(), "map3d.prob_miss = 0.6: must be in (0, 0.5)");
}

TEST(PlanarQuad, CrossingInsideOnTheEdgeAndOutside) {
  const PlanarQuad q = mirror_at_x2();
  EXPECT_NEAR(std::abs(q.normal().x()), 1.0, 1e-12);
  const auto hit = q.crossing({0, 0, 0}, {4, 0.2, 0.1});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->y(), 0.1 * (2.0125 / 2.0), 1e-9);  // on the line at x = 2.0125
  EXPECT_TRUE(q.crossing({0, 0, 0}, {2.0125 * 2, 0.6, 0}).has_value());    // through the edge y = 0.3
  EXPECT_FALSE(q.crossing({0, 0, 0}, {2.0125 * 2, 0.61, 0}).has_value());  // just past it
  EXPECT_FALSE(q.crossing({0, 0, 0}, {1.9, 0, 0}).has_value());            // stops short
  EXPECT_FALSE(q.crossing({0, 1, 0}, {4, 1, 0}).has_value());              // beside it
}

TEST(OccupancyMap3d, OneRayGivesTheSensorModelsHitAndMissProbabilities) {
  OccupancyMap3d map;
  const Eigen::Vector3d end = centre_of(1.0, 0.0, 0.0);
  const std::vector<Eigen::Vector3f> points{point(end)};
  map.insert_sweep(points, {0.0125, 0.0125, 0.0125});
  ASSERT_TRUE(map.occupancy(end).has_value());
  EXPECT_NEAR(*map.occupancy(end), 0.8, 1e-5);
  EXPECT_NEAR(*map.occupancy(centre_of(0.5, 0.0, 0.0)), 0.31, 1e-5);
  EXPECT_FALSE(map.occupancy(centre_of(1.5, 0.0, 0.0)).has_value());  // past the end: unknown
  EXPECT_TRUE(map.occupied(end));
  EXPECT_EQ(map.occupied_voxels(), 1u);
}

TEST(OccupancyMap3d, RepeatedEvidenceIsClampedSoTheMapStaysUpdatable) {
  OccupancyMap3d map;
  const Eigen::Vector3d end = centre_of(1.0, 0.0, 0.0);
  const std::vector<Eigen::Vector3f> points{point(end)};
  for (int i = 0; i < 30; ++i) map.insert_sweep(points, {0.0125, 0.0125, 0.0125});
  EXPECT_NEAR(*map.occupancy(end), 0.95, 1e-4);
  EXPECT_NEAR(*map.occupancy(centre_of(0.5, 0.0, 0.0)), 0.12, 1e-4);
}

TEST(OccupancyMap3d, BeamsPastMaxRangeCarveFreeSpaceOnly) {
  OccupancyMap3d map;  // 30 m
  const std::vector<Eigen::Vector3f> points{point(centre_of(40.0, 0.0, 0.0))};
  map.insert_sweep(points, {0.0125, 0.0125, 0.0125});
  EXPECT_NEAR(*map.occupancy(centre_of(29.0, 0.0, 0.0)), 0.31, 1e-5);
  EXPECT_FALSE(map.occupancy(centre_of(31.0, 0.0, 0.0)).has_value());
  EXPECT_FALSE(map.occupancy(centre_of(40.0, 0.0, 0.0)).has_value());
  EXPECT_EQ(map.occupied_voxels(), 0u);
}

TEST(OccupancyMap3d, ASurfaceIsForcedInOverItsWholeExtentAtTheUpperClamp) {
  OccupancyMap3d map;
  // 60 x 40 cm, its edges a quarter voxel off the voxel bounds: 25 x 17 voxels, one layer.
  const double x = 2.0125, o = kVoxel / 4;
  const PlanarQuad quad{{Eigen::Vector3d(x, -0.3 + o, -0.2 + o), Eigen::Vector3d(x, 0.3 + o, -0.2 + o),
                         Eigen::Vector3d(x, 0.3 + o, 0.2 + o), Eigen::Vector3d(x, -0.3 + o, 0.2 + o)}};
  EXPECT_EQ(map.insert_surface(quad), 25u * 17u);
  for (double y : {-0.29, -0.1, 0.0, 0.17, 0.3})
    for (double z : {-0.19, 0.0, 0.2}) EXPECT_NEAR(*map.occupancy(centre_of(x, y, z)), 0.95, 1e-4);
  EXPECT_FALSE(map.occupancy(centre_of(x, 0.33, 0.0)).has_value());
  EXPECT_FALSE(map.occupancy(centre_of(x, -0.31, 0.0)).has_value());
  EXPECT_FALSE(map.occupancy(centre_of(1.99, 0.0, 0.0)).has_value());
  EXPECT_EQ(map.occupied_voxels(), 25u * 17u);
}

// A sweep from the origin through a mirror at x = 2: its phantom room at x = 3 (inside the
// mirror's cone) and a real wall beside it at y = 1 (outside the cone).
TEST(OccupancyMap3d, ClearBehindRemovesWhatWasSeenThroughTheMirrorAndKeepsTheRest) {
  OccupancyMap3d map;
  std::vector<Eigen::Vector3f> points;
  for (double y = -0.3; y <= 0.3; y += kVoxel)
    for (double z = -0.2; z <= 0.2; z += kVoxel) points.push_back(point(centre_of(3.0, y, z)));
  const Eigen::Vector3d real = centre_of(3.0, 1.0, 0.0);
  points.push_back(point(real));
  const Eigen::Vector3d origin(0.0125, 0.0125, 0.0125);
  map.insert_sweep(points, origin);
  const Eigen::Vector3d phantom = centre_of(3.0, 0.0, 0.0);
  ASSERT_TRUE(map.occupied(phantom));
  ASSERT_TRUE(map.occupancy(centre_of(2.5, 0.0, 0.0)).has_value());  // free space behind the mirror

  const std::vector<Eigen::Vector3d> viewpoints{origin};
  const std::size_t cleared = map.clear_behind(mirror_at_x2(), viewpoints, 2.0);
  EXPECT_GT(cleared, points.size());  // the phantom wall and the free space in front of it
  EXPECT_FALSE(map.occupancy(phantom).has_value());
  EXPECT_FALSE(map.occupancy(centre_of(3.0, 0.29, 0.19)).has_value());
  EXPECT_FALSE(map.occupancy(centre_of(2.5, 0.0, 0.0)).has_value());
  EXPECT_TRUE(map.occupied(real));                                   // outside the cone
  EXPECT_NEAR(*map.occupancy(centre_of(1.0, 0.0, 0.0)), 0.31, 1e-5);  // in front of the mirror
  EXPECT_NEAR(*map.occupancy(centre_of(1.5, 0.5, 0.0)), 0.31, 1e-5);  // on the way to the wall
}

TEST(OccupancyMap3d, ClearBehindStopsAtTheGivenDepth) {
  OccupancyMap3d map;
  const Eigen::Vector3d origin(0.0125, 0.0125, 0.0125);
  const Eigen::Vector3d near = centre_of(2.5, 0.0, 0.0), far = centre_of(4.0, 0.0, 0.0);
  const std::vector<Eigen::Vector3f> points{point(near), point(far)};
  map.insert_sweep(points, origin);
  const std::vector<Eigen::Vector3d> viewpoints{origin};
  map.clear_behind(mirror_at_x2(), viewpoints, 1.0);  // down to x = 3.0125
  EXPECT_FALSE(map.occupancy(near).has_value());
  EXPECT_TRUE(map.occupied(far));
}

// A solid block of equal voxels (OctoMap prunes it to a few big leaves) behind the mirror: what
// is cleared must be exactly the voxels whose centres a brute-force test puts in the cone.
TEST(OccupancyMap3d, ClearBehindSplitsPrunedBlocksVoxelExactly) {
  OccupancyMap3d map;
  const double o = kVoxel / 4;
  for (int k = 0; k < 64; ++k) {
    const double x = 2.0375 + k * kVoxel;
    map.insert_surface({{Eigen::Vector3d(x, -0.8 + o, -0.8 + o), Eigen::Vector3d(x, 0.8 - o, -0.8 + o),
                         Eigen::Vector3d(x, 0.8 - o, 0.8 - o), Eigen::Vector3d(x, -0.8 + o, 0.8 - o)}});
  }
  ASSERT_EQ(map.occupied_voxels(), 64u * 64u * 64u);
  const Eigen::Vector3d origin(0.0125, 0.0125, 0.0125);
  const PlanarQuad mirror = mirror_at_x2();
  // Centres as the grid defines them, (index + 0.5) * voxel (the block starts at voxel 81 along
  // x): the layer i = 39 lies exactly 1 m behind the plane and cells of i = 15 exactly on the
  // cone's top and bottom edges, so the boundary decides; both sides must evaluate the same
  // centres bit for bit.
  std::size_t expected = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = -32; j < 32; ++j)
      for (int k = -32; k < 32; ++k) {
        const Eigen::Vector3d c((81 + i + 0.5) * kVoxel, (j + 0.5) * kVoxel, (k + 0.5) * kVoxel);
        if (c.x() - mirror.corners[0].x() <= 1.0 && mirror.crossing(origin, c)) ++expected;
      }
  ASSERT_GT(expected, 1000u);
  const std::vector<Eigen::Vector3d> viewpoints{origin};
  EXPECT_EQ(map.clear_behind(mirror, viewpoints, 1.0), expected);
  EXPECT_EQ(map.occupied_voxels(), 64u * 64u * 64u - expected);
  EXPECT_FALSE(map.occupancy(centre_of(2.5, 0.0, 0.0)).has_value());
  EXPECT_TRUE(map.occupied(centre_of(2.5, 0.5, 0.0)));   // outside the cone
  EXPECT_TRUE(map.occupied(centre_of(3.5, 0.0, 0.0)));   // deeper than 1 m
}

TEST(OccupancyMap3d, ReflectedPointsGoInAlongTheReflectedBeam) {
  OccupancyMap3d map;
  const Eigen::Vector3d hit = centre_of(2.0, 0.0, 0.0), truth = centre_of(2.0, -1.5, 0.0);
  const std::vector<Eigen::Vector3f> hits{point(hit)}, truths{point(truth)};
  map.insert_reflected(hits, truths);
  EXPECT_NEAR(*map.occupancy(truth), 0.8, 1e-5);
  EXPECT_NEAR(*map.occupancy(centre_of(2.0, -0.75, 0.0)), 0.31, 1e-5);
  EXPECT_FALSE(map.occupancy(centre_of(3.0, 0.0, 0.0)).has_value());  // the phantom's place
}

TEST(OccupancyMap3d, BtFileIsReadByOctoMapWithTheSameVoxels) {
  OccupancyMap3d map;
  map.insert_surface(mirror_at_x2());
  const std::vector<Eigen::Vector3f> points{point(centre_of(1.0, 1.0, 0.5))};
  map.insert_sweep(points, {0.0125, 0.0125, 0.0125});
  const std::string bt = map.to_bt();
  EXPECT_EQ(bt.rfind("# Octomap OcTree binary file", 0), 0u);
  std::istringstream in(bt);
  octomap::OcTree read(0.1);
  ASSERT_TRUE(read.readBinary(in));
  EXPECT_DOUBLE_EQ(read.getResolution(), kVoxel);
  std::ostringstream again;  // OctoMap's own writer on what it read: byte for byte the same
  ASSERT_TRUE(read.writeBinaryConst(again));
  EXPECT_EQ(again.str(), bt);
  std::size_t occupied = 0;
  for (auto it = read.begin_leafs(); it != read.end_leafs(); ++it) occupied += read.isNodeOccupied(*it) ? 1 : 0;
  EXPECT_EQ(occupied, map.occupied_centres().size());
  const octomap::OcTreeNode* node = read.search(2.0125, 0.0, 0.0);
  ASSERT_NE(node, nullptr);
  EXPECT_TRUE(read.isNodeOccupied(node));
  // Writing did not prune or threshold the live tree: the map still holds its probabilities.
  EXPECT_NEAR(*map.occupancy(centre_of(0.5, 0.5, 0.25)), 0.31, 1e-5);
}

// A 4 x 4 x 4 voxel block aligned with the tree (OctoMap prunes it to one leaf two levels up)
// and a loose mirror: read back from the .bt, every occupied voxel is there at the finest size.
TEST(OccupancyMap3d, ReadBackFromBtGivesEveryOccupiedVoxelAtTheFinestResolution) {
  OccupancyMap3d map;
  const double o = kVoxel / 4;
  for (int layer = 0; layer < 4; ++layer) {
    const double x = (layer + 0.5) * kVoxel;
    map.insert_surface({{Eigen::Vector3d(x, o, o), Eigen::Vector3d(x, 0.1 - o, o), Eigen::Vector3d(x, 0.1 - o, 0.1 - o),
                         Eigen::Vector3d(x, o, 0.1 - o)}});
  }
  const double x = 2.0125;  // 60 x 40 cm, edges a quarter voxel off the bounds: 25 x 17 voxels
  map.insert_surface({{Eigen::Vector3d(x, -0.3 + o, -0.2 + o), Eigen::Vector3d(x, 0.3 + o, -0.2 + o),
                       Eigen::Vector3d(x, 0.3 + o, 0.2 + o), Eigen::Vector3d(x, -0.3 + o, 0.2 + o)}});
  const std::size_t expected = 64u + 25u * 17u;
  ASSERT_EQ(map.occupied_voxels(), expected);
  EXPECT_LT(map.occupied_centres().size(), expected);  // the block is a few pruned leaves

  const auto back = OccupancyMap3d::from_bt(map.to_bt());
  ASSERT_TRUE(back.has_value());
  EXPECT_DOUBLE_EQ(back->options().resolution_m, kVoxel);
  EXPECT_EQ(back->occupied_voxels(), expected);
  const std::vector<Eigen::Vector3f> centres = back->occupied_voxel_centres();
  ASSERT_EQ(centres.size(), expected);
  std::set<std::tuple<long, long, long>> distinct;
  for (const Eigen::Vector3f& c : centres) {
    const auto index = [](float v) { return std::lround(v / kVoxel - 0.5); };
    // Centres lie on the voxel grid ...
    EXPECT_NEAR(c.x() / kVoxel - 0.5, static_cast<double>(index(c.x())), 1e-3);
    distinct.emplace(index(c.x()), index(c.y()), index(c.z()));
  }
  EXPECT_EQ(distinct.size(), expected);  // ... and each voxel comes once
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) EXPECT_TRUE(distinct.contains({i, j, k}));
  EXPECT_FALSE(OccupancyMap3d::from_bt("not a map").has_value());
}

}  // namespace
}  // namespace refmap::slam3d
