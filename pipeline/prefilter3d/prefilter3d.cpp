#include "pipeline/prefilter3d/prefilter3d.hpp"

#include "pipeline/prefilter3d/organised_outlier_filter.hpp"

#include <pcl/common/common.h>
#include <pcl/common/pca.h>
#include <pcl/filters/crop_box.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <ctime>
#include <cmath>
#include <limits>
#include <optional>

namespace refmap::pipeline::prefilter3d {

namespace {

using Point = pcl::PointXYZI;
using Cloud = pcl::PointCloud<Point>;
using PlaneModel = pcl::SampleConsensusModelPlane<Point>;

Eigen::Vector3f position(const Point& p) { return {p.x, p.y, p.z}; }

OutlierRule outlier_rule(const PreFilter3dOptions& o) {
  OutlierRule rule;
  rule.range_aware = o.outlier_range_aware;
  rule.min_neighbours = o.outlier_min_neighbours;
  rule.radius_m = o.outlier_radius_m;
  rule.expected_share = o.outlier_expected_share;
  rule.floor_neighbours = o.outlier_floor_neighbours;
  rule.radius_beam_steps = o.outlier_radius_beam_steps;
  rule.beam_step_rad = o.beam_step_rad;
  return rule;
}

// CPU time of the calling thread (ms): a step's own cost, not the shared machine's load.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Milliseconds since `since`, and `since` moved to now: one step's share of filter().
double lap_ms(double& since) {
  const double now = thread_cpu_ms();
  const double ms = now - since;
  since = now;
  return ms;
}

// A cloud of a subset of the points, with where each came from (slot of the sweep, or index of
// the cloud it was cut from). The clouds are kept between sweeps: clear() keeps the capacity.
struct TaggedCloud {
  Cloud::Ptr cloud{new Cloud};
  std::vector<std::uint32_t> from;

  void clear() {
    cloud->clear();
    from.clear();
  }
  void add(const Point& p, std::uint32_t source) {
    cloud->push_back(p);
    from.push_back(source);
  }
  // Finite points only: PCL then takes its k-nearest-neighbour path in RadiusOutlierRemoval.
  void seal() {
    cloud->width = static_cast<std::uint32_t>(cloud->size());
    cloud->height = 1;
    cloud->is_dense = true;
  }
  std::size_t size() const { return from.size(); }
};

struct Plane {
  PlaneRect rect;
  Eigen::VectorXf coefficients;  // ax + by + cz + d = 0
  pcl::Indices inliers;          // into the cluster cloud, sorted
  bool alive = true;
};

}  // namespace

struct Prefilter3d::Impl {
  explicit Impl(const PreFilter3dOptions& o) : options(o), outlier(outlier_rule(o)), backprojection(o) {
    crop.setMin(Eigen::Vector4f(o.box_min_x_m, o.box_min_y_m, o.box_min_z_m, 1.0f));
    crop.setMax(Eigen::Vector4f(o.box_max_x_m, o.box_max_y_m, o.box_max_z_m, 1.0f));
    crop.setNegative(true);  // keep what is outside the robot's box
    clustering.setClusterTolerance(o.cluster_tolerance_m);
    clustering.setMinClusterSize(static_cast<pcl::uindex_t>(o.plane_min_points));
    clustering.setMaxClusterSize(std::numeric_limits<pcl::uindex_t>::max());
    clustering.setSearchMethod(cluster_tree);
  }

  void filter(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
              Prefilter3dResult& out);

