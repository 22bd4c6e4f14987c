// Ground truth of what the scanner saw (docs/simulator.md, "Seen parts"): per object, the
// stretches of its polyline that beams reached, recorded from the labelled echoes as they are
// rendered. refmap-eval scores a map's coverage over these parts only: a stretch no beam
// reached (hidden behind a shelf from every pose) cannot be in any map.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/segment_grid.hpp"

namespace refmap::sim {

// How a beam reached the stretch.
enum class SeenVia : std::uint8_t {
  direct,         // an echo of the surface seen directly (labels r, m, g, s)
  through_glass,  // an echo of the surface seen through glass (label t)
  mirrored,       // an echo of the surface seen via a mirror or metal (label p, its true point)
  crossed,        // a glass pane the beam passed or a mirror/metal it bounced off on its way to
                  // an echo (found by casting the beam's first leg; no echo of its own needed)
};
inline constexpr std::size_t kSeenViaCount = 4;
const char* to_string(SeenVia via);

// [from, to]: metres of arc length along the object's polyline, from its first point.
struct SeenInterval {
  double from = 0.0;
  double to = 0.0;
};

// Sorted, non-overlapping union of the intervals (touching ones joined).
std::vector<SeenInterval> merge_intervals(std::vector<SeenInterval> intervals);

// Gap rule: two echoes of adjacent beams (consecutive steps of one scan) on the same object and
// of the same kind join into one seen stretch when they lie at most link_max_m apart and the
// polyline between them is nearly straight (no wrap around a closed outline); everything between
// two such beams was reached. Each echo also covers half the beam spacing at its range (square-on
// footprint, range * 2 pi / ARES / 2) on either side, so a lone echo is a short stretch and a
// run's ends reach halfway to the beams that missed.
class SeenPartsRecorder {
 public:
  explicit SeenPartsRecorder(const Scene& scene, double link_max_m = 0.25);

  void add(const RenderedScan& scan);

  std::size_t object_count() const { return objects_.size(); }
  // Merged parts of one object seen `via` (std::out_of_range for a bad index).
  std::vector<SeenInterval> parts(std::size_t object, SeenVia via) const;

 private:
  struct Record {  // one echo (or crossing) on an object, in one beam
    std::uint32_t object = 0;
    SeenVia via = SeenVia::direct;
    double arc = 0.0;   // m along the object's polyline
    double half = 0.0;  // m: half the beam spacing at its range
    Vec2 point;
  };
  struct Run {  // a stretch of adjacent beams on one object, still growing
    Record last;
    int last_step = 0;
    double from = 0.0, to = 0.0;
  };
  struct ObjectParts {
    std::vector<Vec2> points;    // the polyline
    std::vector<double> arc_at;  // arc length at each point of the polyline
    MaterialKind kind = MaterialKind::diffuse;
    std::array<std::vector<SeenInterval>, kSeenViaCount> parts;
    std::array<std::size_t, kSeenViaCount> merged_size{};  // size after the last merge
  };

  double arc_of(std::uint32_t object, Vec2 p) const;
  void record(const Record& r, int step);
  void close_runs_before(int step);
  void close(const Run& run);
  void cross_first_leg(Vec2 origin, Vec2 dir, double t_max, int step);

  ScannerConfig scanner_;
  double link_max_m_;
  double step_angle_rad_;
  SegmentGrid grid_;  // the scan plane's segments, for the beams' first legs
  std::vector<ObjectParts> objects_;
  std::vector<Run> runs_;  // reused per scan
};

}  // namespace refmap::sim
