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

#include "drivers/motor/dynamixel_options.hpp"
#include "drivers/scip/client.hpp"
#include "pipeline/loop_closure.hpp"
#include "pipeline/pipeline2d.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "pipeline/postfilter/postfilter_options.hpp"

namespace refmap::daemon {

// One line: "<source>: <dotted.key> = <value>: <what is allowed>" (or "... unknown key '...'").
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where the scans come from (key `mode`).
enum class Mode : std::uint8_t { Scanner, Replay, Sim };

struct ReplayConfig {  // replay.*
  std::string file;    // capture (docs/capture-format.md) or plain SCIP byte file
  bool paced = false;  // true: at the recorded times; false: as fast as the pipeline takes them (lossless)
  double speed = 1.0;  // paced: recorded seconds per host second
  bool loop = false;   // start again at the end
};

struct SimConfig {                      // sim.*: refmapd spawns refmap-sim and streams from it
  std::string scene = "corridor-glass";  // a bundled scene's name, or a scene file
  double speed = 1.0;                    // scene seconds per host second
  bool loop = true;                      // repeat the trajectory
  std::string binary;                    // refmap-sim to run; empty: next to refmapd, then PATH
};

struct HttpConfig {  // http.*: the live map server (docs/api.md)
  bool enabled = true;
  std::string address = "127.0.0.1";  // loopback only unless configured
  std::uint16_t port = 8080;          // 0: any free port (logged, and in the status)
  std::string token;                  // bearer token for POST endpoints; empty: none required
  // Serving a non-loopback address without a token is refused at start unless this is true.
  bool allow_unauthenticated = false;
  std::vector<std::string> allowed_origins;  // browser origins allowed to POST and read (CORS)
  std::uint32_t max_header_bytes = 8192;
  std::uint32_t max_body_bytes = 65536;
  std::uint32_t max_connections = 64;
  std::uint32_t max_connections_per_address = 16;  // HTTP + WebSocket from one client address
  double request_head_timeout_s = 5.0;  // the request line and headers must arrive within this
  double idle_timeout_s = 30.0;         // a kept-alive connection may idle this long
  double rate_limit_per_s = 50.0;  // requests per client address, token bucket
  double rate_burst = 100.0;
  double live_map_rate_hz = 1.0;  // WebSocket map updates
  std::uint32_t live_queue_frames = 64;
  std::uint32_t live_drop_limit = 256;
  // GET map3d.bt / cloud.pcd?source=map wait at most this long for the 3D stage's next
  // publication to carry the map's encoding (s, [0, 60]; 0: serve the newest one made at once).
  double map3d_wait_s = 10.0;
};

struct PostFilterConfig {  // postfilter.* (issue 6)
  bool enabled = true;       // keep the scan history and classify mirrors and glass
  bool loop_closure = true;  // a loop closure starts the filter chain
  bool map_update = true;    // classified objects update the map
  pipeline::postfilter::PostFilterOptions filter;  // postfilter2d.* (appendix A.5.3)
  pipeline::LoopClosureOptions loop;               // loop_closure.* (appendix A.4)
  slam::MapUpdateOptions update;                   // map_update.* (docs/map-update.md)
};

struct CheckpointConfig {   // checkpoint.*, in state_dir
  double interval_s = 60.0;  // 0: on shutdown only
  bool resume = false;       // start from the last checkpoint
};

struct RecordingConfig {  // recording.*, with `record: true`, in state_dir/recordings
  std::uint64_t max_file_bytes = 256ull << 20;
  std::uint32_t max_files = 8;
};

struct Config {
  Mode mode = Mode::Scanner;  // mode
  std::string state_dir;      // state_dir: checkpoints, recordings; empty: none kept
  bool record = false;        // record: capture the live session (issue 2 format), rotated
  ReplayConfig replay;
  SimConfig sim;
  HttpConfig http;
  PostFilterConfig postfilter;
  CheckpointConfig checkpoint;
  RecordingConfig recording;
  std::string log_target = "auto";  // logging.target: auto | journal | terminal
  double watchdog_stall_s = 5.0;    // watchdog.stall_limit_s: a stage busy this long = wedged
  scip::ClientOptions scanner;           // scanner.*
  pipeline::Pipeline2dOptions pipeline;  // prefilter2d.*, slam2d.*, pipeline.* (not .overload)
  // pipeline.overload: nullopt ("auto") = DropOldest live, Backpressure on replay. Resolved
  // into pipeline.overload by the front end, which knows the source.
  std::optional<pipeline::OverloadPolicy> overload;
  std::string log_level = "info";  // logging.level: an spdlog level name

  // Issue 7: the spun scanner. rig.enabled false (the default): the 2D path runs alone and
  // nothing of the 3D stage (PCL, OctoMap, the motor) is created.
  bool rig_enabled = false;       // rig.enabled: scans go to Pipeline3d, which feeds the 2D pipeline
  motor::DynamixelOptions motor;  // motor.* (docs/motor.md); with rig.angle_source: motor
  // rig.* (angle source, rpm, extrinsics), sweep.*, prefilter3d.*, map3d.*, pipeline3d.*; its
  // filters and overload follow pipeline.filters and the resolved pipeline.overload.
  pipeline::Pipeline3dOptions pipeline3d;
};

// The start-up checks that involve the machine's exposure rather than one key's range: a
// non-loopback http.address without http.token (unless http.allow_unauthenticated). One line
// naming the key, or nullopt. Run after every source of configuration has been applied.
std::optional<std::string> exposure_problem(const Config& config);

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

// One key's value in its text form (as the file would have it); throws ConfigError for an
// unknown key.
std::string config_value(const Config& config, std::string_view dotted_key);

// Keys SIGHUP applies to a running refmapd; every other changed key needs a restart.
bool reloadable_key(std::string_view dotted_key);
// The keys whose values differ between two configurations, in file order.
std::vector<std::string> changed_keys(const Config& before, const Config& after);

const char* to_string(Mode mode);
const char* to_string(pipeline::RigAngleSource source);

}  // namespace refmap::daemon
