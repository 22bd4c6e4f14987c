#include "pipeline/postfilter3d/postfilter3d.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <span>

#include "pipeline/postfilter3d/direction_cells.hpp"
#include "pipeline/postfilter3d/ray_geometry.hpp"

namespace refmap::pipeline::postfilter3d {

namespace {

// A beam's crossing of an object's plane, and the scan line it belongs to.
struct LineCrossing {
  Eigen::Vector2f uv;
  std::int64_t sweep = 0;  // HistorySweep3::index
  std::uint16_t line = 0;
  bool same_line(const LineCrossing& o) const { return sweep == o.sweep && line == o.line; }
};

using prefilter3d::IntensitySample3;
using prefilter3d::Object3d;

// One Pre-Filter object of one sweep.
struct Member {
  std::size_t sweep = 0;  // index into history.sweeps()
  int object = 0;         // index into that sweep's objects
};

// Union-find over the Pre-Filter objects of all sweeps: the same plane seen again is one object.
struct Groups {
  std::vector<std::size_t> parent;
  explicit Groups(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the earlier object names the group
  }
};

// The rectangle's axes for a plane normal: u horizontal, v up the slope (a standing mirror or
// pane: its edges are horizontal and along the slope); for a nearly horizontal plane the
// reference axes of `hint`.
void axes_for(const Eigen::Vector3f& normal, const PlaneRect& hint, Eigen::Vector3f& u, Eigen::Vector3f& v) {
  const Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f h = up.cross(normal);
  if (h.norm() < 0.2f) {  // within ~11 deg of horizontal: no "vertical" side
    h = hint.u - hint.u.dot(normal) * normal;
  }
  u = h.normalized();
  v = normal.cross(u).normalized();
  if (v.z() < 0.0f) v = -v, u = -u;
}

}  // namespace

struct PostFilter3d::Impl {
  explicit Impl(const PostFilter3dOptions& o) : options(o), backprojection(o.classify) {
    // A ViewedDirections in which every direction counts as seen: the observed share is judged
    // over all sweeps here (each from its own origin), before the check runs.
    everything.clear(Eigen::Vector3f::Zero());
    for (int e = 0; e < 90; ++e) {
      for (int a = 0; a < 180; ++a) {
        const float az = -3.14159265f + (static_cast<float>(a) + 0.5f) * 3.14159265f / 90.0f;
        const float el = -1.5707963f + (static_cast<float>(e) + 0.5f) * 3.14159265f / 90.0f;
        everything.add({std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)});
      }
    }
  }

  Classified3d build(const SweepHistory3d& history, const std::vector<Member>& members,
                     const std::vector<Eigen::Vector3f>& valid);

  PostFilter3dOptions options;
  prefilter3d::BackprojectionCheck backprojection;
  prefilter3d::ViewedDirections everything, nothing;
  PostFilter3dStats stats;
};