  // Algorithm 14 lines 2-4.
  void receive(const sweep::Sweep& sweep, Prefilter3dCounters& counters);
  void box_filter(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
                  Prefilter3dCounters& counters);
  void remove_outliers(Prefilter3dCounters& counters);
  // Line 5 (eq. 6.12, 6.13): returns the number of surface echoes.
  std::size_t identify_reflections(const sweep::Sweep& sweep, Prefilter3dCounters& counters);
  // Lines 7-8 (Algorithm 15, identifyPlanes()).
  void find_planes(const Eigen::Vector3f& sensor, Prefilter3dCounters& counters, Prefilter3dTimings& timings);
  bool fit_plane(const pcl::Indices& candidates, const Eigen::Vector3f& sensor, Plane& plane);
  void refit(Plane& plane, const Eigen::Vector3f& sensor);
  void merge_planes(const Eigen::Vector3f& sensor, Prefilter3dCounters& counters);
  // Line 9, cleanScanTuple(): the vision cones.
  void remask(const sweep::Sweep& sweep, Prefilter3dResult& out);
  // Algorithm 16.
  void vote(const sweep::Sweep& sweep, Prefilter3dResult& out);

  PreFilter3dOptions options;
  TaggedCloud received;  // in range; from: slot
  std::vector<std::uint32_t> line_begin;  // per line, first index into `received`
  pcl::IndicesPtr batch{new pcl::Indices};
  pcl::Indices batch_kept;
  pcl::CropBox<Point> crop;
  TaggedCloud outside_box;  // from: slot
  OrganisedOutlierFilter outlier;  // both passes: the range-aware rule (or the thesis' fixed one)
  pcl::Indices kept;
  TaggedCloud g3;  // the cleaned echoes (G_3 .. G_5); from: slot
  std::vector<EchoLabel> label;  // per g3 point
  std::vector<float> beam_nearest, beam_farthest;  // per sweep beam, before the outlier filter
  TaggedCloud surface;           // from: g3 index
  std::vector<std::uint32_t> surface_slots;  // per surface echo, its sweep slot
  TaggedCloud cluster_cloud;     // from: g3 index
  // Unsorted radius results: clustering only needs the set, and sorting the thousands of
  // neighbours of a dense patch near the rig axis tripled its time.
  pcl::search::KdTree<Point>::Ptr cluster_tree{new pcl::search::KdTree<Point>(false)};
  pcl::EuclideanClusterExtraction<Point> clustering;
  std::vector<pcl::PointIndices> clusters;
  pcl::Indices remaining, inliers, rest;
  Cloud::Ptr projected{new Cloud};
  Cloud along_axes;  // the projected inliers in their principal axes
  pcl::PCA<Point> pca;
  std::vector<Plane> planes;  // a pool: [0, plane_count) are this sweep's, the rest keep capacity
  std::size_t plane_count = 0;
  Eigen::VectorXf ransac_coefficients, refined;
  std::vector<VisionCone> cones;
  BackprojectionCheck backprojection;
  ViewedDirections viewed;  // of the cleaned echoes (G_3), for the back-projection
  std::vector<IntensitySample3> surface_samples, behind_samples;
  std::vector<float> behind_intensities;
  std::vector<Eigen::Vector3f> behind_points, valid_points;
};

void Prefilter3d::Impl::receive(const sweep::Sweep& sweep, Prefilter3dCounters& counters) {
  received.clear();
  line_begin.assign(static_cast<std::size_t>(sweep.lines) + 1, 0);
  const std::size_t per_line =
      static_cast<std::size_t>(sweep.beams) * static_cast<std::size_t>(kMaxEchoesPerBeam);
  const std::size_t slots = std::min(sweep.points.size(), per_line * static_cast<std::size_t>(sweep.lines));
  for (std::size_t slot = 0; slot < slots; ++slot) {
    if (slot % per_line == 0) line_begin[slot / per_line] = static_cast<std::uint32_t>(received.size());
    const sweep::SweepPoint& s = sweep.points[slot];
    if (!(s.range > 0.0f) || !std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.z)) continue;
    ++counters.echoes;
    // distanceThresFilter() (eq. 6.10).
    if (s.range < options.range_min_m || s.range > options.range_max_m) {
      ++counters.out_of_range;
      continue;
    }
    Point p;
    p.x = s.x;
    p.y = s.y;
    p.z = s.z;
    p.intensity = s.intensity;
    received.add(p, static_cast<std::uint32_t>(slot));
  }
  line_begin.back() = static_cast<std::uint32_t>(received.size());
  received.seal();
}

