// The 3D stage against the real simulator (tools/sim/world3d) and its ground truth: sweeps per
// half turn, the constant-rate rig angle, the scan lines handed to the 2D pipeline, voxels on
// the scene's real surfaces, the mirror's corners, determinism, and the overload policy.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <mutex>
#include <numbers>
#include <optional>
#include <vector>

#include "pipeline/pipeline2d.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "pipeline/scan_conversion.hpp"
#include "sim_scans.hpp"

namespace refmap::pipeline {
namespace {

using testing::RenderedTimedScan;
using testing::SimScans;

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Vector3d to_eigen(const sim3d::Vec3& v) { return {v.x, v.y, v.z}; }

// Distance from p to a planar convex polygon.
double polygon_distance(const Eigen::Vector3d& p, const std::vector<sim3d::Vec3>& face) {
  const Eigen::Vector3d a = to_eigen(face[0]);
  const Eigen::Vector3d n = (to_eigen(face[1]) - a).cross(to_eigen(face[2]) - a).normalized();
  const Eigen::Vector3d q = p - n.dot(p - a) * n;  // projection on the plane
  bool inside = true;
  double edge_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < face.size(); ++i) {
    const Eigen::Vector3d e0 = to_eigen(face[i]);
    const Eigen::Vector3d e1 = to_eigen(face[(i + 1) % face.size()]);
    if ((e1 - e0).cross(q - e0).dot(n) < 0.0) inside = false;
    const double f = std::clamp((p - e0).dot(e1 - e0) / (e1 - e0).squaredNorm(), 0.0, 1.0);
    edge_distance = std::min(edge_distance, (p - (e0 + f * (e1 - e0))).norm());
  }
  // Corner order may be either way round: inside means all on one side.
  if (!inside) {
    inside = true;
    for (std::size_t i = 0; i < face.size(); ++i) {
      const Eigen::Vector3d e0 = to_eigen(face[i]);
      const Eigen::Vector3d e1 = to_eigen(face[(i + 1) % face.size()]);
      if ((e1 - e0).cross(q - e0).dot(n) > 0.0) inside = false;
    }
  }
  return inside ? std::abs(n.dot(p - a)) : edge_distance;
}

// Distance from p to the nearest surface of the scene.
double surface_distance(const sim3d::Scene3d& scene, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const sim3d::Object3& object : scene.objects) {
    for (const auto& face : object.faces) best = std::min(best, polygon_distance(p, face));
  }
  return best;
}

const sim3d::Object3& object_named(const sim3d::Scene3d& scene, const std::string& id) {
  for (const sim3d::Object3& o : scene.objects) {
    if (o.id == id) return o;
  }
  throw std::runtime_error("no object " + id);
}

Pipeline3dOptions standing_options(const sim3d::Scene3d& scene, bool filters) {
  Pipeline3dOptions o;
  o.rig = testing::extrinsics_of(scene);
  o.angle_source = RigAngleSource::ConstantRate;
  o.constant_rpm = scene.rig.rpm;
  o.constant_start_angle_rad = scene.rig.start_angle;
  o.localisation = Localisation::Fixed;
  const sim::Pose2 start = scene.trajectory.pose_at(0.0);
  o.fixed_pose = {start.x, start.y, start.yaw};
  o.filters = filters;
  o.snapshot_every_sweeps = 0;
  return o;
}

// A ScanSink that keeps what it is handed (the 2D pipeline's place), as LaserScans.
class RecordingSink final : public scip::ScanSink {
 public:
  void on_scan(const scip::TimedScan& timed) override {
    LaserScan scan;
    to_laser_scan(timed.scan, SensorGeometry{}, scans.size(), timed.host_time_ns, timed.sensor_time_ms, scan);
    scans.push_back(scan);
  }
  std::vector<LaserScan> scans;
};

