// A UrgBenri recording as the SCIP 2.0 session that would have produced it: handshake replies
// built from the header, an ME request, one scan reply per scan. Pure (no files): the
// refmap-capture tool writes the records to a capture (docs/capture-format.md), which then
// replays through the same ReplyParser as a live sensor.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/scip/capture.hpp"
#include "drivers/ubh/ubh_parser.hpp"

namespace refmap::ubh {

struct ScipRecord {
  scip::RecordType type;
  std::int64_t host_time_ns;
  std::string payload;
};

struct ScipSession {
  scip::CaptureHeader header;        // created times from the first scan's [logtime]
  scip::MeasurementRequest request;  // the scan replies' echo
  std::vector<ScipRecord> records;   // in file order
};

// Host times are the sensor's [timestamp] (ms) in nanoseconds: the recording has no other
// monotonic clock. Fails (std::invalid_argument, naming the key) if the header lacks the
// step range, or if it has no scan.
ScipSession to_scip_session(const UbhRecording& recording);

// "YYYY-MM-DD hh:mm:ss[.mmm]" read as UTC (the file names no time zone): ns since the Unix
// epoch, or nullopt if malformed.
std::optional<std::int64_t> parse_logtime_ns(std::string_view text);

}  // namespace refmap::ubh
