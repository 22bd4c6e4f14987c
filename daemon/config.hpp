// refmapd's configuration (issues 4 and 5): one YAML file, config/refmap.yaml, with every
// tunable of the 2D path in groups scanner / prefilter2d / slam2d / pipeline / logging. The
// defaults are those of the option structs (thesis appendix A where it gives a value); every
// key, unit and range is in docs/configuration.md. Unknown keys, wrong types and values out of
// range are errors (the thesis prototype's launch-file keys did not match the names its code
// read, so defaults won silently).
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/scip/client.hpp"
#include "pipeline/pipeline2d.hpp"

namespace refmap::daemon {

// One line: "<source>: <dotted.key> = <value>: <what is allowed>" (or "... unknown key '...'").
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Config {
  scip::ClientOptions scanner;           // scanner.*
  pipeline::Pipeline2dOptions pipeline;  // prefilter2d.*, slam2d.*, pipeline.* (not .overload)
  // pipeline.overload: nullopt ("auto") = DropOldest live, Backpressure on replay. Resolved
  // into pipeline.overload by the front end, which knows the source.
  std::optional<pipeline::OverloadPolicy> overload;
  std::string log_level = "info";  // logging.level: an spdlog level name
};

// Where refmapd looks when no --config is given.
inline constexpr std::string_view kSystemConfigPath = "/etc/refmap/refmap.yaml";

// Keys a file leaves out keep their defaults; the result is validated.
Config parse_config(std::string_view yaml, std::string_view source_name);
Config load_config(const std::filesystem::path& path);

// Sets one key from its text form (as in the file) and re-validates, e.g.
// apply_override(c, "prefilter2d.ransac_threshold_m", "0.05"). Errors name `source_name`.
void apply_override(Config& config, std::string_view dotted_key, std::string_view value,
                    std::string_view source_name = "--set");
// "KEY=VALUE", as given to --set.
void apply_assignment(Config& config, std::string_view assignment);

// refmapd's start-up configuration: `file` if given, else kSystemConfigPath if it exists, else
// the built-in defaults; then each "KEY=VALUE" of `assignments` in order.
Config startup_config(const std::optional<std::filesystem::path>& file,
                      const std::vector<std::string>& assignments);

// Every key with its current value, as a YAML document in the layout of config/refmap.yaml
// (refmapd --print-config); parse_config(dump_config(c)) reproduces c.
std::string dump_config(const Config& config);
// Every dotted key, in file order.
std::vector<std::string> config_keys();

}  // namespace refmap::daemon
