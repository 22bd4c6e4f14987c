// Options of the 3D Pre-Filter (thesis section 6.2.2, Algorithms 14-17). Defaults are the values
// of appendix A.6.1 (3D-Pre-Filter-node), the thesis' name in brackets; the others are refmap's
// and say why. Units: metres, radians, raw sensor intensity. Configuration keys: prefilter3d.<field>.
#pragma once

#include <optional>
#include <string>

namespace refmap::pipeline::prefilter3d {

struct PreFilter3dOptions {
  // --- Clean-up (Algorithm 14 lines 2-4) ------------------------------------------------------
  // distanceThresFilter() (eq. 6.10): echoes outside [min, max] are invalid.
  float range_min_m = 0.3f;   // [min_measure_distance]
  float range_max_m = 30.0f;  // [max_measure_distance]
  // boxFilter() (eq. 6.11): echoes inside this box, in the robot frame (x forward, y left, z up
  // from the robot's floor point, the 2D pose), are the robot's own body.
  float box_min_x_m = -0.3f;  // [box_min_x_distance]
  float box_min_y_m = -0.3f;  // [box_min_y_distance]
  float box_min_z_m = -0.1f;  // [box_min_z_distance]
  float box_max_x_m = 0.3f;   // [box_max_x_distance]
  float box_max_y_m = 0.3f;   // [box_max_y_distance]
  float box_max_z_m = 0.3f;   // [box_max_z_distance]
  // outlierFilter(): an echo needs this many neighbours within the radius (jumping edges, dust).
  // Used twice, on all echoes and on the surface echoes. 0: off.
  int outlier_min_neighbours = 30;     // [outlierFilter_minNeighbours]
  float outlier_radius_m = 0.1f;       // [outlierFilter_searchRadius]
  // [refmap] The fixed rule keeps 30 neighbours in 0.1 m only within ~3 m of a 10 rpm rig beside
  // its axis (the density falls with range squared): it dropped the corridor seen through
  // stairway-glass-3d's doors. Range-aware (outlier_rule.hpp): per echo, the radius grows to
  // outlier_radius_beam_steps beam spacings where that exceeds outlier_radius_m, and the count
  // asked is outlier_expected_share of the neighbours a surface facing the beam has at that
  // echo's spacing, at least outlier_floor_neighbours, at most outlier_min_neighbours. false:
  // the thesis' fixed rule.
  bool outlier_range_aware = true;
  float outlier_expected_share = 0.25f;  // an edge sees half its disc, an oblique wall less
  int outlier_floor_neighbours = 3;      // a speck of up to this many echoes goes at every range
  float outlier_radius_beam_steps = 4.0f;
  // The scanner's angular step (UTM-30LX-EW: 2 pi / 1440, 0.25 deg), for the spacing along a
  // line; the spacing across lines comes from the sweep's own angles.
  float beam_step_rad = 0.0043633231f;

  // --- identifyReflections() (eq. 6.12, 6.13) ---------------------------------------------------
  // Per beam, echoes farther than this behind the nearest are "affected", the others "surface".
  float echo_difference_m = 0.05f;  // [substract_threshold_distance]

  // --- Objects (Algorithm 15) -------------------------------------------------------------------
  // Euclidean clustering of the surface echoes: neighbours closer than this are one cluster. The
  // thesis names the radius (eps_dist_thres) without a value; the outlier radius is the scale at
  // which the surface echoes were already required to be dense. [refmap]
  float cluster_tolerance_m = 0.1f;
  // A cluster, and a plane's RANSAC inliers, need this many points [planeDetection_minAmountPoints];
  // also the minimum of surface echoes for the object search to run at all (eps_affected_min).
  int plane_min_points = 100;
  // RANSAC plane per cluster: inlier distance (the prototype ignored it and used 0.1 m).
  float plane_threshold_m = 0.05f;  // [planeDetection_threshold_distance]
  int plane_max_iterations = 200;   // [refmap] PCL's RANSAC; seeded with PCL's fixed seed
  int max_planes_per_cluster = 3;   // [refmap] planes are taken from a cluster while enough remain
  int max_objects = 16;             // [refmap] per sweep; more planes are counted and dropped
  // Two planes are one object (merged) when their normals differ by at most merge_angle_rad,
  // each centre lies within plane_threshold_m of the other's plane, and their rectangles overlap
  // or are at most merge_gap_m apart in the plane: a surface split into clusters by a band
  // without surface echoes (a pole in front of it, a clean stripe). The gap is the 2D
  // Post-Filter's corner gap [thres_mirrorcorner = 0.15 m], larger than cluster_tolerance_m.
  float merge_angle_rad = 0.0872665f;  // 5 deg [refmap, as the 2D Post-Filter]
  float merge_gap_m = 0.15f;

