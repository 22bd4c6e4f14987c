#include "tools/sim/seen_parts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

namespace refmap::sim {
namespace {

// The scan plane's segments (the objects whose z range holds the scanner height), as the tracer
// builds them.
std::vector<Segment> plane_segments(const Scene& scene) {
  std::vector<Segment> out;
  for (std::uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
    const Object& o = scene.objects[oi];
    if (scene.scanner.height_m < o.zmin || scene.scanner.height_m > o.zmax) continue;
    for (std::size_t k = 0; k + 1 < o.points.size(); ++k) {
      const Vec2 e = o.points[k + 1] - o.points[k];
      const double len = norm(e);
      out.push_back({o.points[k], o.points[k + 1], {-e.y / len, e.x / len}, oi,
                     static_cast<std::uint32_t>(o.material)});
    }
  }
  return out;
}

std::optional<SeenVia> via_of(EchoLabel label) {
  switch (label) {
    case EchoLabel::real_surface:
    case EchoLabel::mirror_surface:
    case EchoLabel::glass_surface:
    case EchoLabel::metal_surface:
      return SeenVia::direct;
    case EchoLabel::through_glass:
      return SeenVia::through_glass;
    case EchoLabel::mirrored_phantom:
      return SeenVia::mirrored;
    case EchoLabel::mixed_edge:  // no surface where it lies
      return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

const char* to_string(SeenVia via) {
  switch (via) {
    case SeenVia::direct:
      return "direct";
    case SeenVia::through_glass:
      return "through_glass";
    case SeenVia::mirrored:
      return "mirrored";
    case SeenVia::crossed:
      return "crossed";
  }
  return "?";
}

std::vector<SeenInterval> merge_intervals(std::vector<SeenInterval> intervals) {
  std::sort(intervals.begin(), intervals.end(),
            [](const SeenInterval& a, const SeenInterval& b) { return a.from < b.from; });
  std::vector<SeenInterval> out;
  for (const SeenInterval& i : intervals) {
    if (!out.empty() && i.from <= out.back().to) {
      out.back().to = std::max(out.back().to, i.to);
    } else {
      out.push_back(i);
    }
  }
  return out;
}

SeenPartsRecorder::SeenPartsRecorder(const Scene& scene, double link_max_m)
    : scanner_(scene.scanner),
      link_max_m_(link_max_m),
      step_angle_rad_(2.0 * std::numbers::pi / scene.scanner.ares),
      grid_(plane_segments(scene)),
      objects_(scene.objects.size()) {
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    ObjectParts& o = objects_[i];
    o.points = scene.objects[i].points;
    o.kind = scene.materials.at(scene.objects[i].material).kind;
    double arc = 0.0;
    for (std::size_t k = 0; k < o.points.size(); ++k) {
      if (k > 0) arc += norm(o.points[k] - o.points[k - 1]);
      o.arc_at.push_back(arc);
    }
  }
}

double SeenPartsRecorder::arc_of(std::uint32_t object, Vec2 p) const {
  const ObjectParts& o = objects_[object];
  double best = std::numeric_limits<double>::infinity();
  double arc = 0.0;
  for (std::size_t k = 0; k + 1 < o.points.size(); ++k) {
    const Vec2 a = o.points[k];
    const Vec2 e = o.points[k + 1] - a;
    const double len2 = dot(e, e);
    const double t = len2 > 0.0 ? std::clamp(dot(p - a, e) / len2, 0.0, 1.0) : 0.0;
    const double d = norm(a + t * e - p);
    if (d < best) {
      best = d;
      arc = o.arc_at[k] + t * std::sqrt(len2);
    }
  }
  return arc;
}

void SeenPartsRecorder::add(const RenderedScan& scan) {
  runs_.clear();
  const double span = scan.end_time_s - scan.start_time_s;
  const Pose2& p0 = scan.start_pose;
  const Pose2& p1 = scan.end_pose;
  for (std::size_t i = 0; i < scan.beams.size(); ++i) {
    const int step = scan.first_step + static_cast<int>(i);
    close_runs_before(step);
    const RenderedBeam& beam = scan.beams[i];
    if (beam.echo_count == 0) continue;
    bool behind_reflector = false;  // the beam passed glass or bounced: cast its first leg
    double farthest = 0.0;
    for (int k = 0; k < beam.echo_count; ++k) {
      const Echo& e = beam.echoes[static_cast<std::size_t>(k)];
      const auto via = via_of(e.label);
      if (!via) continue;
      const double range = e.range_mm / 1000.0;
      if (*via == SeenVia::through_glass || *via == SeenVia::mirrored) {
        behind_reflector = true;
        farthest = std::max(farthest, range);
      }
      if (e.object >= objects_.size()) continue;  // the robot itself
      record({e.object, *via, arc_of(e.object, e.true_point), range * step_angle_rad_ / 2.0, e.true_point},
             step);
    }
    if (!behind_reflector) continue;
    // The pose at the beam's own time (the trajectory is linear within a scan's 25 ms).
    const double f = span > 0.0 ? scanner_.step_time(step) / span : 0.0;
    const double x = p0.x + f * (p1.x - p0.x), y = p0.y + f * (p1.y - p0.y);
    const double yaw = p0.yaw + f * wrap_angle(p1.yaw - p0.yaw) + scanner_.step_angle(step);
    cross_first_leg({x, y}, {std::cos(yaw), std::sin(yaw)}, farthest, step);
  }
  close_runs_before(std::numeric_limits<int>::max());
}

void SeenPartsRecorder::cross_first_leg(Vec2 origin, Vec2 dir, double t_max, int step) {
  Vec2 o = origin;
  double travelled = 0.0;
  std::uint32_t skip = kNoSegment;
  for (int crossings = 0; crossings < 12 && travelled < t_max; ++crossings) {
    const auto hit = grid_.first_hit(o, dir, t_max - travelled, skip);
    if (!hit) return;
    const Segment& s = grid_.segments()[hit->segment];
    const MaterialKind kind = objects_[s.object].kind;
    if (kind == MaterialKind::diffuse) return;
    o = o + hit->t * dir;
    travelled += hit->t;
    record({s.object, SeenVia::crossed, arc_of(s.object, o), travelled * step_angle_rad_ / 2.0, o}, step);
    if (kind != MaterialKind::glass) return;  // the leg ends at a mirror or metal
    skip = hit->segment;
  }
}

void SeenPartsRecorder::record(const Record& r, int step) {
  for (Run& run : runs_) {
    if (run.last_step != step - 1 || run.last.object != r.object || run.last.via != r.via) continue;
    const double gap = norm(r.point - run.last.point);
    if (gap > link_max_m_ || std::abs(r.arc - run.last.arc) > 1.5 * gap + 1e-3) continue;
    run.from = std::min(run.from, r.arc - r.half);
    run.to = std::max(run.to, r.arc + r.half);
    run.last = r;
    run.last_step = step;
    return;
  }
  runs_.push_back({r, step, r.arc - r.half, r.arc + r.half});
}

void SeenPartsRecorder::close_runs_before(int step) {
  // A run not extended by the previous beam can grow no more.
  const bool scan_ended = step == std::numeric_limits<int>::max();
  const auto done = [&](const Run& run) { return scan_ended || run.last_step < step - 1; };
  for (const Run& run : runs_)
    if (done(run)) close(run);
  std::erase_if(runs_, done);
}

void SeenPartsRecorder::close(const Run& run) {
  ObjectParts& o = objects_[run.last.object];
  const auto v = static_cast<std::size_t>(run.last.via);
  std::vector<SeenInterval>& parts = o.parts[v];
  parts.push_back({std::max(0.0, run.from), std::min(o.arc_at.back(), run.to)});
  // Merge now and then: memory stays bounded by the distinct stretches, not by the scans.
  if (parts.size() > 2 * o.merged_size[v] + 256) {
    parts = merge_intervals(std::move(parts));
    o.merged_size[v] = parts.size();
  }
}

std::vector<SeenInterval> SeenPartsRecorder::parts(std::size_t object, SeenVia via) const {
  return merge_intervals(objects_.at(object).parts[static_cast<std::size_t>(via)]);
}

}  // namespace refmap::sim
