// The trajectory in TUM format (trajectory.tum and GET /api/v1/trajectory?format=tum) and
// map.yaml's plain decimals, from a real refmapd run in sim mode: each TUM line is checked
// against the same pose of the JSON trajectory, converted here (yaw -> quaternion about z).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "tests/daemon/refmapd_e2e.hpp"

namespace {

using namespace refmap::testing::refmapd_e2e;

struct TumPose {
  double t, tx, ty, tz, qx, qy, qz, qw;
};

// Exactly eight numbers a line, nothing else (what evo's TUM reader wants).
std::vector<TumPose> parse_tum(const std::string& text) {
  std::vector<TumPose> poses;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream in(line);
    TumPose p{};
    in >> p.t >> p.tx >> p.ty >> p.tz >> p.qx >> p.qy >> p.qz >> p.qw;
    EXPECT_TRUE(in && (in >> std::ws).eof()) << "not a TUM line: '" << line << "'";
    poses.push_back(p);
  }
  EXPECT_TRUE(text.empty() || text.back() == '\n');
  return poses;
}

// Each TUM pose is the JSON pose: same time (s), position, and the rotation by yaw about z.
void expect_same_poses(const std::vector<TumPose>& tum, const nlohmann::json& json_poses) {
  ASSERT_LE(tum.size(), json_poses.size());
  for (std::size_t i = 0; i < tum.size(); ++i) {
    const nlohmann::json& j = json_poses[i];
    const double yaw = j["yaw"].get<double>();
    // A double holds a Unix time in seconds to ~0.3 us: the JSON side limits the comparison.
    EXPECT_NEAR(tum[i].t, j["time"].get<double>(), 1e-6) << i;
    EXPECT_NEAR(tum[i].tx, j["x"].get<double>(), 1e-6) << i;
    EXPECT_NEAR(tum[i].ty, j["y"].get<double>(), 1e-6) << i;
    EXPECT_EQ(tum[i].tz, 0.0);
    EXPECT_EQ(tum[i].qx, 0.0);
    EXPECT_EQ(tum[i].qy, 0.0);
    EXPECT_NEAR(tum[i].qz, std::sin(yaw / 2), 1e-8) << i;
    EXPECT_NEAR(tum[i].qw, std::cos(yaw / 2), 1e-8) << i;
    // The quaternion's own angle is the yaw again (mod 2 pi).
    const double back = 2 * std::atan2(tum[i].qz, tum[i].qw);
    EXPECT_NEAR(std::remainder(back - yaw, 2 * M_PI), 0.0, 1e-8) << i;
  }
}

class TrajectoryFormatsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refmap-tum-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  fs::path dir_;
};

TEST_F(TrajectoryFormatsTest, TumFileAndEndpointCarryTheJsonPosesAndMapYamlHasPlainDecimals) {
  const unsigned short port = free_tcp_port();
  ChildProcess refmapd(
      {std::string(REFMAP_BIN_DIR) + "/refmapd", "--mode", "sim", "--speed", scaled_speed(2), "--http",
       "127.0.0.1:" + std::to_string(port), "--output-dir", (dir_ / "out").string()},
      dir_ / "refmapd.log");
  // Until the robot has turned (poses with yaw != 0) and moved.
  nlohmann::json status;
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  while (std::chrono::steady_clock::now() < deadline) {
    const HttpReply r = http_get(port, "/api/v1/status");
    if (r.status == 200) status = nlohmann::json::parse(r.body, nullptr, false);
    if (status.is_object() && status["pose"].is_object() && status["map"].is_object() &&
        std::abs(status["pose"]["yaw"].get<double>()) > 0.05 &&
        status["map"]["scans"].get<int>() > 40) {
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(status.is_object() && status["pose"].is_object()) << refmapd.log();

  // The TUM text first: the trajectory only grows, so the JSON fetched after holds every pose.
  const HttpReply tum = http_get(port, "/api/v1/trajectory?format=tum");
  const HttpReply json = http_get(port, "/api/v1/trajectory");
  ASSERT_EQ(tum.status, 200) << tum.body;
  ASSERT_EQ(json.status, 200);
  EXPECT_EQ(tum.headers.at("Content-Type"), "text/plain; charset=utf-8");
  const auto served = parse_tum(tum.body);
  ASSERT_GT(served.size(), 40u);
  expect_same_poses(served, nlohmann::json::parse(json.body)["poses"]);

  // ?since= as for JSON; an unknown format is refused with the reason.
  const auto since = parse_tum(http_get(port, "/api/v1/trajectory?format=tum&since=10").body);
  ASSERT_GE(since.size(), served.size() - 10);
  EXPECT_EQ(since.front().t, served[10].t);
  const HttpReply bad = http_get(port, "/api/v1/trajectory?format=kitti");
  EXPECT_EQ(bad.status, 400);
  EXPECT_NE(bad.body.find("tum"), std::string::npos) << bad.body;
  EXPECT_EQ(http_get(port, "/api/v1/trajectory?format=json").status, 200);

  const HttpReply served_yaml = http_get(port, "/api/v1/map.yaml");
  refmapd.signal(SIGTERM);
  const auto code = refmapd.wait(30s);
  ASSERT_TRUE(code.has_value()) << refmapd.log();
  ASSERT_EQ(*code, 0) << refmapd.log();

  // The files: every pose of trajectory.json, in order, in trajectory.tum.
  const auto poses = nlohmann::json::parse(read_file(dir_ / "out/trajectory.json"))["poses"];
  const auto written = parse_tum(read_file(dir_ / "out/trajectory.tum"));
  ASSERT_EQ(written.size(), poses.size());
  ASSERT_GE(written.size(), served.size());
  expect_same_poses(written, poses);

  // map.yaml (file and endpoint): map_server's keys, the cell size as written in the configuration.
  const float cell = static_cast<float>(status["map"]["resolution"].get<double>());
  for (const std::string& text : {read_file(dir_ / "out/map.yaml"), served_yaml.body}) {
    const YAML::Node y = YAML::Load(text);
    EXPECT_EQ(y["resolution"].Scalar(), "0.025") << text;
    EXPECT_EQ(y["resolution"].as<float>(), cell);
    EXPECT_EQ(y["mode"].Scalar(), "trinary") << text;
    ASSERT_EQ(y["origin"].size(), 3u) << text;
    for (std::size_t i = 0; i < 2; ++i) {
      const std::string v = y["origin"][i].Scalar();
      EXPECT_EQ(v.find_first_of("eE"), std::string::npos) << v;
      // An origin is a whole number of cells from the grid's origin: at most float rounding off.
      const double cells = std::stod(v) / 0.025;
      EXPECT_NEAR(cells, std::round(cells), 1e-3) << v;
    }
  }
}

}  // namespace
