#include "slam/map3d/occupancy_map3d.hpp"

#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <sstream>
#include <utility>

#include "slam/map3d/sweep_octree.hpp"

namespace refmap::slam3d {

namespace {

octomap::point3d to_octo(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}
octomap::point3d to_octo(const Eigen::Vector3f& p) { return {p.x(), p.y(), p.z()}; }

// A node's centre, in double precision from its key. OctoMap's point3d overload of keyToCoord
// rounds each coordinate to float, and GCC 12 at -O2 leaves that rounding out for two of the
// three axes (it keeps keyToCoord's double results): a voxel whose centre lies exactly on a
// region's boundary (exactly `depth` behind the plane, or on the cone's edge) then fell inside
// at -O2 and outside at -O1. The double centre is the grid's own and the same at every level.
Eigen::Vector3d centre_of(const octomap::OcTree& tree, const octomap::OcTreeKey& key, unsigned depth) {
  return {tree.keyToCoord(key[0], depth), tree.keyToCoord(key[1], depth), tree.keyToCoord(key[2], depth)};
}

std::string range_error(const char* field, double value, const char* range) {
  std::ostringstream s;
  s << "map3d." << field << " = " << value << ": must be in " << range;
  return s.str();
}

// The region cleared behind a quad for one viewpoint: behind the plane (the side away from the
// viewpoint), at most `depth` deep, inside the cone from the viewpoint through the quad.
struct ShadowRegion {
  const PlanarQuad* quad;
  Eigen::Vector3d viewpoint;
  Eigen::Vector3d normal;
  double side;  // +1 / -1: the viewpoint's side of the plane
  double depth;

  bool contains(const Eigen::Vector3d& p) const {
    const double behind = -side * normal.dot(p - quad->corners[0]);
    return behind > 0.0 && behind <= depth && quad->crossing(viewpoint, p).has_value();
  }
};

// Removes the voxels inside any of the regions from the tree, walking it from the root.
// OctoMap's own deleteNode() is not used: when it removes a node's last child it leaves an
// empty child array behind and then deletes that node (an assertion in Debian's build, a leak
// otherwise). Here a node that loses all its children is first collapsed (eight equal leaves,
// pruned), so it has no array left when it goes.
class ShadowClearing {
 public:
  ShadowClearing(octomap::OcTree& tree, const std::vector<ShadowRegion>& regions, const Eigen::AlignedBox3d& bounds)
      : tree_(tree), regions_(regions), bounds_(bounds), max_depth_(tree.getTreeDepth()) {}

  std::size_t run() {
    octomap::OcTreeNode* root = tree_.getRoot();
    if (!root) return 0;
    const auto centre_key = static_cast<octomap::key_type>(1u << (max_depth_ - 1));
    if (clear(root, octomap::OcTreeKey(centre_key, centre_key, centre_key), 0)) tree_.clear();
    return voxels_;
  }