// boxFilter() (eq. 6.11) with PCL's CropBox, in the robot frame of each line's time: over a 3 s
// sweep the robot moves, and so does its body in the world frame. Consecutive lines with the
// same pose share one CropBox pass.
void Prefilter3d::Impl::box_filter(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
                                   Prefilter3dCounters& counters) {
  outside_box.clear();
  crop.setInputCloud(received.cloud);
  const auto flush = [&](std::optional<slam::Pose2> pose) {
    if (batch->empty()) return;
    if (pose) {
      const Eigen::Affine3f world_from_robot =
          Eigen::Translation3f(static_cast<float>(pose->x), static_cast<float>(pose->y), 0.0f) *
          Eigen::AngleAxisf(static_cast<float>(pose->yaw), Eigen::Vector3f::UnitZ());
      crop.setTransform(world_from_robot.inverse());  // applied to the points first
      crop.setIndices(batch);
      crop.filter(batch_kept);
    } else {
      batch_kept = *batch;
    }
    counters.robot_body += batch->size() - batch_kept.size();
    for (const auto i : batch_kept) {
      outside_box.add((*received.cloud)[static_cast<std::size_t>(i)], received.from[static_cast<std::size_t>(i)]);
    }
    batch->clear();
  };
  std::optional<slam::Pose2> batch_pose;
  for (int line = 0; line < sweep.lines; ++line) {
    const auto begin = line_begin[static_cast<std::size_t>(line)];
    const auto end = line_begin[static_cast<std::size_t>(line) + 1];
    if (begin == end) continue;
    const std::uint32_t middle_slot = received.from[(begin + end) / 2];
    const std::optional<slam::Pose2> pose = robot.pose_at(sweep.points[middle_slot].time_ns);
    if (!pose) ++counters.lines_without_pose;
    const bool same = pose.has_value() == batch_pose.has_value() &&
                      (!pose || (pose->x == batch_pose->x && pose->y == batch_pose->y &&
                                 pose->yaw == batch_pose->yaw));
    if (!same) flush(batch_pose);
    batch_pose = pose;
    for (auto i = begin; i < end; ++i) batch->push_back(static_cast<pcl::index_t>(i));
  }
  flush(batch_pose);
  outside_box.seal();
}

// outlierFilter() on all echoes (jumping edges, dust), by the per-echo rule (outlier_rule.hpp).
void Prefilter3d::Impl::remove_outliers(Prefilter3dCounters& counters) {
  g3.clear();
  if (options.outlier_min_neighbours > 0 && !outside_box.cloud->empty()) {
    outlier.filter(outside_box.cloud, outside_box.from, kept);
    counters.outlier_tree_queries += outlier.tree_queries();
  } else {
    kept.resize(outside_box.size());
    for (std::size_t i = 0; i < kept.size(); ++i) kept[i] = static_cast<pcl::index_t>(i);
  }
  counters.outliers += outside_box.size() - kept.size();
  for (const auto i : kept) {
    const auto k = static_cast<std::size_t>(i);
    g3.add((*outside_box.cloud)[k], outside_box.from[k]);
  }
  g3.seal();
}

