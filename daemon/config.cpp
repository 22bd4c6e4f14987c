#include "daemon/config.hpp"

#include <yaml-cpp/yaml.h>

#include <boost/asio/ip/address.hpp>

#include <fstream>
#include <algorithm>
#include <set>
#include <sstream>

#include "daemon/config_registry.hpp"

namespace refmap::daemon {

namespace {

using detail::ConfigKey;

// A value as it goes into a one-line message: control characters escaped, long text cut.
std::string quote_value(std::string_view text) {
  std::string out;
  for (const char ch : text.substr(0, 60)) {
    if (ch == '\n') {
      out += "\\n";
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      out += '?';
    } else {
      out += ch;
    }
  }
  if (text.size() > 60) out += "...";
  return out;
}

[[noreturn]] void fail(std::string_view source, const std::string& what) {
  throw ConfigError(std::string(source) + ": " + what);
}

[[noreturn]] void unknown_key(std::string_view source, const std::string& dotted) {
  std::string what = "unknown key '" + quote_value(dotted) + "'";
  if (const ConfigKey* near = detail::nearest_key(dotted)) {
    what += " (did you mean '" + std::string(near->key) + "'?)";
  }
  fail(source, what);
}

// True when some key lies under `prefix` (a group such as "slam2d").
bool is_group(std::string_view prefix) {
  for (const ConfigKey& k : detail::config_registry()) {
    if (k.key.size() > prefix.size() && k.key.starts_with(prefix) && k.key[prefix.size()] == '.') {
      return true;
    }
  }
  return false;
}

std::string_view kind_of(const YAML::Node& node) {
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a list";
  return "empty";
}

void set_key(Config& config, const ConfigKey& key, std::string_view value,
             std::string_view source) {
  if (auto problem = key.set(config, value)) {
    fail(source, std::string(key.key) + " = " + quote_value(value) + ": " + *problem);
  }
}

// A sequence of plain scalars, as the flow text "[a, b, c]" that a list key's set() parses.
std::string list_text(const ConfigKey& key, const YAML::Node& node, std::string_view source) {
  std::string text = "[";
  for (std::size_t i = 0; i < node.size(); ++i) {
    const YAML::Node item = node[i];
    if (!item.IsScalar() || (item.Tag() == "!" && !key.text)) {
      fail(source, std::string(key.key) + ": must be " + key.type + " (item " + std::to_string(i + 1) +
                       (key.text ? " is not a plain value)" : " is not a plain number)"));
    }
    text += (i == 0 ? "" : ", ") + item.Scalar();
  }
  return text + "]";
}

void set_from_node(Config& config, const ConfigKey& key, const YAML::Node& node,
                   std::string_view source) {
  if (key.list && node.IsSequence()) {
    set_key(config, key, list_text(key, node, source), source);
    return;
  }
  if (!node.IsScalar()) {
    fail(source, std::string(key.key) + ": must be " + std::string(key.type) + ", not " +
                     std::string(kind_of(node)));
  }
  const std::string& text = node.Scalar();
  // A quoted scalar is a string in YAML: "0.04" is not a number.
  if (!key.text && node.Tag() == "!") {
    fail(source, std::string(key.key) + " = \"" + quote_value(text) + "\": must be " +
                     std::string(key.type) + ", not a quoted string");
  }
  set_key(config, key, text, source);
}

void walk(Config& config, const YAML::Node& map, const std::string& prefix, std::string_view source,
          std::set<std::string>& seen) {
  for (const auto& entry : map) {
    if (!entry.first.IsScalar()) fail(source, "a key under '" + prefix + "' is not a name");
    const std::string dotted =
        prefix.empty() ? entry.first.Scalar() : prefix + "." + entry.first.Scalar();
    if (!seen.insert(dotted).second) fail(source, "duplicate key '" + quote_value(dotted) + "'");
    if (const ConfigKey* key = detail::find_key(dotted)) {
      set_from_node(config, *key, entry.second, source);
    } else if (is_group(dotted)) {
      if (entry.second.IsNull()) continue;  // an empty group keeps its defaults
      if (!entry.second.IsMap()) {
        fail(source, dotted + ": must be a map of keys, not " +
                         (entry.second.IsScalar() ? "'" + quote_value(entry.second.Scalar()) + "'"
                                                  : std::string(kind_of(entry.second))));
      }
      walk(config, entry.second, dotted, source, seen);
    } else {
      unknown_key(source, dotted);
    }
  }
}

void validate(const Config& config, std::string_view source) {
  if (auto problem = detail::validate_config(config)) fail(source, *problem);
}

}  // namespace

Config parse_config(std::string_view yaml, std::string_view source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    fail(source_name, "line " + std::to_string(e.mark.line + 1) + ", column " +
                          std::to_string(e.mark.column + 1) + ": " + quote_value(e.msg));
  }
  Config config;
  if (root.IsNull()) return config;  // an empty file: every default
  if (!root.IsMap()) fail(source_name, "must be a map of groups (scanner, prefilter2d, ...)");
  std::set<std::string> seen;
  try {
    walk(config, root, "", source_name, seen);
  } catch (const YAML::Exception& e) {
    fail(source_name, quote_value(e.msg));
  }
  validate(config, source_name);
  return config;
}

