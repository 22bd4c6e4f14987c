#include "pipeline/postfilter/history_geometry.hpp"

#include <cmath>

namespace refmap::pipeline::postfilter {

Line2 to_sensor_frame(const Line2& line, const slam::Pose2& world_from_sensor) {
  // n_w . (R p_s + t) = offset  <=>  (R^T n_w) . p_s = offset - n_w . t
  const float c = static_cast<float>(std::cos(world_from_sensor.yaw));
  const float s = static_cast<float>(std::sin(world_from_sensor.yaw));
  const Eigen::Vector2f n = line.normal;
  Line2 out;
  out.normal = Eigen::Vector2f(c * n.x() + s * n.y(), -s * n.x() + c * n.y());
  out.offset = line.offset - n.dot(world_from_sensor.translation().cast<float>());
  return out;
}

ObjectView view_from(const LineSegment& object_world, const slam::Pose2& world_from_sensor,
                     float margin_rad) {
  const slam::Pose2 sensor_from_world = world_from_sensor.inverse();
  ObjectView view;
  view.sector = span_up_angles(sensor_from_world * object_world.first,
                               sensor_from_world * object_world.last, margin_rad);
  view.line = to_sensor_frame(object_world.line, world_from_sensor);
  return view;
}

BeamPlacement place(const ObjectView& view, const Eigen::Vector2f& p_sensor, float epsilon_m) {
  const float range = p_sensor.norm();
  if (!(range > 0.0f)) return {};
  if (!view.sector.contains(std::atan2(p_sensor.y(), p_sensor.x()))) return {};
  const Eigen::Vector2f direction = p_sensor / range;
  // The beam origin + r * direction meets the line at r = offset / (normal . direction).
  const float cosine = view.line.normal.dot(direction);
  if (std::abs(cosine) < 1e-6f) return {};
  const float line_range = view.line.offset / cosine;
  if (!(line_range > 0.0f)) return {};  // the line lies behind the sensor along this beam
  const float behind = range - line_range;
  const Placement placement = behind < -epsilon_m  ? Placement::kFront
                              : behind > epsilon_m ? Placement::kBehind
                                                   : Placement::kOn;
  return {placement, line_range};
}

}  // namespace refmap::pipeline::postfilter
