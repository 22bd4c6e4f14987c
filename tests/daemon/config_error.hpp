// The message of the ConfigError that parsing a configuration text throws, for the
// configuration tests.
#pragma once

#include <string>

#include "daemon/config.hpp"

namespace refmap::testing {

// The message of the ConfigError that parsing `yaml` throws ("" if none).
inline std::string parse_error(const std::string& yaml) {
  try {
    daemon::parse_config(yaml, "test.yaml");
  } catch (const daemon::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace refmap::testing
