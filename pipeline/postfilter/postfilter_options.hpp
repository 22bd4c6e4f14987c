// Options of the 2D Post-Filter (thesis section 6.1.3, Algorithms 10-13). Defaults are the
// values of appendix A.5.3 (2D Post-Filter V2) where the thesis gives one, A.6.2 (3D
// Post-Filter) for the votes the 2D table leaves out, named in brackets; the others are refmap's.
// Units: metres, radians, raw sensor intensity.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace refmap::pipeline::postfilter {

struct PostFilterOptions {
  // --- Storage chain (Algorithm 10) -----------------------------------------------------------
  // Valid points are kept with a scan only near what may be a reflective object: inside the
  // sector of one of the scan's Pre-Filter objects or of an object already known, with the
  // segment stretched by this much at each end first (the Pre-Filter sees only the part of a
  // mirror inside its echo window, the phantom spans all of it). [refmap]
  float keep_margin_m = 0.5f;
  // Scans whose points lie on or behind an object found by an earlier run are kept in full, so
  // that the map update can erase what they saw through a mirror that did not echo. This makes
  // the evidence of a later run depend on when earlier runs happened (the decisions do not).
  bool keep_known_object_scans = true;
  // Valid points of every scan also go into a world grid of this cell size (centroid per cell),
  // the target of the back-projection check; its memory grows with the area, not the time.
  float valid_cell_m = 0.05f;  // (0, 1]
  // Memory budget of the history (MiB; config postfilter.history_max_mb, checked there: [0,
  // 1e6]; 0: unbounded). Over it, the oldest full scans are decimated first, then turned into
  // summaries (ScanHistory::compact(); docs/postfilter.md, "Memory budget").
  double history_max_mb = 128.0;

  // --- Object fit over the history (Algorithm 11 line 3, findLine()) ---------------------------
  float ransac_threshold_m = 0.04f;  // perpendicular inlier distance [ransac_threshold]
  int ransac_iterations = 200;       // [ransac_iterations = 100], doubled: far more points here
  int ransac_max_points = 20000;     // candidates are scored on an even subsample of this size
  int min_object_points = 20;        // inliers one object needs [ransac_points2fit = 20]
  int min_supporting_scans = 3;      // distinct scans among them (one scan is the Pre-Filter's job)
  float min_length_m = 0.10f;        // shorter inlier runs are corner/edge artefacts, not surfaces
  // Inliers further apart than this along the line are different objects; collinear objects
  // whose ends are closer than this are one [thres_mirrorcorner].
  float corner_gap_m = 0.15f;
  float merge_angle_rad = 0.0872665f;  // 5 deg: "collinear" for merging
  int max_objects = 32;
  std::uint64_t seed = 0x9057F117E2DULL;  // the RANSAC stream; fixed, so a run is reproducible

  // --- Re-label (Algorithm 11 lines 4-19) ------------------------------------------------------
  float plane_epsilon_m = 0.05f;  // eps along the beam [thres_mirrorline]
  // Per side. The thesis' 2.5 deg [thres_angleThreshold = 10 steps] suits the Pre-Filter's
  // one-scan line; the history's object is precise to about a centimetre (its mirror ends come
  // from the reflections), and 2.5 deg past the end of a mirror seen from 4 m is 17 cm of the
  // real wall behind it: those points would be called "behind" (and erased by the map update),
  // and they spoil the votes. One beam step (0.25 deg) covers the mixed echoes at the ends.
  float sector_margin_rad = 0.0043633231f;

  // --- Votes (Algorithm 12) --------------------------------------------------------------------
  int min_vote_points = 10;  // a vote with fewer surface / behind points abstains
  // Vote 1 multiplies intensities by range^p first, undoing the sensor's fall-off I ~ r^-p:
  // the surface and what is behind it lie at different distances, so the factor then compares
  // materials, not distances (false: the thesis' raw means). p must be the sensor's: 2 is the
  // thesis' eq. 7.5 and refmap-sim's default; the real UTM-30LX captures give 0 over 0.3-3.4 m
  // (docs/simulator.md, "Intensity model"): set 0 for the real sensor. Vote 3 uses raw
  // intensities, as the thesis does: the spread of distances in what a mirror shows is part of
  // its variation, while what lies behind a pane is one diffuse surface.
  bool range_corrected_factor = true;
  float intensity_range_exponent = 2.0f;
  float fall_off_exponent() const { return range_corrected_factor ? intensity_range_exponent : 0.0f; }
  // Vote 1: f = mean I(behind) / mean I(surface); f > threshold votes glass, otherwise mirror
  // [thres_mean_intens_factor]. Direction from physics: a pane echoes weakly and the diffuse
  // wall behind it brightly (f >> 1); a mirror's specular peak is ~2.5x white paper while what
  // it shows comes back after a second path and a reflectance < 1 (f < 1).
  float intensity_factor_threshold = 1.0f;
  // Vote 2: mirror the behind points across the line and register them to the valid points;
  // converged with |t| <= max translation and |rotation| <= max rotation and at least
  // icp_min_fitness of the points matched within icp_inlier_m votes mirror, otherwise glass.
  int icp_min_points = 100;                  // [thres_MinPointsICP]
  float icp_max_translation_m = 0.10f;       // [thres_MaxDistICPTrans]
  float icp_max_rotation_rad = 0.17453293f;  // 10 deg [thres_MaxAngleICPTrans]
  float icp_max_correspondence_m = 0.30f;    // nearest-neighbour gate of the ICP
  float icp_inlier_m = 0.05f;                // "matched" after convergence
  float icp_min_fitness = 0.5f;              // share of points matched
  int icp_max_iterations = 50;
  int icp_max_source_points = 5000;  // even subsample of the mirrored points
  // Vote 3: share of behind intensities within +-variation_band of their scan's median; a share
  // >= threshold (nearly constant: a diffuse object through glass) votes glass, otherwise mirror
  // [sizeVarFactor = 0.2, threshold_variation_intensity = 0.4].
  float variation_band = 0.2f;
  float variation_threshold = 0.4f;

  // --- Mirror ends (refmap) --------------------------------------------------------------------
  // A mirror's ends move out to where beams were still reflected (reflection_extent.hpp): the
  // mirror image of a behind point within icp_inlier_m of a valid point came via the mirror.
  // The end is the mirror_edge_rank-th most extreme scan; it moves by at most corner_gap_m.
  bool extend_mirror_ends = true;
  int mirror_edge_rank = 3;

  // The first problem as "postfilter2d.field = value: must be in <range>", or nullopt.
  std::optional<std::string> validate() const;
};

}  // namespace refmap::pipeline::postfilter
