// The table of configuration keys behind daemon/config.hpp: each dotted key with the Config
// field it sets, its type and its range, in one place so that keys, fields and ranges cannot
// drift apart. Internal to refmap_daemon (the tests use it to check completeness).
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "daemon/config.hpp"

namespace refmap::daemon::detail {

struct ConfigKey {
  std::string_view key;   // dotted, e.g. "prefilter2d.ransac_threshold_m"
  std::string type;  // for messages: "a number", "an integer", "true or false", ...
  bool text = false;      // string-valued: a quoted YAML scalar is accepted
  // Parses and stores `value`; returns what is wrong ("must be in (0, 1]") without storing.
  std::function<std::optional<std::string>(Config&, std::string_view value)> set;
  std::function<std::string(const Config&)> get;  // the value as it would be written
  // A YAML sequence of numbers ([0, 0, 0.5]); set() and get() use the flow form "[a, b, c]",
  // which --set also takes.
  bool list = false;
};

std::span<const ConfigKey> config_registry();
const ConfigKey* find_key(std::string_view dotted);
// A registry key at most two edits from `dotted` (for "did you mean"), or nullptr.
const ConfigKey* nearest_key(std::string_view dotted);

// The checks that involve more than one key, and the components' own validate():
// "key = value: must be ..." for the first problem, or nullopt.
std::optional<std::string> validate_config(const Config& config);

}  // namespace refmap::daemon::detail
