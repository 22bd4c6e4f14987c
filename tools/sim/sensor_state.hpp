// The simulated UTM-30LX-EW as a pure SCIP 2.0 state machine (UTM-30LX-EW protocol spec,
// chapter 3): a request line in, the reply bytes out; one scan period at a time for continuous
// commands. No sockets, no host clock: the sensor clock is virtual and advances 25 ms per scan
// period (docs/simulator.md, "Timing and determinism").
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/scip/command.hpp"
#include "drivers/scip/reply.hpp"

namespace refmap::sim {

inline constexpr int kAmin = 0;     // PP AMIN
inline constexpr int kAmax = 1080;  // PP AMAX
inline constexpr int kStepCount = kAmax - kAmin + 1;
inline constexpr std::uint32_t kScanPeriodMs = 25;  // 2400 rpm
inline constexpr std::size_t kMaxRequestLine = 64;  // longer request lines answer 0D

// Renders the echoes of every step kAmin..kAmax of one scan. Steps report error codes (values
// below DMIN 23, e.g. 1 = no object) rather than nothing.
class ScanRenderer {
 public:
  virtual ~ScanRenderer() = default;
  // scene_time_s: scene time of step 0 of the scan; steps.size() == kStepCount.
  virtual void render(double scene_time_s, std::span<scip::StepEchoes> steps) = 0;
  // Called right after render() with the sensor timestamp the scan goes out with.
  virtual void stamped(std::uint32_t /*sensor_stamp_ms*/) {}
  // Scene time at which the trajectory ends (s); 0 for a static scene.
  virtual double duration_s() const { return 0.0; }
};

// What happens when a session's scene time passes the end of the trajectory.
enum class TrajectoryEnd : std::uint8_t {
  hold,  // the robot stands still at its last pose (default)
  loop,  // scene time wraps to 0
  once,  // no more scans; trajectory_ended() turns true (the server closes and exits)
};

// The identification strings of VV, PP and II (spec 3.21-3.23, Tables 18, 20, 22).
struct SensorIdentity {
  std::string vendor = "Hokuyo Automatic Co.,Ltd.";
  std::string product = "SOKUIKI Sensor TOP-URG UTM-30LX-EW";
  std::string firmware = "1.1.0 (2011-09-30)";
  std::string protocol = "SCIP 2.0";
  std::string serial = "H1100000";
  std::string model = "UTM-30LX-EW";
};

struct SensorConfig {
  SensorIdentity identity;
  TrajectoryEnd trajectory_end = TrajectoryEnd::hold;
  std::uint32_t clock_start_ms = 0;  // sensor clock at construction
};

// Operation states of spec 3.2 (Figure 11) that the simulator models.
enum class SensorMode : std::uint8_t { standby, single_scan, multi_scan, time_adjust, sleep };

class SensorState {
 public:
  SensorState(ScanRenderer& renderer, SensorConfig config = {});

  // A new client: standby, laser off, nothing streaming, scene time restarts at the session's
  // first measurement. The sensor clock keeps running.
  void begin_session();

  // One request line without its terminator; appends the reply (nothing for an empty line).
  void handle_request(std::string_view line, std::string& out);

  // One scan period of the motor: advances the clock by 25 ms and, if a continuous command is
  // due a scan in this period, appends its scan reply. Returns true if a scan was appended.
  bool scan_period(std::string& out);

  bool streaming() const { return mode_ == SensorMode::multi_scan; }
  bool trajectory_ended() const { return ended_; }
  // Two RB requests in a row were answered: the sensor reboots (the server drops the link).
  bool reboot_requested() const { return reboot_; }
  SensorMode mode() const { return mode_; }

  // Sensor clock, 24 bits, ms (spec 2.9). RS/RT set it to zero.
  std::uint32_t clock_ms() const;
  // Virtual time since construction (ms), never reset: drives scene time.
  std::uint64_t virtual_ms() const { return virtual_ms_; }
  // Host-clock mode only: moves the virtual time forward to `virtual_ms` (never back).
  void advance_to(std::uint64_t virtual_ms);

  // Fault injection: TM0 answers kTm0BootStatus while set (a sensor still booting).
  void set_tm0_blocked(bool blocked) { tm0_blocked_ = blocked; }
  static constexpr std::string_view kTm0BootStatus = "10";

 private:
  struct Stream {
    scip::MeasurementRequest request;
    std::string echo;   // the request line; digits 13-14 carry the remaining scans
    int remaining = 0;  // scans still to send; -1 = unlimited
    int skip = 0;       // scan periods to wait before the next measured scan
  };

  void handle_measurement(std::string_view line, std::string_view params, std::string& out);
  void handle_tm(std::string_view line, std::string_view params, std::string& out);
  void append_info(std::string_view command, std::string& out) const;
  // Renders the scan that starts now into groups_ for `request`; false if the trajectory ended.
  bool measure(const scip::MeasurementRequest& request, std::uint32_t& stamp);
  void reset_clock();

  ScanRenderer& renderer_;
  SensorConfig config_;
  SensorMode mode_ = SensorMode::standby;
  std::uint64_t virtual_ms_ = 0;
  std::uint64_t clock_zero_ms_ = 0;  // virtual time at which the sensor clock read 0
  bool session_started_ = false;     // a measurement of this session has fixed scene time 0
  std::uint64_t session_start_ms_ = 0;
  bool ended_ = false;
  bool reboot_ = false;
  bool rb_pending_ = false;  // the previous request was an RB answered with 01
  bool tm0_blocked_ = false;
  Stream stream_;
  std::vector<scip::StepEchoes> full_;    // kStepCount rendered steps
  std::vector<scip::StepEchoes> groups_;  // sliced and clustered steps of one reply
  std::string scratch_;
};

// Clusters steps [start, end] of a full scan (index = step - kAmin) into groups of `cluster`:
// each group reports the step with the smallest first-echo distance, error codes (values < DMIN)
// not considered unless all are errors, then the smallest error code (spec 3.5); a multi-echo
// group keeps all echoes of that step (spec 2.10.1, "Multiecho").
void cluster_steps(std::span<const scip::StepEchoes> full, int start, int end, int cluster,
                   std::vector<scip::StepEchoes>& out);

}  // namespace refmap::sim
