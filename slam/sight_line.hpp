// A measured beam as a sight line, and whether it went through a reflective segment (issue 15,
// "Do no harm": a mirror's shadow is the set of rays that actually went through it).
//
// A sight line is not the beam itself: it runs from the scan's position to the point reported
// (or to the centroid of the cell the points fell in), while the beam left the scanner at an
// angle known only within its angular step and, for a cell's centroid, within the cone to that
// cell. Where it passes the segment's end, which of the two it did is known only within that
// width; seen obliquely, a sight line 4 mm from a mirror's end meets the mirror's line 6 cm
// beyond it (office-mirror). So a sight line went through the segment when its end lies behind
// the segment's line (the segment's virtual half-space, seen from its origin) and it passes
// within its beam's half-width of the segment, not only when it meets the segment itself.
#pragma once

#include <Eigen/Core>
#include <optional>

namespace refmap::slam {

// One measured beam as a sight line, world frame (m).
struct SightLine {
  Eigen::Vector2f from{0.0f, 0.0f};  // sensor origin
  Eigen::Vector2f to{0.0f, 0.0f};    // the reported point
  // Half the side of the cell the reported point is known within (m; 0: exact). The beam is
  // then a cone from the origin to that cell.
  float end_radius_m = 0.0f;
};

struct SightCrossingOptions {
  // The segment's ends are known within this (m, >= 0): it is lengthened by it at each end.
  float segment_margin_m = 0.02f;
  // rad: the beam's angular step (UTM-30LX-EW: 0.25 degree); the beam is that wide.
  float beam_increment = 0.00436332313f;
  // The end must lie more than this behind the segment's line (m, >= 0): a point on the line is
  // a hit on the surface, not a beam through it.
  float behind_m = 0.0f;
};

// Half the width a sight line's beam may have strayed from it at range t (m): half its angular
// footprint, plus the cone to the cell its end is known within (that cell's half side scaled
// down to range t).
float sight_line_half_width(const SightLine& s, float length, float t, float beam_increment);

// Where (m from `from`, along the sight line) the sight line went through the segment a-b under
// the rule above: the range at which it meets the segment's line; nullopt if it did not.
std::optional<float> sight_line_through(const SightLine& s, const Eigen::Vector2f& a,
                                        const Eigen::Vector2f& b,
                                        const SightCrossingOptions& options);

}  // namespace refmap::slam