// identifyReflections() (eq. 6.12, 6.13), per beam as the 2D Pre-Filter does: when the farthest
// echo lies more than echo_difference_m behind the nearest, echoes within it of the nearest are
// surface, the others affected; otherwise all valid. The per-beam spread is taken over the
// beam's echoes before the outlier filter (in range, outside the robot's box): what a mirror
// shows lies far down the folded path where the lines are sparse (a mirror beside the rig
// shows a wall 5-7 m away, 10-15 cm between lines), and the outlier filter drops those echoes;
// judged after it, the beam would look single and its mirror echo valid (room-mirror-3d's second
// mirror was never found). The echoes the outlier filter dropped stay dropped. The points of a
// beam are consecutive (slot order).
std::size_t Prefilter3d::Impl::identify_reflections(const sweep::Sweep& sweep,
                                                    Prefilter3dCounters& counters) {
  label.assign(g3.size(), EchoLabel::kValid);
  std::size_t surface_count = 0;
  const auto beam_of = [](std::uint32_t slot) { return slot / kMaxEchoesPerBeam; };
  // Per beam of the sweep: nearest and farthest echo before the outlier filter.
  const std::size_t beams = sweep.points.size() / kMaxEchoesPerBeam;
  beam_nearest.assign(beams, std::numeric_limits<float>::infinity());
  beam_farthest.assign(beams, 0.0f);
  for (const std::uint32_t slot : outside_box.from) {
    const float r = sweep.points[slot].range;
    beam_nearest[beam_of(slot)] = std::min(beam_nearest[beam_of(slot)], r);
    beam_farthest[beam_of(slot)] = std::max(beam_farthest[beam_of(slot)], r);
  }
  std::uint32_t last_split = std::numeric_limits<std::uint32_t>::max();
  for (std::size_t i = 0; i < g3.size(); ++i) {
    const std::uint32_t beam = beam_of(g3.from[i]);
    const float nearest = beam_nearest[beam];
    if (!(beam_farthest[beam] - nearest > options.echo_difference_m)) continue;
    if (beam != last_split) ++counters.double_echo_beams;
    last_split = beam;
    const bool on_surface = sweep.points[g3.from[i]].range - nearest <= options.echo_difference_m;
    label[i] = on_surface ? EchoLabel::kSurface : EchoLabel::kAffected;
    surface_count += on_surface;
  }
  counters.surface_echoes += surface_count;
  return surface_count;
}

// The plane of a cluster (or what is left of it): PCL's RANSAC with the configured threshold
// (the prototype's fit ignored it), the coefficients refined on the inliers, the inliers
// re-selected with the refined plane. PCL's RANSAC is seeded with a fixed value (12345) unless
// asked to be random, and a fresh model per fit makes each fit depend on its points only.
bool Prefilter3d::Impl::fit_plane(const pcl::Indices& candidates, const Eigen::Vector3f& sensor,
                                  Plane& plane) {
  auto model = std::make_shared<PlaneModel>(cluster_cloud.cloud, candidates);
  pcl::RandomSampleConsensus<Point> ransac(model, options.plane_threshold_m);
  ransac.setMaxIterations(options.plane_max_iterations);
  ransac.setNumberOfThreads(1);  // deterministic
  if (!ransac.computeModel()) return false;
  ransac.getInliers(inliers);
  ransac.getModelCoefficients(ransac_coefficients);
  if (static_cast<int>(inliers.size()) < options.plane_min_points) return false;
  model->optimizeModelCoefficients(inliers, ransac_coefficients, plane.coefficients);
  model->selectWithinDistance(plane.coefficients, options.plane_threshold_m, inliers);
  if (static_cast<int>(inliers.size()) < options.plane_min_points) return false;
  plane.inliers.assign(inliers.begin(), inliers.end());
  std::sort(plane.inliers.begin(), plane.inliers.end());
  plane.alive = true;
  refit(plane, sensor);
  return true;
}

