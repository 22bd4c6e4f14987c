// Model for registration by raycasting the TSD grid (thesis Algorithm 4): along every beam of
// the sensor at a pose, the first positive-to-non-positive transition of the TSD values is a
// surface; its position is refined on the bilinear field and its normal is the field's gradient.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "slam/beam_geometry.hpp"
#include "slam/pose2.hpp"
#include "slam/tsd_grid.hpp"

namespace refmap::slam {

// Surface points seen from a pose; world frame. Kept by the caller so its capacity is reused.
struct Model {
  std::vector<Eigen::Vector2f> points;
  std::vector<Eigen::Vector2f> normals;  // unit, towards free space (the sensor's side)
  std::vector<int> beams;                // index of the beam that found each point
  void clear() {
    points.clear();
    normals.clear();
    beams.clear();
  }
};

struct RaycastOptions {
  float min_range = 0.0f;         // m (appendix A: min_range 0)
  float free_step_factor = 0.5f;  // step tsd * rho * factor in free space (at least one cell)
  // A surface point closer than this to the previously kept one (beam order) is dropped: near
  // the sensor neighbouring rays hit the same cells, and a denser model only slows registration.
  float min_point_spacing = 0.025f;  // m (one cell)
};

// Fills `model` (cleared first) with the surfaces seen from world_from_sensor.
void raycast(const TsdGrid& grid, const Pose2& world_from_sensor, const BeamGeometry& beams,
             const RaycastOptions& options, Model& model);

}  // namespace refmap::slam
