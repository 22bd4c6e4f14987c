#include "daemon/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/daemon/config_error.hpp"

namespace refmap::daemon {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

const std::filesystem::path kSource = REFMAP_SOURCE_DIR;
const std::filesystem::path kShipped = kSource / "config/refmap.yaml";

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

using refmap::testing::parse_error;

void collect_leaves(const YAML::Node& map, const std::string& prefix,
                    std::vector<std::string>& out) {
  for (const auto& entry : map) {
    const std::string key =
        prefix.empty() ? entry.first.Scalar() : prefix + "." + entry.first.Scalar();
    if (entry.second.IsMap()) {
      collect_leaves(entry.second, key, out);
    } else {
      out.push_back(key);
    }
  }
}

TEST(ConfigTest, ShippedConfigEqualsBuiltInDefaults) {
  const Config shipped = load_config(kShipped);
  const Config defaults;
  EXPECT_EQ(dump_config(shipped), dump_config(defaults));
  // Spot checks of appendix A values, on the structs themselves.
  EXPECT_EQ(shipped.pipeline.prefilter.ransac_threshold_m, 0.04f);
  EXPECT_EQ(shipped.pipeline.prefilter.ransac_iterations, 100);
  EXPECT_EQ(shipped.pipeline.prefilter.min_surface_points, 30);
  EXPECT_EQ(shipped.pipeline.prefilter.echo_difference_m, 0.05f);
  EXPECT_EQ(shipped.pipeline.prefilter.seed, defaults.pipeline.prefilter.seed);
  EXPECT_EQ(shipped.pipeline.slam.max_correction_translation, 1.0f);
  EXPECT_EQ(shipped.pipeline.slam.max_correction_sin_rotation, 0.5f);
  EXPECT_EQ(shipped.pipeline.slam.registration.icp.max_iterations, 80);
  EXPECT_EQ(shipped.pipeline.slam.grid.size_exp, 11);
  EXPECT_EQ(shipped.pipeline.slam.grid.truncation_cells, 10);
  EXPECT_EQ(shipped.pipeline.slam.max_range, 30.0f);
  EXPECT_EQ(shipped.scanner.measurement, scip::MeasurementRequest{});
  EXPECT_EQ(shipped.scanner.stall_timeout, defaults.scanner.stall_timeout);
  EXPECT_FALSE(shipped.overload.has_value());
  EXPECT_EQ(shipped.log_level, "info");
}

TEST(ConfigTest, ShippedConfigSetsEveryKeyInOrder) {
  std::vector<std::string> leaves;
  collect_leaves(YAML::LoadFile(kShipped.string()), "", leaves);
  EXPECT_EQ(leaves, config_keys());
}

TEST(ConfigTest, DocumentationNamesEveryKey) {
  const std::string docs = read_text(kSource / "docs/configuration.md");
  for (const std::string& key : config_keys()) {
    const std::string leaf = key.substr(key.find('.') + 1);
    EXPECT_THAT(docs, HasSubstr("`" + leaf + "`")) << key;
  }
}

TEST(ConfigTest, DumpRoundTrips) {
  Config changed;
  apply_override(changed, "slam2d.cell_size_m", "0.015");
  apply_override(changed, "pipeline.overload", "drop");
  apply_override(changed, "scanner.command", "ME0000108001000");
  apply_override(changed, "logging.level", "debug");
  const Config again = parse_config(dump_config(changed), "dump");
  EXPECT_EQ(dump_config(again), dump_config(changed));
  EXPECT_EQ(again.pipeline.slam.grid.cell_size, 0.015f);
  EXPECT_EQ(again.overload, pipeline::OverloadPolicy::DropOldest);
}

TEST(ConfigTest, PartialAndEmptyFilesKeepDefaults) {
  EXPECT_EQ(dump_config(parse_config("", "empty")), dump_config(Config{}));
  EXPECT_EQ(dump_config(parse_config("# nothing\nslam2d:\n", "empty group")),
            dump_config(Config{}));
  const Config c = parse_config("prefilter2d:\n  ransac_threshold_m: 0.05\n", "partial");
  EXPECT_EQ(c.pipeline.prefilter.ransac_threshold_m, 0.05f);
  EXPECT_EQ(c.pipeline.prefilter.ransac_iterations, 100);
}

TEST(ConfigTest, ExampleMessagesAreExact) {
  EXPECT_EQ(parse_error("prefilter2d:\n  ransac_threshold_m: -1\n"),
            "test.yaml: prefilter2d.ransac_threshold_m = -1: must be in (0, 1]");
  EXPECT_EQ(parse_error("prefilter2d:\n  ransac_treshold_m: 0.04\n"),
            "test.yaml: unknown key 'prefilter2d.ransac_treshold_m' "
            "(did you mean 'prefilter2d.ransac_threshold_m'?)");
}

struct BadCase {
  std::string yaml;
  std::vector<std::string> expected;  // substrings of the message
};

TEST(ConfigTest, EveryInvalidKeyOrValueGivesOneLineNamingIt) {
  const std::vector<BadCase> cases = {
      // Unknown keys: top level, nested, too deep.
      {"scaner:\n  host: a\n", {"unknown key 'scaner'"}},
      {"slam2d:\n  cellsize: 0.015\n", {"unknown key 'slam2d.cellsize'"}},
      {"slam2d:\n  grid:\n    cell_size: 0.1\n", {"unknown key 'slam2d.grid'"}},
      {"logging:\n  level: info\n  file: x\n", {"unknown key 'logging.file'"}},
      {"slam2d:\n  cell_size_m: 0.03\n  cell_size_m: 0.04\n", {"slam2d.cell_size_m"}},
      // Wrong types.
      {"slam2d:\n  cell_size_m: abc\n", {"slam2d.cell_size_m = abc", "must be a number"}},
      {"slam2d:\n  cell_size_m: \"0.05\"\n", {"slam2d.cell_size_m", "quoted string"}},
      {"slam2d:\n  cell_size_m: [0.05]\n", {"slam2d.cell_size_m", "a number, not a list"}},
      {"slam2d:\n  cell_size_m: {a: 1}\n", {"slam2d.cell_size_m", "not a map"}},
      {"slam2d:\n  cell_size_m:\n", {"slam2d.cell_size_m", "not empty"}},
      {"slam2d:\n  icp_max_iterations: 8.5\n", {"slam2d.icp_max_iterations = 8.5", "integer"}},
      {"prefilter2d:\n  ransac_iterations: 1e3\n", {"prefilter2d.ransac_iterations", "integer"}},
      {"scanner:\n  time_sync: yes\n", {"scanner.time_sync = yes", "true or false"}},
      {"slam2d: 5\n", {"slam2d", "must be a map"}},
      {"- a\n- b\n", {"must be a map"}},
      {"slam2d:\n  coarse_search: sometimes\n",
       {"slam2d.coarse_search = sometimes", "never, on_poor_fit, always"}},
      // Out of range, every group.
      {"scanner:\n  port: 0\n", {"scanner.port = 0", "[1, 65535]"}},
      {"scanner:\n  port: 70000\n", {"scanner.port = 70000"}},
      {"scanner:\n  stall_timeout_ms: -5\n", {"scanner.stall_timeout_ms = -5", "[1, 600000]"}},
      {"scanner:\n  command: XX00\n", {"scanner.command = XX00", "measurement request"}},
      {"scanner:\n  host: \"\"\n", {"scanner.host", "host name"}},
      {"prefilter2d:\n  range_max_m: 0.1\n", {"prefilter2d.range_max_m = 0.1", "(0.3, 100]"}},
      {"prefilter2d:\n  max_objects: 0\n", {"prefilter2d.max_objects = 0"}},
      {"prefilter2d:\n  ransac_threshold_m: nan\n", {"prefilter2d.ransac_threshold_m = nan"}},
      {"slam2d:\n  max_correction_sin_rotation: 1.5\n",
       {"slam2d.max_correction_sin_rotation = 1.5", "(0, 1]"}},
      {"slam2d:\n  max_correction_translation_m: 0\n", {"slam2d.max_correction_translation_m"}},
      {"slam2d:\n  size_exp: 30\n", {"slam2d.size_exp = 30", "[6, 16]"}},
      {"slam2d:\n  min_range_m: 40\n", {"slam2d.max_range_m = 30", "> slam2d.min_range_m (40)"}},
      {"slam2d:\n  icp_kernel_min_m: 0.2\n", {"slam2d.icp_kernel_start_m", "icp_kernel_min_m"}},
      {"pipeline:\n  queue_capacity: 0\n", {"pipeline.queue_capacity = 0", "[1, 1024]"}},
      {"pipeline:\n  live_backlog: 8\n", {"pipeline.queue_capacity = 8", "pipeline.live_backlog"}},
      {"pipeline:\n  overload: fast\n", {"pipeline.overload = fast", "auto, drop, wait"}},
      {"logging:\n  level: loud\n", {"logging.level = loud", "one of trace, debug, info"}},
      // The service's keys (issue 5).
      {"mode: robot\n", {"mode = robot", "one of scanner, replay, sim"}},
      {"mode:\n  scanner: true\n", {"mode", "not a map"}},
      {"record: sometimes\n", {"record = sometimes", "true or false"}},
      {"recrd: true\n", {"unknown key 'recrd'"}},
      {"replay:\n  speed: 0\n", {"replay.speed = 0", "(0, 1000]"}},
      {"replay:\n  loop: 1\n", {"replay.loop = 1", "true or false"}},
      {"sim:\n  scene: \"\"\n", {"sim.scene", "bundled scene or a scene file"}},
      {"sim:\n  speed: 500\n", {"sim.speed = 500", "(0, 100]"}},
      {"http:\n  port: 65536\n", {"http.port = 65536", "[0, 65535]"}},
      {"http:\n  address: \"\"\n", {"http.address", "IP address"}},
      {"http:\n  token: \"a b\"\n", {"http.token", "must not contain spaces"}},
      {"http:\n  max_header_bytes: 10\n", {"http.max_header_bytes = 10", "[1024, 1048576]"}},
      {"http:\n  max_connections: 0\n", {"http.max_connections = 0"}},
      {"http:\n  rate_limit_per_s: -1\n", {"http.rate_limit_per_s = -1"}},
      {"http:\n  live_map_rate_hz: 0\n", {"http.live_map_rate_hz = 0", "(0, 50]"}},
      {"http:\n  live_queue_frames: 0\n", {"http.live_queue_frames = 0"}},
      {"http:\n  enabled: on\n", {"http.enabled = on", "true or false"}},
      {"http:\n  prot: 1\n", {"unknown key 'http.prot'"}},
      {"checkpoint:\n  interval_s: -1\n", {"checkpoint.interval_s = -1", "[0, 86400]"}},
      {"checkpoint:\n  resume: maybe\n", {"checkpoint.resume = maybe"}},
      {"recording:\n  max_file_bytes: 10\n", {"recording.max_file_bytes = 10"}},
      {"recording:\n  max_files: 0\n", {"recording.max_files = 0"}},
      {"watchdog:\n  stall_limit_s: 0\n", {"watchdog.stall_limit_s = 0", "(0, 3600]"}},
      {"logging:\n  target: syslog\n", {"logging.target = syslog", "auto, journal, terminal"}},
      // Not YAML.
      {"slam2d: {cell_size_m: 1\n", {"line "}},
  };
  for (const BadCase& c : cases) {
    const std::string message = parse_error(c.yaml);
    ASSERT_FALSE(message.empty()) << c.yaml;
    EXPECT_THAT(message, StartsWith("test.yaml: ")) << c.yaml;
    EXPECT_THAT(message, Not(HasSubstr("\n"))) << c.yaml;
    for (const std::string& part : c.expected) EXPECT_THAT(message, HasSubstr(part)) << c.yaml;
  }
}

TEST(ConfigTest, OverridesSetAndValidate) {
  Config c;
  apply_override(c, "prefilter2d.ransac_threshold_m", "0.05");
  EXPECT_EQ(c.pipeline.prefilter.ransac_threshold_m, 0.05f);
  apply_assignment(c, "slam2d.coarse_search=always");
  EXPECT_EQ(c.pipeline.slam.registration.coarse, slam::CoarseSearchMode::kAlways);
  apply_assignment(c, "scanner.port=0x2AB4");  // YAML 1.2 hex
  EXPECT_EQ(c.scanner.port, 10932);
  apply_assignment(c, "scanner.connect_timeout_ms=+500");
  EXPECT_EQ(c.scanner.connect_timeout.count(), 500);

  const std::string before = dump_config(c);
  try {
    apply_override(c, "prefilter2d.ransac_threshold_m", "-1");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "--set: prefilter2d.ransac_threshold_m = -1: must be in (0, 1]");
  }
  EXPECT_EQ(dump_config(c), before);  // unchanged after an error
  EXPECT_THROW(apply_override(c, "slam2d.max_range_m", "0.0"), ConfigError);
  EXPECT_THROW(apply_override(c, "pipeline.live_backlog", "8"), ConfigError);  // relation
  EXPECT_THROW(apply_override(c, "slam2d", "1"), ConfigError);                 // a group
  EXPECT_THROW(apply_assignment(c, "slam2d.cell_size_m"), ConfigError);        // no '='
  try {
    apply_assignment(c, "prefilter2d.ransac_treshold_m=0.05");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), StartsWith("--set: unknown key 'prefilter2d.ransac_treshold_m'"));
  }
  EXPECT_EQ(dump_config(c), before);
}

