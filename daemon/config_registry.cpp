#include "daemon/config_registry.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include <boost/asio/ip/address.hpp>

#include "daemon/http/http_options.hpp"
#include "drivers/scip/command.hpp"

namespace refmap::daemon::detail {

namespace {

using Problem = std::optional<std::string>;

// A closed interval, or half-open at the low end: (lo, hi].
struct Bounds {
  double lo, hi;
  bool open_low = false;
  bool contains(double v) const { return (open_low ? v > lo : v >= lo) && v <= hi; }
  std::string describe() const {
    return std::string(1, open_low ? '(' : '[') + number(lo) + ", " + number(hi) + "]";
  }
  // Shortest text that reads back as the same double: 1048576, not 1.04858e+06.
  static std::string number(double v) {
    char buffer[64];
    const bool whole = v == std::floor(v) && std::abs(v) < 1e15;
    const auto [end, ec] = whole ? std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::fixed, 0)
                                 : std::to_chars(buffer, buffer + sizeof buffer, v);
    return ec == std::errc{} ? std::string(buffer, end) : std::string("?");
  }
};
constexpr Bounds positive(double hi) { return {0.0, hi, true}; }

std::string_view strip_plus(std::string_view text) {
  if (text.size() > 1 && text.front() == '+') text.remove_prefix(1);
  return text;
}

std::optional<double> parse_real(std::string_view text) {
  text = strip_plus(text);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

// Decimal, or hexadecimal with 0x (YAML 1.2 core schema).
template <typename T>
std::optional<T> parse_integer(std::string_view text) {
  text = strip_plus(text);
  int base = 10;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    text.remove_prefix(2);
    base = 16;
  }
  T v{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v, base);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return v;
}

template <typename T>
std::string shortest(T value) {  // round-trips through parse_real / parse_integer
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc{} ? std::string(buffer, end) : std::string("?");
}

// A field of Config, for reading and writing: REFMAP_FIELD(pipeline.slam.max_range).
#define REFMAP_FIELD(path) \
  [](auto& c) -> auto& { return c.path; }

template <typename Field>
using FieldType = std::remove_cvref_t<decltype(std::declval<Field>()(std::declval<Config&>()))>;

// Floating-point field; no bounds: the component's validate() checks it.
template <typename Field>
ConfigKey real(std::string_view key, Field field, std::optional<Bounds> bounds = std::nullopt) {
  using T = FieldType<Field>;
  return {key, "a number", false,
          [field, bounds](Config& c, std::string_view text) -> Problem {
            const auto v = parse_real(text);
            if (!v) return "must be a number";
            if (bounds && !bounds->contains(*v)) return "must be in " + bounds->describe();
            if (std::abs(*v) > static_cast<double>(std::numeric_limits<T>::max())) {
              return "is out of range";
            }
            field(c) = static_cast<T>(*v);
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(field(c)); }};
}

template <typename Field>
ConfigKey integer(std::string_view key, Field field, std::optional<Bounds> bounds = std::nullopt) {
  using T = FieldType<Field>;
  return {key, "an integer", false,
          [field, bounds](Config& c, std::string_view text) -> Problem {
            // Parsed wide first, so that 65536 for a 16-bit field is "out of range", not
            // "not an integer".
            const auto wide = parse_integer<long long>(text);
            if (!wide) return "must be an integer";
            const auto v = static_cast<double>(*wide);
            if (bounds && !bounds->contains(v)) return "must be an integer in " + bounds->describe();
            if (v < static_cast<double>(std::numeric_limits<T>::min()) ||
                v > static_cast<double>(std::numeric_limits<T>::max())) {
              return std::is_unsigned_v<T> ? "must be a non-negative integer in range"
                                           : "is out of range";
            }
            field(c) = static_cast<T>(*wide);
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(field(c)); }};
}

template <typename Field>
ConfigKey milliseconds(std::string_view key, Field field, Bounds bounds, std::int64_t step = 1) {
  return {key, "an integer (milliseconds)", false,
          [field, bounds, step](Config& c, std::string_view text) -> Problem {
            const auto v = parse_integer<std::int64_t>(text);
            if (!v) return "must be an integer (milliseconds)";
            if (!bounds.contains(static_cast<double>(*v))) {
              return "must be an integer in " + bounds.describe();
            }
            if (*v % step != 0) return "must be a multiple of " + std::to_string(step);
            field(c) = std::chrono::milliseconds(*v);
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(field(c).count()); }};
}

// An integer number of MiB stored as bytes (std::size_t).
template <typename Field>
ConfigKey mebibytes(std::string_view key, Field field, Bounds bounds) {
  return {key, "an integer (MiB)", false,
          [field, bounds](Config& c, std::string_view text) -> Problem {
            const auto v = parse_integer<std::int64_t>(text);
            if (!v || !bounds.contains(static_cast<double>(*v))) {
              return "must be an integer (MiB) in " + bounds.describe();
            }
            field(c) = static_cast<std::size_t>(*v) << 20;
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(field(c) >> 20); }};
}

// A duration kept in milliseconds, given in seconds.
template <typename Field>
ConfigKey seconds_as_ms(std::string_view key, Field field, Bounds bounds) {
  return {key, "a number (seconds)", false,
          [field, bounds](Config& c, std::string_view text) -> Problem {
            const auto v = parse_real(text);
            if (!v) return "must be a number (seconds)";
            if (!bounds.contains(*v)) return "must be in " + bounds.describe();
            field(c) = std::chrono::milliseconds(std::llround(*v * 1000.0));
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(static_cast<double>(field(c).count()) / 1000.0); }};
}

template <typename Field>
ConfigKey boolean(std::string_view key, Field field) {
  return {key, "true or false", false,
          [field](Config& c, std::string_view text) -> Problem {
            if (text != "true" && text != "false") return "must be true or false";
            field(c) = text == "true";
            return std::nullopt;
          },
          [field](const Config& c) { return std::string(field(c) ? "true" : "false"); }};
}

// One of a fixed set of names.
template <typename Field, typename T = FieldType<Field>>
ConfigKey choice(std::string_view key, Field field,
                 std::vector<std::pair<std::string_view, T>> names) {
  std::string allowed = "one of";
  for (std::size_t i = 0; i < names.size(); ++i) {
    allowed += (i == 0 ? " " : ", ");
    allowed += names[i].first;
  }
  return {key, allowed, true,
          [field, names, allowed](Config& c, std::string_view text) -> Problem {
            for (const auto& [name, value] : names) {
              if (name == text) {
                field(c) = value;
                return std::nullopt;
              }
            }
            return "must be " + allowed;
          },
          [field, names](const Config& c) {
            for (const auto& [name, value] : names) {
              if (value == field(c)) return std::string(name);
            }
            return std::string("?");
          }};
}

ConfigKey host(std::string_view key) {
  return {key, "a host name or address", true,
          [](Config& c, std::string_view text) -> Problem {
            const bool blank = std::any_of(text.begin(), text.end(), [](unsigned char ch) {
              return std::isspace(ch) || std::iscntrl(ch);
            });
            if (text.empty() || text.size() > 253 || blank) {
              return "must be a host name or address";
            }
            c.scanner.host = std::string(text);
            return std::nullopt;
          },
          [](const Config& c) { return c.scanner.host; }};
}

// Free text; `check` returns what is wrong with a value, or nullopt.
template <typename Field>
ConfigKey text(std::string_view key, Field field, std::string_view type,
               std::function<Problem(std::string_view)> check = nullptr) {
  return {key, std::string(type), true,
          [field, check](Config& c, std::string_view value) -> Problem {
            if (std::any_of(value.begin(), value.end(),
                            [](unsigned char ch) { return std::iscntrl(ch); })) {
              return "must not contain control characters";
            }
            if (check) {
              if (auto problem = check(value)) return problem;
            }
            field(c) = std::string(value);
            return std::nullopt;
          },
          [field](const Config& c) {
            const std::string& v = field(c);
            return v.empty() ? std::string("\"\"") : v;
          }};
}

Problem no_blanks(std::string_view value) {
  if (std::any_of(value.begin(), value.end(), [](unsigned char ch) { return std::isspace(ch); })) {
    return "must not contain spaces";
  }
  return std::nullopt;
}

ConfigKey measurement_request(std::string_view key) {
  return {key, "a SCIP measurement request", true,
          [](Config& c, std::string_view text) -> Problem {
            const auto request = scip::parse_measurement_request(text);
            if (!request) return "must be a SCIP measurement request such as NE0000108001000";
            c.scanner.measurement = *request;
            return std::nullopt;
          },
          [](const Config& c) {
            std::string line = scip::encode_request(c.scanner.measurement);
            if (!line.empty() && line.back() == '\n') line.pop_back();
            return line;
          }};
}


// "[a, b, c]" or "a, b, c" -> the items (trimmed); nullopt for an empty item.
std::optional<std::vector<std::string_view>> split_list(std::string_view text) {
  const auto trim = [](std::string_view t) {
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.remove_prefix(1);
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.remove_suffix(1);
    return t;
  };
  text = trim(text);
  if (text.size() >= 2 && text.front() == '[' && text.back() == ']') text = trim(text.substr(1, text.size() - 2));
  std::vector<std::string_view> items;
  if (text.empty()) return items;
  for (;;) {
    const std::size_t comma = text.find(',');
    const std::string_view item = trim(text.substr(0, comma));
    if (item.empty()) return std::nullopt;
    items.push_back(item);
    if (comma == std::string_view::npos) return items;
    text.remove_prefix(comma + 1);
  }
}

// A list of text items ([] when empty); each item passes `check`.
template <typename Field>
ConfigKey text_list(std::string_view key, Field field, std::string_view type,
                    std::function<Problem(std::string_view)> check) {
  ConfigKey k{key, std::string(type), true,
              [field, check](Config& c, std::string_view text) -> Problem {
                const auto items = split_list(text);
                if (!items) return "must be a list [a, b, ...] with no empty item";
                std::vector<std::string> values;
                for (std::string_view item : *items) {
                  if (item.size() >= 2 && (item.front() == '"' || item.front() == '\'') && item.back() == item.front()) {
                    item = item.substr(1, item.size() - 2);
                  }
                  if (auto problem = check(item)) return "item '" + std::string(item) + "' " + *problem;
                  values.emplace_back(item);
                }
                field(c) = std::move(values);
                return std::nullopt;
              },
              [field](const Config& c) {
                std::string out = "[";
                for (const std::string& v : field(c)) out += (out.size() == 1 ? "" : ", ") + v;
                return out + "]";
              }};
  k.list = true;
  return k;
}

template <typename T>
std::string list_of(std::initializer_list<T> values) {
  std::string out = "[";
  for (const T& v : values) out += (out.size() == 1 ? "" : ", ") + shortest(v);
  return out + "]";
}

// Three numbers [x, y, z] (m) whose vector is at most `max_norm` long.
template <typename Field>
ConfigKey vector3(std::string_view key, Field field, double max_norm) {
  const std::string type = "a list of three numbers [x, y, z]";
  ConfigKey k{key, type, false,
              [field, max_norm](Config& c, std::string_view text) -> Problem {
                const auto items = split_list(text);
                if (!items || items->size() != 3) return "must be a list of three numbers [x, y, z]";
                Eigen::Vector3d v;
                for (int i = 0; i < 3; ++i) {
                  const auto x = parse_real((*items)[static_cast<std::size_t>(i)]);
                  if (!x) return "must be a list of three numbers [x, y, z]";
                  v[i] = *x;
                }
                if (v.norm() > max_norm) return "must be at most " + Bounds::number(max_norm) + " m long";
                field(c) = v;
                return std::nullopt;
              },
              [field](const Config& c) {
                const Eigen::Vector3d& v = field(c);
                return list_of({v.x(), v.y(), v.z()});
              }};
  k.list = true;
  return k;
}

// A 2D pose [x, y, yaw] (m, m, rad).
template <typename Field>
ConfigKey pose2(std::string_view key, Field field) {
  ConfigKey k{key, "a list [x, y, yaw]", false,
              [field](Config& c, std::string_view text) -> Problem {
                const auto items = split_list(text);
                if (!items || items->size() != 3) return "must be a list [x, y, yaw] (m, m, rad)";
                double v[3];
                for (std::size_t i = 0; i < 3; ++i) {
                  const auto x = parse_real((*items)[i]);
                  if (!x) return "must be a list [x, y, yaw] (m, m, rad)";
                  v[i] = *x;
                }
                if (std::abs(v[0]) > 1e6 || std::abs(v[1]) > 1e6) return "x and y must be within 1e6 m";
                if (std::abs(v[2]) > 7.0) return "yaw must be in [-7, 7] rad";
                field(c) = slam::Pose2{v[0], v[1], v[2]};
                return std::nullopt;
              },
              [field](const Config& c) {
                const slam::Pose2& p = field(c);
                return list_of({p.x, p.y, p.yaw});
              }};
  k.list = true;
  return k;
}

// A list of at most `max_items` integers, each in [lo, hi] (may be empty: "[]").
template <typename Field>
ConfigKey integer_list(std::string_view key, Field field, Bounds bounds, std::size_t max_items) {
  using T = typename FieldType<Field>::value_type;
  const std::string type = "a list of integers in " + bounds.describe();
  ConfigKey k{key, type, false,
              [field, bounds, max_items, type](Config& c, std::string_view text) -> Problem {
                const auto items = split_list(text);
                if (!items) return "must be " + type;
                if (items->size() > max_items) return "must have at most " + std::to_string(max_items) + " items";
                FieldType<Field> values;
                for (const std::string_view item : *items) {
                  const auto v = parse_integer<long long>(item);
                  if (!v || !bounds.contains(static_cast<double>(*v))) return "must be " + type;
                  values.push_back(static_cast<T>(*v));
                }
                field(c) = std::move(values);
                return std::nullopt;
              },
              [field](const Config& c) {
                std::string out = "[";
                for (const auto v : field(c)) out += (out.size() == 1 ? "" : ", ") + shortest(v);
                return out + "]";
              }};
  k.list = true;
  return k;
}

// An integer from a fixed set (e.g. the baud rates a servo supports).
template <typename Field>
ConfigKey integer_of(std::string_view key, Field field, std::vector<long long> allowed) {
  using T = FieldType<Field>;
  std::string names;
  for (const long long a : allowed) names += (names.empty() ? "" : ", ") + std::to_string(a);
  return {key, "one of " + names, false,
          [field, allowed, names](Config& c, std::string_view text) -> Problem {
            const auto v = parse_integer<long long>(text);
            if (!v || std::find(allowed.begin(), allowed.end(), *v) == allowed.end()) return "must be one of " + names;
            field(c) = static_cast<T>(*v);
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(field(c)); }};
}

std::vector<ConfigKey> make_registry() {
  using pipeline::OverloadPolicy;
  using slam::CoarseSearchMode;
  constexpr double kPi = 3.14159265358979;
  // Ranges keep values physically meaningful for a UTM-30LX-EW (60 m) and bound memory.
  return {
      choice("mode", REFMAP_FIELD(mode),
             {{"scanner", Mode::Scanner}, {"replay", Mode::Replay}, {"sim", Mode::Sim}}),
      text("state_dir", REFMAP_FIELD(state_dir), "a directory"),
      boolean("record", REFMAP_FIELD(record)),

      host("scanner.host"),
      integer("scanner.port", REFMAP_FIELD(scanner.port), Bounds{1, 65535}),
      measurement_request("scanner.command"),
      milliseconds("scanner.connect_timeout_ms", REFMAP_FIELD(scanner.connect_timeout),
                   {1, 600000}),
      milliseconds("scanner.reply_timeout_ms", REFMAP_FIELD(scanner.reply_timeout), {1, 600000}),
      milliseconds("scanner.stall_timeout_ms", REFMAP_FIELD(scanner.stall_timeout), {1, 600000}),
      seconds_as_ms("scanner.reconnect_max_s", REFMAP_FIELD(scanner.backoff_max), Bounds{0.1, 600}),
      boolean("scanner.time_sync", REFMAP_FIELD(scanner.time_sync)),
      integer("scanner.time_sync_queries", REFMAP_FIELD(scanner.time_sync_queries), Bounds{1, 100}),

      // Ranges: PrefilterOptions::validate().
      real("prefilter2d.range_min_m", REFMAP_FIELD(pipeline.prefilter.range_min_m)),
      real("prefilter2d.range_max_m", REFMAP_FIELD(pipeline.prefilter.range_max_m)),
      integer("prefilter2d.sparse_window_beams",
              REFMAP_FIELD(pipeline.prefilter.sparse_window_beams)),
      integer("prefilter2d.sparse_min_neighbours",
              REFMAP_FIELD(pipeline.prefilter.sparse_min_neighbours)),
      real("prefilter2d.jump_min_m", REFMAP_FIELD(pipeline.prefilter.jump_min_m)),
      real("prefilter2d.jump_max_incidence_rad",
           REFMAP_FIELD(pipeline.prefilter.jump_max_incidence_rad)),
      real("prefilter2d.mixed_pixel_m", REFMAP_FIELD(pipeline.prefilter.mixed_pixel_m)),
      real("prefilter2d.echo_difference_m", REFMAP_FIELD(pipeline.prefilter.echo_difference_m)),
      integer("prefilter2d.min_surface_points",
              REFMAP_FIELD(pipeline.prefilter.min_surface_points)),
      integer("prefilter2d.ransac_iterations", REFMAP_FIELD(pipeline.prefilter.ransac_iterations)),
      real("prefilter2d.ransac_threshold_m", REFMAP_FIELD(pipeline.prefilter.ransac_threshold_m)),
      integer("prefilter2d.min_object_points", REFMAP_FIELD(pipeline.prefilter.min_object_points)),
      real("prefilter2d.object_max_gap_m", REFMAP_FIELD(pipeline.prefilter.object_max_gap_m)),
      integer("prefilter2d.max_objects", REFMAP_FIELD(pipeline.prefilter.max_objects)),
      integer("prefilter2d.seed", REFMAP_FIELD(pipeline.prefilter.seed)),
      real("prefilter2d.plane_epsilon_m", REFMAP_FIELD(pipeline.prefilter.plane_epsilon_m)),
      real("prefilter2d.sector_margin_rad", REFMAP_FIELD(pipeline.prefilter.sector_margin_rad)),

      integer("slam2d.size_exp", REFMAP_FIELD(pipeline.slam.grid.size_exp), Bounds{6, 16}),
      mebibytes("slam2d.map_max_mb", REFMAP_FIELD(pipeline.slam.grid.max_bytes),
                Bounds{0, 1 << 20}),
      real("slam2d.cell_size_m", REFMAP_FIELD(pipeline.slam.grid.cell_size), Bounds{0.005, 1.0}),
      integer("slam2d.truncation_cells", REFMAP_FIELD(pipeline.slam.grid.truncation_cells),
              Bounds{1, 100}),
      real("slam2d.noise_m", REFMAP_FIELD(pipeline.slam.grid.noise), positive(1.0)),
      real("slam2d.max_weight", REFMAP_FIELD(pipeline.slam.grid.max_weight), Bounds{1, 1e6}),
      boolean("slam2d.keep_free_behind_surface", REFMAP_FIELD(pipeline.slam.grid.keep_free_behind_surface)),
      real("slam2d.behind_tail_min_factor", REFMAP_FIELD(pipeline.slam.grid.behind_tail_min_factor),
           Bounds{0, 1}),
      real("slam2d.min_range_m", REFMAP_FIELD(pipeline.slam.min_range), Bounds{0, 100}),
      real("slam2d.max_range_m", REFMAP_FIELD(pipeline.slam.max_range), positive(100)),
      real("slam2d.model_angle_margin_rad", REFMAP_FIELD(pipeline.slam.model_angle_margin),
           Bounds{0, kPi / 2}),
      integer("slam2d.model_oversampling", REFMAP_FIELD(pipeline.slam.model_oversampling),
              Bounds{1, 8}),
      real("slam2d.max_correction_translation_m",
           REFMAP_FIELD(pipeline.slam.max_correction_translation), positive(100)),
      real("slam2d.max_correction_sin_rotation",
           REFMAP_FIELD(pipeline.slam.max_correction_sin_rotation), positive(1)),
      real("slam2d.motion_damping", REFMAP_FIELD(pipeline.slam.motion_damping), Bounds{0, 1}),
      boolean("slam2d.deskew", REFMAP_FIELD(pipeline.deskew)),
      real("slam2d.push_min_translation_m", REFMAP_FIELD(pipeline.slam.push_min_translation),
           Bounds{0, 10}),
      real("slam2d.push_min_rotation_rad", REFMAP_FIELD(pipeline.slam.push_min_rotation),
           Bounds{0, kPi}),
      integer("slam2d.icp_max_iterations",
              REFMAP_FIELD(pipeline.slam.registration.icp.max_iterations), Bounds{1, 10000}),
      real("slam2d.icp_max_correspondence_m",
           REFMAP_FIELD(pipeline.slam.registration.icp.max_correspondence), positive(10)),
      real("slam2d.icp_kernel_start_m", REFMAP_FIELD(pipeline.slam.registration.icp.kernel_start),
           positive(10)),
      real("slam2d.icp_kernel_min_m", REFMAP_FIELD(pipeline.slam.registration.icp.kernel_min),
           positive(10)),
      real("slam2d.icp_kernel_decay", REFMAP_FIELD(pipeline.slam.registration.icp.kernel_decay),
           positive(1)),
      real("slam2d.icp_inlier_distance_m",
           REFMAP_FIELD(pipeline.slam.registration.icp.inlier_distance), positive(1)),
      real("slam2d.icp_converged_translation_m",
           REFMAP_FIELD(pipeline.slam.registration.icp.converged_translation), positive(1)),
      real("slam2d.icp_converged_rotation_rad",
           REFMAP_FIELD(pipeline.slam.registration.icp.converged_rotation), positive(1)),
      choice("slam2d.coarse_search", REFMAP_FIELD(pipeline.slam.registration.coarse),
             {{"never", CoarseSearchMode::kNever},
              {"on_poor_fit", CoarseSearchMode::kOnPoorFit},
              {"always", CoarseSearchMode::kAlways}}),
      real("slam2d.good_fit", REFMAP_FIELD(pipeline.slam.registration.good_fit), Bounds{0, 1}),
      real("slam2d.degenerate_ratio", REFMAP_FIELD(pipeline.slam.registration.degenerate_ratio), Bounds{0, 0.999}),
      real("slam2d.degenerate_conflict_margin",
           REFMAP_FIELD(pipeline.slam.registration.degenerate_conflict_margin), Bounds{0, 1}),
      real("slam2d.conflict_weight", REFMAP_FIELD(pipeline.slam.registration.conflict_weight), Bounds{0, 1}),
      real("slam2d.min_inlier_fraction",
           REFMAP_FIELD(pipeline.slam.registration.min_inlier_fraction), Bounds{0, 1}),
      integer("slam2d.min_correspondences",
              REFMAP_FIELD(pipeline.slam.registration.min_correspondences), Bounds{1, 100000}),
      real("slam2d.coarse_window_translation_m",
           REFMAP_FIELD(pipeline.slam.registration.search.window_translation), positive(10)),
      real("slam2d.coarse_window_rotation_rad",
           REFMAP_FIELD(pipeline.slam.registration.search.window_rotation), positive(3.2)),
      real("slam2d.coarse_search_max_range_m",
           REFMAP_FIELD(pipeline.slam.registration.search.max_range), positive(100)),
      boolean("slam2d.coarse_search_range_weight",
              REFMAP_FIELD(pipeline.slam.registration.search.range_weight)),
      boolean("slam2d.wide_search", REFMAP_FIELD(pipeline.slam.wide_search.enabled)),
      real("slam2d.wide_search_translation_m",
           REFMAP_FIELD(pipeline.slam.wide_search.window_translation), positive(50)),
      real("slam2d.wide_search_rotation_rad",
           REFMAP_FIELD(pipeline.slam.wide_search.window_rotation), positive(3.2)),
      real("slam2d.wide_search_max_translation_m",
           REFMAP_FIELD(pipeline.slam.wide_search.max_window_translation), positive(50)),
      real("slam2d.wide_search_max_rotation_rad",
           REFMAP_FIELD(pipeline.slam.wide_search.max_window_rotation), positive(3.2)),
      real("slam2d.wide_search_ambiguous_fit",
           REFMAP_FIELD(pipeline.slam.wide_search.ambiguous_fit), Bounds{0, 1}),
      real("slam2d.wide_search_min_fit", REFMAP_FIELD(pipeline.slam.wide_search.min_fit),
           Bounds{0, 1}),
      real("slam2d.wide_search_better_fit_margin",
           REFMAP_FIELD(pipeline.slam.wide_search.better_fit_margin), Bounds{0, 1}),
      integer("slam2d.lost_after_rejections",
              REFMAP_FIELD(pipeline.slam.wide_search.lost_after_rejections), Bounds{1, 1000000}),
      real("slam2d.lost_after_s", REFMAP_FIELD(pipeline.slam.wide_search.lost_after_s),
           positive(86400)),
      real("slam2d.model_refresh_translation_m",
           REFMAP_FIELD(pipeline.slam.model_refresh_translation), Bounds{0, 10}),
      real("slam2d.model_refresh_rotation_rad", REFMAP_FIELD(pipeline.slam.model_refresh_rotation),
           Bounds{0, 3.2}),
      real("slam2d.registration_point_spacing_m",
           REFMAP_FIELD(pipeline.slam.registration_point_spacing), Bounds{0, 1}),
      real("slam2d.model_point_spacing_m", REFMAP_FIELD(pipeline.slam.raycast.min_point_spacing),
           Bounds{0, 1}),

      boolean("pipeline.filters", REFMAP_FIELD(pipeline.filters)),
      choice("pipeline.overload", REFMAP_FIELD(overload),
             {{"auto", std::nullopt},
              {"drop", OverloadPolicy::DropOldest},
              {"wait", OverloadPolicy::Backpressure}}),
      integer("pipeline.queue_capacity", REFMAP_FIELD(pipeline.queue_capacity), Bounds{1, 1024}),
      integer("pipeline.live_backlog", REFMAP_FIELD(pipeline.live_backlog), Bounds{0, 1023}),
      integer("pipeline.snapshot_every_scans", REFMAP_FIELD(pipeline.snapshot_every_scans),
              Bounds{0, 1e6}),

      text("replay.file", REFMAP_FIELD(replay.file), "a capture file"),
      boolean("replay.paced", REFMAP_FIELD(replay.paced)),
      real("replay.speed", REFMAP_FIELD(replay.speed), positive(1000)),
      boolean("replay.loop", REFMAP_FIELD(replay.loop)),

      text("sim.scene", REFMAP_FIELD(sim.scene), "a scene name or file",
           [](std::string_view v) -> Problem {
             if (v.empty()) return "must name a bundled scene or a scene file";
             return std::nullopt;
           }),
      real("sim.speed", REFMAP_FIELD(sim.speed), positive(100)),
      boolean("sim.loop", REFMAP_FIELD(sim.loop)),
      text("sim.binary", REFMAP_FIELD(sim.binary), "a program path"),

      boolean("http.enabled", REFMAP_FIELD(http.enabled)),
      text("http.address", REFMAP_FIELD(http.address), "an IP address",
           [](std::string_view v) -> Problem {
             // A literal: the server binds it as given, and a host name would need a resolver
             // (and could name several addresses).
             boost::system::error_code ec;
             boost::asio::ip::make_address(std::string(v), ec);
             if (v.empty() || ec) return "must be an IP address literal (IPv4 or IPv6) such as 127.0.0.1 or ::1";
             return std::nullopt;
           }),
      integer("http.port", REFMAP_FIELD(http.port), Bounds{0, 65535}),
      text("http.token", REFMAP_FIELD(http.token), "a token", no_blanks),
      boolean("http.allow_unauthenticated", REFMAP_FIELD(http.allow_unauthenticated)),
      text_list("http.allowed_origins", REFMAP_FIELD(http.allowed_origins), "a list of origins [http://host:port, ...]",
                [](std::string_view v) -> Problem {
                  if (const std::string problem = http::origin_problem(v); !problem.empty()) return problem;
                  return std::nullopt;
                }),
      integer("http.max_header_bytes", REFMAP_FIELD(http.max_header_bytes), Bounds{1024, 1 << 20}),
      integer("http.max_body_bytes", REFMAP_FIELD(http.max_body_bytes), Bounds{0, 64 << 20}),
      integer("http.max_connections", REFMAP_FIELD(http.max_connections), Bounds{1, 10000}),
      integer("http.max_connections_per_address", REFMAP_FIELD(http.max_connections_per_address), Bounds{1, 10000}),
      real("http.request_head_timeout_s", REFMAP_FIELD(http.request_head_timeout_s), positive(600)),
      real("http.idle_timeout_s", REFMAP_FIELD(http.idle_timeout_s), positive(3600)),
      real("http.rate_limit_per_s", REFMAP_FIELD(http.rate_limit_per_s), positive(1e6)),
      real("http.rate_burst", REFMAP_FIELD(http.rate_burst), Bounds{1, 1e6}),
      real("http.live_map_rate_hz", REFMAP_FIELD(http.live_map_rate_hz), positive(50)),
      integer("http.live_queue_frames", REFMAP_FIELD(http.live_queue_frames), Bounds{1, 100000}),
      integer("http.live_drop_limit", REFMAP_FIELD(http.live_drop_limit), Bounds{1, 1e9}),
      real("http.map3d_wait_s", REFMAP_FIELD(http.map3d_wait_s), Bounds{0, 60}),

      boolean("postfilter.enabled", REFMAP_FIELD(postfilter.enabled)),
      boolean("postfilter.loop_closure", REFMAP_FIELD(postfilter.loop_closure)),
      boolean("postfilter.map_update", REFMAP_FIELD(postfilter.map_update)),
      // Cells of a live map update written between two scans (0: no limit; docs/map-update.md).
      integer("postfilter.update_cells_per_scan", REFMAP_FIELD(pipeline.update_cells_per_scan), Bounds{0, 1e9}),
      // The 2D Post-Filter history's memory budget (MiB; 0: unbounded; docs/postfilter.md).
      real("postfilter.history_max_mb", REFMAP_FIELD(postfilter.filter.history_max_mb), Bounds{0, 1e6}),

      // Ranges: PostFilterOptions::validate() and LoopClosureOptions::validate().
      real("postfilter2d.keep_margin_m", REFMAP_FIELD(postfilter.filter.keep_margin_m)),
      real("postfilter2d.valid_cell_m", REFMAP_FIELD(postfilter.filter.valid_cell_m)),
      real("postfilter2d.ransac_threshold_m", REFMAP_FIELD(postfilter.filter.ransac_threshold_m)),
      integer("postfilter2d.ransac_iterations", REFMAP_FIELD(postfilter.filter.ransac_iterations)),
      integer("postfilter2d.min_object_points", REFMAP_FIELD(postfilter.filter.min_object_points)),
      integer("postfilter2d.min_supporting_scans", REFMAP_FIELD(postfilter.filter.min_supporting_scans)),
      real("postfilter2d.min_length_m", REFMAP_FIELD(postfilter.filter.min_length_m)),
      real("postfilter2d.corner_gap_m", REFMAP_FIELD(postfilter.filter.corner_gap_m)),
      real("postfilter2d.merge_angle_rad", REFMAP_FIELD(postfilter.filter.merge_angle_rad)),
      integer("postfilter2d.max_objects", REFMAP_FIELD(postfilter.filter.max_objects)),
      integer("postfilter2d.seed", REFMAP_FIELD(postfilter.filter.seed)),
      real("postfilter2d.plane_epsilon_m", REFMAP_FIELD(postfilter.filter.plane_epsilon_m)),
      real("postfilter2d.sector_margin_rad", REFMAP_FIELD(postfilter.filter.sector_margin_rad)),
      integer("postfilter2d.min_vote_points", REFMAP_FIELD(postfilter.filter.min_vote_points)),
      real("postfilter2d.intensity_factor_threshold",
           REFMAP_FIELD(postfilter.filter.intensity_factor_threshold)),
      real("postfilter2d.intensity_range_exponent",
           REFMAP_FIELD(postfilter.filter.intensity_range_exponent)),
      integer("postfilter2d.icp_min_points", REFMAP_FIELD(postfilter.filter.icp_min_points)),
      real("postfilter2d.icp_max_translation_m", REFMAP_FIELD(postfilter.filter.icp_max_translation_m)),
      real("postfilter2d.icp_max_rotation_rad", REFMAP_FIELD(postfilter.filter.icp_max_rotation_rad)),
      real("postfilter2d.icp_min_fitness", REFMAP_FIELD(postfilter.filter.icp_min_fitness)),
      real("postfilter2d.variation_band", REFMAP_FIELD(postfilter.filter.variation_band)),
      real("postfilter2d.variation_threshold", REFMAP_FIELD(postfilter.filter.variation_threshold)),
      real("loop_closure.radius_m", REFMAP_FIELD(postfilter.loop.radius_m)),
      integer("loop_closure.min_pose_gap", REFMAP_FIELD(postfilter.loop.min_pose_gap)),
      real("loop_closure.rearm_distance_m", REFMAP_FIELD(postfilter.loop.rearm_distance_m)),
      // Ranges: MapUpdateOptions::validate().
      real("map_update.segment_margin_m", REFMAP_FIELD(postfilter.update.segment_margin_m)),
      choice("map_update.mirror_shadow", REFMAP_FIELD(postfilter.update.mirror_shadow),
             {{"rays", slam::MirrorShadow::kRays}, {"region", slam::MirrorShadow::kRegion}}),
      real("map_update.erase_margin_m", REFMAP_FIELD(postfilter.update.erase_margin_m)),
      real("map_update.max_erase_depth_m", REFMAP_FIELD(postfilter.update.max_erase_depth_m)),
      boolean("map_update.erase_far_mirrored_surfaces",
              REFMAP_FIELD(postfilter.update.erase_far_mirrored_surfaces)),
      boolean("map_update.keep_real_behind_mirror", REFMAP_FIELD(postfilter.update.keep_real_behind_mirror)),
      real("robot.footprint_radius_m", REFMAP_FIELD(postfilter.update.robot_footprint_radius_m),
           Bounds{0, 5}),

      real("checkpoint.interval_s", REFMAP_FIELD(checkpoint.interval_s), Bounds{0, 86400}),
      boolean("checkpoint.resume", REFMAP_FIELD(checkpoint.resume)),

      integer("recording.max_file_bytes", REFMAP_FIELD(recording.max_file_bytes),
              Bounds{1 << 16, 1e12}),
      integer("recording.max_files", REFMAP_FIELD(recording.max_files), Bounds{1, 100000}),

      real("watchdog.stall_limit_s", REFMAP_FIELD(watchdog_stall_s), positive(3600)),

      choice("logging.target", REFMAP_FIELD(log_target),
             {{"auto", "auto"}, {"journal", "journal"}, {"terminal", "terminal"}}),
      choice("logging.level", REFMAP_FIELD(log_level),
             {{"trace", "trace"},
              {"debug", "debug"},
              {"info", "info"},
              {"warn", "warn"},
              {"error", "error"},
              {"critical", "critical"},
              {"off", "off"}}),

      // Issue 7: the spun scanner. Ranges of the groups without bounds here: their
      // components' validate() (RigExtrinsics, SweepOptions, PreFilter3dOptions, Map3dOptions).
      boolean("rig.enabled", REFMAP_FIELD(rig_enabled)),
      choice("rig.angle_source", REFMAP_FIELD(pipeline3d.angle_source),
             {{"motor", pipeline::RigAngleSource::Motor}, {"constant_rate", pipeline::RigAngleSource::ConstantRate}}),
      real("rig.rpm", REFMAP_FIELD(pipeline3d.constant_rpm), Bounds{-120, 120}),
      real("rig.start_angle_rad", REFMAP_FIELD(pipeline3d.constant_start_angle_rad), Bounds{-2 * kPi, 2 * kPi}),
      vector3("rig.mount", REFMAP_FIELD(pipeline3d.rig.mount), 5.0),
      vector3("rig.optical_offset", REFMAP_FIELD(pipeline3d.rig.optical_offset), 0.5),
      real("rig.tilt_rad", REFMAP_FIELD(pipeline3d.rig.tilt_rad), Bounds{-0.5, 0.5}),
      real("rig.clock_offset_s", REFMAP_FIELD(pipeline3d.rig.clock_offset_s), Bounds{-1, 1}),

      // Ranges: docs/motor.md (DynamixelOptions::validate() checks them again).
      text("motor.device", REFMAP_FIELD(motor.device), "a device path",
           [](std::string_view v) -> Problem {
             if (v.empty()) return "must name the serial device, e.g. /dev/serial/by-id/usb-FTDI_...";
             return std::nullopt;
           }),
      integer_of("motor.baud", REFMAP_FIELD(motor.baud), {9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000}),
      integer("motor.id", REFMAP_FIELD(motor.id), Bounds{0, 252}),
      integer_list("motor.models", REFMAP_FIELD(motor.models), Bounds{0, 65535}, 64),
      real("motor.rpm", REFMAP_FIELD(motor.rpm), Bounds{-60, 60}),
      milliseconds("motor.poll_period_ms", REFMAP_FIELD(motor.poll_period), {5, 100}),
      milliseconds("motor.reply_timeout_ms", REFMAP_FIELD(motor.reply_timeout), {2, 1000}),
      integer("motor.retries", REFMAP_FIELD(motor.retries), Bounds{0, 10}),
      integer("motor.max_consecutive_timeouts", REFMAP_FIELD(motor.max_consecutive_timeouts), Bounds{1, 1000}),
      milliseconds("motor.bus_watchdog_ms", REFMAP_FIELD(motor.bus_watchdog), {20, 2540}, 20),
      milliseconds("motor.stall_timeout_ms", REFMAP_FIELD(motor.stall_timeout), {100, 60000}),
      integer("motor.stall_min_advance_ticks", REFMAP_FIELD(motor.stall_min_advance_ticks), Bounds{1, 4096}),
      milliseconds("motor.temperature_period_ms", REFMAP_FIELD(motor.temperature_period), {20, 60000}),
      integer("motor.temperature_limit_c", REFMAP_FIELD(motor.temperature_limit_c), Bounds{20, 100}),
      integer("motor.temperature_hysteresis_c", REFMAP_FIELD(motor.temperature_hysteresis_c), Bounds{0, 50}),
      boolean("motor.reboot_on_hardware_error", REFMAP_FIELD(motor.reboot_on_hardware_error)),
      milliseconds("motor.hardware_error_retry_ms", REFMAP_FIELD(motor.hardware_error_retry), {100, 600000}),
      milliseconds("motor.reboot_wait_ms", REFMAP_FIELD(motor.reboot_wait), {0, 10000}),
      milliseconds("motor.backoff_initial_ms", REFMAP_FIELD(motor.backoff_initial), {10, 60000}),
      milliseconds("motor.backoff_max_ms", REFMAP_FIELD(motor.backoff_max), {10, 600000}),
      integer("motor.ring_capacity", REFMAP_FIELD(motor.ring_capacity), Bounds{16, 1 << 20}),

      integer("sweep.max_lines", REFMAP_FIELD(pipeline3d.sweep.max_lines), Bounds{1, 4000}),
      real("sweep.min_range_m", REFMAP_FIELD(pipeline3d.sweep.min_range_m), Bounds{0, 100}),
      real("sweep.max_range_m", REFMAP_FIELD(pipeline3d.sweep.max_range_m), positive(100)),

      real("prefilter3d.range_min_m", REFMAP_FIELD(pipeline3d.prefilter.range_min_m)),
      real("prefilter3d.range_max_m", REFMAP_FIELD(pipeline3d.prefilter.range_max_m)),
      real("prefilter3d.box_min_x_m", REFMAP_FIELD(pipeline3d.prefilter.box_min_x_m)),
      real("prefilter3d.box_min_y_m", REFMAP_FIELD(pipeline3d.prefilter.box_min_y_m)),
      real("prefilter3d.box_min_z_m", REFMAP_FIELD(pipeline3d.prefilter.box_min_z_m)),
      real("prefilter3d.box_max_x_m", REFMAP_FIELD(pipeline3d.prefilter.box_max_x_m)),
      real("prefilter3d.box_max_y_m", REFMAP_FIELD(pipeline3d.prefilter.box_max_y_m)),
      real("prefilter3d.box_max_z_m", REFMAP_FIELD(pipeline3d.prefilter.box_max_z_m)),
      integer("prefilter3d.outlier_min_neighbours", REFMAP_FIELD(pipeline3d.prefilter.outlier_min_neighbours)),
      real("prefilter3d.outlier_radius_m", REFMAP_FIELD(pipeline3d.prefilter.outlier_radius_m)),
      boolean("prefilter3d.outlier_range_aware", REFMAP_FIELD(pipeline3d.prefilter.outlier_range_aware)),
      real("prefilter3d.outlier_expected_share", REFMAP_FIELD(pipeline3d.prefilter.outlier_expected_share)),
      integer("prefilter3d.outlier_floor_neighbours", REFMAP_FIELD(pipeline3d.prefilter.outlier_floor_neighbours)),
      real("prefilter3d.outlier_radius_beam_steps", REFMAP_FIELD(pipeline3d.prefilter.outlier_radius_beam_steps)),
      real("prefilter3d.beam_step_rad", REFMAP_FIELD(pipeline3d.prefilter.beam_step_rad)),
      real("prefilter3d.echo_difference_m", REFMAP_FIELD(pipeline3d.prefilter.echo_difference_m)),
      real("prefilter3d.cluster_tolerance_m", REFMAP_FIELD(pipeline3d.prefilter.cluster_tolerance_m)),
      integer("prefilter3d.plane_min_points", REFMAP_FIELD(pipeline3d.prefilter.plane_min_points)),
      real("prefilter3d.plane_threshold_m", REFMAP_FIELD(pipeline3d.prefilter.plane_threshold_m)),
      integer("prefilter3d.plane_max_iterations", REFMAP_FIELD(pipeline3d.prefilter.plane_max_iterations)),
      integer("prefilter3d.max_planes_per_cluster", REFMAP_FIELD(pipeline3d.prefilter.max_planes_per_cluster)),
      integer("prefilter3d.max_objects", REFMAP_FIELD(pipeline3d.prefilter.max_objects)),
      real("prefilter3d.merge_angle_rad", REFMAP_FIELD(pipeline3d.prefilter.merge_angle_rad)),
      real("prefilter3d.merge_gap_m", REFMAP_FIELD(pipeline3d.prefilter.merge_gap_m)),
      real("prefilter3d.vision_cone_threshold_m", REFMAP_FIELD(pipeline3d.prefilter.vision_cone_threshold_m)),
      integer("prefilter3d.min_vote_points", REFMAP_FIELD(pipeline3d.prefilter.min_vote_points)),
      boolean("prefilter3d.range_corrected_factor", REFMAP_FIELD(pipeline3d.prefilter.range_corrected_factor)),
      real("prefilter3d.intensity_factor_threshold", REFMAP_FIELD(pipeline3d.prefilter.intensity_factor_threshold)),
      real("prefilter3d.intensity_range_exponent", REFMAP_FIELD(pipeline3d.prefilter.intensity_range_exponent)),
      real("prefilter3d.icp_max_translation_m", REFMAP_FIELD(pipeline3d.prefilter.icp_max_translation_m)),
      real("prefilter3d.icp_max_rotation_rad", REFMAP_FIELD(pipeline3d.prefilter.icp_max_rotation_rad)),
      real("prefilter3d.icp_max_fitness", REFMAP_FIELD(pipeline3d.prefilter.icp_max_fitness)),
      integer("prefilter3d.icp_min_points", REFMAP_FIELD(pipeline3d.prefilter.icp_min_points)),
      real("prefilter3d.icp_max_correspondence_m", REFMAP_FIELD(pipeline3d.prefilter.icp_max_correspondence_m)),
      integer("prefilter3d.icp_max_iterations", REFMAP_FIELD(pipeline3d.prefilter.icp_max_iterations)),
      real("prefilter3d.icp_inlier_m", REFMAP_FIELD(pipeline3d.prefilter.icp_inlier_m)),
      real("prefilter3d.icp_min_matched_share", REFMAP_FIELD(pipeline3d.prefilter.icp_min_matched_share)),
      integer("prefilter3d.icp_max_source_points", REFMAP_FIELD(pipeline3d.prefilter.icp_max_source_points)),
      integer("prefilter3d.icp_max_target_points", REFMAP_FIELD(pipeline3d.prefilter.icp_max_target_points)),
      real("prefilter3d.icp_min_observed_share", REFMAP_FIELD(pipeline3d.prefilter.icp_min_observed_share)),
      real("prefilter3d.variation_band", REFMAP_FIELD(pipeline3d.prefilter.variation_band)),
      real("prefilter3d.variation_threshold", REFMAP_FIELD(pipeline3d.prefilter.variation_threshold)),
      real("prefilter3d.blind_factor_ratio", REFMAP_FIELD(pipeline3d.prefilter.blind_factor_ratio)),

      real("map3d.resolution_m", REFMAP_FIELD(pipeline3d.map.resolution_m)),
      real("map3d.prob_hit", REFMAP_FIELD(pipeline3d.map.prob_hit)),
      real("map3d.prob_miss", REFMAP_FIELD(pipeline3d.map.prob_miss)),
      real("map3d.clamp_min", REFMAP_FIELD(pipeline3d.map.clamp_min)),
      real("map3d.clamp_max", REFMAP_FIELD(pipeline3d.map.clamp_max)),
      real("map3d.max_range_m", REFMAP_FIELD(pipeline3d.map.max_range_m)),
      choice("map3d.insertion", REFMAP_FIELD(pipeline3d.map.insertion),
             {{"fast", slam3d::Map3dInsertion::fast},
              {"octomap", slam3d::Map3dInsertion::octomap},
              {"coarse", slam3d::Map3dInsertion::coarse}}),
      integer_of("map3d.coarse_cell_voxels", REFMAP_FIELD(pipeline3d.map.coarse_cell_voxels), {2, 4, 8}),
      real("map3d.coarse_exact_m", REFMAP_FIELD(pipeline3d.map.coarse_exact_m), Bounds{0, 2}),

      // Ranges: PostFilter3dOptions::validate(). Its classification reuses the Pre-Filter's
      // fields (appendix A.6.2 = A.6.1); merge_angle_rad, merge_gap_m and max_objects are the
      // Post-Filter's own (across sweeps), so the classification's three of those names go under
      // postfilter3d.classify.* (bounds here, so an error names that key, not the other one).
      real("postfilter3d.range_min_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.range_min_m)),
      real("postfilter3d.range_max_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.range_max_m)),
      real("postfilter3d.box_min_x_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.box_min_x_m)),
      real("postfilter3d.box_min_y_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.box_min_y_m)),
      real("postfilter3d.box_min_z_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.box_min_z_m)),
      real("postfilter3d.box_max_x_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.box_max_x_m)),
      real("postfilter3d.box_max_y_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.box_max_y_m)),
      real("postfilter3d.box_max_z_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.box_max_z_m)),
      integer("postfilter3d.outlier_min_neighbours", REFMAP_FIELD(pipeline3d.postfilter_options.classify.outlier_min_neighbours)),
      real("postfilter3d.outlier_radius_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.outlier_radius_m)),
      real("postfilter3d.echo_difference_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.echo_difference_m)),
      real("postfilter3d.cluster_tolerance_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.cluster_tolerance_m)),
      integer("postfilter3d.plane_min_points", REFMAP_FIELD(pipeline3d.postfilter_options.classify.plane_min_points)),
      real("postfilter3d.plane_threshold_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.plane_threshold_m)),
      integer("postfilter3d.plane_max_iterations", REFMAP_FIELD(pipeline3d.postfilter_options.classify.plane_max_iterations)),
      integer("postfilter3d.max_planes_per_cluster", REFMAP_FIELD(pipeline3d.postfilter_options.classify.max_planes_per_cluster)),
      real("postfilter3d.vision_cone_threshold_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.vision_cone_threshold_m)),
      integer("postfilter3d.min_vote_points", REFMAP_FIELD(pipeline3d.postfilter_options.classify.min_vote_points)),
      boolean("postfilter3d.range_corrected_factor", REFMAP_FIELD(pipeline3d.postfilter_options.classify.range_corrected_factor)),
      real("postfilter3d.intensity_factor_threshold", REFMAP_FIELD(pipeline3d.postfilter_options.classify.intensity_factor_threshold)),
      real("postfilter3d.intensity_range_exponent", REFMAP_FIELD(pipeline3d.postfilter_options.classify.intensity_range_exponent)),
      real("postfilter3d.icp_max_translation_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_translation_m)),
      real("postfilter3d.icp_max_rotation_rad", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_rotation_rad)),
      real("postfilter3d.icp_max_fitness", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_fitness)),
      integer("postfilter3d.icp_min_points", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_min_points)),
      real("postfilter3d.icp_max_correspondence_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_correspondence_m)),
      integer("postfilter3d.icp_max_iterations", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_iterations)),
      real("postfilter3d.icp_inlier_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_inlier_m)),
      real("postfilter3d.icp_min_matched_share", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_min_matched_share)),
      integer("postfilter3d.icp_max_source_points", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_source_points)),
      integer("postfilter3d.icp_max_target_points", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_max_target_points)),
      real("postfilter3d.icp_min_observed_share", REFMAP_FIELD(pipeline3d.postfilter_options.classify.icp_min_observed_share)),
      real("postfilter3d.variation_band", REFMAP_FIELD(pipeline3d.postfilter_options.classify.variation_band)),
      real("postfilter3d.variation_threshold", REFMAP_FIELD(pipeline3d.postfilter_options.classify.variation_threshold)),
      real("postfilter3d.blind_factor_ratio", REFMAP_FIELD(pipeline3d.postfilter_options.classify.blind_factor_ratio)),
      integer("postfilter3d.max_sweeps", REFMAP_FIELD(pipeline3d.postfilter_options.max_sweeps)),
      real("postfilter3d.valid_cell_m", REFMAP_FIELD(pipeline3d.postfilter_options.valid_cell_m)),
      integer("postfilter3d.max_valid_cells", REFMAP_FIELD(pipeline3d.postfilter_options.max_valid_cells)),
      integer("postfilter3d.max_object_points_per_sweep", REFMAP_FIELD(pipeline3d.postfilter_options.max_object_points_per_sweep)),
      real("postfilter3d.keep_margin_m", REFMAP_FIELD(pipeline3d.postfilter_options.keep_margin_m)),
      real("postfilter3d.merge_angle_rad", REFMAP_FIELD(pipeline3d.postfilter_options.merge_angle_rad)),
      real("postfilter3d.merge_offset_m", REFMAP_FIELD(pipeline3d.postfilter_options.merge_offset_m)),
      real("postfilter3d.merge_gap_m", REFMAP_FIELD(pipeline3d.postfilter_options.merge_gap_m)),
      integer("postfilter3d.max_objects", REFMAP_FIELD(pipeline3d.postfilter_options.max_objects)),
      real("postfilter3d.classify.merge_angle_rad", REFMAP_FIELD(pipeline3d.postfilter_options.classify.merge_angle_rad),
           Bounds{0, 1.5707963}),
      real("postfilter3d.classify.merge_gap_m", REFMAP_FIELD(pipeline3d.postfilter_options.classify.merge_gap_m),
           Bounds{0, 10}),
      integer("postfilter3d.classify.max_objects", REFMAP_FIELD(pipeline3d.postfilter_options.classify.max_objects),
              Bounds{1, 1024}),
      real("postfilter3d.extent_min_depth_m", REFMAP_FIELD(pipeline3d.postfilter_options.extent_min_depth_m)),
      real("postfilter3d.clear_depth_m", REFMAP_FIELD(pipeline3d.postfilter_options.clear_depth_m)),
      real("postfilter3d.refit_inlier_m", REFMAP_FIELD(pipeline3d.postfilter_options.refit_inlier_m)),
      boolean("postfilter3d.reflect_fit", REFMAP_FIELD(pipeline3d.postfilter_options.reflect_fit)),
      real("postfilter3d.reflect_pair_m", REFMAP_FIELD(pipeline3d.postfilter_options.reflect_pair_m)),
      integer("postfilter3d.reflect_min_pairs", REFMAP_FIELD(pipeline3d.postfilter_options.reflect_min_pairs)),
      real("postfilter3d.reflect_max_angle_rad", REFMAP_FIELD(pipeline3d.postfilter_options.reflect_max_angle_rad)),
      real("postfilter3d.reflect_max_offset_m", REFMAP_FIELD(pipeline3d.postfilter_options.reflect_max_offset_m)),
      real("postfilter3d.self_radius_m", REFMAP_FIELD(pipeline3d.postfilter_options.self_radius_m)),

      boolean("pipeline3d.filters", REFMAP_FIELD(pipeline3d.filters)),
      choice("pipeline3d.localisation", REFMAP_FIELD(pipeline3d.localisation),
             {{"horizontal_lines", pipeline::Localisation::HorizontalLines}, {"fixed", pipeline::Localisation::Fixed}}),
      real("pipeline3d.horizontal_window_deg", REFMAP_FIELD(pipeline3d.horizontal_window_deg), Bounds{0.1, 45}),
      pose2("pipeline3d.fixed_pose", REFMAP_FIELD(pipeline3d.fixed_pose)),
      integer("pipeline3d.pose_wait_ms", REFMAP_FIELD(pipeline3d.pose_wait_ms), Bounds{1, 60000}),
      integer("pipeline3d.queue_capacity", REFMAP_FIELD(pipeline3d.queue_capacity), Bounds{4, 4096}),
      integer("pipeline3d.live_scan_backlog", REFMAP_FIELD(pipeline3d.live_scan_backlog), Bounds{1, 4095}),
      integer("pipeline3d.sweep_queue_capacity", REFMAP_FIELD(pipeline3d.sweep_queue_capacity), Bounds{1, 16}),
      integer("pipeline3d.snapshot_every_sweeps", REFMAP_FIELD(pipeline3d.snapshot_every_sweeps), Bounds{0, 1000}),
      boolean("pipeline3d.postfilter", REFMAP_FIELD(pipeline3d.postfilter)),
      real("pipeline3d.loop_closure_radius_m", REFMAP_FIELD(pipeline3d.loop_closure.radius_m), Bounds{0.1, 100}),
      integer("pipeline3d.loop_closure_min_pose_gap", REFMAP_FIELD(pipeline3d.loop_closure.min_pose_gap), Bounds{1, 1e6}),
      real("pipeline3d.loop_closure_rearm_distance_m", REFMAP_FIELD(pipeline3d.loop_closure.rearm_distance_m), positive(1000)),
  };
}

#undef REFMAP_FIELD

// lhs > rhs (strict) or lhs >= rhs, between two numeric keys.
struct Relation {
  std::string_view lhs, rhs;
  bool strict;
};
constexpr Relation kRelations[] = {
    {"slam2d.max_range_m", "slam2d.min_range_m", true},
    {"slam2d.icp_kernel_start_m", "slam2d.icp_kernel_min_m", false},
    {"slam2d.wide_search_max_translation_m", "slam2d.wide_search_translation_m", false},
    {"slam2d.wide_search_max_rotation_rad", "slam2d.wide_search_rotation_rad", false},
    {"pipeline.queue_capacity", "pipeline.live_backlog", true},
    {"motor.backoff_max_ms", "motor.backoff_initial_ms", false},
    {"sweep.max_range_m", "sweep.min_range_m", true},
    {"pipeline3d.queue_capacity", "pipeline3d.live_scan_backlog", true},
    {"pipeline3d.loop_closure_rearm_distance_m", "pipeline3d.loop_closure_radius_m", false},
};

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::span<const ConfigKey> config_registry() {
  static const std::vector<ConfigKey> registry = make_registry();
  return registry;
}

const ConfigKey* find_key(std::string_view dotted) {
  for (const ConfigKey& k : config_registry()) {
    if (k.key == dotted) return &k;
  }
  return nullptr;
}

const ConfigKey* nearest_key(std::string_view dotted) {
  const ConfigKey* best = nullptr;
  std::size_t best_distance = 3;
  for (const ConfigKey& k : config_registry()) {
    const std::size_t d = edit_distance(dotted, k.key);
    if (d < best_distance) {
      best = &k;
      best_distance = d;
    }
  }
  return best;
}

std::optional<std::string> validate_config(const Config& config) {
  if (auto problem = config.pipeline.prefilter.validate()) return problem;
  if (auto problem = config.postfilter.filter.validate()) return problem;
  if (const std::string problem = config.postfilter.loop.validate(); !problem.empty()) {
    return "loop_closure." + problem;
  }
  if (const std::string problem = config.postfilter.update.validate(); !problem.empty()) {
    return "map_update." + problem;
  }
  const pipeline::Pipeline3dOptions& p3 = config.pipeline3d;
  if (const std::string problem = p3.rig.validate(); !problem.empty()) return problem;
  if (const std::string problem = p3.sweep.validate(); !problem.empty()) return problem;
  if (auto problem = p3.prefilter.validate()) return problem;
  if (const std::string problem = p3.map.validate(); !problem.empty()) return problem;
  if (auto problem = p3.postfilter_options.validate()) return problem;
  if (p3.angle_source == pipeline::RigAngleSource::ConstantRate && p3.constant_rpm == 0.0) {
    return "rig.rpm = 0: must not be 0 with rig.angle_source constant_rate";
  }
  if (config.rig_enabled && config.mode == Mode::Replay && p3.angle_source == pipeline::RigAngleSource::Motor) {
    return "rig.angle_source = motor: mode replay has no motor readings (use constant_rate)";
  }
  for (const Relation& r : kRelations) {
    const std::string lhs = find_key(r.lhs)->get(config), rhs = find_key(r.rhs)->get(config);
    const double a = parse_real(lhs).value_or(0.0), b = parse_real(rhs).value_or(0.0);
    if (r.strict ? a > b : a >= b) continue;
    return std::string(r.lhs) + " = " + lhs + ": must be " + (r.strict ? "> " : ">= ") +
           std::string(r.rhs) + " (" + rhs + ")";
  }
  if (const std::string problem = config.motor.validate(); !problem.empty()) return problem;
  // The 3D stage's own check last (its names are its fields'; the keys above catch first).
  if (const std::string problem = p3.validate(); !problem.empty()) return problem;
  return std::nullopt;
}

}  // namespace refmap::daemon::detail
