#include "drivers/motor/dynamixel_options.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "drivers/motor/protocol.hpp"

namespace refmap::motor {
namespace {

template <class Rep, class Period>
bool in_ms(std::chrono::duration<Rep, Period> d, long lo, long hi) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
  return ms >= lo && ms <= hi;
}

}  // namespace

std::string DynamixelOptions::validate() const {
  static constexpr std::array<unsigned, 7> kBauds{9600,    57600,   115200, 1000000,
                                                  2000000, 3000000, 4000000};
  if (device.empty()) return "motor.device: must not be empty";
  if (std::find(kBauds.begin(), kBauds.end(), baud) == kBauds.end())
    return "motor.baud: one of 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000";
  if (id > kMaxId) return "motor.id: 0..252";
  if (!std::isfinite(rpm) || std::abs(rpm) > 60.0) return "motor.rpm: [-60, 60]";
  if (!in_ms(poll_period, 5, 100)) return "motor.poll_period_ms: [5, 100]";
  if (!in_ms(reply_timeout, 2, 1000)) return "motor.reply_timeout_ms: [2, 1000]";
  if (retries < 0 || retries > 10) return "motor.retries: [0, 10]";
  if (max_consecutive_timeouts < 1 || max_consecutive_timeouts > 1000)
    return "motor.max_consecutive_timeouts: [1, 1000]";
  if (!in_ms(bus_watchdog, 20, 2540) || bus_watchdog.count() % 20 != 0)
    return "motor.bus_watchdog_ms: [20, 2540], a multiple of 20";
  if (!in_ms(stall_timeout, 100, 60000)) return "motor.stall_timeout_ms: [100, 60000]";
  if (stall_min_advance_ticks < 1 || stall_min_advance_ticks > kTicksPerTurn)
    return "motor.stall_min_advance_ticks: [1, 4096]";
  if (!in_ms(temperature_period, 20, 60000)) return "motor.temperature_period_ms: [20, 60000]";
  if (temperature_limit_c < 20 || temperature_limit_c > 100)
    return "motor.temperature_limit_c: [20, 100]";
  if (temperature_hysteresis_c < 0 || temperature_hysteresis_c > 50)
    return "motor.temperature_hysteresis_c: [0, 50]";
  if (!in_ms(hardware_error_retry, 100, 600000))
    return "motor.hardware_error_retry_ms: [100, 600000]";
  if (!in_ms(reboot_wait, 0, 10000)) return "motor.reboot_wait_ms: [0, 10000]";
  if (!in_ms(backoff_initial, 10, 60000)) return "motor.backoff_initial_ms: [10, 60000]";
  if (backoff_max < backoff_initial || !in_ms(backoff_max, 10, 600000))
    return "motor.backoff_max_ms: [backoff_initial_ms, 600000]";
  if (ring_capacity < 16 || ring_capacity > (1U << 20)) return "motor.ring_capacity: [16, 1048576]";
  return {};
}

}  // namespace refmap::motor
