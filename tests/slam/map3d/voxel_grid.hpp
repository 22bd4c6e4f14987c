// The voxel size the 3D map tests build on: Map3dOptions' default (thesis: 2.5 cm), so that
// voxel bounds are multiples of it.
#pragma once

namespace refmap::slam3d::testing {

inline constexpr double kVoxel = 0.025;

}  // namespace refmap::slam3d::testing
