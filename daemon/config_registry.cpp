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
ConfigKey milliseconds(std::string_view key, Field field, Bounds bounds) {
  return {key, "an integer (milliseconds)", false,
          [field, bounds](Config& c, std::string_view text) -> Problem {
            const auto v = parse_integer<std::int64_t>(text);
            if (!v) return "must be an integer (milliseconds)";
            if (!bounds.contains(static_cast<double>(*v))) {
              return "must be an integer in " + bounds.describe();
            }
            field(c) = std::chrono::milliseconds(*v);
            return std::nullopt;
          },
          [field](const Config& c) { return shortest(field(c).count()); }};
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
             if (v.empty()) return "must be an IP address such as 127.0.0.1";
             return no_blanks(v);
           }),
      integer("http.port", REFMAP_FIELD(http.port), Bounds{0, 65535}),
      text("http.token", REFMAP_FIELD(http.token), "a token", no_blanks),
      integer("http.max_header_bytes", REFMAP_FIELD(http.max_header_bytes), Bounds{1024, 1 << 20}),
      integer("http.max_body_bytes", REFMAP_FIELD(http.max_body_bytes), Bounds{0, 64 << 20}),
      integer("http.max_connections", REFMAP_FIELD(http.max_connections), Bounds{1, 10000}),
      real("http.rate_limit_per_s", REFMAP_FIELD(http.rate_limit_per_s), positive(1e6)),
      real("http.rate_burst", REFMAP_FIELD(http.rate_burst), Bounds{1, 1e6}),
      real("http.live_map_rate_hz", REFMAP_FIELD(http.live_map_rate_hz), positive(50)),
      integer("http.live_queue_frames", REFMAP_FIELD(http.live_queue_frames), Bounds{1, 100000}),
      integer("http.live_drop_limit", REFMAP_FIELD(http.live_drop_limit), Bounds{1, 1e9}),

      boolean("postfilter.enabled", REFMAP_FIELD(postfilter.enabled)),
      boolean("postfilter.loop_closure", REFMAP_FIELD(postfilter.loop_closure)),
      boolean("postfilter.map_update", REFMAP_FIELD(postfilter.map_update)),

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
      real("map_update.erase_margin_m", REFMAP_FIELD(postfilter.update.erase_margin_m)),
      real("map_update.max_erase_depth_m", REFMAP_FIELD(postfilter.update.max_erase_depth_m)),
      boolean("map_update.erase_far_mirrored_surfaces",
              REFMAP_FIELD(postfilter.update.erase_far_mirrored_surfaces)),
      boolean("map_update.keep_real_behind_mirror", REFMAP_FIELD(postfilter.update.keep_real_behind_mirror)),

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
    {"pipeline.queue_capacity", "pipeline.live_backlog", true},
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
  for (const Relation& r : kRelations) {
    const std::string lhs = find_key(r.lhs)->get(config), rhs = find_key(r.rhs)->get(config);
    const double a = parse_real(lhs).value_or(0.0), b = parse_real(rhs).value_or(0.0);
    if (r.strict ? a > b : a >= b) continue;
    return std::string(r.lhs) + " = " + lhs + ": must be " + (r.strict ? "> " : ">= ") +
           std::string(r.rhs) + " (" + rhs + ")";
  }
  return std::nullopt;
}

}  // namespace refmap::daemon::detail