Config load_config(const std::filesystem::path& path) {
  // A directory opens as a stream that reads nothing: it would run on the defaults.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ConfigError(path.string() + ": is a directory, not a configuration file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path.string() + ": cannot open the configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(path.string() + ": cannot read the configuration file");
  return parse_config(text.str(), path.string());
}

void apply_override(Config& config, std::string_view dotted_key, std::string_view value,
                    std::string_view source_name) {
  const ConfigKey* key = detail::find_key(dotted_key);
  if (!key) unknown_key(source_name, std::string(dotted_key));
  Config changed = config;  // unchanged on error
  set_key(changed, *key, value, source_name);
  validate(changed, source_name);
  config = std::move(changed);
}

void apply_assignment(Config& config, std::string_view assignment) {
  const auto equals = assignment.find('=');
  if (equals == std::string_view::npos || equals == 0) {
    throw ConfigError("--set: '" + quote_value(assignment) + "' is not KEY=VALUE");
  }
  apply_override(config, assignment.substr(0, equals), assignment.substr(equals + 1));
}

Config startup_config(const std::optional<std::filesystem::path>& file,
                      const std::vector<std::string>& assignments) {
  Config config;
  if (file) {
    config = load_config(*file);
  } else if (std::error_code ec; std::filesystem::exists(kSystemConfigPath, ec)) {
    config = load_config(kSystemConfigPath);
  }
  for (const std::string& assignment : assignments) apply_assignment(config, assignment);
  return config;
}

std::optional<std::string> exposure_problem(const Config& config) {
  const HttpConfig& h = config.http;
  if (!h.enabled || !h.token.empty() || h.allow_unauthenticated) return std::nullopt;
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(h.address, ec);
  if (!ec && address.is_loopback()) return std::nullopt;
  return "http.token is empty but http.address = " + h.address +
         " is reachable from the network: set http.token (or http.allow_unauthenticated: true)";
}

std::string dump_config(const Config& config) {
  std::string out, group;
  for (const ConfigKey& key : detail::config_registry()) {
    const auto dot = key.key.find('.');
    if (dot == std::string_view::npos) {  // a top-level key
      group.clear();
      out += std::string(key.key) + ": " + key.get(config) + "\n";
      continue;
    }
    const std::string_view this_group = key.key.substr(0, dot);
    if (this_group != group) {
      group = this_group;
      out += group + ":\n";
    }
    out += "  " + std::string(key.key.substr(dot + 1)) + ": " + key.get(config) + "\n";
  }
  return out;
}

std::string config_value(const Config& config, std::string_view dotted_key) {
  const ConfigKey* key = detail::find_key(dotted_key);
  if (!key) throw ConfigError("unknown key '" + std::string(dotted_key) + "'");
  return key->get(config);
}

bool reloadable_key(std::string_view dotted_key) {
  // What the running daemon can apply without restarting a stage (daemon/service.cpp).
  static constexpr std::string_view kReloadable[] = {"logging.level", "checkpoint.interval_s",
                                                     "watchdog.stall_limit_s"};
  return std::find(std::begin(kReloadable), std::end(kReloadable), dotted_key) !=
         std::end(kReloadable);
}

std::vector<std::string> changed_keys(const Config& before, const Config& after) {
  std::vector<std::string> keys;
  for (const ConfigKey& key : detail::config_registry()) {
    if (key.get(before) != key.get(after)) keys.emplace_back(key.key);
  }
  return keys;
}

const char* to_string(pipeline::RigAngleSource source) {
  return source == pipeline::RigAngleSource::Motor ? "motor" : "constant_rate";
}

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::Scanner:
      return "scanner";
    case Mode::Replay:
      return "replay";
    case Mode::Sim:
      return "sim";
  }
  return "?";
}

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const ConfigKey& key : detail::config_registry()) keys.emplace_back(key.key);
  return keys;
}

}  // namespace refmap::daemon
