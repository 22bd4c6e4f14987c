// Polar geometry of a scanner's beams, sensor frame (x forward, y left, angles counter-clockwise).
#pragma once

#include <cmath>

namespace refmap::slam {

struct BeamGeometry {
  float angle_min = -2.35619449f;       // rad: UTM-30LX first step, -135 deg
  float angle_increment = 0.00436332f;  // rad: 0.25 deg
  int count = 1081;                     // appendix A: 1081 steps over 270 deg
  float max_range = 30.0f;              // m (appendix A, TSD-SLAM max_range)

  float angle(int i) const { return angle_min + static_cast<float>(i) * angle_increment; }
};

}  // namespace refmap::slam
