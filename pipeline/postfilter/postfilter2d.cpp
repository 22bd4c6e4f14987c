#include "pipeline/postfilter/postfilter2d.hpp"

#include <algorithm>
#include <limits>

#include "pipeline/postfilter/history_geometry.hpp"
#include "pipeline/postfilter/object_fit.hpp"
#include "pipeline/postfilter/reflection_extent.hpp"
#include "slam/model_index.hpp"

namespace refmap::pipeline::postfilter {

namespace {

LineSegment segment_of_object(const ReflectiveObject& o) {
  LineSegment s;
  s.first = o.a;
  s.last = o.b;
  s.line = o.line;
  return s;
}

// An object to label and vote on in this run: freshly fitted, or an earlier decision the fit
// did not find again.
struct Candidate {
  LineSegment segment;
  int supporting_scans = 0;
  SeenAt first_seen, last_seen;
  int previous = -1;  // index into the previous objects, when it is one of them / matches one
  bool fitted = false;
};

struct Evidence {
  std::vector<IntensitySample> surface, behind;
  std::vector<Eigen::Vector2f> behind_world;
  std::vector<BehindPoint> behind_points;
  // Behind the object stretched by corner_gap_m, seen no more obliquely than kMinEdgeCosine allows:
  // where its true ends may be (reflection_extent.hpp).
  std::vector<BehindPoint> edge_points;
};

// Beams more oblique than this to a line say little about where along it they crossed.
constexpr float kMinEdgeCosine = 0.5f;  // 60 deg incidence

// Re-labels every stored point against every object as seen from its scan's pose (Algorithm 11
// lines 4-19); where sectors overlap, the line the beam meets first decides.
std::vector<Evidence> relabel_history(std::span<const FullScan> scans,
                                      std::span<const LineSegment> segments, bool edges,
                                      const PostFilterOptions& options, PostFilterRunStats& stats,
                                      RunProgress& progress) {
  progress.begin(
      edges ? "re-labelling the history" : "re-labelling the history at the mirrors' ends", "scans",
      scans.size());
  std::vector<Evidence> evidence(segments.size());
  std::vector<ObjectView> views(segments.size()), edge_views(segments.size());
  stats.relabelled_valid = stats.relabelled_surface = stats.relabelled_behind = 0;
  for (std::uint32_t k = 0; k < scans.size(); ++k) {
    const FullScan& scan = scans[k];
    const slam::Pose2 sensor_from_world = scan.pose.inverse();
    for (std::size_t c = 0; c < segments.size(); ++c) {
      views[c] = view_from(segments[c], scan.pose, options.sector_margin_rad);
      if (edges)
        edge_views[c] = view_from(stretched(segments[c], options.corner_gap_m), scan.pose, 0.0f);
    }
    for (const HistoryPoint& p : scan.points) {
      const Eigen::Vector2f local = sensor_from_world * p.world;
      int best = -1;
      BeamPlacement best_place;
      for (std::size_t c = 0; c < segments.size(); ++c) {
        const BeamPlacement where = place(views[c], local, options.plane_epsilon_m);
        if (edges && p.known_only == 0) {
          const BeamPlacement edge = place(edge_views[c], local, options.plane_epsilon_m);
          if (edge.placement == Placement::kBehind &&
              std::abs(edge_views[c].line.normal.dot(local.normalized())) >= kMinEdgeCosine) {
            evidence[c].edge_points.push_back(
                {p.world, p.intensity, scan.pose, scan.sequence, p.beam});
          }
        }
        if (where.placement == Placement::kOutside) continue;
        if (best < 0 || where.line_range_m < best_place.line_range_m) {
          best = static_cast<int>(c);
          best_place = where;
        }
      }
      if (best < 0 || best_place.placement == Placement::kFront) {
        ++stats.relabelled_valid;
        continue;
      }
      Evidence& e = evidence[static_cast<std::size_t>(best)];
      const IntensitySample sample{p.intensity, local.norm(), k};
      const bool votes = p.known_only == 0;  // see HistoryPoint::known_only
      if (best_place.placement == Placement::kOn) {
        ++stats.relabelled_surface;
        if (votes) e.surface.push_back(sample);
      } else {
        ++stats.relabelled_behind;
        if (votes) {
          e.behind.push_back(sample);
          e.behind_world.push_back(p.world);
        }
        e.behind_points.push_back({p.world, p.intensity, scan.pose, scan.sequence, p.beam});
      }
    }
    progress.advance();
  }
  return evidence;
}

// Mirror `c`'s ends moved out to where its reflections were seen (reflection_extent.hpp), the
// edge points that are no evidence of a reflection left out first.
LineSegment reflected_extent(std::span<const Candidate> candidates, std::size_t c,
                             std::vector<BehindPoint>& edge_points, const ScanHistory& history,
                             const slam::ModelIndex& valid_index, const slam::Pose2& transform,
                             const PostFilterOptions& options) {
  const LineSegment& mirror = candidates[c].segment;
  drop_seen_directly(edge_points, history, stretched(mirror, options.corner_gap_m));
  std::vector<LineSegment> others;
  for (std::size_t k = 0; k < candidates.size(); ++k)
    if (k != c) others.push_back(candidates[k].segment);
  drop_met_elsewhere(edge_points, others);
  return extend_by_reflections(
      mirror, edge_points, valid_index, transform,
      {options.icp_inlier_m, options.mirror_edge_rank, options.corner_gap_m});
}

// Facing mirrors show each other: the surface echoes of mirror B seen in mirror A fit a line
// at B's reflection across A's line, behind A, where nothing stands (its points are phantoms
// behind A). A fitted line that lies on that reflection (lies_on) is dropped.
std::vector<bool> mirror_images(std::span<const ReflectiveObject> objects,
                                const PostFilterOptions& options) {
  std::vector<bool> image(objects.size(), false);
  for (std::size_t c = 0; c < objects.size(); ++c) {
    for (std::size_t a = 0; a < objects.size() && !image[c]; ++a) {
      if (a == c || objects[a].kind != ObjectKind::kMirror) continue;
      for (std::size_t b = 0; b < objects.size() && !image[c]; ++b) {
        if (b == a || b == c || objects[b].kind != ObjectKind::kMirror) continue;
        image[c] = lies_on(segment_of_object(objects[c]),
                           mirrored(segment_of_object(objects[b]), objects[a].line), options);
      }
    }
  }
  return image;
}

}  // namespace

ReflectiveObject reconcile(const ReflectiveObject& earlier, const ReflectiveObject& fresh,
                           bool refitted) {
  const bool keep_earlier = earlier.kind != ObjectKind::kUnknown &&
                            (!refitted || earlier.supporting_scans > fresh.supporting_scans);
  ReflectiveObject out = fresh;
  if (keep_earlier) {
    out = earlier;  // the decision and the geometry it was made on
    out.surface_points = fresh.surface_points;
    out.behind_points = fresh.behind_points;
    return out;
  }
  out.id = earlier.id;
  if (earlier.first_seen.sequence < out.first_seen.sequence) out.first_seen = earlier.first_seen;
  return out;
}

PostFilter2d::PostFilter2d(const PostFilterOptions& options)
    : options_(options), history_(options) {}

bool PostFilter2d::add(const MaskedScan& scan, const slam::Pose2& world_from_sensor) {
  return history_.add(scan, world_from_sensor, known_);
}

std::span<const BehindPoint> PostFilter2d::behind_points(std::uint32_t id) const {
  const auto it = behind_.find(id);
  if (it == behind_.end()) return {};
  return it->second;
}

const std::vector<ReflectiveObject>& PostFilter2d::run(RunProgress* progress_or_null) {
  RunProgress unwatched;
  RunProgress& progress = progress_or_null != nullptr ? *progress_or_null : unwatched;
  const std::span<const FullScan> scans = history_.full_scans();
  stats_ = PostFilterRunStats{};
  progress.begin("collecting surface points", "scans", scans.size());

  // Object recognition over all surface points of the history (Algorithm 11 line 3), in
  // sequence and beam order so that the result does not depend on the order of add().
  // Only surface points of beams that also have an affected echo count (eq. 6.2: the nearest
  // echo of a beam with a farther one): the Pre-Filter's re-mask also calls single echoes
  // "surface" when they lie near its line inside the sector margin, e.g. a cabinet face just
  // behind a mirror's end, which would stretch the object.
  std::vector<SurfaceSample> samples;
  for (std::uint32_t k = 0; k < scans.size(); ++k) {
    const std::vector<HistoryPoint>& points = scans[k].points;
    for (std::size_t begin = 0; begin < points.size();) {  // points are in beam order
      std::size_t end = begin;
      bool affected = false;
      for (; end < points.size() && points[end].beam == points[begin].beam; ++end) {
        affected = affected || points[end].label == EchoLabel::kAffected;
      }
      for (std::size_t i = begin; affected && i < end; ++i) {
        if (points[i].label == EchoLabel::kSurface) samples.push_back({points[i].world, k});
      }
      begin = end;
    }
    progress.advance();
  }
  progress.begin("fitting objects", "surface points", 0);
  const std::vector<FittedObject> fitted = fit_objects(samples, options_);

  std::vector<Candidate> candidates;
  std::vector<bool> previous_matched(objects_.size(), false);
  for (const FittedObject& f : fitted) {
    Candidate c;
    c.segment = f.segment;
    c.supporting_scans = f.supporting_scans;
    c.fitted = true;
    std::uint32_t first = std::numeric_limits<std::uint32_t>::max(), last = 0;
    for (const std::uint32_t i : f.samples) {
      first = std::min(first, samples[i].scan);
      last = std::max(last, samples[i].scan);
    }
    c.first_seen = {scans[first].sequence, scans[first].host_time_ns};
    c.last_seen = {scans[last].sequence, scans[last].host_time_ns};
    for (std::size_t p = 0; p < objects_.size(); ++p) {
      if (!previous_matched[p] &&
          same_object(segment_of_object(objects_[p]), c.segment, options_)) {
        c.previous = static_cast<int>(p);
        previous_matched[p] = true;
        break;
      }
    }
    candidates.push_back(c);
  }
  for (std::size_t p = 0; p < objects_.size(); ++p) {
    if (previous_matched[p] || objects_[p].kind == ObjectKind::kUnknown) continue;
    Candidate c;
    c.segment = segment_of_object(objects_[p]);
    c.supporting_scans = objects_[p].supporting_scans;
    c.first_seen = objects_[p].first_seen;
    c.last_seen = objects_[p].last_seen;
    c.previous = static_cast<int>(p);
    candidates.push_back(c);
  }

  std::vector<LineSegment> segments;
  for (const Candidate& c : candidates) segments.push_back(c.segment);
  std::vector<Evidence> evidence =
      relabel_history(scans, segments, true, options_, stats_, progress);

  // Identify the object types (Algorithm 12) and keep better-supported earlier decisions.
  const std::vector<Eigen::Vector2f> valid = history_.valid_centroids();
  const std::vector<LineSegment> seen_segments = segments;  // before any mirror's ends move
  slam::ModelIndex valid_index(options_.icp_max_correspondence_m);
  valid_index.build(valid);
  const int run_number = stats_.run = last_run_number_ + 1;
  last_run_number_ = run_number;
  std::vector<ReflectiveObject> fresh;
  bool geometry_changed = false;
  progress.begin("voting", "objects", candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const Candidate& candidate = candidates[c];
    Evidence& e = evidence[c];
    ReflectiveObject o;
    o.a = candidate.segment.first;
    o.b = candidate.segment.last;
    o.length_m = candidate.segment.length_m();
    o.line = candidate.segment.line;
    o.votes.intensity_factor = intensity_factor_vote(e.surface, e.behind, options_);
    o.votes.backprojection = backprojection_vote(
        o.line, e.behind_world, reflection_targets(valid, seen_segments, c, options_.valid_cell_m),
        options_);
    o.votes.variation = variation_vote(e.behind, options_);
    const Decision decision = decide(o.votes);
    o.kind = decision.kind;
    o.confidence = decision.confidence;
    if (o.kind == ObjectKind::kMirror && options_.extend_mirror_ends && candidate.fitted) {
      const LineSegment extended =
          reflected_extent(candidates, c, e.edge_points, history_, valid_index,
                           o.votes.backprojection.transform, options_);
      o.a = extended.first;
      o.b = extended.last;
      o.length_m = extended.length_m();
      geometry_changed = geometry_changed || extended.first != candidate.segment.first ||
                         extended.last != candidate.segment.last;
    }
    segments[c] = segment_of_object(o);
    o.supporting_scans = candidate.supporting_scans;
    o.surface_points = static_cast<int>(e.surface.size());
    o.behind_points = static_cast<int>(e.behind.size());
    o.first_seen = candidate.first_seen;
    o.last_seen = candidate.last_seen;
    o.decided_in_run = run_number;
    fresh.push_back(o);
    progress.advance();
  }
  // The mirrors' ends moved: label again, so that the points behind them (for the map update)
  // and the counts match the final geometry. The votes stay those of the first labelling.
  if (geometry_changed)
    evidence = relabel_history(scans, segments, false, options_, stats_, progress);
  progress.end();

  const std::vector<bool> images = mirror_images(fresh, options_);
  stats_.mirror_images = static_cast<std::size_t>(std::count(images.begin(), images.end(), true));
  std::vector<ReflectiveObject> next;
  std::map<std::uint32_t, std::vector<BehindPoint>> next_behind;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (images[c]) continue;
    ReflectiveObject o = fresh[c];
    o.surface_points = static_cast<int>(evidence[c].surface.size());
    o.behind_points = static_cast<int>(evidence[c].behind_points.size());
    if (candidates[c].previous >= 0) {
      o = reconcile(objects_[static_cast<std::size_t>(candidates[c].previous)], o,
                    candidates[c].fitted);
    }
    if (o.id == 0) o.id = next_id_++;
    next_behind[o.id] = std::move(evidence[c].behind_points);
    next.push_back(o);
  }
  std::sort(next.begin(), next.end(),
            [](const ReflectiveObject& x, const ReflectiveObject& y) { return x.id < y.id; });
  objects_ = std::move(next);
  behind_ = std::move(next_behind);
  known_.clear();
  for (const ReflectiveObject& o : objects_) known_.push_back(segment_of_object(o));

  stats_.history_scans = history_.size();
  stats_.full_scans = scans.size();
  stats_.surface_samples = samples.size();
  stats_.valid_cells = valid.size();
  return objects_;
}

}  // namespace refmap::pipeline::postfilter