TEST(ConstantRateRigAngle, MatchesTheSimulatorsRigAngleFromTheSensorStamps) {
  SimScans sim(sim3d::load_scene3d(testing::scene_path("room-mirror-3d")));
  sweep::ConstantRateRigAngle rate(sim.scene().rig.rpm, sim.scene().rig.start_angle);
  RenderedTimedScan scan;
  const double step_s = sim.scene().scanner.scan_period_s / sim.scene().scanner.ares;
  for (int k : {0, 1, 7, 119, 120, 121, 400}) {
    sim.render(k, scan);
    // Host times far from the sensor's: only the stamp and the beam offset count.
    rate.begin_scan(scan.host_time_ns + 123'456'789, scan.sensor_time_ms);
    const std::int64_t first = scan.host_time_ns + 123'456'789;
    EXPECT_NEAR(*rate.angle_at(first), scan.start_rig_angle, 1e-6) << "scan " << k;
    const std::int64_t last = first + static_cast<std::int64_t>(std::llround(1080 * step_s * 1e9));
    EXPECT_NEAR(*rate.angle_at(last), scan.end_rig_angle, 1e-6) << "scan " << k;
  }
}

TEST(Pipeline3d, OneSweepPerHalfTurn) {
  SimScans sim(sim3d::load_scene3d(testing::scene_path("room-mirror-3d")));
  Pipeline3dOptions options = standing_options(sim.scene(), /*filters=*/false);
  std::vector<std::int64_t> indices;
  std::mutex m;
  options.snapshot_every_sweeps = 1;
  Pipeline3d pipe(options, nullptr, nullptr, nullptr, [&](const std::shared_ptr<const Map3dSnapshot>& s) {
    const std::lock_guard lock(m);
    indices.push_back(s->sweep_index);
  });
  // 250 scans at 1.5 deg each: from 0 to 375 deg, three half turns begun (the last one cut).
  sim.feed(pipe, 0, 250);
  pipe.finish();
  const Pipeline3dStats s = pipe.stats();
  EXPECT_EQ(s.scans_in, 250u);
  EXPECT_EQ(s.scans_dropped, 0u);
  EXPECT_EQ(s.sweep_counters.scans, 250u);
  EXPECT_EQ(s.sweeps, 3u);
  ASSERT_GE(indices.size(), 3u);
  EXPECT_EQ(indices[0], 0);
  EXPECT_EQ(indices[1], 1);
  EXPECT_EQ(indices[2], 2);
  ASSERT_TRUE(pipe.snapshot());
  EXPECT_EQ(pipe.snapshot()->sweeps, 3u);
  EXPECT_EQ(s.sweep_counters.beams_without_angle, 0u);
  EXPECT_EQ(s.sweep_counters.beams_without_pose, 0u);
}

// The costly encodings are made only for a publication someone asked for, once however often
// asked, and always for the final one; a snapshot nobody asked for carries the newest ones made
// before it, labelled with the snapshot they belong to.
TEST(Pipeline3d, MapEncodingsAreMadeOnRequestAndAlwaysAtTheEnd) {
  SimScans sim(sim3d::load_scene3d(testing::scene_path("room-mirror-3d")));
  Pipeline3dOptions options = standing_options(sim.scene(), /*filters=*/false);
  options.snapshot_every_sweeps = 1;
  std::vector<std::shared_ptr<const Map3dSnapshot>> seen;  // the map thread only, until finish()
  Pipeline3d* self = nullptr;
  Pipeline3d pipe(options, nullptr, nullptr, nullptr, [&](const std::shared_ptr<const Map3dSnapshot>& s) {
    seen.push_back(s);
    if (s->version == 1) self->request_map_parts(kMap3dBinary);  // for the next one: the binary only
  });
  self = &pipe;
  pipe.request_map_parts(kMap3dAllParts);  // for the first publication
  pipe.request_map_parts(kMap3dBinary);    // asked twice: made once
  // Scan 120 cuts the first half turn; the ten after it are the second sweep, flushed by finish().
  sim.feed(pipe, 0, 130);
  pipe.finish();
  ASSERT_EQ(seen.size(), 3u);  // after sweep 1, after sweep 2, the final one
  const Map3dSnapshot& first = *seen[0];
  const Map3dSnapshot& second = *seen[1];
  const Map3dSnapshot& last = *seen[2];
  EXPECT_TRUE(first.fresh(kMap3dBinary) && first.fresh(kMap3dOccupied));
  EXPECT_GT(first.occupied_voxels(), 10000u);
  EXPECT_GT(first.memory_bytes, 0u);
  // The second: a new binary; the centres are the first snapshot's, said so.
  EXPECT_TRUE(second.fresh(kMap3dBinary));
  EXPECT_FALSE(second.fresh(kMap3dOccupied));
  EXPECT_EQ(second.occupied.version, 1u);
  EXPECT_EQ(second.occupied.value, first.occupied.value);  // shared, not copied
  EXPECT_NE(*second.octomap_bt.value, *first.octomap_bt.value);  // the second sweep changed the map
  EXPECT_FALSE(first.final || second.final);
  // The final one: nothing asked, everything made, and it is the map itself.
  EXPECT_TRUE(last.final);
  EXPECT_TRUE(last.fresh(kMap3dBinary) && last.fresh(kMap3dOccupied));
  ASSERT_NE(pipe.map(), nullptr);
  EXPECT_TRUE(*last.octomap_bt.value == pipe.map()->to_bt());
  EXPECT_EQ(last.occupied_voxels(), pipe.map()->occupied_centres().size());
  const Pipeline3dStats st = pipe.stats();
  EXPECT_EQ(st.binary_encodings, 3u);
  EXPECT_EQ(st.occupied_encodings, 2u);
}