namespace {

// The members' plane: least squares over their surface echoes (the Pre-Filter's RANSAC inliers
// and the re-masked surface echoes of its cone), the normal towards the viewpoints, then refitted
// on the echoes near it. The first member's rectangle is the reference (normal side, axes for
// flat planes); the extent is still its.
PlaneRect fit_plane(std::span<const HistorySweep3> sweeps, const std::vector<Member>& members,
                    const PostFilter3dOptions& options) {
  const PlaneRect& first = sweeps[members.front().sweep].objects[static_cast<std::size_t>(members.front().object)].rect;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  Eigen::Vector3d origin_sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const Member& m : members) {
    for (const HistoryPoint3& p : sweeps[m.sweep].points) {
      if (p.label != EchoLabel::kSurface || p.object != m.object) continue;
      const Eigen::Vector3d q = p.point.cast<double>();
      sum += q;
      outer += q * q.transpose();
      origin_sum += p.origin.cast<double>();
      ++n;
    }
  }
  PlaneRect rect = first;
  if (n >= 3) {
    const Eigen::Vector3d mean = sum / static_cast<double>(n);
    const Eigen::Matrix3d cov = outer / static_cast<double>(n) - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3f normal = eig.eigenvectors().col(0).cast<float>().normalized();  // smallest
    const Eigen::Vector3f towards = (origin_sum / static_cast<double>(n) - mean).cast<float>();
    if (normal.dot(towards) < 0.0f) normal = -normal;
    rect.centre = mean.cast<float>();
    rect.normal = normal;
  }
  // Refit on the echoes within refit_inlier_m of that plane, twice: a sweep whose pose was off
  // (room-mirror-3d in refmapd: one sweep while driving, its mirror 4 deg and 4.5 cm off the
  // other four's) still merges (same_plane's 5 deg, 5 cm) but must not tilt the plane: a mirror
  // folds a point 6 m down the path 2 x 6 m x its error away.
  for (int round = 0; round < 2 && n >= 3 && options.refit_inlier_m > 0.0f; ++round) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    Eigen::Matrix3d oo = Eigen::Matrix3d::Zero();
    std::size_t k = 0;
    for (const Member& m : members) {
      for (const HistoryPoint3& p : sweeps[m.sweep].points) {
        if (p.label != EchoLabel::kSurface || p.object != m.object) continue;
        if (std::abs(rect.signed_distance(p.point)) > options.refit_inlier_m) continue;
        const Eigen::Vector3d q = p.point.cast<double>();
        s += q;
        oo += q * q.transpose();
        ++k;
      }
    }
    if (k < 3 || 2 * k < n) break;  // not a majority: keep the plane of all of them
    const Eigen::Vector3d mean = s / static_cast<double>(k);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(oo / static_cast<double>(k) - mean * mean.transpose());
    Eigen::Vector3f normal = eig.eigenvectors().col(0).cast<float>().normalized();
    if (normal.dot(rect.normal) < 0.0f) normal = -normal;
    rect.centre = mean.cast<float>();
    rect.normal = normal;
  }
  axes_for(rect.normal, first, rect.u, rect.v);

  return rect;
}

// Of the beams through the plane, those beyond a solid part of it as seen from the core (the
// members' Pre-Filter rectangles, where the object certainly is) went past another object's
// edge, not through this one: bedroom-standing-3d's wardrobe mirror ends 0.4 m before the
// wardrobe does, and the beams past the wardrobe's end, to the wall 0.6 m behind its front,
// made the mirror 0.62 m too wide. Per axis and side, walking out from the core over the through
// crossings within its span on the other axis: a gap of more than `gap` (the merge rule's: parts
// farther apart are two objects) with a stopped beam in it that a beam of another line confirms
// within `gap` is a solid part, and the through crossings beyond it are dropped. Stopped beams
// alone cannot say it: the object's own surface echoes outside a sweep's Pre-Filter rectangle
// are kept as valid echoes on the plane, and every beam there went through as well.
void drop_beyond_solid(std::vector<LineCrossing>& through, const std::vector<LineCrossing>& stopped,
                       const Eigen::Vector2f& core_lo, const Eigen::Vector2f& core_hi, float gap) {
  const auto solid_between = [&](int axis, float from, float to) {
    const int other = 1 - axis;
    std::vector<const LineCrossing*> near;  // stopped within the span, by position on the axis
    for (const LineCrossing& st : stopped) {
      if (st.uv[other] < core_lo[other] || st.uv[other] > core_hi[other]) continue;
      if (st.uv[axis] > from - gap && st.uv[axis] < to + gap) near.push_back(&st);
    }
    std::sort(near.begin(), near.end(), [&](const LineCrossing* a, const LineCrossing* b) {
      return a->uv[axis] < b->uv[axis];
    });
    for (std::size_t i = 0; i < near.size(); ++i) {
      if (near[i]->uv[axis] <= from || near[i]->uv[axis] >= to) continue;
      for (std::size_t j = i + 1; j < near.size() && near[j]->uv[axis] - near[i]->uv[axis] <= gap;
           ++j) {
        if (!near[j]->same_line(*near[i])) return true;
      }
      for (std::size_t j = i; j-- > 0 && near[i]->uv[axis] - near[j]->uv[axis] <= gap;) {
        if (!near[j]->same_line(*near[i])) return true;
      }
    }
    return false;
  };
  for (int axis = 0; axis < 2; ++axis) {
    const int other = 1 - axis;
    for (const float side : {-1.0f, 1.0f}) {
      // Distances out from the core's edge of the through crossings within its span.
      const float edge = side > 0.0f ? core_hi[axis] : core_lo[axis];
      std::vector<float> out;
      for (const LineCrossing& t : through) {
        if (t.uv[other] < core_lo[other] || t.uv[other] > core_hi[other]) continue;
        const float d = side * (t.uv[axis] - edge);
        if (d > 0.0f) out.push_back(d);
      }
      std::sort(out.begin(), out.end());
      float reached = 0.0f;
      for (const float d : out) {
        const float lo = edge + side * reached, hi = edge + side * d;
        if (d - reached > gap && solid_between(axis, std::min(lo, hi), std::max(lo, hi))) {
          std::erase_if(
              through, [&](const LineCrossing& t) { return side * (t.uv[axis] - edge) > reached; });
          break;
        }
        reached = d;
      }
    }
  }
}

