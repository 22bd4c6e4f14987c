// The whole 3D path on a bundled scene, in-process: rendered sweeps (scene_sweeps.hpp) -> 3D
// Pre-Filter -> sweep history -> 3D Post-Filter -> map update, with the map as the 3D stage
// builds it (valid and surface echoes inserted per sweep, affected ones held back) and scored
// against the scene's truth before and after the update (tools/eval/map3d_score.hpp).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "pipeline/postfilter3d/postfilter3d.hpp"
#include "pipeline/prefilter3d/prefilter3d.hpp"
#include "slam/map3d/occupancy_map3d.hpp"
#include "tests/pipeline/postfilter3d/scene_sweeps.hpp"
#include "tools/eval/map3d_score.hpp"

namespace refmap::pipeline::postfilter3d::testing {

inline std::vector<eval3d::FoundObject3d> found_of(const std::vector<Classified3d>& objects) {
  std::vector<eval3d::FoundObject3d> out;
  for (const Classified3d& o : objects) {
    eval3d::FoundObject3d f;
    f.kind = postfilter::to_string(o.kind);
    for (std::size_t i = 0; i < 4; ++i) f.corners[i] = o.corners[i].cast<double>();
    f.width_m = o.width_m;
    f.height_m = o.height_m;
    out.push_back(f);
  }
  return out;
}

struct ScenePipeline {
  SceneSweeps rendered;
  std::vector<prefilter3d::Prefilter3dResult> pre;  // per sweep
  SweepHistory3d history;
  std::vector<Classified3d> objects;
  slam3d::OccupancyMap3d map;
  eval3d::Map3dScore before, after;
  eval3d::Map3dScore naive;  // every echo inserted (no Pre-Filter), when asked for
  eval3d::Map3dScore naive_after;  // that map after the same update
  MapUpdate3dStats update;
};

// The sweeps of a scene through the 3D Pre-Filter, with each sweep's line origins.
struct Prefiltered {
  SceneSweeps rendered;
  std::vector<prefilter3d::Prefilter3dResult> pre;  // per sweep
  std::vector<std::vector<Eigen::Vector3d>> origins;
};

inline Prefiltered prefilter(SceneSweeps rendered, const PostFilter3dOptions& options = {}) {
  Prefiltered p;
  p.rendered = std::move(rendered);
  const TruthPoses poses(p.rendered.scene);
  prefilter3d::Prefilter3d filter(options.classify);
  for (const sweep::Sweep& s : p.rendered.sweeps) {
    p.pre.emplace_back();
    filter.filter(s, poses, p.pre.back());
    p.origins.push_back(line_origins(s, poses, extrinsics_of(p.rendered.scene)));
  }
  return p;
}

// History and Post-Filter over pre-filtered sweeps added in `order` (indices into the sweeps;
// empty: time order).
inline std::vector<Classified3d> classify(const Prefiltered& p, SweepHistory3d& history, std::vector<std::size_t> order = {},
                                          const PostFilter3dOptions& options = {}) {
  if (order.empty()) {
    for (std::size_t i = 0; i < p.rendered.sweeps.size(); ++i) order.push_back(i);
  }
  for (const std::size_t i : order) history.add(p.rendered.sweeps[i], p.pre[i], p.origins[i]);
  PostFilter3d post(options);
  return post.run(history);
}

// The map is built in time order, as the 3D stage does; `score_naive` also scores a map of every
// echo (no Pre-Filter).
inline ScenePipeline run_pipeline(SceneSweeps rendered, const PostFilter3dOptions& options = {},
                                  bool score_naive = false) {
  ScenePipeline r;
  Prefiltered p = prefilter(std::move(rendered), options);
  r.history = SweepHistory3d(options);
  r.objects = classify(p, r.history, {}, options);
  r.rendered = std::move(p.rendered);
  r.pre = std::move(p.pre);

  const std::vector<Eigen::Vector3d> sweep_origins = eval3d::sweep_origins(r.rendered.scene);
  std::vector<Eigen::Vector3f> mapping;
  for (std::size_t i = 0; i < r.rendered.sweeps.size(); ++i) {
    const sweep::Sweep& s = r.rendered.sweeps[i];
    mapping.clear();
    const std::size_t slots = static_cast<std::size_t>(s.lines) * static_cast<std::size_t>(s.beams) * kMaxEchoesPerBeam;
    for (std::size_t k = 0; k < slots && k < s.points.size(); ++k) {
      const EchoLabel l = r.pre[i].labels[k];
      if (s.points[k].range <= 0.0f || l == EchoLabel::kInvalid || l == EchoLabel::kAffected) continue;
      mapping.emplace_back(s.points[k].x, s.points[k].y, s.points[k].z);
    }
    r.map.insert_sweep(mapping, s.origin);
  }
  const double res = r.map.options().resolution_m;
  if (score_naive) {
    slam3d::OccupancyMap3d naive;
    for (const sweep::Sweep& s : r.rendered.sweeps) {
      mapping.clear();
      const std::size_t slots = static_cast<std::size_t>(s.lines) * static_cast<std::size_t>(s.beams) * kMaxEchoesPerBeam;
      for (std::size_t k = 0; k < slots && k < s.points.size(); ++k) {
        if (s.points[k].range > 0.0f) mapping.emplace_back(s.points[k].x, s.points[k].y, s.points[k].z);
      }
      naive.insert_sweep(mapping, s.origin);
    }
    r.naive = eval3d::score_map3d(r.rendered.scene, naive.occupied_centres(), res, {}, sweep_origins);
    apply_map_update(r.objects, r.history, naive, options);
    r.naive_after = eval3d::score_map3d(r.rendered.scene, naive.occupied_centres(), res, {}, sweep_origins);
  }
  r.before = eval3d::score_map3d(r.rendered.scene, r.map.occupied_centres(), res, {}, sweep_origins);
  r.update = apply_map_update(r.objects, r.history, r.map, options);
  const auto found = found_of(r.objects);
  r.after = eval3d::score_map3d(r.rendered.scene, r.map.occupied_centres(), res, found, sweep_origins);
  return r;
}

inline ScenePipeline run_scene_pipeline(const std::string& name, const PostFilter3dOptions& options = {}) {
  return run_pipeline(render_scene_sweeps(name), options);
}

}  // namespace refmap::pipeline::postfilter3d::testing