// Corners (figure 6.17, eq. 6.14, 6.15): the inliers projected on the plane, their principal
// axes by PCL's PCA, and the extent along the two major ones (the minor one is the normal:
// projected points have no thickness). Re-estimates the coefficients on all inliers first (they
// may be the union of two merged planes).
void Prefilter3d::Impl::refit(Plane& plane, const Eigen::Vector3f& sensor) {
  PlaneModel model(cluster_cloud.cloud, plane.inliers);
  model.optimizeModelCoefficients(plane.inliers, plane.coefficients, refined);
  plane.coefficients = refined;
  model.projectPoints(plane.inliers, plane.coefficients, *projected, false);
  pca.setInputCloud(projected);
  const Eigen::Matrix3f axes = pca.getEigenVectors();  // columns, by decreasing eigenvalue
  const Eigen::Vector4f mean = pca.getMean();
  pca.project(*projected, along_axes);
  Point lo, hi;
  pcl::getMinMax3D(along_axes, lo, hi);
  plane.rect = rectangle_from_extent(mean.head<3>(), axes.col(0), axes.col(1), {lo.x, lo.y},
                                     {hi.x, hi.y}, sensor);
}

// identifyPlanes() (Algorithm 15): outlierFilter() on the surface echoes, Euclidean clusters of
// what remains, and per cluster up to max_planes_per_cluster RANSAC planes.
void Prefilter3d::Impl::find_planes(const Eigen::Vector3f& sensor, Prefilter3dCounters& counters,
                                    Prefilter3dTimings& timings) {
  double clock = thread_cpu_ms();
  plane_count = 0;
  surface.clear();
  surface_slots.clear();
  for (std::size_t i = 0; i < g3.size(); ++i) {
    if (label[i] != EchoLabel::kSurface) continue;
    surface.add((*g3.cloud)[i], static_cast<std::uint32_t>(i));
    surface_slots.push_back(g3.from[i]);
  }
  surface.seal();
  if (options.outlier_min_neighbours > 0) {
    outlier.filter(surface.cloud, surface_slots, kept);
    counters.outlier_tree_queries += outlier.tree_queries();
  } else {
    kept.resize(surface.size());
    for (std::size_t i = 0; i < kept.size(); ++i) kept[i] = static_cast<pcl::index_t>(i);
  }
  // The isolated surface echoes leave G_5 (Algorithm 14 line 7).
  counters.surface_outliers += surface.size() - kept.size();
  for (std::size_t i = 0, k = 0; i < surface.size(); ++i) {
    if (k < kept.size() && static_cast<std::size_t>(kept[k]) == i) {
      ++k;
      continue;
    }
    label[surface.from[i]] = EchoLabel::kInvalid;
  }
  cluster_cloud.clear();
  for (const auto i : kept) {
    const auto k = static_cast<std::size_t>(i);
    cluster_cloud.add((*surface.cloud)[k], surface.from[k]);
  }
  cluster_cloud.seal();
  timings.surface_outliers_ms += lap_ms(clock);
  if (static_cast<int>(cluster_cloud.size()) < options.plane_min_points) return;

  clustering.setInputCloud(cluster_cloud.cloud);
  clusters.clear();  // extract() appends to what is there
  clustering.extract(clusters);
  counters.clusters += clusters.size();
  timings.clusters_ms += lap_ms(clock);
  for (const pcl::PointIndices& cluster : clusters) {
    remaining = cluster.indices;
    std::sort(remaining.begin(), remaining.end());
    for (int k = 0; k < options.max_planes_per_cluster &&
                    static_cast<int>(remaining.size()) >= options.plane_min_points;
         ++k) {
      if (plane_count == planes.size()) planes.emplace_back();
      Plane& plane = planes[plane_count];
      if (!fit_plane(remaining, sensor, plane)) break;
      ++plane_count;
      ++counters.planes;
      rest.clear();
      std::set_difference(remaining.begin(), remaining.end(), plane.inliers.begin(),
                          plane.inliers.end(), std::back_inserter(rest));
      remaining.swap(rest);
    }
  }
  timings.planes_ms += lap_ms(clock);
}

