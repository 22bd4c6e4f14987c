// refmapd with the spun scanner (issue 7), end to end over real parts: refmap-sim serving the
// room-mirror-3d scene over loopback TCP (constant-rate rig), and refmapd driving refmap-sim's
// emulated Dynamixel over a real pty (--motor-pty). Checked over real HTTP against the scene's
// geometry: map3d.bt parses with OctoMap's own reader and its occupied voxels lie on the room's
// walls, floor and ceiling; cloud.pcd's header announces what it carries; bad queries, 3D off,
// a 3D map not there yet and unknown 3D keys are refused with a reason.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <boost/beast/websocket.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "tests/daemon/refmapd_e2e.hpp"

namespace {

using namespace refmap::testing::refmapd_e2e;
using ::testing::HasSubstr;

const fs::path kScene = fs::path(REFMAP_SOURCE_DIR) / "config/scenes/room-mirror-3d.yaml";

// room-mirror-3d in refmapd's map frame: the map's origin is the scanner's first horizontal pose,
// the robot's start (3, 2.5) in the scene, on the floor (the rig's axis point is 0.5 m above it,
// the default rig.mount). The room is the box [0, 6] x [0, 5] x [0, 2.6] in the scene.
constexpr double kRoomMin[3] = {-3.0, -2.5, 0.0};
constexpr double kRoomMax[3] = {3.0, 2.5, 2.6};
// Mirror 1 (leaning on the door) in the map frame: its centre.
constexpr double kMirrorCentre[3] = {5.9575 - 3.0, 2.5 - 2.5, 0.2031};

// How long a 3D run may take to reach a status (wait_status): longer than a 2D run's default.
constexpr std::chrono::seconds kStatusWait3d = 90s;

// Distance of p to the nearest of the room's six faces.
double distance_to_room_surface(const octomap::point3d& p) {
  double best = 1e9;
  for (int axis = 0; axis < 3; ++axis) {
    best = std::min({best, std::abs(p(axis) - kRoomMin[axis]), std::abs(p(axis) - kRoomMax[axis])});
  }
  return best;
}

struct Occupancy {
  std::size_t occupied = 0, on_surfaces = 0, outside = 0;
};

// Every occupied leaf, at its centre: how many lie within `tolerance` of a room surface and how
// many outside the room grown by it (what a mirror's phantoms would be).
Occupancy classify(const octomap::OcTree& tree, double tolerance) {
  Occupancy o;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    ++o.occupied;
    if (distance_to_room_surface(c) <= tolerance) ++o.on_surfaces;
    for (int axis = 0; axis < 3; ++axis) {
      if (c(axis) < kRoomMin[axis] - tolerance || c(axis) > kRoomMax[axis] + tolerance) {
        ++o.outside;
        break;
      }
    }
  }
  return o;
}

std::unique_ptr<octomap::OcTree> read_bt(const std::string& bytes) {
  std::istringstream in(bytes);
  auto tree = std::make_unique<octomap::OcTree>(0.1);
  if (!tree->readBinary(in)) return nullptr;
  return tree;
}

// The PCD header's fields (up to DATA) and where the data starts.
struct PcdHeader {
  std::map<std::string, std::string> fields;
  std::size_t data_offset = 0;
};
PcdHeader parse_pcd_header(const std::string& bytes) {
  PcdHeader h;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) break;
    const std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.empty() || line[0] == '#') continue;
    const std::size_t space = line.find(' ');
    h.fields[line.substr(0, space)] = space == std::string::npos ? "" : line.substr(space + 1);
    if (line.rfind("DATA", 0) == 0) {
      h.data_offset = pos;
      break;
    }
  }
  return h;
}

class Refmapd3dTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refmap-3d-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  std::unique_ptr<ChildProcess> start_sim(const fs::path& scene, std::vector<std::string> flags, unsigned short& port) {
    const fs::path port_file = dir_ / "sim.port";
    std::vector<std::string> argv = {kBin + "/refmap-sim", "--scene", scene.string(), "--listen", "127.0.0.1:0",
                                     "--port-file", port_file.string(), "--quiet"};
    argv.insert(argv.end(), flags.begin(), flags.end());
    auto sim = std::make_unique<ChildProcess>(argv, dir_ / "sim.log");
    for (int i = 0; i < 1500 && !fs::exists(port_file); ++i) std::this_thread::sleep_for(10ms);
    port = 0;
    std::ifstream(port_file) >> port;
    return sim;
  }

  std::unique_ptr<ChildProcess> start_refmapd(std::vector<std::string> flags, const std::string& log = "refmapd.log") {
    flags.insert(flags.begin(), kBin + "/refmapd");
    return std::make_unique<ChildProcess>(flags, dir_ / log);
  }

  fs::path dir_;
};