// The object's extent in its plane (rect's u, v): where the deep behind echoes' beams crossed
// the plane, within the members' rectangles grown by keep_margin_m; sets rect's centre, width
// and height.
void measure_extent(std::span<const HistorySweep3> sweeps, const std::vector<Member>& members,
                    const PostFilter3dOptions& options, PlaneRect& rect) {
  const prefilter3d::PreFilter3dOptions& c = options.classify;
  // The members' rectangles in the new frame, grown by keep_margin_m: where extent evidence may
  // come from.
  Eigen::Vector2f grown_lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector2f grown_hi = -grown_lo;
  for (const Member& m : members) {
    for (const Eigen::Vector3f& corner : sweeps[m.sweep].objects[static_cast<std::size_t>(m.object)].corners) {
      const Eigen::Vector2f uv = rect.in_plane(corner);
      grown_lo = grown_lo.cwiseMin(uv);
      grown_hi = grown_hi.cwiseMax(uv);
    }
  }
  const Eigen::Vector2f core_lo = grown_lo, core_hi = grown_hi;
  grown_lo.array() -= options.keep_margin_m;
  grown_hi.array() += options.keep_margin_m;

  // Extent: where the deep behind echoes' beams crossed the plane (every beam a mirror folds,
  // or a pane lets through, is one), each edge moved halfway out to the nearest beam beyond it
  // that did not go through (ended on or near the plane); the surface echoes' projections only
  // without enough deep ones: a surface echo near the plane may be the door the mirror leans
  // on, seen past its edge (the Pre-Filter's cone labels it surface when its rectangle is off).
  Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector2f hi = -lo;
  Eigen::Vector2f surface_lo = lo, surface_hi = hi;
  std::vector<LineCrossing> through, stopped;
  const auto in_grown = [&](const Eigen::Vector2f& uv) {
    return (uv.array() >= grown_lo.array()).all() && (uv.array() <= grown_hi.array()).all();
  };
  for (const HistorySweep3& s : sweeps) {
    for (const HistoryPoint3& p : s.points) {
      if (p.label == EchoLabel::kSurface) {
        if (std::abs(rect.signed_distance(p.point)) > c.plane_threshold_m) continue;
        const Eigen::Vector2f uv = rect.in_plane(p.point);
        if (!in_grown(uv)) continue;
        surface_lo = surface_lo.cwiseMin(uv);
        surface_hi = surface_hi.cwiseMax(uv);
      }
      const auto crossing = cross_plane(rect, p.origin, p.point);
      if (!crossing || !in_grown(crossing->uv)) continue;
      if (crossing->behind_m > options.extent_min_depth_m) {
        through.push_back({crossing->uv, s.index, p.line});
      } else if (p.label == EchoLabel::kValid && std::abs(crossing->behind_m) <= options.extent_min_depth_m) {
        stopped.push_back({crossing->uv, s.index, p.line});
      }
    }
  }
  drop_beyond_solid(through, stopped, core_lo, core_hi, options.merge_gap_m);
  for (const LineCrossing& t : through) {
    lo = lo.cwiseMin(t.uv);
    hi = hi.cwiseMax(t.uv);
  }
  if (static_cast<int>(through.size()) < c.plane_min_points) {
    lo = surface_lo;
    hi = surface_hi;
  } else {
    // Per side, the nearest stopped beam beyond the edge, across the object's span on the other
    // axis, at most merge_gap_m out (farther: no beam sampled the gap; keep the edge). Not one of
    // the edge's own line: its beams cross the plane a few mm apart, the next line's several cm
    // out (1.5 deg at 10 rpm), so a stopped beam beside the edge on the same line says nothing
    // of where between the two lines the edge is (on room-mirror-3d's mirror 2, seen from one
    // pose, every edge line had such beams, and the height came out 2.3 cm short).
    Eigen::Vector2f out_lo = lo, out_hi = hi;
    for (int axis = 0; axis < 2; ++axis) {
      const int other = 1 - axis;
      const auto edge_line = [&](bool low) {
        const LineCrossing* edge = &through.front();
        for (const LineCrossing& t : through) {
          if (low ? t.uv[axis] < edge->uv[axis] : t.uv[axis] > edge->uv[axis]) edge = &t;
        }
        return *edge;
      };
      const LineCrossing low_line = edge_line(true), high_line = edge_line(false);
      float below = -std::numeric_limits<float>::infinity(), above = std::numeric_limits<float>::infinity();
      for (const LineCrossing& st : stopped) {
        const Eigen::Vector2f& uv = st.uv;
        if (uv[other] < lo[other] || uv[other] > hi[other]) continue;
        if (uv[axis] < lo[axis] && !st.same_line(low_line)) below = std::max(below, uv[axis]);
        if (uv[axis] > hi[axis] && !st.same_line(high_line)) above = std::min(above, uv[axis]);
      }
      if (lo[axis] - below <= options.merge_gap_m) out_lo[axis] = 0.5f * (lo[axis] + below);
      if (above - hi[axis] <= options.merge_gap_m) out_hi[axis] = 0.5f * (hi[axis] + above);
    }
    lo = out_lo;
    hi = out_hi;
  }
  if ((lo.array() <= hi.array()).all()) {
    const Eigen::Vector2f mid = 0.5f * (lo + hi);
    rect.centre += mid.x() * rect.u + mid.y() * rect.v;
    rect.width_m = hi.x() - lo.x();
    rect.height_m = hi.y() - lo.y();
  }
}

}  // namespace

