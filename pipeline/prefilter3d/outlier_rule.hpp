// The outlier filter's rule per echo (outlierFilter(), Algorithm 14 lines 4 and 7): how many
// neighbours within which radius an echo needs to count as real. Pure: no PCL, no sweep.
//
// The thesis' fixed rule (30 neighbours within 0.1 m) assumes one point density everywhere, but a
// spun scanner's density falls with range squared and with the distance from the rig axis: a
// beam at range r whose direction makes the angle theta with the axis (rho = r sin theta from it)
// lands, on a surface facing it, on a lattice with spacings
//
//     a = r * beam_step        (along the scan line: the scanner's angular step, 0.25 deg)
//     b = rho * line_step      (across lines: the rig's turn per line, 1.5 deg at 10 rpm)
//
// and a disc of radius R holds N(R, a, b) lattice points besides the echo itself (counted
// exactly, line by line: sum over |j| <= R/b of 2 floor(sqrt(R^2 - (j b)^2) / a) + 1, minus one;
// pi R^2 / (a b) for a dense lattice). The range-aware rule asks for a share of that:
//
//     R_i = max(outlier_radius_m, outlier_radius_beam_steps * a)
//     k_i = min(outlier_min_neighbours, max(outlier_floor_neighbours, floor(share * N(R_i, a, b))))
//
// It is the thesis' rule wherever share * N >= 30 (with share 0.25 and R = 0.1 m: a b <= 2.6e-4
// m^2, i.e. within 1.5 m of a 10 rpm rig beside its axis, farther near it), asks for fewer where
// the lattice thins out, and grows the radius once the beam spacing reaches a quarter of it (5.7 m
// at 0.25 deg), so that an echo keeps a few expected neighbours on its own line and an isolated
// speck (no neighbour at all) is dropped at every range. A wall 8 m away beside the axis: a = 3.5
// cm, b = 21 cm, R = 0.14 m holds 8 lattice points, all on the echo's own line; it needs 3.
#pragma once

namespace refmap::pipeline::prefilter3d {

// Lattice points (spacings a along, b across lines) within `radius` of one of them, itself not
// counted. a, b > 0. Lines farther than 64 rows use the area estimate pi R^2 / (a b).
int lattice_neighbours(float radius, float a, float b);

struct OutlierNeed {
  float radius_m = 0.0f;
  int min_neighbours = 0;  // 0: keep
};

struct OutlierRule {
  bool range_aware = true;
  int min_neighbours = 30;  // the thesis' count: the cap (0: the filter is off)
  float radius_m = 0.1f;    // the thesis' radius: the least radius
  float expected_share = 0.25f;
  int floor_neighbours = 3;
  float radius_beam_steps = 4.0f;
  float beam_step_rad = 0.0043633231f;  // 2 pi / 1440
  float line_step_rad = 0.0261799f;     // pi / 120 (10 rpm at 40 Hz)

  // For an echo at `range` (m) from the optical centre, `axis_distance` (m) from the rig axis.
  OutlierNeed need(float range, float axis_distance) const;
};

}  // namespace refmap::pipeline::prefilter3d
