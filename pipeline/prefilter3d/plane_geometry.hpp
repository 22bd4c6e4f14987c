// The geometry of the 3D Pre-Filter's objects, without PCL: the rectangle of a plane's inliers
// (figure 6.17, eq. 6.14, 6.15), the rule that merges two of them, and the vision cone of four
// planes through the sensor position and the corners (figure 6.21). World frame, metres.
#pragma once

#include <Eigen/Core>
#include <array>

namespace refmap::pipeline::prefilter3d {

// A planar rectangle. `normal` faces the sensor; `u` runs along the width, `v` along the height
// (the side nearer to the world's vertical for a standing plane, the shorter one otherwise);
// u, v, normal are orthonormal.
struct PlaneRect {
  Eigen::Vector3f centre{0.0f, 0.0f, 0.0f};
  Eigen::Vector3f normal{1.0f, 0.0f, 0.0f};
  Eigen::Vector3f u{0.0f, 1.0f, 0.0f};
  Eigen::Vector3f v{0.0f, 0.0f, 1.0f};
  float width_m = 0.0f;
  float height_m = 0.0f;

  // Counter-clockwise seen along -normal (from the sensor): -u-v, +u-v, +u+v, -u+v.
  std::array<Eigen::Vector3f, 4> corners() const;
  // Signed distance of a point from the plane, positive on the sensor's side.
  float signed_distance(const Eigen::Vector3f& p) const { return normal.dot(p - centre); }
  // Coordinates of a point in (u, v) about the centre.
  Eigen::Vector2f in_plane(const Eigen::Vector3f& p) const {
    return {u.dot(p - centre), v.dot(p - centre)};
  }
};

// The rectangle spanned by the extent [min, max] of a plane's points along two orthonormal
// in-plane axes a, b (the principal axes of the points, the major one first), about the plane
// point `origin`. Names width and height, and orients the normal towards `sensor`.
PlaneRect rectangle_from_extent(const Eigen::Vector3f& origin, const Eigen::Vector3f& a,
                                const Eigen::Vector3f& b, const Eigen::Vector2f& min,
                                const Eigen::Vector2f& max, const Eigen::Vector3f& sensor);

struct MergeRule {
  float max_angle_rad = 0.0872665f;  // between the normals
  float max_offset_m = 0.05f;        // of each centre from the other's plane
  float max_gap_m = 0.1f;            // between the rectangles, in the first one's plane
};

// The same plane seen in two clusters: parallel, coplanar and overlapping (or nearly touching).
bool same_plane(const PlaneRect& a, const PlaneRect& b, const MergeRule& rule);

// The cone of four planes through the sensor position and consecutive corners of an object: an
// echo whose point lies inside was measured along a beam that met the object's rectangle.
class VisionCone {
 public:
  VisionCone() = default;
  VisionCone(const Eigen::Vector3f& sensor, const PlaneRect& rect);

  bool contains(const Eigen::Vector3f& p) const;
  // Distance from the sensor along the ray towards p at which it meets the object's plane;
  // +infinity when the ray runs parallel to it or away from it.
  float plane_range(const Eigen::Vector3f& p) const;

  const Eigen::Vector3f& sensor() const { return sensor_; }

 private:
  Eigen::Vector3f sensor_{0.0f, 0.0f, 0.0f};
  std::array<Eigen::Vector3f, 4> sides_{};  // inward normals of the four planes
  Eigen::Vector3f normal_{1.0f, 0.0f, 0.0f};
  float sensor_height_ = 0.0f;  // signed distance of the sensor from the object's plane
};

}  // namespace refmap::pipeline::prefilter3d