 private:
  bool inside_any(const Eigen::Vector3d& p) const {
    return std::any_of(regions_.begin(), regions_.end(), [&](const ShadowRegion& r) { return r.contains(p); });
  }
  // Each region is convex: a box whose eight corners lie in one region lies in it whole.
  bool wholly_inside(const Eigen::Vector3d& centre, double size) const {
    for (const ShadowRegion& r : regions_) {
      bool all = true;
      for (int k = 0; k < 8 && all; ++k) {
        const Eigen::Vector3d corner(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
        all = r.contains(centre + 0.5 * size * corner);
      }
      if (all) return true;
    }
    return false;
  }
  std::size_t voxels_in(unsigned depth) const {
    const std::size_t side = std::size_t{1} << (max_depth_ - depth);
    return side * side * side;
  }

  // True when the caller is to remove `node` (it is then a leaf).
  bool clear(octomap::OcTreeNode* node, const octomap::OcTreeKey& key, unsigned depth) {
    const double size = tree_.getNodeSize(depth);
    const Eigen::Vector3d centre = centre_of(tree_, key, depth);
    const Eigen::AlignedBox3d cell(centre.array() - 0.5 * size, centre.array() + 0.5 * size);
    if (!cell.intersects(bounds_)) return false;
    const bool leaf = !tree_.nodeHasChildren(node);
    if (depth == max_depth_) {
      if (!inside_any(centre)) return false;
      ++voxels_;
      return true;
    }
    if (leaf && wholly_inside(centre, size)) {
      voxels_ += voxels_in(depth);
      return true;
    }
    if (leaf) tree_.expandNode(node);  // a pruned block the region's boundary passes through
    const auto offset = static_cast<octomap::key_type>((1u << (max_depth_ - 1)) >> (depth + 1));
    for (unsigned i = 0; i < 8; ++i) {
      if (!tree_.nodeChildExists(node, i)) continue;
      octomap::OcTreeKey child_key;
      octomap::computeChildKey(i, offset, key, child_key);
      octomap::OcTreeNode* child = tree_.getNodeChild(node, i);
      if (clear(child, child_key, depth + 1)) tree_.deleteNodeChild(node, i);
    }
    if (tree_.nodeHasChildren(node)) {
      node->updateOccupancyChildren();
      return false;
    }
    for (unsigned i = 0; i < 8; ++i) tree_.createNodeChild(node, i);  // equal, so prunable
    tree_.pruneNode(node);
    return true;
  }

  octomap::OcTree& tree_;
  const std::vector<ShadowRegion>& regions_;
  const Eigen::AlignedBox3d& bounds_;
  unsigned max_depth_;
  std::size_t voxels_ = 0;
};

}  // namespace

std::string Map3dOptions::validate() const {
  if (!(resolution_m >= 0.005 && resolution_m <= 1.0)) return range_error("resolution_m", resolution_m, "[0.005, 1]");
  if (!(prob_hit > 0.5 && prob_hit < 1.0)) return range_error("prob_hit", prob_hit, "(0.5, 1)");
  if (!(prob_miss > 0.0 && prob_miss < 0.5)) return range_error("prob_miss", prob_miss, "(0, 0.5)");
  if (!(clamp_min > 0.0 && clamp_min < 0.5)) return range_error("clamp_min", clamp_min, "(0, 0.5)");
  if (!(clamp_max > 0.5 && clamp_max < 1.0)) return range_error("clamp_max", clamp_max, "(0.5, 1)");
  if (!(max_range_m > 0.0 && max_range_m <= 100.0)) return range_error("max_range_m", max_range_m, "(0, 100]");
  if (insertion != Map3dInsertion::fast && insertion != Map3dInsertion::octomap && insertion != Map3dInsertion::coarse)
    return "map3d.insertion = " + std::to_string(static_cast<int>(insertion)) + ": must be fast, octomap or coarse";
  if (coarse_cell_voxels != 2 && coarse_cell_voxels != 4 && coarse_cell_voxels != 8)
    return range_error("coarse_cell_voxels", coarse_cell_voxels, "{2, 4, 8}");
  if (!(coarse_exact_m >= 0.0 && coarse_exact_m <= 2.0)) return range_error("coarse_exact_m", coarse_exact_m, "[0, 2]");
  return {};
}

Eigen::Vector3d PlanarQuad::centre() const {
  return (corners[0] + corners[1] + corners[2] + corners[3]) / 4.0;
}

Eigen::Vector3d PlanarQuad::normal() const {
  // Diagonals' cross product: robust to a slightly non-planar or nearly degenerate corner.
  return (corners[2] - corners[0]).cross(corners[3] - corners[1]).normalized();
}

std::optional<Eigen::Vector3d> PlanarQuad::crossing(const Eigen::Vector3d& from,
                                                    const Eigen::Vector3d& to) const {
  const Eigen::Vector3d n = normal();
  const Eigen::Vector3d d = to - from;
  const double denom = n.dot(d);
  if (std::abs(denom) < 1e-12) return std::nullopt;  // parallel to the plane
  const double t = n.dot(corners[0] - from) / denom;
  if (t < 0.0 || t > 1.0) return std::nullopt;
  const Eigen::Vector3d p = from + t * d;
  constexpr double kOnEdge = 1e-9;  // m^2: a point on an edge is inside
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector3d& a = corners[i];
    const Eigen::Vector3d& b = corners[(i + 1) % 4];
    if ((b - a).cross(p - a).dot(n) < -kOnEdge) return std::nullopt;
  }
  return p;
}

struct OccupancyMap3d::Tree {
  explicit Tree(const Map3dOptions& o) : octree(o.resolution_m) {
    octree.setProbHit(o.prob_hit);
    octree.setProbMiss(o.prob_miss);
    octree.setClampingThresMin(o.clamp_min);
    octree.setClampingThresMax(o.clamp_max);
  }
  SweepOcTree octree;
  // Reused between sweeps: once sized, a sweep of the same extent allocates nothing but nodes.
  VoxelBricks sweep;
  VoxelBricks coarse_cells;  // the coarse insertion's cells that cast their long ray already
  octomap::KeyRay ray;
  octomap::Pointcloud cloud;  // the octomap insertion's input
};

OccupancyMap3d::OccupancyMap3d(const Map3dOptions& options)
    : options_(options), tree_(std::make_unique<Tree>(options)) {}
OccupancyMap3d::~OccupancyMap3d() = default;
OccupancyMap3d::OccupancyMap3d(OccupancyMap3d&&) noexcept = default;
OccupancyMap3d& OccupancyMap3d::operator=(OccupancyMap3d&&) noexcept = default;

void OccupancyMap3d::insert_sweep(std::span<const Eigen::Vector3f> points, const Eigen::Vector3d& origin) {
  SweepOcTree& tree = tree_->octree;
  if (options_.insertion == Map3dInsertion::fast) {
    tree.collect(points, to_octo(origin), options_.max_range_m, tree_->sweep, tree_->ray);
    tree.apply(tree_->sweep);
    return;
  }
  if (options_.insertion == Map3dInsertion::coarse) {
    const CoarseCarving coarse{static_cast<unsigned>(std::countr_zero(static_cast<unsigned>(options_.coarse_cell_voxels))),
                               options_.coarse_exact_m, &tree_->coarse_cells};
    tree.collect(points, to_octo(origin), options_.max_range_m, tree_->sweep, tree_->ray, &coarse);
    tree.apply(tree_->sweep);
    return;
  }
  octomap::Pointcloud& cloud = tree_->cloud;
  cloud.clear();
  cloud.reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud.push_back(to_octo(p));
  // discretize: one update per voxel per sweep however many beams end in it (OctoMap's own
  // answer to the many near-duplicate rays of a dense sweep). Lazy: inner nodes are updated and
  // the tree pruned once per sweep, not once per voxel.
  tree.insertPointCloud(cloud, to_octo(origin), options_.max_range_m, true, true);
  tree.updateInnerOccupancy();
  tree.prune();
}

std::size_t OccupancyMap3d::insert_surface(const PlanarQuad& quad) {
  octomap::OcTree& tree = tree_->octree;
  const auto& c = quad.corners;
  const double longest = std::max({(c[1] - c[0]).norm(), (c[2] - c[3]).norm(), (c[3] - c[0]).norm(),
                                   (c[2] - c[1]).norm()});
  // Half-voxel sampling of the bilinear patch: every voxel the surface passes through is hit.
  const int steps = std::max(1, static_cast<int>(std::ceil(2.0 * longest / options_.resolution_m)));
  octomap::KeySet keys;
  for (int i = 0; i <= steps; ++i) {
    const double u = static_cast<double>(i) / steps;
    const Eigen::Vector3d lo = c[0] + u * (c[1] - c[0]);
    const Eigen::Vector3d hi = c[3] + u * (c[2] - c[3]);
    for (int j = 0; j <= steps; ++j) {
      const Eigen::Vector3d p = lo + (static_cast<double>(j) / steps) * (hi - lo);
      octomap::OcTreeKey key;
      if (tree.coordToKeyChecked(to_octo(p), key)) keys.insert(key);
    }
  }
  const float top = tree.getClampingThresMaxLog();
  for (const octomap::OcTreeKey& key : keys) tree.setNodeValue(key, top);
  return keys.size();
}

std::size_t OccupancyMap3d::clear_behind(const PlanarQuad& quad, std::span<const Eigen::Vector3d> viewpoints,
                                         double depth_m) {
  octomap::OcTree& tree = tree_->octree;
  const Eigen::Vector3d n = quad.normal();
  const double depth = std::clamp(depth_m, 0.0, options_.max_range_m);
  std::vector<ShadowRegion> regions;
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : viewpoints) {
    const double height = n.dot(v - quad.corners[0]);
    if (std::abs(height) < 1e-6) continue;  // in the plane: sees nothing through it
    regions.push_back({&quad, v, n, height > 0 ? 1.0 : -1.0, depth});
    for (const Eigen::Vector3d& c : quad.corners) {
      box.extend(c);
      // The cone's edge through this corner, down to `depth` behind the plane (a grazing view
      // reaches far sideways: bounded by the map's range).
      const Eigen::Vector3d d = c - v;
      const double sink = std::abs(n.dot(d));
      const double reach = sink > 1e-9 ? std::min(depth / sink, options_.max_range_m / d.norm()) : 0.0;
      box.extend(c + reach * d);
    }
  }
  if (regions.empty()) return 0;