// Every occupied voxel of the filtered map lies on a real surface of the scene; the naive map
// (no filters) has the mirror's phantoms behind the door, outside the room; the mirror is
// reported where it stands.
TEST(Pipeline3d, VoxelsLieOnRealSurfacesAndTheMirrorIsFound) {
  const sim3d::Scene3d scene = sim3d::load_scene3d(testing::scene_path("room-mirror-3d"));
  auto run = [&](bool filters) {
    SimScans sim(scene);
    Pipeline3d pipe(standing_options(scene, filters), nullptr, nullptr, nullptr);
    sim.feed(pipe, 0, 120);  // the first half turn (scan 120 would begin the next)
    pipe.finish();
    return pipe.snapshot();
  };
  const auto filtered = run(true);
  const auto naive = run(false);
  ASSERT_TRUE(filtered && naive);
  ASSERT_GT(filtered->occupied.value->size(), 10000u);

  auto outside_room = [](const Eigen::Vector3f& v) {
    return v.x() > 6.05f || v.x() < -0.05f || v.y() > 5.05f || v.y() < -0.05f || v.z() < -0.05f || v.z() > 2.65f;
  };
  std::size_t off_surface = 0, outside = 0;
  for (const Eigen::Vector3f& v : *filtered->occupied.value) {
    // A voxel centre is up to half a diagonal (2.2 cm) from the echo; plus the sensor noise.
    if (surface_distance(scene, v.cast<double>()) > 0.05) ++off_surface;
    if (outside_room(v)) ++outside;
  }
  const std::size_t naive_outside = static_cast<std::size_t>(
      std::count_if(naive->occupied.value->begin(), naive->occupied.value->end(), outside_room));
  RecordProperty("occupied", static_cast<int>(filtered->occupied.value->size()));
  RecordProperty("off_surface", static_cast<int>(off_surface));
  RecordProperty("outside_room", static_cast<int>(outside));
  RecordProperty("naive_outside_room", static_cast<int>(naive_outside));
  RecordProperty("naive_occupied", static_cast<int>(naive->occupied.value->size()));
  EXPECT_LT(static_cast<double>(off_surface), 0.01 * static_cast<double>(filtered->occupied.value->size()))
      << off_surface << " of " << filtered->occupied.value->size();
  // The naive map shows what the mirror reflects as if it lay behind the door; the filtered one
  // not. (Mirror 2 gives no echo of its own in this half turn, so the Pre-Filter cannot find it,
  // and its phantoms, 7.7 m out beyond the north wall, stay until the Post-Filter: recorded above.)
  auto behind_door = [](const Eigen::Vector3f& v) { return v.x() > 6.05f; };
  const auto behind = std::count_if(filtered->occupied.value->begin(), filtered->occupied.value->end(), behind_door);
  const auto naive_behind = std::count_if(naive->occupied.value->begin(), naive->occupied.value->end(), behind_door);
  RecordProperty("behind_door", static_cast<int>(behind));
  RecordProperty("naive_behind_door", static_cast<int>(naive_behind));
  EXPECT_GT(naive_outside, 100u);
  EXPECT_GT(naive_behind, 100);
  EXPECT_LT(behind * 20, naive_behind) << behind << " vs naive " << naive_behind;

  // The cloud keeps the labels: surface echoes on the mirror, affected ones behind it.
  const auto surface = std::count_if(filtered->cloud.begin(), filtered->cloud.end(),
                                     [](const CloudPoint3& p) { return p.label == EchoLabel::kSurface; });
  const auto affected = std::count_if(filtered->cloud.begin(), filtered->cloud.end(),
                                      [](const CloudPoint3& p) { return p.label == EchoLabel::kAffected; });
  EXPECT_GT(surface, 100);
  EXPECT_GT(affected, 100);

  // The mirror near its truth corners (the Pre-Filter's rectangle from one sweep: thesis 58.4 x
  // 36.1 cm for 60 x 40; allow 6 cm per corner).
  const auto& truth = object_named(scene, "mirror-1").faces.front();
  const Object3dInfo* found = nullptr;
  for (const Object3dInfo& o : filtered->objects) {
    const Eigen::Vector3f centre = 0.25f * (o.corners[0] + o.corners[1] + o.corners[2] + o.corners[3]);
    if ((centre - Eigen::Vector3f(5.96f, 2.5f, 0.2f)).norm() < 0.2f) found = &o;
  }
  ASSERT_NE(found, nullptr) << filtered->objects.size() << " objects";
  for (const sim3d::Vec3& corner : truth) {
    double nearest = 1e9;
    for (const Eigen::Vector3f& c : found->corners) {
      nearest = std::min(nearest, (c.cast<double>() - to_eigen(corner)).norm());
    }
    EXPECT_LT(nearest, 0.06) << "truth corner " << corner.x << " " << corner.y << " " << corner.z;
  }
  RecordProperty("mirror", std::to_string(found->width_m) + " x " + std::to_string(found->height_m) + " " + found->kind);
  EXPECT_NEAR(found->width_m, 0.60, 0.08);
  EXPECT_NEAR(found->height_m, 0.40, 0.08);
}