// One merged object: its plane refitted on all its surface echoes, its extent from those and from
// where the deep behind echoes' beams crossed it, the history re-labelled against it, the votes.
Classified3d PostFilter3d::Impl::build(const SweepHistory3d& history, const std::vector<Member>& members,
                                       const std::vector<Eigen::Vector3f>& valid) {
  const auto sweeps = history.sweeps();
  const prefilter3d::PreFilter3dOptions& c = options.classify;
  Classified3d out;

  PlaneRect rect = fit_plane(sweeps, members, options);
  measure_extent(sweeps, members, options, rect);

  // Re-label every kept echo against the merged object, from its own line's optical centre
  // (cleanScanTuple() of Algorithm 19), and gather the votes' evidence.
  std::vector<IntensitySample3> surface, behind;
  std::vector<float> behind_intensities;
  std::vector<Eigen::Vector3f> behind_points;
  std::vector<std::size_t> behind_sweep;
  const float eps = c.vision_cone_threshold_m;
  for (std::size_t si = 0; si < sweeps.size(); ++si) {
    for (const HistoryPoint3& p : sweeps[si].points) {
      const auto crossing = cross_plane(rect, p.origin, p.point);
      if (!crossing || !inside(rect, crossing->uv, 0.0f)) continue;
      if (crossing->behind_m < -eps) continue;
      if (crossing->behind_m <= eps) {
        surface.push_back({p.intensity, p.range_m});
      } else {
        behind.push_back({p.intensity, p.range_m});
        behind_intensities.push_back(p.intensity);
        behind_points.push_back(p.point);
        behind_sweep.push_back(si);
      }
    }
  }
  out.surface_points = static_cast<int>(surface.size());
  out.behind_points = static_cast<int>(behind.size());
  stats.surface_points += surface.size();
  stats.behind_points += behind.size();

  out.votes.intensity_factor = prefilter3d::intensity_factor_vote(surface, behind, c);
  out.votes.variation = prefilter3d::variation_vote(behind_intensities, c);
  // Back-projection: the mirrored behind echoes are checkable where some sweep saw their
  // direction (from its own origin); the check itself then runs against all valid echoes.
  int observed = 0;
  for (std::size_t i = 0; i < behind_points.size(); ++i) {
    const Eigen::Vector3f mirrored = prefilter3d::reflect_across(rect, behind_points[i]);
    for (const HistorySweep3& s : sweeps) {
      if (DirectionCells::seen(s.viewed_bits, s.origin, mirrored)) {
        ++observed;
        break;
      }
    }
  }
  const float observed_share =
      behind_points.empty() ? 0.0f : static_cast<float>(observed) / static_cast<float>(behind_points.size());
  const bool checkable = observed_share >= c.icp_min_observed_share;
  out.votes.backprojection = backprojection.run(rect, behind_points, valid, checkable ? everything : nothing);
  if (static_cast<int>(behind_points.size()) >= c.icp_min_points) out.votes.backprojection.observed_share = observed_share;

  const prefilter3d::Decision decision = prefilter3d::decide(out.votes, c);
  out.kind = decision.kind;
  out.confidence = decision.confidence;
  out.rect = rect;
  out.corners = rect.corners();
  out.width_m = rect.width_m;
  out.height_m = rect.height_m;
  for (const Member& m : members) out.sweep_indices.push_back(sweeps[m.sweep].index);
  std::sort(out.sweep_indices.begin(), out.sweep_indices.end());
  out.sweep_indices.erase(std::unique(out.sweep_indices.begin(), out.sweep_indices.end()), out.sweep_indices.end());
  out.sweeps = static_cast<int>(out.sweep_indices.size());
  return out;
}