  ShadowClearing clearing{tree, regions, box};
  return clearing.run();
}

void OccupancyMap3d::insert_reflected(std::span<const Eigen::Vector3f> mirror_hits,
                                      std::span<const Eigen::Vector3f> true_points) {
  const std::size_t n = std::min(mirror_hits.size(), true_points.size());
  for (std::size_t i = 0; i < n; ++i) {
    tree_->octree.insertRay(to_octo(mirror_hits[i]), to_octo(true_points[i]), options_.max_range_m);
  }
}

std::optional<double> OccupancyMap3d::occupancy(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* node = tree_->octree.search(to_octo(p));
  if (!node) return std::nullopt;
  return node->getOccupancy();
}

bool OccupancyMap3d::occupied(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* node = tree_->octree.search(to_octo(p));
  return node && tree_->octree.isNodeOccupied(node);
}

std::string OccupancyMap3d::to_bt() const {
  // writeBinaryConst() would write the same, but Debian's liboctomap is built with its debug
  // output on and prints " done." to stderr after every map: one stray log line per snapshot.
  // So the five header lines it writes are written here, and OctoMap writes the nodes.
  std::ostringstream out;
  out << "# Octomap OcTree binary file\n# (feel free to add / change comments, but leave the first "
         "line as it is!)\n#\n"
      << "id " << tree_->octree.getTreeType() << '\n'
      << "size " << tree_->octree.size() << '\n'
      << "res " << tree_->octree.getResolution() << '\n'
      << "data\n";
  tree_->octree.writeBinaryData(out);
  return std::move(out).str();
}

