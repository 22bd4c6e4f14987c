// Issue 6's robustness points end to end: real refmap-sim, refmap-capture, refmapd and
// refmap-eval processes over loopback. Two mirrors in one room are two mirror objects, a room
// without mirror or glass gives no object, and the objects do not depend on when triggers
// arrive. Expected values come from the scenes' ground truth (refmap-eval), not from refmapd.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/daemon/refmapd_e2e.hpp"
#include "tests/support/child_process.hpp"
#include "tests/support/http_get.hpp"
#include "tests/support/timeout_scale.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;
using refmap::testing::ChildProcess;
using refmap::testing::free_tcp_port;
using refmap::testing::http_request;
using refmap::testing::scaled;

using refmap::testing::refmapd_e2e::kBin;
using refmap::testing::refmapd_e2e::kScenes;

json read_json(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return json::parse(s.str(), nullptr, false);
}

class PostFilterE2e : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("refmap-pf-e2e-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // refmap-sim serving `scene` once through, as fast as its client reads (--speed 0), on a free
  // port; `port` is 0 if it did not come up.
  std::unique_ptr<ChildProcess> start_sim(const std::string& scene, unsigned short& port,
                                          const std::vector<std::string>& extra = {}) {
    const fs::path port_file = dir_ / (scene + ".port");
    std::vector<std::string> argv = {kBin + "/refmap-sim", "--scene", (kScenes / (scene + ".yaml")).string(),
                                     "--listen", "127.0.0.1:0", "--port-file", port_file.string(),
                                     "--speed", "0", "--once", "--quiet"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto sim = std::make_unique<ChildProcess>(argv, dir_ / (scene + "-sim.log"));
    port = 0;
    const auto due = std::chrono::steady_clock::now() + scaled(30s);
    while (!fs::exists(port_file) && std::chrono::steady_clock::now() < due) std::this_thread::sleep_for(10ms);
    std::ifstream(port_file) >> port;
    return sim;
  }

  // A batch run of refmapd on `scene` streamed by refmap-sim (lossless: --overload wait, so the
  // run is the same however the two cores are shared) and scored by refmap-eval against the
  // scene's ground truth. Returns the refmap-eval JSON (null on failure, with a test failure).
  json run_and_score(const std::string& scene, const fs::path& out) {
    const fs::path truth = dir_ / (scene + "-truth.json");
    unsigned short sim_port = 0;
    auto sim = start_sim(scene, sim_port, {"--truth", truth.string()});
    EXPECT_NE(sim_port, 0) << sim->log();
    if (sim_port == 0) return nullptr;
    ChildProcess refmapd({kBin + "/refmapd", "--scanner", "127.0.0.1:" + std::to_string(sim_port),
                          "--stop-on-disconnect", "--overload", "wait", "--http", "off", "--output-dir",
                          out.string()},
                         dir_ / (scene + "-refmapd.log"));
    const auto code = refmapd.wait(120s);
    EXPECT_EQ(code.value_or(-1), 0) << refmapd.log();
    EXPECT_EQ(sim->wait(30s).value_or(-1), 0) << sim->log();
    if (code.value_or(-1) != 0) return nullptr;
    const fs::path eval_log = dir_ / (scene + "-eval.json");
    ChildProcess eval({kBin + "/refmap-eval", "--truth", truth.string(), "--run", out.string(), "--json"},
                      eval_log);
    EXPECT_EQ(eval.wait(120s).value_or(-1), 0) << eval.log();
    const json j = read_json(eval_log);
    EXPECT_FALSE(j.is_discarded()) << eval.log();
    return j.is_discarded() ? json(nullptr) : j;
  }

  fs::path dir_;
};

TEST_F(PostFilterE2e, TwoMirrorsInOneRoomAreTwoMirrorObjects) {
  const fs::path out = dir_ / "out";
  const json eval = run_and_score("office-two-mirrors", out);
  ASSERT_FALSE(eval.is_null());
  std::cout << "[ eval     ] " << eval["objects"].dump() << " false " << eval["false_objects"].dump()
            << " phantom_fraction " << eval["phantom_fraction"] << "\n";

  const json objects = read_json(out / "objects.json");
  ASSERT_FALSE(objects.is_discarded());
  ASSERT_EQ(objects["objects"].size(), 2u) << objects["objects"].dump(1);
  for (const json& o : objects["objects"]) {
    EXPECT_EQ(o["kind"], "mirror") << o.dump();
    EXPECT_NEAR(o["length_m"].get<double>(), 0.52, 0.02) << o.dump();  // both are 52 cm
  }
  EXPECT_NE(objects["objects"][0]["id"], objects["objects"][1]["id"]);

  // refmap-eval matches each truth mirror to the found object lying on it (in the scene frame).
  ASSERT_EQ(eval["objects"].size(), 2u) << eval.dump(1);
  std::vector<std::string> found_ids;
  for (const json& t : eval["objects"]) {
    SCOPED_TRACE(t["truth_id"].dump());
    EXPECT_EQ(t["kind"], "mirror");
    EXPECT_EQ(t["found_kind"], "mirror");
    ASSERT_FALSE(t["length_err_m"].is_null());
    EXPECT_LT(std::abs(t["length_err_m"].get<double>()), 0.02);
    found_ids.push_back(t["found_id"].dump());
  }
  EXPECT_NE(found_ids[0], found_ids[1]) << "one found object for each mirror";
  EXPECT_TRUE(eval["false_objects"].empty()) << eval["false_objects"].dump(1);
}

TEST_F(PostFilterE2e, RoomWithoutMirrorOrGlassGivesNoObjects) {
  const fs::path out = dir_ / "out";
  const json eval = run_and_score("plain-office", out);
  ASSERT_FALSE(eval.is_null());
  const json objects = read_json(out / "objects.json");
  ASSERT_FALSE(objects.is_discarded()) << "objects.json is written even when empty";
  EXPECT_TRUE(objects["objects"].empty()) << objects["objects"].dump(1);
  EXPECT_TRUE(objects["backprojected_points"].empty());
  EXPECT_GE(objects["runs"].get<int>(), 1);  // the filter chain did run (at the end)
  EXPECT_TRUE(eval["objects"].empty());     // the scene has no mirror or glass
  EXPECT_TRUE(eval["false_objects"].empty()) << eval["false_objects"].dump(1);
}

// The same capture replayed twice: once with the filter chain started only by the replay itself
// (loop closure, end), once paced with extra POST /api/v1/postfilter triggers throughout: the
// early runs see only part of the room (one mirror, or a piece of one).
TEST_F(PostFilterE2e, ObjectsDoNotDependOnWhenTriggersArrive) {
  const fs::path capture = dir_ / "two-mirrors.rfcap";
  {
    unsigned short sim_port = 0;
    auto sim = start_sim("office-two-mirrors", sim_port);
    ASSERT_NE(sim_port, 0) << sim->log();
    ChildProcess cap({kBin + "/refmap-capture", "--scanner", "127.0.0.1:" + std::to_string(sim_port),
                      "--stop-on-disconnect", "--output", capture.string()},
                     dir_ / "capture.log");
    ASSERT_EQ(cap.wait(120s).value_or(-1), 0) << cap.log();
    ASSERT_EQ(sim->wait(30s).value_or(-1), 0) << sim->log();
  }

  ChildProcess plain({kBin + "/refmapd", "--replay", capture.string(), "--http", "off", "--output-dir",
                      (dir_ / "plain").string()},
                     dir_ / "plain.log");
  ASSERT_EQ(plain.wait(120s).value_or(-1), 0) << plain.log();

  // Paced at 12x (about 5 s for the 64 s capture), a trigger every 0.3 s until it ends. The
  // period is scaled with the build: a replay is lossless, so each run holds the pipeline up,
  // and a sanitizer build's runs (0.6 s each under TSan) taken back to back would advance the
  // replay by a few scans per run (700 runs, no end within the test's time).
  const unsigned short port = free_tcp_port();
  ChildProcess triggered({kBin + "/refmapd", "--replay", capture.string(), "--paced", "--speed", "12", "--http",
                          "127.0.0.1:" + std::to_string(port), "--output-dir", (dir_ / "triggered").string()},
                         dir_ / "triggered.log");
  int accepted = 0;
  const auto deadline = std::chrono::steady_clock::now() + scaled(120s);
  while (triggered.running() && std::chrono::steady_clock::now() < deadline) {
    if (http_request(port, "POST", "/api/v1/postfilter").status == 202) ++accepted;
    std::this_thread::sleep_for(scaled(300ms));
  }
  ASSERT_EQ(triggered.wait(30s).value_or(-1), 0) << triggered.log();

  const json a = read_json(dir_ / "plain/objects.json");
  const json b = read_json(dir_ / "triggered/objects.json");
  ASSERT_FALSE(a.is_discarded());
  ASSERT_FALSE(b.is_discarded());
  std::cout << "[ triggers ] " << accepted << " accepted; runs " << a["runs"] << " vs " << b["runs"] << "\n";
  ASSERT_GE(accepted, 5);
  // Some triggers may coalesce, or land after the last scan.
  EXPECT_GE(b["runs"].get<int>(), a["runs"].get<int>() + 3) << "the extra triggers ran the filter chain";
  EXPECT_EQ(a["history"]["scans"], b["history"]["scans"]);

  // The same objects: same kinds, end points within 1 cm (in either order).
  ASSERT_EQ(a["objects"].size(), 2u) << a["objects"].dump(1);
  ASSERT_EQ(a["objects"].size(), b["objects"].size()) << b["objects"].dump(1);
  const auto point = [](const json& p) { return std::array<double, 2>{p[0].get<double>(), p[1].get<double>()}; };
  const auto dist = [](std::array<double, 2> p, std::array<double, 2> q) {
    return std::hypot(p[0] - q[0], p[1] - q[1]);
  };
  for (const json& x : a["objects"]) {
    const auto xa = point(x["a"]), xb = point(x["b"]);
    double best = 1e9;
    const json* match = nullptr;
    for (const json& y : b["objects"]) {
      const auto ya = point(y["a"]), yb = point(y["b"]);
      const double e = std::min(std::max(dist(xa, ya), dist(xb, yb)), std::max(dist(xa, yb), dist(xb, ya)));
      if (e < best) {
        best = e;
        match = &y;
      }
    }
    ASSERT_NE(match, nullptr);
    EXPECT_LT(best, 0.01) << x.dump() << "\n" << match->dump();
    EXPECT_EQ(x["kind"], (*match)["kind"]) << x.dump() << "\n" << match->dump();
  }
}

}  // namespace
