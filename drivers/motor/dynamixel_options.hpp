// Options of the Dynamixel (Protocol 2.0, XM430/XH430) rig motor. YAML keys: docs/motor.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace refmap::motor {

struct DynamixelOptions {
  // A stable path: /dev/serial/by-id/usb-FTDI_..., a udev symlink, or the emulator's link.
  std::string device = "/dev/serial/by-id/usb-FTDI_USB__-__Serial_Converter-if00-port0";
  unsigned baud = 57600;  // 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000
  std::uint8_t id = 1;    // 0..252
  // Model numbers accepted at ping (XM430-W350 1020, XM430-W210 1030, XH430-W350 1010,
  // XH430-W210 1000). Empty: any.
  std::vector<std::uint16_t> models{1000, 1010, 1020, 1030};
  double rpm = 10.0;                                     // [-60, 60], thesis 10
  std::chrono::milliseconds poll_period{20};             // [5, 100] ms: >= 50 Hz by default
  std::chrono::milliseconds reply_timeout{30};           // [2, 1000] ms
  int retries = 1;                                       // [0, 10] resends after a timeout
  int max_consecutive_timeouts = 25;                     // [1, 1000]: then the link is reopened
  std::chrono::milliseconds bus_watchdog{500};           // [20, 2540] ms, 20 ms units
  std::chrono::milliseconds stall_timeout{1000};         // [100, 60000] ms
  std::int32_t stall_min_advance_ticks = 8;              // [1, 4096]: below this = not moving
  std::chrono::milliseconds temperature_period{1000};    // [20, 60000] ms
  int temperature_limit_c = 70;                          // [20, 100] degC: torque off
  int temperature_hysteresis_c = 5;                      // [0, 50]: restart below limit - this
  bool reboot_on_hardware_error = true;                  // reboot and restart after an alert
  std::chrono::milliseconds hardware_error_retry{2000};  // [100, 600000] ms
  std::chrono::milliseconds reboot_wait{600};            // [0, 10000] ms after Reboot
  std::chrono::milliseconds backoff_initial{100};        // [10, 60000] ms
  std::chrono::milliseconds backoff_max{2000};           // [backoff_initial, 600000] ms
  std::size_t ring_capacity = 1024;                      // [16, 1 << 20] readings (20 s at 50 Hz)

  // Empty when valid, else "motor.<field>: why".
  std::string validate() const;
};

}  // namespace refmap::motor
