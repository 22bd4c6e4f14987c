// Which sweeps the 3D Post-Filter's history keeps, and when the robot has stopped (issue 15).
//
// A sweep is a half turn of the rig seen from its optical centre. One taken within
// `spacing_m` of the last kept sweep of the same half of the turn (the two halves' centres differ
// by twice the rig's optical offset) shows the same surfaces from the same place: it adds no
// viewpoint, so the history does not keep it (the Loop-Closure detector's key positions, thesis
// section 6.1.4, use the same spacing: "a robot that stands still adds nothing"). Without this a
// robot standing still fills the history with copies of one view: memory and each Post-Filter
// run grow with the time it stands, and the merge weighs that one view ever more.
//
// The first such sweep after kept ones means the robot has stopped: the moment a robot-mounted
// mapper has seen all it will see from here, and the 3D stage runs the Post-Filter then (once
// per stop). Map thread only; no allocation.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace refmap::pipeline {

class KeySweeps {
 public:
  explicit KeySweeps(double spacing_m) : spacing_m_(spacing_m) {}

  struct Decision {
    bool keep = true;      // a new viewpoint: into the history
    bool stopped = false;  // the first sweep not kept since the last kept one
  };

  // `index`: Sweep::index (its parity is the half of the turn); `origin`: Sweep::origin.
  Decision add(std::int64_t index, const Eigen::Vector3d& origin) {
    Half& half = halves_[static_cast<std::size_t>(index & 1)];
    Decision d;
    if (half.any && (origin - half.origin).norm() < spacing_m_) {
      d.keep = false;
      d.stopped = !standing_;
      standing_ = true;
      ++skipped_;
      return d;
    }
    half = {origin, true};
    standing_ = false;
    return d;
  }

  bool standing() const { return standing_; }
  std::uint64_t skipped() const { return skipped_; }

 private:
  struct Half {
    Eigen::Vector3d origin{0.0, 0.0, 0.0};
    bool any = false;
  };
  double spacing_m_;
  std::array<Half, 2> halves_{};
  bool standing_ = false;
  std::uint64_t skipped_ = 0;
};

}  // namespace refmap::pipeline