std::string OccupancyMap3d::to_ot() const {
  std::ostringstream out;
  tree_->octree.write(out);
  return std::move(out).str();
}

std::optional<OccupancyMap3d> OccupancyMap3d::from_bt(const std::string& bytes, Map3dOptions options) {
  if (!bytes.starts_with("# Octomap OcTree binary file")) return std::nullopt;
  OccupancyMap3d map(options);
  std::istringstream in(bytes);
  if (!map.tree_->octree.readBinary(in)) return std::nullopt;  // sets the file's resolution
  map.options_.resolution_m = map.tree_->octree.getResolution();
  return map;
}

namespace {

// Every finest voxel centre of the leaves whose occupancy is `occupied`.
std::vector<Eigen::Vector3f> voxel_centres(const octomap::OcTree& tree, bool occupied) {
  std::vector<Eigen::Vector3f> centres;
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it) != occupied) continue;
    const int n = 1 << (tree.getTreeDepth() - it.getDepth());
    const double first = -0.5 * it.getSize() + 0.5 * res;  // the leaf's lowest voxel centre, relative
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          centres.emplace_back(static_cast<float>(it.getX() + first + i * res),
                               static_cast<float>(it.getY() + first + j * res),
                               static_cast<float>(it.getZ() + first + k * res));
  }
  return centres;
}

}  // namespace

std::vector<Eigen::Vector3f> OccupancyMap3d::occupied_voxel_centres() const {
  return voxel_centres(tree_->octree, true);
}

std::vector<Eigen::Vector3f> OccupancyMap3d::free_voxel_centres() const { return voxel_centres(tree_->octree, false); }

std::vector<Eigen::Vector3f> OccupancyMap3d::occupied_centres() const {
  std::vector<Eigen::Vector3f> centres;
  const octomap::OcTree& tree = tree_->octree;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) centres.emplace_back(it.getX(), it.getY(), it.getZ());
  }
  return centres;
}

std::size_t OccupancyMap3d::occupied_voxels() const {
  const octomap::OcTree& tree = tree_->octree;
  const unsigned max_depth = tree.getTreeDepth();
  std::size_t voxels = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const std::size_t side = std::size_t{1} << (max_depth - it.getDepth());
    voxels += side * side * side;
  }
  return voxels;
}

std::size_t OccupancyMap3d::memory_bytes() const { return tree_->octree.memoryUsage(); }

}  // namespace refmap::slam3d
