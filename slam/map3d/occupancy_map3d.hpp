// The 3D map of issue 7: an OctoMap occupancy octree (thesis section 6.2 and appendix A.6's
// sensor model) fed with filtered sweeps, and edited in place after classification as the 2D
// map is (slam/map_update.hpp): a mirror's surface is inserted, what was mapped behind it from
// the places that looked into it is cleared, the mirrored points are inserted where they really
// are; behind glass everything is kept. The thesis built two maps; refmap keeps this one.
//
// OctoMap stays behind this header (pimpl): the daemon and the HTTP server that include it do
// not pay for OctoMap's templates. Single-threaded: owned by the 3D map stage.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace refmap::slam3d {

// How a sweep goes into the tree (docs/map3d.md, "Insertion"):
// - fast: the same map as OctoMap's own insertion (the same voxels with the same log-odds,
//   tested node for node), computed with bit masks and one tree walk: ~10x faster;
// - octomap: OctoMap's insertPointCloud(discretize, lazy) + updateInnerOccupancy + prune, the
//   reference;
// - coarse: fast, but free space is carved along one ray per coarse cell of end voxels (beams
//   0.25 deg apart pass the same voxels) and only the last coarse_exact_m before each end voxel
//   along its own ray: the same hits, a subset of the free voxels. Opt-in.
enum class Map3dInsertion { fast, octomap, coarse };

struct Map3dOptions {
  double resolution_m = 0.025;  // voxel edge (thesis: 2.5 cm)
  double prob_hit = 0.8;        // sensor model (appendix A.6)
  double prob_miss = 0.31;
  double clamp_min = 0.12;      // clamping thresholds: the map stays updatable
  double clamp_max = 0.95;
  double max_range_m = 30.0;    // longer beams carve free space up to this range only
  Map3dInsertion insertion = Map3dInsertion::fast;
  // coarse insertion only: the cell edge in voxels (2, 4 or 8) and the stretch before each end
  // point carved along its own ray (m).
  int coarse_cell_voxels = 4;
  double coarse_exact_m = 0.25;

  // Empty when valid, else "map3d.<field> = <value>: must be in <range>".
  std::string validate() const;
};

// A planar, convex quadrilateral (a mirror or a pane) by its corners in order, world frame (m).
struct PlanarQuad {
  std::array<Eigen::Vector3d, 4> corners;

  Eigen::Vector3d centre() const;
  // Unit normal by the right-hand rule over the corner order.
  Eigen::Vector3d normal() const;
  // Where the segment from -> to crosses the quad, if it does (end points included).
  std::optional<Eigen::Vector3d> crossing(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
};

class OccupancyMap3d {
 public:
  explicit OccupancyMap3d(const Map3dOptions& options = {});
  ~OccupancyMap3d();
  OccupancyMap3d(OccupancyMap3d&&) noexcept;
  OccupancyMap3d& operator=(OccupancyMap3d&&) noexcept;

  const Map3dOptions& options() const { return options_; }

  // One sweep: a ray from origin to each point (world frame, m): free space along it, a hit at
  // its end (the thesis' sensor model, beams past max range carve free space only).
  void insert_sweep(std::span<const Eigen::Vector3f> points, const Eigen::Vector3d& origin);

  // Forces the quad's surface in: every voxel it passes through is set to the upper clamping
  // value, so one later miss does not erase a mirror that returns few echoes. Voxels written.
  std::size_t insert_surface(const PlanarQuad& quad);

  // Clears (makes unknown) every known voxel behind the quad as seen from any of the viewpoints
  // (the segment from a viewpoint to the voxel's centre crosses the quad: the vision cone of the
  // thesis' four planes through the sensor and the corners), at most depth_m behind its plane.
  // Voxels cleared.
  std::size_t clear_behind(const PlanarQuad& quad, std::span<const Eigen::Vector3d> viewpoints,
                           double depth_m);

  // Mirrored points put back where they really are: a ray from each one's hit on the mirror to
  // its true position (free space where the light really went, a hit at the end).
  void insert_reflected(std::span<const Eigen::Vector3f> mirror_hits,
                        std::span<const Eigen::Vector3f> true_points);

  // Occupancy probability of the voxel holding p, or nullopt when it is unknown.
  std::optional<double> occupancy(const Eigen::Vector3d& p) const;
  bool occupied(const Eigen::Vector3d& p) const;

  // OctoMap binary (.bt, what octovis and octomap_server read), written with writeBinaryConst:
  // the live tree is neither pruned nor thresholded by writing it.
  std::string to_bt() const;
  // OctoMap's full format (.ot): every node with its log-odds, so two maps compare exactly.
  std::string to_ot() const;
  // A map read back from to_bt()'s bytes (e.g. a run's map3d.bt): the file's resolution, the
  // other options from `options`; nullopt when the bytes are not an OcTree binary file. The
  // binary format holds occupied / free only: voxels come back at the clamping thresholds.
  static std::optional<OccupancyMap3d> from_bt(const std::string& bytes, Map3dOptions options = {});
  // Centres of the occupied voxels (leaf centres; a pruned leaf counts once, at its centre).
  std::vector<Eigen::Vector3f> occupied_centres() const;
  std::size_t occupied_voxels() const;  // at the finest resolution
  // The centre of every occupied voxel at the finest resolution (a pruned leaf gives all of its
  // voxels): occupied_voxels() points.
  std::vector<Eigen::Vector3f> occupied_voxel_centres() const;
  // The same for the known free voxels (comparing insertions, docs/map3d.md).
  std::vector<Eigen::Vector3f> free_voxel_centres() const;
  std::size_t memory_bytes() const;

 private:
  struct Tree;
  Map3dOptions options_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace refmap::slam3d
