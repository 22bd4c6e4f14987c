// UrgBenri `.ubh` recordings (Hokuyo's viewer "UrgBenri Standard"): a pure, line-based parser.
// Format and layout as found in a real recording: docs/capture-format.md ("UrgBenri recordings").
//
// The file is text: `[key]` on one line, its value on the next. Header keys come first; then
// each scan is `[timestamp]` (sensor clock, ms), `[logtime]` (host wall time) and `[scan]`, whose
// value is one `distance|intensity` pair per step, `;`-separated. Damage is counted and the
// damaged scan skipped; nothing the file holds can make the parser throw or crash.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "drivers/scip/reply.hpp"

namespace refmap::ubh {

// The header keys refmap uses, typed; every key as read is kept in `keys`.
struct UbhHeader {
  std::string model;         // [model], e.g. UTM-30LX-EW
  std::string serial;        // [serialNumber]
  std::string capture_mode;  // [captureMode], e.g. ME_Capture_mode
  std::string app;           // [appName] [appVersion]
  int front_step = -1;       // [frontStep]
  int min_distance_mm = -1;  // [minDistance]: smaller distances are error codes
  int max_distance_mm = -1;  // [maxDistance]
  int motor_speed_rpm = -1;  // [motorSpeed]
  int total_steps = -1;      // [totalSteps]: steps per full turn (ARES)
  int scan_msec = -1;        // [scanMsec]
  int start_step = -1;       // [startStep]
  int end_step = -1;         // [endStep]
  int grouping = -1;         // [grouping]: steps per value (SCIP cluster)
  std::vector<std::pair<std::string, std::string>> keys;

  // Values a scan must carry: ceil((end - start + 1) / grouping); 0 if the header lacks them.
  int expected_steps() const;
};

struct UbhScan {
  std::int64_t timestamp_ms = 0;        // [timestamp]: the sensor's clock
  std::string logtime;                  // [logtime]: "YYYY-MM-DD hh:mm:ss.mmm" as written
  std::vector<scip::StepEchoes> steps;  // one echo a step (the recording holds no more)
};

// One damaged line: where it was and why it was not used.
struct UbhIssue {
  std::uint64_t line = 0;  // 1-based
  std::string message;
};

struct UbhRecording {
  UbhHeader header;
  std::vector<UbhScan> scans;
  std::uint64_t lines = 0;
  std::uint64_t corrupt_lines = 0;  // damaged lines, not used
  std::uint64_t skipped_scans = 0;  // scans not kept because a line of theirs was damaged
  std::uint64_t unknown_keys = 0;   // well-formed `[key]` lines refmap does not know (ignored)
  std::vector<UbhIssue> issues;     // the first kMaxIssues damaged lines, for messages
  static constexpr std::size_t kMaxIssues = 20;
};

// Values above this do not fit the sensor's 18-bit fields (3 SCIP characters).
inline constexpr std::uint32_t kMaxValue = (1u << 18) - 1;

// Feed lines in order ('\n' removed; a trailing '\r' is ignored), then take the recording.
class UbhParser {
 public:
  void feed_line(std::string_view line);
  // Ends the input (a scan left without its `[scan]` line is counted as damage).
  UbhRecording finish();

 private:
  enum class Pending : std::uint8_t { None, Header, Timestamp, Logtime, Scan, Unknown };
  void on_key(std::string_view key);
  void on_value(std::string_view value);
  void on_header_value(std::string_view value);
  void on_scan_value(std::string_view value);
  void corrupt(std::string message);
  void skip_scan();

  UbhRecording out_;
  Pending pending_ = Pending::None;
  std::string pending_key_;
  bool in_scans_ = false;
  std::optional<UbhScan> scan_;  // the scan being read (its [timestamp] was good)
  bool skipping_ = false;        // the scan being read is damaged: its other lines are ignored
};

// Parses a whole text.
UbhRecording parse_ubh(std::string_view text);

// "distance|intensity;..." into steps; nullopt (with the reason) if any pair is malformed.
std::optional<std::vector<scip::StepEchoes>> parse_scan_values(std::string_view value,
                                                               std::string* why = nullptr);

}  // namespace refmap::ubh
