// The history's evidence for a mirror's map update (issue 15, "Do no harm";
// slam/mirror_shadow.hpp): every valid-point cell of the history with the distinct viewpoints
// that hit it is a set of sight lines (viewpoint -> the cell's centroid). Once the objects of a
// run are known, a sight line that crossed no decided object (mirror or glass) is direct: its
// free space was seen, and a cell hit so from two viewpoints is a real surface; one that
// crossed a mirror went through it and belongs to that mirror's shadow.
//
// Computed on the Post-Filter's thread for each run that updates a mirror, never on the SLAM
// thread.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "pipeline/postfilter/postfilter2d.hpp"
#include "slam/mirror_shadow.hpp"

namespace refmap::pipeline::postfilter {

struct ShadowEvidenceOptions {
  float segment_margin_m = 0.02f;  // an object's ends are known within this (m)
  // A reported point within this of an object's line (along the sight line) is on it, not
  // behind: the Post-Filter's plane_epsilon_m.
  float plane_epsilon_m = 0.05f;
  float cell_m = 0.05f;  // the history grid's cell (PostFilterOptions::valid_cell_m)
  float beam_increment = 0.00436332313f;  // rad: the scans' angular step (the beam's width)
};

// What the history's sight lines saw without crossing any of `objects`' mirrors. A pane lets
// the light through: what a beam through glass measured was seen (drive-by: the backgrounds seen
// through the glass samples, where the mirror samples' shadows cross them, were erased). Glass
// and unknown objects are ignored.
std::shared_ptr<const slam::DirectEvidence> direct_evidence(
    std::span<const ValidCellViews> cells, std::span<const ReflectiveObject> objects,
    const ShadowEvidenceOptions& options);

// The history's sight lines that crossed `mirror` and ended behind it.
std::vector<slam::SightLine> through_sight_lines(std::span<const ValidCellViews> cells,
                                                 const ReflectiveObject& mirror,
                                                 const ShadowEvidenceOptions& options);

}  // namespace refmap::pipeline::postfilter