TEST_F(Refmapd3dTest, ConstantRateRoomServesAnOctoMapOnTheWallsAndItsClouds) {
  unsigned short sim_port = 0;
  auto sim = start_sim(kScene, {"--speed", "0", "--once"}, sim_port);
  ASSERT_GT(sim_port, 0) << sim->log();
  const unsigned short port = free_tcp_port();
  // Backpressure (--overload wait): refmap-sim at --speed 0 serves as fast as refmapd reads, and
  // every scan reaches the 3D stage; the rig angle comes from the scans' sensor stamps.
  auto refmapd = start_refmapd({"--scanner", "127.0.0.1:" + std::to_string(sim_port), "--stop-on-disconnect",
                                "--keep-serving", "--overload", "wait", "--http", "127.0.0.1:" + std::to_string(port),
                                "--output-dir", (dir_ / "out").string(), "--set", "rig.enabled=true", "--set",
                                "rig.angle_source=constant_rate"});
  // 14 s of scene at 10 rpm: four whole half turns and a part. When the source ends the
  // pipelines are finished (the last sweeps, the final Post-Filter run, the outputs) and then the
  // final maps are served (--keep-serving): the same as the run writes.
  const auto status = wait_status(port, [](const nlohmann::json& s) {
    return s["finished"] == true && s.contains("map3d") && s["map3d"]["final"] == true;
  }, kStatusWait3d);
  ASSERT_FALSE(status.is_null()) << refmapd->log();
  EXPECT_EQ(status["rig"]["enabled"], true);
  EXPECT_EQ(status["rig"]["angle_source"], "constant_rate");
  EXPECT_FALSE(status.contains("motor"));
  EXPECT_EQ(status["map3d"]["scans_dropped"], 0);
  EXPECT_GT(status["map3d"]["horizontal_forwarded"].get<int>(), 0);  // the 2D pipeline localises
  EXPECT_GT(status["counters"]["scans_processed"].get<int>(), 0);
  EXPECT_GE(status["map3d"]["postfilter_runs"].get<int>(), 1);  // the final run, before serving
  EXPECT_EQ(status["map3d"]["pose_timeouts"], 0);
  const std::string served_objects = http_get(port, "/api/v1/objects").body;

  // map3d.bt: OctoMap's own reader; the occupied voxels are the room's surfaces.
  HttpReply bt = http_get(port, "/api/v1/map3d.bt");
  ASSERT_EQ(bt.status, 200) << bt.body;
  EXPECT_EQ(bt.headers["Content-Type"], "application/octet-stream");
  const auto tree = read_bt(bt.body);
  ASSERT_NE(tree, nullptr);
  EXPECT_DOUBLE_EQ(tree->getResolution(), 0.025);
  const Occupancy o = classify(*tree, 0.10);
  ASSERT_GT(o.occupied, 10000u);
  EXPECT_GT(static_cast<double>(o.on_surfaces), 0.95 * static_cast<double>(o.occupied))
      << o.on_surfaces << " of " << o.occupied;
  // Phantoms behind the mirrors lie outside the room; few: the mirrors are small, and the final
  // Post-Filter run has cleared behind them.
  EXPECT_LT(static_cast<double>(o.outside), 0.05 * static_cast<double>(o.occupied));

  // cloud.pcd: the map's occupied voxel centres (default) and the latest sweep.
  HttpReply map_cloud = http_get(port, "/api/v1/cloud.pcd");
  ASSERT_EQ(map_cloud.status, 200) << map_cloud.body;
  PcdHeader mh = parse_pcd_header(map_cloud.body);
  EXPECT_EQ(mh.fields["VERSION"], "0.7");
  EXPECT_EQ(mh.fields["FIELDS"], "x y z intensity label");
  EXPECT_EQ(mh.fields["DATA"], "binary");
  const std::size_t map_points = std::stoul(mh.fields["POINTS"]);
  EXPECT_EQ(mh.fields["WIDTH"], mh.fields["POINTS"]);
  EXPECT_EQ(std::to_string(map_points), map_cloud.headers["X-Points"]);
  EXPECT_EQ(map_cloud.body.size() - mh.data_offset, map_points * 20);  // 4 x F32 + U32
  EXPECT_GT(map_points, 0u);
  HttpReply sweep_cloud = http_get(port, "/api/v1/cloud.pcd?source=sweep");
  ASSERT_EQ(sweep_cloud.status, 200);
  PcdHeader sh = parse_pcd_header(sweep_cloud.body);
  const std::size_t sweep_points = std::stoul(sh.fields["POINTS"]);
  EXPECT_GT(sweep_points, 10000u);  // a half turn of 1081-beam lines
  EXPECT_EQ(sweep_cloud.body.size() - sh.data_offset, sweep_points * 20);

  HttpReply bad = http_get(port, "/api/v1/cloud.pcd?source=octree");
  EXPECT_EQ(bad.status, 400);
  const auto bad_json = nlohmann::json::parse(bad.body, nullptr, false);
  EXPECT_EQ(bad_json["error"], "bad_query");
  EXPECT_THAT(bad_json["reason"].get<std::string>(), HasSubstr("source must be map"));

  // The live WebSocket greets with the current 3D snapshot.
  {
    namespace beast = boost::beast;
    boost::asio::io_context io;
    beast::websocket::stream<beast::tcp_stream> ws(io);
    beast::get_lowest_layer(ws).connect(
        boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
    ws.handshake("127.0.0.1", "/api/v1/live");
    nlohmann::json map3d;
    for (int i = 0; i < 10 && map3d.is_null(); ++i) {
      beast::flat_buffer b;
      beast::get_lowest_layer(ws).expires_after(10s);
      ws.read(b);
      const auto j = nlohmann::json::parse(beast::buffers_to_string(b.data()), nullptr, false);
      if (!j.is_discarded() && j["type"] == "map3d") map3d = j;
    }
    ASSERT_FALSE(map3d.is_null());
    EXPECT_GE(map3d["sweeps"].get<int>(), 3);
    EXPECT_GT(map3d["occupied_voxels"].get<std::size_t>(), 0u);
    EXPECT_TRUE(map3d["objects"].is_array());
    beast::error_code ec;
    ws.close(beast::websocket::close_code::normal, ec);
  }

  refmapd->signal(SIGTERM);
  const auto code = refmapd->wait(60s);
  ASSERT_TRUE(code.has_value()) << refmapd->log();
  EXPECT_EQ(*code, 0) << refmapd->log();

  // The output directory: the final map (after the last Post-Filter run) and its cloud.
  // What was served after the source ended is the run's final map and objects.
  EXPECT_TRUE(read_file(dir_ / "out/map3d.bt") == bt.body) << "served map differs from out/map3d.bt";
  const auto run_json = nlohmann::json::parse(read_file(dir_ / "out/run.json"));
  EXPECT_EQ(run_json["stats3d"]["sweeps"], status["map3d"]["sweeps"]);
  EXPECT_EQ(run_json["stop_reason"], "source ended");
  EXPECT_EQ(nlohmann::json::parse(served_objects)["objects3d"],
            nlohmann::json::parse(read_file(dir_ / "out/objects.json"))["objects3d"]);
  const auto final_tree = read_bt(read_file(dir_ / "out/map3d.bt"));
  ASSERT_NE(final_tree, nullptr);
  const Occupancy f = classify(*final_tree, 0.10);
  EXPECT_GT(static_cast<double>(f.on_surfaces), 0.95 * static_cast<double>(f.occupied));
  const std::string pcd = read_file(dir_ / "out/cloud.pcd");
  PcdHeader fh = parse_pcd_header(pcd);
  EXPECT_EQ(pcd.size() - fh.data_offset, std::stoul(fh.fields["POINTS"]) * 20);
  EXPECT_GT(std::stoul(fh.fields["POINTS"]), 10000u);
  // objects.json carries the 3D objects with their corners; mirror 1 is among them.
  const auto objects = nlohmann::json::parse(read_file(dir_ / "out/objects.json"));
  ASSERT_TRUE(objects["objects3d"].is_array());
  bool mirror_found = false;
  for (const auto& obj : objects["objects3d"]) {
    ASSERT_EQ(obj["corners"].size(), 4u);
    double c[3] = {0, 0, 0};
    for (const auto& corner : obj["corners"]) {
      for (int i = 0; i < 3; ++i) c[i] += corner[static_cast<std::size_t>(i)].get<double>() / 4.0;
    }
    const double d = std::hypot(c[0] - kMirrorCentre[0], c[1] - kMirrorCentre[1], c[2] - kMirrorCentre[2]);
    mirror_found |= d < 0.10;
  }
  EXPECT_TRUE(mirror_found) << objects["objects3d"].dump();
}

// A map3d request waits for the next sweep's encoding (http.map3d_wait_s, 10 s by default). A
// sweep of a simulation slowed by scaled_speed() takes the factor longer, so the wait follows it
// (within the key's range), or a sanitizer build gets the documented 503 "try again".
std::string map3d_wait_for_a_sweep() {
  return "http.map3d_wait_s=" + std::to_string(std::min(60.0, 10.0 * refmap::testing::timeout_scale()));
}

TEST_F(Refmapd3dTest, MotorOverARealPtyTurnsTheRigAndStopsWithTorqueOff) {
  const unsigned short port = free_tcp_port();
  // Mode sim: refmapd starts refmap-sim with --motor-pty and drives its emulated servo. The 2 s
  // bus watchdog keeps a starved emulator thread on a loaded machine from stopping the rig
  // (docs/motor.md, "Emulator").
  auto refmapd = start_refmapd({"--mode", "sim", "--scene", kScene.string(), "--speed", "1", "--state-dir",
                                (dir_ / "state").string(), "--http", "127.0.0.1:" + std::to_string(port),
                                "--output-dir", (dir_ / "out").string(), "--set", "rig.enabled=true", "--set",
                                "motor.bus_watchdog_ms=2000", "--set", map3d_wait_for_a_sweep()});
  // Half a turn at 10 rpm is 3 s: the first sweep is mapped a few seconds after the rig starts.
  const auto status = wait_status(port, [](const nlohmann::json& s) {
    return s.contains("map3d") && s["map3d"]["version"].get<int>() >= 1 && s.contains("motor") &&
           s["motor"]["state"] == "running";
  }, kStatusWait3d);
  ASSERT_FALSE(status.is_null()) << refmapd->log();
  EXPECT_EQ(status["rig"]["angle_source"], "motor");
  EXPECT_EQ(status["motor"]["model_number"], 1020);  // the emulated XM430-W350
  EXPECT_GE(status["motor"]["sessions"].get<int>(), 1);
  EXPECT_GT(status["motor"]["readings"].get<int>(), 50);
  EXPECT_EQ(status["motor"]["start_failures"], 0);
  EXPECT_GT(status["map3d"]["motor_readings"].get<int>(), 0);
  EXPECT_THAT(status["motor"]["device"].get<std::string>(), HasSubstr("motor.pty"));
  // The rig has turned: the angle grows at about 10 rpm (1.05 rad/s), not stands.
  EXPECT_GT(status["motor"]["angle_rad"].get<double>(), 1.0);

  HttpReply metrics = http_get(port, "/metrics");
  EXPECT_THAT(metrics.body, HasSubstr("refmap_motor_running 1"));
  EXPECT_THAT(metrics.body, HasSubstr("refmap_3d_sweeps_total"));

  HttpReply bt = http_get(port, "/api/v1/map3d.bt");
  ASSERT_EQ(bt.status, 200);
  const auto tree = read_bt(bt.body);
  ASSERT_NE(tree, nullptr);
  const Occupancy o = classify(*tree, 0.10);
  ASSERT_GT(o.occupied, 1000u);
  // The rig angle comes from the motor's host-time readings here (not the scene's clock): the
  // walls still come out where they are.
  EXPECT_GT(static_cast<double>(o.on_surfaces), 0.9 * static_cast<double>(o.occupied))
      << o.on_surfaces << " of " << o.occupied;

  refmapd->signal(SIGTERM);
  const auto code = refmapd->wait(60s);
  ASSERT_TRUE(code.has_value()) << refmapd->log();
  EXPECT_EQ(*code, 0) << refmapd->log();
  EXPECT_THAT(refmapd->log(), HasSubstr("motor stopped (torque off)"));
  EXPECT_FALSE(fs::exists(dir_ / "state/sim/motor.pty"));  // refmap-sim removed its link at exit
  EXPECT_TRUE(fs::exists(dir_ / "out/map3d.bt"));
}

TEST_F(Refmapd3dTest, ThreeDOffAndNotYetAreRefusedWithAReason) {
  // 3D off (the default): a 2D run, and the 3D resources say why they are missing.
  unsigned short sim_port = 0;
  auto sim = start_sim(fs::path(REFMAP_SOURCE_DIR) / "config/scenes/corridor-glass.yaml", {"--speed", "0", "--once"},
                       sim_port);
  ASSERT_GT(sim_port, 0);
  const unsigned short port = free_tcp_port();
  auto off = start_refmapd({"--scanner", "127.0.0.1:" + std::to_string(sim_port), "--stop-on-disconnect",
                            "--keep-serving", "--http", "127.0.0.1:" + std::to_string(port)},
                           "off.log");
  const auto status =
      wait_status(port, [](const nlohmann::json& s) { return !s["map"].is_null(); }, kStatusWait3d);
  ASSERT_FALSE(status.is_null()) << off->log();
  EXPECT_EQ(status["rig"]["enabled"], false);
  EXPECT_FALSE(status.contains("map3d"));
  for (const std::string target : {"/api/v1/map3d.bt", "/api/v1/cloud.pcd", "/api/v1/cloud.pcd?source=sweep"}) {
    HttpReply r = http_get(port, target);
    EXPECT_EQ(r.status, 404) << target;
    const auto j = nlohmann::json::parse(r.body, nullptr, false);
    EXPECT_EQ(j["error"], "no_3d") << target;
    EXPECT_THAT(j["reason"].get<std::string>(), HasSubstr("rig.enabled")) << target;
  }
  EXPECT_FALSE(nlohmann::json::parse(http_get(port, "/api/v1/objects").body).contains("objects3d"));
  off->signal(SIGTERM);
  EXPECT_EQ(off->wait(60s), std::optional<int>(0)) << off->log();

  // 3D on, but no scanner answers yet: no sweep, so 503 with the reason.
  const unsigned short port2 = free_tcp_port();
  const unsigned short nobody = free_tcp_port();
  auto waiting = start_refmapd({"--scanner", "127.0.0.1:" + std::to_string(nobody), "--http",
                                "127.0.0.1:" + std::to_string(port2), "--set", "rig.enabled=true", "--set",
                                "rig.angle_source=constant_rate"},
                               "waiting.log");
  const auto up =
      wait_status(port2, [](const nlohmann::json& s) { return s.contains("map3d"); }, kStatusWait3d);
  ASSERT_FALSE(up.is_null()) << waiting->log();
  EXPECT_EQ(up["map3d"]["version"], 0);
  for (const std::string target : {"/api/v1/map3d.bt", "/api/v1/cloud.pcd"}) {
    HttpReply r = http_get(port2, target);
    EXPECT_EQ(r.status, 503) << target;
    const auto j = nlohmann::json::parse(r.body, nullptr, false);
    EXPECT_EQ(j["error"], "no_map3d") << target;
    EXPECT_THAT(j["reason"].get<std::string>(), HasSubstr("first sweep")) << target;
  }
  // A bad query is refused before anything else.
  EXPECT_EQ(http_get(port2, "/api/v1/cloud.pcd?source=").status, 400);
  waiting->signal(SIGTERM);
  EXPECT_EQ(waiting->wait(60s), std::optional<int>(0)) << waiting->log();
}

TEST_F(Refmapd3dTest, UnknownOrBadThreeDKeysStopStartUpNamingThem) {
  struct Case {
    std::vector<std::string> flags;
    std::string message;
  };
  std::ofstream(dir_ / "bad.yaml") << "rig:\n  enabled: true\n  tilt: 0.1\n";
  const std::vector<Case> cases = {
      {{"--set", "prefilter3d.outlier_radius=0.1"},
       "refmapd: --set: unknown key 'prefilter3d.outlier_radius' (did you mean 'prefilter3d.outlier_radius_m'?)"},
      {{"--config", (dir_ / "bad.yaml").string()},
       "refmapd: " + (dir_ / "bad.yaml").string() + ": unknown key 'rig.tilt'"},
      {{"--set", "rig.mount=[0, 0, 9]"}, "refmapd: --set: rig.mount = [0, 0, 9]: must be at most 5 m long"},
      {{"--set", "motor.bus_watchdog_ms=510"}, "refmapd: --set: motor.bus_watchdog_ms = 510: must be a multiple of 20"},
      {{"--set", "map3d.prob_miss=0.6"}, "refmapd: --set: map3d.prob_miss = 0.6: must be in (0, 0.5)"},
      {{"--set", "rig.angle_source=laser"}, "rig.angle_source = laser: must be one of motor, constant_rate"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> flags = {"--scanner", "127.0.0.1:9", "--http", "off"};
    flags.insert(flags.end(), c.flags.begin(), c.flags.end());
    auto refmapd = start_refmapd(flags, "bad.log");
    const auto code = refmapd->wait(30s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 2) << refmapd->log();
    EXPECT_THAT(refmapd->log(), HasSubstr(c.message));
  }
}

}  // namespace