// Range along a horizontal ray from (x, y) at heading `a` to the walls of the [0, 6] x [0, 5]
// room: the scene's 2D cut at the rig axis height (the door is 1 cm proud of the east wall).
double room_cut(double x, double y, double a) {
  const double dx = std::cos(a), dy = std::sin(a);
  double t = std::numeric_limits<double>::infinity();
  if (dx > 1e-9) t = std::min(t, (5.99 - x) / dx);  // east wall or door (both within 1 cm)
  if (dx < -1e-9) t = std::min(t, (0.0 - x) / dx);
  if (dy > 1e-9) t = std::min(t, (5.0 - y) / dy);
  if (dy < -1e-9) t = std::min(t, (0.0 - y) / dy);
  return t;
}

// The near-horizontal scans go to the 2D pipeline, the upside-down ones with their beam order
// mirrored: each forwarded beam sees what an upright scanner at its angle sees in the 2D cut.
TEST(Pipeline3d, ForwardsHorizontalLinesMirroredAtPi) {
  // Off the room's symmetry axis and turned, so a wrongly mirrored scan would not fit the cut.
  const sim3d::Scene3d scene = testing::scene_with_trajectory(
      "room-mirror-3d", "trajectory:\n  poses:\n    - [0, 2.0, 1.5, 20]\n    - [20, 2.0, 1.5, 20]\n");
  SimScans sim(scene);
  Pipeline3dOptions options = standing_options(scene, /*filters=*/false);
  RecordingSink sink;
  Pipeline3d pipe(options, nullptr, &sink, nullptr);
  RenderedTimedScan scan;
  std::vector<int> expected_upright, expected_mirrored;
  for (int k = 0; k < 250; ++k) {
    sim.render(k, scan);
    // The truth's angle at the middle beam (exact for a constant rate).
    const double mid = 0.5 * (scan.start_rig_angle + scan.end_rig_angle);
    const double wrapped = std::abs(slam::wrap_angle(mid));
    if (wrapped <= options.horizontal_window_deg * kDeg) expected_upright.push_back(k);
    if (std::numbers::pi - wrapped <= options.horizontal_window_deg * kDeg) expected_mirrored.push_back(k);
    pipe.on_scan(scan.timed());
  }
  pipe.finish();
  // 0 to 375 deg at 1.5 deg per scan: near 0, 180 and 360 deg.
  ASSERT_FALSE(expected_upright.empty());
  ASSERT_FALSE(expected_mirrored.empty());
  const std::size_t expected = expected_upright.size() + expected_mirrored.size();
  ASSERT_EQ(sink.scans.size(), expected);
  EXPECT_EQ(pipe.stats().horizontal_forwarded, expected);
  EXPECT_EQ(pipe.stats().horizontal_mirrored, expected_mirrored.size());

  const double yaw = 20.0 * kDeg;
  std::size_t upright_seen = 0;
  for (const LaserScan& s : sink.scans) {
    const std::int64_t k = s.host_time_ns / 25'000'000;
    const bool mirrored = std::find(expected_mirrored.begin(), expected_mirrored.end(), k) != expected_mirrored.end();
    if (!mirrored) ++upright_seen;
    int compared = 0, fits = 0;
    for (int b = 0; b < s.beam_count; ++b) {
      if (s.echo_count[static_cast<std::size_t>(b)] == 0) continue;
      const double expected_range = room_cut(2.0, 1.5, yaw + s.beam_angle(b));
      ++compared;
      if (std::abs(s.echoes[static_cast<std::size_t>(b)][0].range_m - expected_range) < 0.05) ++fits;
    }
    ASSERT_GT(compared, 900) << "scan " << k;
    // Beams near the corners and those on the mirrors' lower edge miss by more.
    EXPECT_GT(fits, compared * 9 / 10) << "scan " << k << (mirrored ? " (mirrored)" : "");
  }
  EXPECT_EQ(upright_seen, expected_upright.size());
}

