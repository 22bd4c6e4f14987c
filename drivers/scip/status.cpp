#include "drivers/scip/status.hpp"

#include "drivers/scip/command.hpp"

namespace refmap::scip {
namespace {

// Codes shared by all commands (spec 3.3.1).
std::string_view general_meaning(std::string_view s) {
  if (s == "00") return "accepted";
  if (s == "0L") return "sensor in abnormal condition";
  if (s == "0M") return "sensor unstable";
  if (s == "0E") return "command not defined";
  if (s == "0F") return "command not supported by this sensor";
  if (s == "0G") return "user string too long";
  if (s == "0H") return "user string has invalid characters";
  if (s == "0C") return "request too short";
  if (s == "0D") return "request too long";
  if (s == "10") return "denied in the current sensor state";
  return {};
}

std::string_view measurement_meaning(std::string_view s, bool continuous) {
  if (s == "99") return "normal scan reply";
  if (s == "01") return "start step invalid";
  if (s == "02") return "end step invalid";
  if (s == "03") return "cluster count invalid";
  if (s == "04") return "end step out of range";
  if (s == "05") return "end step smaller than start step";
  if (continuous && s == "06") return "scan interval invalid";
  if (continuous && s == "07") return "number of scans invalid";
  if (continuous && s == "98") return "measurement resumed after a laser check";
  if (!continuous && s == "10") return "laser is off (send BM first)";
  if (s.size() == 2 && s >= "21" && s <= "49") return "hardware error: sensor stopped to check";
  return {};
}

std::string_view command_meaning(std::string_view cmd, std::string_view s) {
  if (cmd.substr(0, 2) == "BM") {
    if (s == "01") return "laser not lit: sensor unstable or abnormal";
    if (s == "02") return "laser already on";
  }
  if (cmd.substr(0, 2) == "TM") {
    if (s == "01") return "invalid control code";
    if (s == "02") return "already in time-adjust mode";
    if (s == "03") return "already out of time-adjust mode";
    if (s == "04") return "not in time-adjust mode";
  }
  if (cmd.substr(0, 2) == "RB") {
    if (s == "01") return "first reboot request received";
  }
  if (cmd.substr(0, 2) == "CR" && s == "04") return "speed ratio not supported";
  return {};
}

}  // namespace

std::string status_meaning(std::string_view command, std::string_view status) {
  std::string_view meaning;
  if (const auto kind = measurement_from_code(command.substr(0, 2))) {
    meaning = measurement_meaning(status, traits(*kind).continuous);
  } else {
    meaning = command_meaning(command, status);
  }
  if (meaning.empty()) meaning = general_meaning(status);
  if (meaning.empty()) return "unknown status";
  return std::string(meaning);
}

std::string describe_status(std::string_view command, std::string_view status) {
  std::string name(command.substr(0, command.substr(0, 2) == "TM" ? 3 : 2));
  std::string verdict = is_success_status(status) ? " ok" : " rejected";
  return name + verdict + " (status " + std::string(status) + "): " +
         status_meaning(command, status);
}

}  // namespace refmap::scip
