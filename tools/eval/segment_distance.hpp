// Distances to the segments of a ground truth (walls, mirrors, glass), shared by the map
// metrics, the object matching and the plots.
#pragma once

#include <Eigen/Core>

namespace refmap::eval {

// Distance from p to the segment a-b (to a itself when the segment has no length).
double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b);

}  // namespace refmap::eval
