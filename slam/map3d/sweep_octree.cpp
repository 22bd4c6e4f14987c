#include "slam/map3d/sweep_octree.hpp"

#include <algorithm>
#include <cassert>

namespace refmap::slam3d {

namespace {

constexpr unsigned kTreeDepth = 16;                                        // OctoMap's fixed depth
constexpr unsigned kBrickDepth = kTreeDepth - VoxelBricks::kBrickBits;   // a brick's node

VoxelKey to_key(const octomap::OcTreeKey& k) { return {k[0], k[1], k[2]}; }

// The bits [begin, begin + count) of a 512-bit plane; count is 512, 64, 8 or 1 (a subtree of a
// brick: Morton order makes it contiguous and aligned).
struct BitRange {
  const std::array<std::uint64_t, VoxelBricks::kWords>& words;
  unsigned begin, count;

  bool any() const {
    if (count == 512) return std::any_of(words.begin(), words.end(), [](std::uint64_t w) { return w != 0; });
    return chunk() != 0;
  }
  bool all() const {
    if (count == 512) return std::all_of(words.begin(), words.end(), [](std::uint64_t w) { return w == ~0ull; });
    return chunk() == (count == 64 ? ~0ull : (1ull << count) - 1);
  }
  std::uint64_t chunk() const {
    const std::uint64_t w = words[begin >> 6];
    return count == 64 ? w : (w >> (begin & 63u)) & ((1ull << count) - 1);
  }
};

template <class It>
bool any_in(It first, It last, VoxelPlane plane) {
  return std::any_of(first, last, [plane](const VoxelBricks::Brick& b) {
    return BitRange{b.plane(plane), 0, 512}.any();
  });
}

}  // namespace

void SweepOcTree::collect(std::span<const Eigen::Vector3f> points, const octomap::point3d& origin,
                          double max_range, VoxelBricks& out, octomap::KeyRay& ray,
                          const CoarseCarving* coarse) const {
  out.clear();
  if (coarse) coarse->cells->clear();
  const auto mark_ray = [&](const octomap::point3d& from, const octomap::point3d& to) {
    if (computeRayKeys(from, to, ray)) out.mark_all(ray, VoxelPlane::miss);
  };
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;  // a bad point must not become a key
    octomap::OcTreeKey key;
    if (!coordToKeyChecked(octomap::point3d(p.x(), p.y(), p.z()), key)) continue;
    if (!out.mark(to_key(key), VoxelPlane::seen)) continue;  // one ray per end voxel
    const octomap::point3d centre = keyToCoord(key);
    const double length = (centre - origin).norm();
    const bool in_range = length <= max_range;
    const octomap::point3d end =
        in_range ? centre : origin + (centre - origin).normalized() * static_cast<float>(max_range);
    if (!coarse) {
      mark_ray(origin, end);
    } else {
      const double carved = std::min(length, max_range);
      if (carved <= coarse->exact_m) {
        mark_ray(origin, end);
      } else {
        const octomap::point3d split =
            origin + (centre - origin).normalized() * static_cast<float>(carved - coarse->exact_m);
        const unsigned b = coarse->cell_bits;
        const VoxelKey cell{static_cast<std::uint16_t>(key[0] >> b), static_cast<std::uint16_t>(key[1] >> b),
                            static_cast<std::uint16_t>(key[2] >> b)};
        if (coarse->cells->mark(cell, VoxelPlane::seen)) mark_ray(origin, split);  // the cell's long ray
        mark_ray(split, end);
      }
    }
    if (in_range) out.mark(to_key(key), VoxelPlane::hit);
  }
  out.finish();
}

void SweepOcTree::apply(const VoxelBricks& sweep) {
  const std::span<const VoxelBricks::Brick> bricks = sweep.bricks();
  if (bricks.empty()) return;
  bool created = false;
  if (root == nullptr) {
    root = new octomap::OcTreeNode();
    ++tree_size;
    size_changed = true;
    created = true;
  }
  walk(root, 0, bricks.begin(), bricks.end(), created);
}

