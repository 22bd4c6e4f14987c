// Tells the operator when the 2D SLAM loses its track and when it finds it again: one warning
// per episode (the pose it was last sure of and the reason, slam2d.lost_after_*), one message
// on recovery. Runs on the SLAM thread; logs only on the two transitions.
#pragma once

#include <spdlog/spdlog.h>

#include <numbers>

#include "pipeline/pipeline2d.hpp"

namespace refmap::daemon {

class TrackLog : public pipeline::ScanObserver {
 public:
  void on_scan(const pipeline::MaskedScan& scan, const slam::ScanResult& result) override {
    if (result.track_lost) {
      spdlog::warn(
          "refmapd: 2D track lost at scan {} ({}): pose x {:.2f} m, y {:.2f} m, yaw {:.1f} deg "
          "(not registered; searching the map around it)",
          scan.sequence, slam::to_string(result.lost_reason), result.pose.x, result.pose.y,
          result.pose.yaw * 180.0 / std::numbers::pi);
    } else if (result.track_recovered) {
      spdlog::warn(
          "refmapd: 2D track recovered at scan {}: pose x {:.2f} m, y {:.2f} m, yaw {:.1f} deg{}",
          scan.sequence, result.pose.x, result.pose.y, result.pose.yaw * 180.0 / std::numbers::pi,
          result.relocalised ? " (relocalised against the map)" : "");
    }
  }
};

}  // namespace refmap::daemon