// The same plane across clusters (a mirror split by its frame, a pane by a mullion) is one
// object: parallel, coplanar, overlapping or nearly touching. Fused inliers, refitted.
void Prefilter3d::Impl::merge_planes(const Eigen::Vector3f& sensor, Prefilter3dCounters& counters) {
  const MergeRule rule{options.merge_angle_rad, options.plane_threshold_m, options.merge_gap_m};
  for (std::size_t i = 0; i < plane_count; ++i) {
    if (!planes[i].alive) continue;
    for (bool merged = true; merged;) {
      merged = false;
      for (std::size_t j = i + 1; j < plane_count; ++j) {
        if (!planes[j].alive || !same_plane(planes[i].rect, planes[j].rect, rule)) continue;
        rest.clear();
        std::set_union(planes[i].inliers.begin(), planes[i].inliers.end(),
                       planes[j].inliers.begin(), planes[j].inliers.end(), std::back_inserter(rest));
        planes[i].inliers.swap(rest);
        planes[j].alive = false;
        refit(planes[i], sensor);
        ++counters.merged_planes;
        merged = true;
      }
    }
  }
}

// cleanScanTuple() (figure 6.21): inside an object's cone an echo within the threshold of its
// plane along the beam is on the surface, one farther behind is affected, a nearer one valid;
// where cones overlap the nearest plane along the beam decides. Outside every cone all echoes
// are valid (the thesis' "all other points"); invalid ones stay invalid.
void Prefilter3d::Impl::remask(const sweep::Sweep& sweep, Prefilter3dResult& out) {
  const Eigen::Vector3f sensor = sweep.origin.cast<float>();
  cones.clear();
  for (const Object3d& object : out.objects) cones.emplace_back(sensor, object.rect);
  const float eps = options.vision_cone_threshold_m;
  for (std::size_t i = 0; i < g3.size(); ++i) {
    if (label[i] == EchoLabel::kInvalid) continue;
    const Eigen::Vector3f p = position((*g3.cloud)[i]);
    float plane_range = std::numeric_limits<float>::infinity();
    int object = -1;
    for (std::size_t o = 0; o < cones.size(); ++o) {
      if (!cones[o].contains(p)) continue;
      const float r = cones[o].plane_range(p);
      if (r < plane_range) {
        plane_range = r;
        object = static_cast<int>(o);
      }
    }
    if (object < 0) {
      label[i] = EchoLabel::kValid;
      continue;
    }
    const float behind = (p - sensor).norm() - plane_range;
    label[i] = behind < -eps ? EchoLabel::kValid : behind > eps ? EchoLabel::kAffected : EchoLabel::kSurface;
    if (label[i] != EchoLabel::kValid) out.object[g3.from[i]] = static_cast<std::int16_t>(object);
  }
}

// analyzeObjectType() (Algorithm 16) per object, from the re-masked echoes.
void Prefilter3d::Impl::vote(const sweep::Sweep& sweep, Prefilter3dResult& out) {
  valid_points.clear();
  viewed.clear(sweep.origin.cast<float>());
  for (std::size_t i = 0; i < g3.size(); ++i) {
    const Eigen::Vector3f p = position((*g3.cloud)[i]);
    viewed.add(p);
    if (label[i] == EchoLabel::kValid) valid_points.push_back(p);
  }
  for (Object3d& object : out.objects) {
    surface_samples.clear();
    behind_samples.clear();
    behind_intensities.clear();
    behind_points.clear();
    for (std::size_t i = 0; i < g3.size(); ++i) {
      const std::uint32_t slot = g3.from[i];
      if (out.object[slot] != object.id) continue;
      const sweep::SweepPoint& s = sweep.points[slot];
      if (label[i] == EchoLabel::kSurface) {
        surface_samples.push_back({s.intensity, s.range});
      } else if (label[i] == EchoLabel::kAffected) {
        behind_samples.push_back({s.intensity, s.range});
        behind_intensities.push_back(s.intensity);
        behind_points.push_back(position((*g3.cloud)[i]));
      }
    }
    object.surface_points = static_cast<int>(surface_samples.size());
    object.behind_points = static_cast<int>(behind_samples.size());
    object.votes.intensity_factor = intensity_factor_vote(surface_samples, behind_samples, options);
    object.votes.backprojection = backprojection.run(object.rect, behind_points, valid_points, viewed);
    object.votes.variation = variation_vote(behind_intensities, options);
    const Decision decision = decide(object.votes, options);
    object.kind = decision.kind;
    object.confidence = decision.confidence;
  }
}

