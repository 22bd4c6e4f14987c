// SCIP 2.0 request messages (UTM-30LX-EW protocol spec, chapter 3): encoding and parsing.
// Parsing is used on reply echoes by the reply parser and on requests by the simulator.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace refmap::scip {

// The measurement commands of Table 1.
enum class Measurement : std::uint8_t { GD, GE, GS, HD, HE, MD, ME, MS, ND, NE };

// What a measurement command's data look like on the wire.
struct MeasurementTraits {
  bool continuous;      // M*/N*: start reply, then one scan reply per scan (status 99)
  int distance_width;   // characters per distance: 2 (GS/MS) or 3
  bool has_intensity;   // a 3-character intensity follows each distance (GE/ME/HE/NE)
  bool multi_echo;      // further echoes of a step follow after '&' (HD/HE/ND/NE)
};

MeasurementTraits traits(Measurement kind);
std::string_view code(Measurement kind);
std::optional<Measurement> measurement_from_code(std::string_view two_letters);

// Commands without parameters (plus TM's control code).
enum class Simple : std::uint8_t { VV, PP, II, BM, QT, RS, RT, TM0, TM1, TM2 };
std::string_view code(Simple command);

// A measurement request, or the echo of one. For continuous commands in scan replies the
// sensor replaces `num_scans` by the number of scans still to come.
struct MeasurementRequest {
  Measurement kind = Measurement::NE;
  int start_step = 0;     // 4 digits
  int end_step = 1080;    // 4 digits
  int cluster = 1;        // 2 digits; 0 means 1
  int scan_interval = 0;  // 1 digit, continuous only: scans skipped between measured scans
  int num_scans = 0;      // 2 digits, continuous only: 0 = unlimited
  std::string user_string;  // without the ';', at most 16 characters

  int effective_cluster() const { return cluster == 0 ? 1 : cluster; }
  // Steps in a scan reply: ceil((end - start + 1) / cluster).
  int step_count() const;
  bool operator==(const MeasurementRequest&) const = default;
};

inline constexpr std::size_t kMaxUserStringLength = 16;

// Request line including the LF terminator. Throws std::invalid_argument if a field does
// not fit its digits or the user string is too long or has characters the spec forbids.
std::string encode_request(const MeasurementRequest& request);
std::string encode_request(Simple command, std::string_view user_string = {});

// Parses "NE0000108001000" (optionally ";user"), without a terminator. nullopt if it is not
// a well-formed measurement request (wrong code, length or non-digit parameters).
std::optional<MeasurementRequest> parse_measurement_request(std::string_view text);

// Characters a user string may contain (spec 2.3: letters, digits, ' ', '.', '_', '+', '-', '@').
bool is_valid_user_string(std::string_view s);

}  // namespace refmap::scip
