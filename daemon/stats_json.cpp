#include "daemon/stats_json.hpp"

#include <string>

#include "daemon/run_outputs.hpp"

namespace refmap::daemon {

nlohmann::json motor_health_json(const motor::MotorHealth& h) {
  return {{"state", std::string(motor::to_string(h.state))},
          {"readings", h.readings},
          {"ring_overflows", h.ring_overflows},
          {"timeouts", h.timeouts},
          {"retries", h.retries},
          {"bad_crc", h.bad_crc},
          {"malformed", h.malformed},
          {"status_errors", h.status_errors},
          {"alerts", h.alerts},
          {"stalls", h.stalls},
          {"over_temperature", h.over_temperature},
          {"watchdog_expiries", h.watchdog_expiries},
          {"sessions", h.sessions},
          {"reconnects", h.reconnects},
          {"open_failures", h.open_failures},
          {"start_failures", h.start_failures},
          {"hardware_error", h.hardware_error},
          {"temperature_c", h.temperature_c},
          {"model_number", h.model_number},
          {"angle_rad", h.angle_rad}};
}

nlohmann::json latency3d_json(const pipeline::Pipeline3dStats& st) {
  return {{"assembly", latency_to_json(st.assembly)},
          {"prefilter", latency_to_json(st.prefilter)},
          {"insertion", latency_to_json(st.insertion)},
          {"postfilter", latency_to_json(st.postfilter)}};
}

}  // namespace refmap::daemon