TEST(ConfigTest, StartupConfigAppliesFileThenSetsInOrder) {
  const Config c = startup_config(
      kShipped, {"slam2d.max_range_m=20", "slam2d.max_range_m=25", "pipeline.filters=false"});
  EXPECT_EQ(c.pipeline.slam.max_range, 25.0f);
  EXPECT_FALSE(c.pipeline.filters);
  EXPECT_THROW(startup_config(kSource / "no-such.yaml", {}), ConfigError);
}

// Runs a shell command; returns its exit status and combined output.
std::pair<int, std::string> run(const std::string& command) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, ""};
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

class RefmapdConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("refmap-config-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  const std::string refmapd_ = REFMAP_BIN_DIR "/refmapd";
  std::filesystem::path dir_;
};

TEST_F(RefmapdConfigTest, BadConfigFileExitsWithOneLineNamingTheKey) {
  const std::string file = write("bad.yaml", "slam2d:\n  max_correction_sin_rotation: 2\n");
  const auto [status, output] = run(refmapd_ + " --config " + file + " --replay nothing.cap");
  EXPECT_EQ(status, 2);
  EXPECT_THAT(output, HasSubstr(file + ": slam2d.max_correction_sin_rotation = 2: must be in"));
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;

  const std::string typo = write("typo.yaml", "pipeline:\n  queue_capacty: 8\n");
  const auto [typo_status, typo_output] = run(refmapd_ + " --config " + typo + " --replay x");
  EXPECT_EQ(typo_status, 2);
  EXPECT_THAT(typo_output, HasSubstr("unknown key 'pipeline.queue_capacty'"));
}