// Replays give the same map, to the byte.
TEST(Pipeline3d, ReplayIsDeterministic) {
  const sim3d::Scene3d scene = sim3d::load_scene3d(testing::scene_path("room-mirror-3d"));
  auto run = [&]() {
    SimScans sim(scene);
    Pipeline3d pipe(standing_options(scene, true), nullptr, nullptr, nullptr);
    sim.feed(pipe, 0, 125);
    pipe.finish();
    return pipe.snapshot();
  };
  const auto a = run();
  const auto b = run();
  ASSERT_TRUE(a && b && a->octomap_bt.value && b->octomap_bt.value);
  EXPECT_GT(a->octomap_bt.value->size(), 1000u);
  EXPECT_TRUE(*a->octomap_bt.value == *b->octomap_bt.value);
  EXPECT_EQ(a->occupied.value->size(), b->occupied.value->size());
  EXPECT_EQ(a->objects.size(), b->objects.size());
}

// Localised by the real 2D pipeline fed with the horizontal lines: the 3D map lies in the 2D
// map's frame (its origin the first scanner pose), and a replay is still deterministic.
TEST(Pipeline3d, LocalisesWithThe2dPipelinesTrajectoryDeterministically) {
  const sim3d::Scene3d scene = sim3d::load_scene3d(testing::scene_path("room-mirror-3d"));
  auto run = [&](Pipeline3dStats& stats) {
    SimScans sim(scene);
    Pipeline2d two_d(Pipeline2dOptions{});
    Pipeline3dOptions options = standing_options(scene, /*filters=*/false);
    options.localisation = Localisation::HorizontalLines;
    Pipeline3d pipe(options, nullptr, &two_d, &two_d.trajectory_log());
    sim.feed(pipe, 0, 125);
    pipe.finish();
    two_d.finish();
    stats = pipe.stats();
    return pipe.snapshot();
  };
  Pipeline3dStats sa, sb;
  const auto a = run(sa);
  const auto b = run(sb);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(sa.pose_timeouts, 0u);
  EXPECT_GT(sa.horizontal_forwarded, 1u);
  EXPECT_EQ(sa.sweep_counters.beams_without_pose, 0u);
  EXPECT_TRUE(*a->octomap_bt.value == *b->octomap_bt.value);

  // The robot stood at (3, 2.5) facing +x: the 2D map's origin.
  std::size_t off = 0;
  for (const Eigen::Vector3f& v : *a->occupied.value) {
    if (surface_distance(scene, v.cast<double>() + Eigen::Vector3d(3.0, 2.5, 0.0)) > 0.06) ++off;
  }
  ASSERT_GT(a->occupied.value->size(), 10000u);
  RecordProperty("occupied", static_cast<int>(a->occupied.value->size()));
  RecordProperty("off_surface", static_cast<int>(off));
  RecordProperty("forwarded", static_cast<int>(sa.horizontal_forwarded));
  EXPECT_LT(static_cast<double>(off), 0.05 * static_cast<double>(a->occupied.value->size()))
      << off << " of " << a->occupied.value->size();
}

