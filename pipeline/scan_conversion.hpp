// From the driver's SCIP scan (steps, millimetres, error codes) to the pipeline's LaserScan
// (beams, metres, angles). Pure; no allocation.
#pragma once

#include <cstdint>

#include "drivers/scip/reply.hpp"
#include "pipeline/laser_scan.hpp"

namespace refmap::pipeline {

// Angular layout of the sensor (PP: ARES, AFRT; defaults of the UTM-30LX-EW).
struct SensorGeometry {
  int angular_resolution = 1440;  // steps per full turn
  int front_step = 540;           // step pointing along the sensor's +x
  std::uint32_t dmin_mm = 23;     // smaller values are error codes
  double scan_period_s = 0.025;   // 2400 rpm
};

// Steps -> beams: beam i covers the cluster starting at first_step + i*cluster; its angle is the
// cluster's centre. Error codes become "no return" (echo count 0). Echoes keep the sensor's order.
void to_laser_scan(const scip::Scan& scan, const SensorGeometry& geometry, std::uint64_t sequence,
                   std::int64_t host_time_ns, std::uint64_t sensor_time_ms, LaserScan& out);

}  // namespace refmap::pipeline
