// The range check every options struct's validate() uses: one message format for all of them,
// "<group>.<field> = <value>: must be in [lo, hi]" ("(lo, hi]" when the low end is open), which
// names the configuration key. NaN fails every check.
#pragma once

#include <optional>
#include <sstream>
#include <string>
#include <string_view>

namespace refmap::pipeline {

template <typename T>
std::optional<std::string> check_range(std::string_view group, const char* field, T value, T lo, T hi,
                                       bool open_low = false) {
  const bool ok = (open_low ? value > lo : value >= lo) && value <= hi;
  if (ok) return std::nullopt;
  std::ostringstream message;
  message << group << '.' << field << " = " << value << ": must be in " << (open_low ? '(' : '[') << lo
          << ", " << hi << ']';
  return message.str();
}

}  // namespace refmap::pipeline