// A node above the bricks: its bricks are [first, last), a run in Morton order.
void SweepOcTree::walk(octomap::OcTreeNode* node, unsigned depth, BrickIt first, BrickIt last, bool just_created) {
  if (!just_created && !nodeHasChildren(node)) {
    // A pruned leaf over all these bricks: OctoMap's early abort skips a voxel whose leaf is
    // already clamped in the update's direction; if that holds for all, nothing changes here.
    const float v = node->getLogOdds();
    const bool misses_change = v > clamping_thres_min && any_in(first, last, VoxelPlane::miss);
    const bool hits_change = v < clamping_thres_max && any_in(first, last, VoxelPlane::hit);
    if (!misses_change && !hits_change) return;
    expandNode(node);
  }
  const unsigned shift = 3 * (kBrickDepth - 1 - depth);
  while (first != last) {
    const auto pos = static_cast<unsigned>((first->morton >> shift) & 7u);
    BrickIt end = first;
    while (end != last && ((end->morton >> shift) & 7u) == pos) ++end;
    bool created = false;
    if (!nodeChildExists(node, pos)) {
      createNodeChild(node, pos);
      created = true;
    }
    octomap::OcTreeNode* child = getNodeChild(node, pos);
    if (depth + 1 == kBrickDepth) {
      assert(end - first == 1);
      walk_brick(child, depth + 1, *first, 0, created);
    } else {
      walk(child, depth + 1, first, end, created);
    }
    first = end;
  }
  finish_inner(node, depth);
}

// A node inside a brick: its voxels are the brick's bits [begin, begin + 8^(16 - depth)).
void SweepOcTree::walk_brick(octomap::OcTreeNode* node, unsigned depth, const VoxelBricks::Brick& brick,
                             unsigned begin, bool just_created) {
  const unsigned count = 1u << (3 * (kTreeDepth - depth));
  const BitRange miss{brick.plane(VoxelPlane::miss), begin, count};
  const BitRange hit{brick.plane(VoxelPlane::hit), begin, count};
  const bool has_miss = miss.any(), has_hit = hit.any();
  if (!has_miss && !has_hit) return;
  // Every voxel below gets the same update: the 8 equal children OctoMap would make (or
  // create) here would be pruned back into this node with exactly this value.
  const bool uniform = (has_miss && !has_hit && miss.all()) || (has_hit && !has_miss && hit.all());
  if (!just_created && !nodeHasChildren(node)) {
    const float v = node->getLogOdds();
    const bool misses_change = has_miss && v > clamping_thres_min;
    const bool hits_change = has_hit && v < clamping_thres_max;
    if (!misses_change && !hits_change) return;  // clamped already: OctoMap's early abort
    if (depth == kTreeDepth || uniform) {
      updateNodeLogOdds(node, has_hit ? prob_hit_log : prob_miss_log);
      return;
    }
    expandNode(node);
  } else if (just_created && (depth == kTreeDepth || uniform)) {
    updateNodeLogOdds(node, has_hit ? prob_hit_log : prob_miss_log);
    return;
  }
  const unsigned child_count = count / 8;
  for (unsigned pos = 0; pos < 8; ++pos) {
    const unsigned child_begin = begin + pos * child_count;
    if (!BitRange{miss.words, child_begin, child_count}.any() && !BitRange{hit.words, child_begin, child_count}.any())
      continue;
    bool created = false;
    if (!nodeChildExists(node, pos)) {
      createNodeChild(node, pos);
      created = true;
    }
    walk_brick(getNodeChild(node, pos), depth + 1, brick, child_begin, created);
  }
  finish_inner(node, depth);
}

// OctoMap's updateInnerOccupancy() and prune() for one touched node, children first: the value
// is the children's maximum, and eight equal leaves fold into their parent (never the root, as
// OctoMap's prune()).
void SweepOcTree::finish_inner(octomap::OcTreeNode* node, unsigned depth) {
  if (depth > 0 && pruneNode(node)) return;
  node->updateOccupancyChildren();
}

}  // namespace refmap::slam3d
