// SCIP 2.0 status codes (protocol spec 3.3.1 and the per-command tables) as messages.
#pragma once

#include <string>
#include <string_view>

namespace refmap::scip {

// "00" accepted; "99" a normal scan reply of a continuous command.
inline bool is_success_status(std::string_view status) {
  return status == "00" || status == "99";
}

// What a status means for the command whose code starts `command` ("NE", "BM", "TM1", ...).
std::string status_meaning(std::string_view command, std::string_view status);

// One line for the log, e.g. "NE rejected (status 05): end step smaller than start step".
std::string describe_status(std::string_view command, std::string_view status);

}  // namespace refmap::scip