  // --- cleanScanTuple(): the vision cone (Algorithm 14 line 9, figure 6.21) ---------------------
  // Inside an object's cone, echoes within this distance of its plane along the beam are on the
  // surface, farther ones behind it ("affected"), nearer ones valid.
  float vision_cone_threshold_m = 0.05f;  // [visionCone_threshold]

  // --- Votes (Algorithm 16) ---------------------------------------------------------------------
  int min_vote_points = 10;  // [refmap, as the 2D Post-Filter] fewer surface / behind echoes: abstain
  // Vote 1, meanIntensFactorCheck() (eq. 6.16, 6.17): f = mean I(behind) / mean I(surface), each
  // intensity times range^p first (p: the sensor's fall-off I ~ r^-p; 2 is eq. 7.5 and
  // refmap-sim's default, the real UTM-30LX gives 0, docs/simulator.md; range_corrected_factor
  // false: the thesis' raw means); f > threshold votes glass, otherwise mirror (the 2D rule).
  bool range_corrected_factor = true;
  float intensity_range_exponent = 2.0f;
  float fall_off_exponent() const { return range_corrected_factor ? intensity_range_exponent : 0.0f; }
  float intensity_factor_threshold = 1.0f;  // [thres_mean_intens_factor]
  // Vote 2, transformationCheck(): the behind echoes mirrored across the plane, registered to
  // the valid echoes near them by PCL's ICP; converged, |translation| <= icp_max_translation_m,
  // rotation angle <= icp_max_rotation_rad, PCL fitness score (mean squared distance of the
  // matched points, m^2) <= icp_max_fitness and at least icp_min_matched_share of the mirrored
  // points within icp_inlier_m votes mirror, otherwise glass.
  float icp_max_translation_m = 0.6f;    // [max_Dist_ICP]
  float icp_max_rotation_rad = 0.175f;   // [max_Rot_ICP]
  float icp_max_fitness = 0.1f;          // [fitness_Fct_ICP]
  int icp_min_points = 100;              // [refmap; the 2D thres_MinPointsICP] fewer: abstain
  float icp_max_correspondence_m = 0.3f; // [refmap] ICP's pairing gate (the prototype: PCL's default)
  int icp_max_iterations = 50;           // [refmap] (the prototype: PCL's default)
  float icp_inlier_m = 0.05f;            // [refmap] "matched" after convergence
  float icp_min_matched_share = 0.5f;    // [refmap] a fitness over 3 matched points says nothing
  int icp_max_source_points = 2000;      // [refmap] even subsample of the mirrored echoes
  int icp_max_target_points = 20000;     // [refmap] even subsample of the valid echoes near them
  // [refmap] The vote abstains when fewer of the mirrored points than this lie in directions
  // the sweep has echoes in: a mirror facing the rig shows its blind cone, where nothing can
  // confirm (mirror) or refute (glass) the reflection (the thesis' second drawback of the check).
  float icp_min_observed_share = 0.5f;
  // Vote 3, intensVariationCheck() (Algorithm 17): share of behind intensities (raw) within
  // +-variation_band of their median; a share >= threshold (nearly constant: one diffuse surface
  // through glass) votes glass, otherwise mirror (the 2D rule, from notes/physics.md).
  float variation_band = 0.2f;       // [sizeVarFactor]
  float variation_threshold = 0.4f;  // [threshold_variation_intensity]
  // [refmap] evaluateResults() for a blind back-projection (votes3d.hpp, decide()): with the
  // back-projection abstaining and the intensity votes split, an intensity factor at least this
  // ratio clear of its threshold decides; 0: the plain majority (unknown).
  float blind_factor_ratio = 2.0f;

  // The first problem as "prefilter3d.<field> = <value>: must be ...", or nullopt.
  std::optional<std::string> validate() const;
};

}  // namespace refmap::pipeline::prefilter3d
