// Point clouds as PCD files (the Point Cloud Library's format, v0.7, DATA binary) for
// GET /api/v1/cloud.pcd and the cloud.pcd of a run's output directory. PCL's io writes the
// format; this header keeps PCL out of everything that includes it, so the daemon and the
// server pay PCL's compile time in one translation unit only.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace refmap::daemon::cloud {

// One point of a served cloud: world frame (m), raw sensor intensity (0 where there is none,
// e.g. a voxel centre), and a label (pipeline echo label, or 0).
struct CloudPoint {
  float x = 0.0f, y = 0.0f, z = 0.0f;
  float intensity = 0.0f;
  std::uint32_t label = 0;
};

// A binary PCD with fields x y z intensity (F32) and label (U32), WIDTH = number of points,
// HEIGHT 1 (unorganised), VIEWPOINT the identity. An empty span gives a valid file of 0 points.
std::string encode_pcd_binary(std::span<const CloudPoint> points);

}  // namespace refmap::daemon::cloud