TEST_F(RefmapdConfigTest, SetAndFlagsOverrideTheFile) {
  const auto [bad_status, bad_output] =
      run(refmapd_ + " --config " + kShipped.string() + " --set logging.level=loud --replay x");
  EXPECT_EQ(bad_status, 2);
  EXPECT_THAT(bad_output, HasSubstr("--set: logging.level = loud"));

  const std::string file = write("good.yaml", "pipeline:\n  overload: wait\n");
  const auto [status, output] =
      run(refmapd_ + " --config " + file + " --set slam2d.cell_size_m=0.015 --overload drop" +
          " --filters off --print-config");
  EXPECT_EQ(status, 0) << output;
  EXPECT_THAT(output, HasSubstr("cell_size_m: 0.015\n"));
  EXPECT_THAT(output, HasSubstr("overload: drop\n"));
  EXPECT_THAT(output, HasSubstr("filters: false\n"));
}

}  // namespace
TEST_F(RefmapdConfigTest, BadServiceFlagsExitWithOneLineNamingThem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--mode robot", "--mode: mode = robot: must be one of scanner, replay, sim"},
      {"--http localhost", "--http must be ADDR:PORT or off, not 'localhost'"},
      {"--http 127.0.0.1:99999", "--http must be ADDR:PORT or off"},
      {"--mode sim --replay x.cap", "--mode sim contradicts the source flag given"},
      {"--scanner a:1 --replay x.cap", "give one of --scanner (or --live) and --replay"},
      {"--mode sim --set http.port=-1", "--set: http.port = -1"},
      {"--mode sim --set checkpoint.resume=yes", "--set: checkpoint.resume = yes: must be true or false"},
      {"--mode sim --set sim.speed=0", "--set: sim.speed = 0: must be in (0, 100]"},
      {"--mode sim --set htp.port=1", "unknown key 'htp.port'"},
  };
  for (const auto& [flags, expected] : cases) {
    const auto [status, output] = run(refmapd_ + " " + flags + " --print-config");
    EXPECT_EQ(status, 2) << flags << "\n" << output;
    EXPECT_THAT(output, HasSubstr(expected)) << flags;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
  }
}

}  // namespace refmap::daemon
