#include "pipeline/prefilter3d/plane_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace refmap::pipeline::prefilter3d {

namespace {

// A plane whose normal is within ~45 deg of the horizontal stands: its height is measured along
// the world's vertical, as one would measure a mirror or a door.
constexpr float kStandingMaxNormalZ = 0.7071f;

}  // namespace

std::array<Eigen::Vector3f, 4> PlaneRect::corners() const {
  const Eigen::Vector3f hu = 0.5f * width_m * u, hv = 0.5f * height_m * v;
  return {centre - hu - hv, centre + hu - hv, centre + hu + hv, centre - hu + hv};
}

PlaneRect rectangle_from_extent(const Eigen::Vector3f& origin, const Eigen::Vector3f& a,
                                const Eigen::Vector3f& b, const Eigen::Vector2f& min,
                                const Eigen::Vector2f& max, const Eigen::Vector3f& sensor) {
  PlaneRect rect;
  const Eigen::Vector2f middle = 0.5f * (min + max);
  const Eigen::Vector2f size = max - min;
  rect.centre = origin + middle.x() * a + middle.y() * b;
  rect.normal = a.cross(b).normalized();
  if (rect.normal.dot(sensor - rect.centre) < 0.0f) rect.normal = -rect.normal;
  const bool standing = std::abs(rect.normal.z()) < kStandingMaxNormalZ;
  const bool b_is_height = standing ? std::abs(b.z()) >= std::abs(a.z()) : size.y() <= size.x();
  rect.v = b_is_height ? b : a;
  rect.height_m = b_is_height ? size.y() : size.x();
  rect.width_m = b_is_height ? size.x() : size.y();
  if (rect.v.z() < 0.0f) rect.v = -rect.v;  // up, for a standing plane
  rect.u = rect.v.cross(rect.normal).normalized();
  return rect;
}

bool same_plane(const PlaneRect& a, const PlaneRect& b, const MergeRule& rule) {
  if (std::abs(a.normal.dot(b.normal)) < std::cos(rule.max_angle_rad)) return false;
  if (std::abs(a.signed_distance(b.centre)) > rule.max_offset_m ||
      std::abs(b.signed_distance(a.centre)) > rule.max_offset_m) {
    return false;
  }
  // b's corners in a's plane; the gap between their bounding box and a's rectangle.
  Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector2f hi = -lo;
  for (const Eigen::Vector3f& corner : b.corners()) {
    const Eigen::Vector2f q = a.in_plane(corner);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector2f half(0.5f * a.width_m, 0.5f * a.height_m);
  const float gap_u = std::max({0.0f, lo.x() - half.x(), -half.x() - hi.x()});
  const float gap_v = std::max({0.0f, lo.y() - half.y(), -half.y() - hi.y()});
  return std::hypot(gap_u, gap_v) <= rule.max_gap_m;
}

VisionCone::VisionCone(const Eigen::Vector3f& sensor, const PlaneRect& rect)
    : sensor_(sensor), normal_(rect.normal), sensor_height_(rect.signed_distance(sensor)) {
  const auto corners = rect.corners();
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Eigen::Vector3f& c0 = corners[i];
    const Eigen::Vector3f& c1 = corners[(i + 1) % corners.size()];
    Eigen::Vector3f side = (c0 - sensor).cross(c1 - sensor);
    if (side.dot(rect.centre - sensor) < 0.0f) side = -side;  // inward
    const float norm = side.norm();
    sides_[i] = norm > 0.0f ? Eigen::Vector3f(side / norm) : Eigen::Vector3f::Zero();
  }
}

bool VisionCone::contains(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f d = p - sensor_;
  return std::all_of(sides_.begin(), sides_.end(),
                     [&](const Eigen::Vector3f& side) { return side.dot(d) >= 0.0f; }) &&
         normal_.dot(d) < 0.0f;  // towards the plane: excludes the mirrored cone behind the sensor
}

float VisionCone::plane_range(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f d = p - sensor_;
  const float length = d.norm();
  const float cosine = length > 0.0f ? normal_.dot(d) / length : 0.0f;
  if (!(cosine < -1e-6f) || !(sensor_height_ > 0.0f)) return std::numeric_limits<float>::infinity();
  return sensor_height_ / -cosine;
}

}  // namespace refmap::pipeline::prefilter3d