void Prefilter3d::Impl::filter(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
                               Prefilter3dResult& out) {
  out.counters = {};
  out.timings = {};
  Prefilter3dTimings& timings = out.timings;
  const double start = thread_cpu_ms();
  double clock = start;
  out.labels.assign(sweep.points.size(), EchoLabel::kInvalid);
  out.object.assign(sweep.points.size(), -1);
  out.objects.clear();
  out.objects.reserve(static_cast<std::size_t>(options.max_objects));
  Prefilter3dCounters& counters = out.counters;
  const Eigen::Vector3f sensor = sweep.origin.cast<float>();

  receive(sweep, counters);                                     // line 2, distanceThresFilter()
  timings.receive_ms = lap_ms(clock);
  box_filter(sweep, robot, counters);                           // line 3, boxFilter()
  timings.box_ms = lap_ms(clock);
  outlier.set_sweep(sweep, robot);
  remove_outliers(counters);                                    // line 4, outlierFilter()
  timings.outliers_ms = lap_ms(clock);
  const std::size_t surface_count = identify_reflections(sweep, counters);  // line 5
  timings.reflections_ms = lap_ms(clock);
  if (static_cast<int>(surface_count) >= options.plane_min_points) {         // line 6
    find_planes(sensor, counters, timings);                     // lines 7-8, Algorithm 15
    clock = thread_cpu_ms();
    merge_planes(sensor, counters);
    for (std::size_t p = 0; p < plane_count; ++p) {
      const Plane& plane = planes[p];
      if (!plane.alive) continue;
      // A patch narrower than the inlier slab (2 x plane_threshold_m) does not fix its normal:
      // RANSAC may tilt the plane freely about the patch's long axis (a few scan lines of a
      // partial sweep on a pane gave a plane 60 deg off it). Not an object.
      if (std::min(plane.rect.width_m, plane.rect.height_m) < 2.0f * options.plane_threshold_m) {
        ++counters.degenerate_planes;
        continue;
      }
      if (static_cast<int>(out.objects.size()) >= options.max_objects) {
        ++counters.dropped_planes;
        continue;
      }
      Object3d object;
      object.id = static_cast<int>(out.objects.size());
      object.rect = plane.rect;
      object.corners = plane.rect.corners();
      object.plane_inliers = static_cast<int>(plane.inliers.size());
      out.objects.push_back(object);
    }
  }
  timings.planes_ms += lap_ms(clock);
  // Line 9 (cleanScanTuple) with objects; line 11 (G_out <- G_3: all valid) without.
  remask(sweep, out);
  timings.remask_ms = lap_ms(clock);
  if (!out.objects.empty()) vote(sweep, out);
  timings.votes_ms = lap_ms(clock);

  for (std::size_t i = 0; i < g3.size(); ++i) out.labels[g3.from[i]] = label[i];
  for (const EchoLabel l : out.labels) {
    counters.valid += l == EchoLabel::kValid;
    counters.surface += l == EchoLabel::kSurface;
    counters.affected += l == EchoLabel::kAffected;
  }
  counters.invalid = counters.echoes - counters.valid - counters.surface - counters.affected;
  timings.total_ms = thread_cpu_ms() - start;
}

Prefilter3d::Prefilter3d(const PreFilter3dOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Prefilter3d::~Prefilter3d() = default;

void Prefilter3d::filter(const sweep::Sweep& sweep, const sweep::RobotPoseSource& robot,
                         Prefilter3dResult& out) {
  impl_->filter(sweep, robot, out);
}

const PreFilter3dOptions& Prefilter3d::options() const { return impl_->options; }

}  // namespace refmap::pipeline::prefilter3d