// Live: the driver is never held up; what the 3D path cannot take is dropped and counted.
TEST(Pipeline3d, DropOldestCountsDropsUnderOverload) {
  const sim3d::Scene3d scene = sim3d::load_scene3d(testing::scene_path("room-mirror-3d"));
  SimScans sim(scene);
  std::vector<RenderedTimedScan> scans(250);
  for (int k = 0; k < 250; ++k) sim.render(k, scans[static_cast<std::size_t>(k)]);
  Pipeline3dOptions options = standing_options(scene, true);
  options.overload = OverloadPolicy::DropOldest;
  options.queue_capacity = 4;
  options.live_scan_backlog = 2;
  options.sweep_queue_capacity = 1;
  Pipeline3d pipe(options, nullptr, nullptr, nullptr);
  for (const RenderedTimedScan& s : scans) pipe.on_scan(s.timed());  // as fast as it goes
  pipe.finish();
  const Pipeline3dStats s = pipe.stats();
  EXPECT_EQ(s.scans_in, 250u);
  RecordProperty("dropped", static_cast<int>(s.scans_dropped));
  RecordProperty("sweeps", static_cast<int>(s.sweeps));
  EXPECT_GT(s.scans_dropped, 0u);
  // Every scan is either placed or counted as dropped.
  EXPECT_EQ(s.sweep_counters.scans + s.scans_dropped, s.scans_in);
}

// Live: a request runs the Post-Filter after the sweep in progress (not only at the end).
TEST(Pipeline3d, LiveRequestRunsThePostFilterBeforeFinish) {
  const sim3d::Scene3d scene = sim3d::load_scene3d(testing::scene_path("room-mirror-3d"));
  SimScans sim(scene);
  Pipeline3dOptions options = standing_options(scene, true);
  options.overload = OverloadPolicy::DropOldest;
  Pipeline3d pipe(options, nullptr, nullptr, nullptr);
  sim.feed(pipe, 0, 120);
  pipe.request_postfilter();
  sim.feed(pipe, 120, 125);  // scan 120 closes the first sweep
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (pipe.stats().postfilter_runs == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(pipe.stats().postfilter_runs, 1u);
  pipe.finish();
  EXPECT_EQ(pipe.stats().postfilter_runs, 2u) << "and the final run";
  EXPECT_GT(pipe.stats().postfilter_objects, 0u);
}

// Replay: a request waits for finish(), whose run is the only one.
TEST(Pipeline3d, ReplayRequestWaitsForTheFinalRun) {
  const sim3d::Scene3d scene = sim3d::load_scene3d(testing::scene_path("room-mirror-3d"));
  SimScans sim(scene);
  Pipeline3d pipe(standing_options(scene, true), nullptr, nullptr, nullptr);
  sim.feed(pipe, 0, 120);
  pipe.request_postfilter();
  sim.feed(pipe, 120, 125);
  pipe.finish();
  EXPECT_EQ(pipe.stats().postfilter_runs, 1u);
  EXPECT_EQ(pipe.stats().sweeps, 2u);
}

TEST(Pipeline3dOptions, ValidateNamesTheField) {
  Pipeline3dOptions o;
  EXPECT_EQ(o.validate(), "");
  o.horizontal_window_deg = 50.0;
  EXPECT_NE(o.validate().find("pipeline3d.horizontal_window_deg"), std::string::npos) << o.validate();
  o = {};
  o.angle_source = RigAngleSource::ConstantRate;
  o.constant_rpm = 0.0;
  EXPECT_NE(o.validate().find("pipeline3d.constant_rpm"), std::string::npos);
  o = {};
  o.sweep.max_lines = 0;
  EXPECT_NE(o.validate().find("sweep.max_lines"), std::string::npos);
  o = {};
  o.map.prob_miss = 0.6;
  EXPECT_NE(o.validate().find("map3d.prob_miss"), std::string::npos);
  o = {};
  o.live_scan_backlog = o.queue_capacity;
  EXPECT_NE(o.validate().find("pipeline3d.live_scan_backlog"), std::string::npos);
  // The motor mode needs a motor.
  EXPECT_THROW(Pipeline3d(Pipeline3dOptions{}, nullptr, nullptr, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace refmap::pipeline
