// refmap-capture --to-mcap: a capture's scans as an MCAP file with refmapd's Foxglove channels
// and schemas (docs/foxglove.md), so a recorded session opens in Foxglove without mapping it.
// A capture holds the wire, not a map: the scan channels (/scan/echo0..2, every echo with its
// intensity, as refmapd publishes them) and the laser's frame (/tf base_link -> laser) carry
// messages; /map, /trajectory and /objects are there, empty (refmapd --replay FILE
// --record-mcap OUT fills them by mapping the capture).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace refmap::capture {

struct McapConversion {
  std::uint64_t scans = 0;         // scans converted
  std::uint64_t messages = 0;      // MCAP messages written
  std::uint64_t parse_errors = 0;  // replies the driver could not decode (left out)
  std::string damage;              // the capture's damage (truncated / corrupt), if any
  std::string error;               // empty on success; then the file is complete
};

// Writes `mcap` from `capture` (a .refcap or a plain SCIP byte file). On error the partial
// output is removed and error() says why (no decodable scan, a write failure).
// `after_scan`, if given, is called after each scan with the capture bytes read so far and the
// scans converted (the progress line of refmap-capture --to-mcap).
McapConversion refcap_to_mcap(
    const std::filesystem::path& capture, const std::filesystem::path& mcap,
    const std::function<void(std::uint64_t bytes, std::uint64_t scans)>& after_scan = {});

}  // namespace refmap::capture