PostFilter3d::PostFilter3d(const PostFilter3dOptions& options) : impl_(std::make_unique<Impl>(options)) {}
PostFilter3d::~PostFilter3d() = default;

std::vector<Classified3d> PostFilter3d::run(const SweepHistory3d& history,
                                            RunProgress* progress_or_null) {
  RunProgress unwatched;
  RunProgress& progress = progress_or_null != nullptr ? *progress_or_null : unwatched;
  Impl& m = *impl_;
  m.stats = {};
  const auto sweeps = history.sweeps();
  m.stats.sweeps = sweeps.size();

  // Algorithm 19 line 5, separateObject() over the history: the sweeps' objects (found by the
  // Pre-Filter, in the world frame already) merged where they are the same plane.
  std::vector<Member> all;
  for (std::size_t s = 0; s < sweeps.size(); ++s) {
    for (std::size_t o = 0; o < sweeps[s].objects.size(); ++o) all.push_back({s, static_cast<int>(o)});
  }
  m.stats.pre_objects = all.size();
  const prefilter3d::MergeRule rule{m.options.merge_angle_rad, m.options.merge_offset_m, m.options.merge_gap_m};
  progress.begin("merging the sweeps' objects", "objects", all.size());
  Groups groups(all.size());
  const auto rect_of = [&](const Member& x) -> const PlaneRect& {
    return sweeps[x.sweep].objects[static_cast<std::size_t>(x.object)].rect;
  };
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      // Normals may face opposite ways only if seen from both sides; same_plane() wants them
      // alike, as the viewpoints of one surface are on one side.
      if (prefilter3d::same_plane(rect_of(all[i]), rect_of(all[j]), rule) ||
          prefilter3d::same_plane(rect_of(all[j]), rect_of(all[i]), rule)) {
        groups.unite(i, j);
      }
    }
    progress.advance();
  }
  std::vector<std::vector<Member>> merged;
  std::vector<std::size_t> root_of_group;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const std::size_t r = groups.find(i);
    auto it = std::find(root_of_group.begin(), root_of_group.end(), r);
    if (it == root_of_group.end()) {
      root_of_group.push_back(r);
      merged.emplace_back();
      it = root_of_group.end() - 1;
    }
    merged[static_cast<std::size_t>(it - root_of_group.begin())].push_back(all[i]);
  }
  m.stats.merged_objects = merged.size();

  const std::vector<Eigen::Vector3f> valid = history.valid_centroids();
  m.stats.valid_cells = valid.size();
  std::vector<Classified3d> out;
  const std::size_t to_build =
      std::min(merged.size(), static_cast<std::size_t>(std::max(0, m.options.max_objects)));
  progress.begin("re-labelling the history and voting", "objects", to_build);
  for (const auto& members : merged) {
    if (out.size() >= to_build) break;
    out.push_back(m.build(history, members, valid));
    progress.advance();
  }
  progress.end();
  // Ids in order of the first sweep that saw each (the groups are in that order already), from 1.
  for (std::size_t i = 0; i < out.size(); ++i) out[i].id = static_cast<std::uint32_t>(i + 1);
  return out;
}

const PostFilter3dStats& PostFilter3d::last_run() const { return impl_->stats; }
const PostFilter3dOptions& PostFilter3d::options() const { return impl_->options; }

}  // namespace refmap::pipeline::postfilter3d
