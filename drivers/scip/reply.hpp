// Typed SCIP 2.0 replies, as produced by ReplyParser and consumed by the encoder.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "drivers/scip/command.hpp"

namespace refmap::scip {

inline constexpr int kMaxEchoes = 3;          // the UTM-30LX-EW reports up to 3 echoes a step
inline constexpr std::uint32_t kDefaultDmin = 23;  // mm; smaller values are error codes

// One echo of one step: range in millimetres and, where the command sends it, intensity.
struct Echo {
  std::uint32_t range_mm = 0;
  std::uint32_t intensity = 0;
  // Values below DMIN are error codes (1 no object, 2 too near, 3 measurement error, ...).
  bool is_error(std::uint32_t dmin = kDefaultDmin) const { return range_mm < dmin; }
  bool operator==(const Echo&) const = default;
};

// All echoes of one step (or cluster of steps), nearest first as the sensor sends them.
struct StepEchoes {
  std::uint8_t count = 0;
  std::array<Echo, kMaxEchoes> echo{};
  bool operator==(const StepEchoes& o) const {
    for (int i = 0; i < count; ++i)
      if (echo[static_cast<std::size_t>(i)] != o.echo[static_cast<std::size_t>(i)]) return false;
    return count == o.count;
  }
};

// One scan reply. `steps[i]` covers sensor steps first_step() + i*cluster ... .
struct Scan {
  MeasurementRequest echo;        // the request echo; num_scans = remaining scans
  std::uint32_t timestamp_ms = 0; // raw 24-bit sensor clock
  std::vector<StepEchoes> steps;

  int first_step() const { return echo.start_step; }
  int cluster() const { return echo.effective_cluster(); }
  bool has_intensity() const { return traits(echo.kind).has_intensity; }
};

// VV: version information.
struct VersionInfo {
  std::string vendor, product, firmware, protocol, serial;
};

// PP: sensor parameters.
struct SensorParams {
  std::string model;
  int dmin_mm = 0, dmax_mm = 0, angular_resolution = 0, first_step = 0, last_step = 0,
      front_step = 0, scan_rpm = 0;
};

// II: sensor state.
struct StateInfo {
  std::string model, laser, scan_speed, measurement_mode, bit_rate, status;
  std::uint32_t time_ms = 0;  // TIME: 6 hex digits on UTM models, 4 SCIP characters on older ones
};

// TM1: the sensor's clock.
struct TimeInfo {
  std::uint32_t timestamp_ms = 0;
};

// The key:value lines of VV/PP/II in the order received, for anything not typed above.
using KeyValues = std::vector<std::pair<std::string, std::string>>;

// The body of a reply. Scans are passed by pointer into the parser's reused buffer (valid
// during the callback only) so that streaming allocates nothing per scan.
using ReplyBody =
    std::variant<std::monostate, VersionInfo, SensorParams, StateInfo, TimeInfo, const Scan*>;

struct Reply {
  std::string_view echo;    // the request echo line (valid during the callback)
  std::string_view status;  // two characters
  ReplyBody body;
  KeyValues fields;         // VV/PP/II only
  std::uint64_t offset = 0; // stream offset of the reply's first byte

  bool ok() const { return status == "00" || status == "99"; }
  const Scan* scan() const {
    auto p = std::get_if<const Scan*>(&body);
    return p ? *p : nullptr;
  }
};

}  // namespace refmap::scip
