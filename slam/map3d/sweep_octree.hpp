// Internal to refmap_map3d (includes OctoMap; only the library's own sources include it).
//
// An OcTree that takes a whole sweep at once, with the same result as OctoMap's
// insertPointCloud(discretize, lazy) + updateInnerOccupancy() + prune(): the same voxels get the
// same single update each (tested leaf for leaf), computed with cheaper structures:
// - the sweep's voxel sets are bit masks over 8^3 bricks (VoxelBricks), not hash sets of keys;
// - the tree is walked once, in Morton order, per brick instead of twice from the root per voxel
//   (OctoMap's search() for its early abort, then the update);
// - a voxel already clamped in the update's direction is skipped, as OctoMap does, but a whole
//   pruned block at once; a block every voxel of which gets the same update is updated as the
//   one leaf it would be pruned back to, instead of being split into 8 and merged again;
// - inner nodes are refreshed and pruned only along the touched subtrees, on the way up (OctoMap
//   walks the whole tree twice per sweep for this, which grows with the map).
#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Core>
#include <span>

#include "slam/map3d/voxel_bricks.hpp"

namespace refmap::slam3d {

// The coarse insertion's parameters (Map3dInsertion::coarse).
struct CoarseCarving {
  unsigned cell_bits = 2;     // cells of 2^cell_bits voxels a side
  double exact_m = 0.25;      // carved along each end voxel's own ray before it
  VoxelBricks* cells = nullptr;  // scratch: cells whose long ray is cast
};

class SweepOcTree : public octomap::OcTree {
 public:
  explicit SweepOcTree(double voxel_m) : octomap::OcTree(voxel_m) {}

  // OctoMap's discretised update sets for one sweep: each end voxel (points outside the tree's
  // range are dropped) casts one ray from the origin to its centre; misses along it, a hit in
  // it when within max_range, else misses up to max_range only. Hits win over misses.
  // With `coarse`, the first end voxel of each coarse cell casts its ray up to exact_m before
  // its end, and every end voxel the last exact_m (a subset of the free voxels; the same hits).
  void collect(std::span<const Eigen::Vector3f> points, const octomap::point3d& origin, double max_range,
               VoxelBricks& out, octomap::KeyRay& ray, const CoarseCarving* coarse = nullptr) const;

  // Applies the collected updates (lazily) and leaves the touched part of the tree with its
  // inner nodes up to date and pruned.
  void apply(const VoxelBricks& sweep);

 private:
  using BrickIt = std::span<const VoxelBricks::Brick>::iterator;
  void walk(octomap::OcTreeNode* node, unsigned depth, BrickIt first, BrickIt last, bool just_created);
  void walk_brick(octomap::OcTreeNode* node, unsigned depth, const VoxelBricks::Brick& brick, unsigned begin,
                  bool just_created);
  void finish_inner(octomap::OcTreeNode* node, unsigned depth);
};

}  // namespace refmap::slam3d
