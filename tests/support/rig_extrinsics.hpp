// The rig calibration a 3D scene file describes, as the sweep assembler takes it: the tests
// assemble sweeps with the scene's own mount, optical offset and tilt.
#pragma once

#include "pipeline/sweep/sweep_assembler.hpp"
#include "tools/sim/world3d/scene3d.hpp"

namespace refmap::testing {

inline pipeline::sweep::RigExtrinsics extrinsics_of(const sim3d::Scene3d& scene) {
  pipeline::sweep::RigExtrinsics x;
  x.mount = {scene.rig.mount.x, scene.rig.mount.y, scene.rig.mount.z};
  x.optical_offset = {scene.rig.optical_offset.x, scene.rig.optical_offset.y, scene.rig.optical_offset.z};
  x.tilt_rad = scene.rig.tilt;
  return x;
}

}  // namespace refmap::testing
