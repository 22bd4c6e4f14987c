// refmapd as a service, end to end: real refmapd and refmap-sim processes, the live map server
// over loopback, refmap-sim's fault flags, SIGHUP, sd_notify through a socket the test owns,
// and a load test whose map must equal the map of a run without clients.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <boost/beast/websocket.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <thread>

#include "tests/daemon/refmapd_e2e.hpp"

namespace {

using namespace refmap::testing::refmapd_e2e;
using ::testing::HasSubstr;

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("refmap-service-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // refmap-sim on a free port with extra flags; returns its port.
  std::unique_ptr<ChildProcess> start_sim(const std::vector<std::string>& flags, unsigned short& port,
                                          const std::string& scene = "corridor-glass") {
    const fs::path port_file = dir_ / ("sim-" + std::to_string(sims_++) + ".port");
    std::vector<std::string> argv = {kBin + "/refmap-sim", "--scene", (kScenes / (scene + ".yaml")).string(),
                                     "--listen", "127.0.0.1:0", "--port-file", port_file.string()};
    argv.insert(argv.end(), flags.begin(), flags.end());
    auto sim = std::make_unique<ChildProcess>(argv, dir_ / ("sim-" + std::to_string(sims_) + ".log"));
    for (int i = 0; i < 1000 && !fs::exists(port_file); ++i) std::this_thread::sleep_for(10ms);
    std::ifstream(port_file) >> port;
    return sim;
  }

  std::unique_ptr<ChildProcess> start_refmapd(std::vector<std::string> flags, const std::string& log,
                                              std::vector<std::string> env = {}) {
    flags.insert(flags.begin(), kBin + "/refmapd");
    return std::make_unique<ChildProcess>(flags, dir_ / log, std::move(env));
  }

  fs::path dir_;
  int sims_ = 0;
};

TEST_F(ServiceTest, SimModeServesAGrowingMapAndStopsCleanlyOnSigterm) {
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--mode", "sim", "--speed", scaled_speed(2), "--http", "127.0.0.1:" + std::to_string(port),
                                "--output-dir", (dir_ / "out").string()},
                               "refmapd.log");
  const auto first = wait_status(port, [](const nlohmann::json& s) { return !s["map"].is_null(); });
  ASSERT_FALSE(first.is_null()) << refmapd->log();
  EXPECT_EQ(first["mode"], "sim");
  EXPECT_EQ(first["source"]["link"], "streaming");
  EXPECT_THAT(first["source"]["scene"].get<std::string>(), HasSubstr("corridor-glass"));
  const auto v1 = first["map"]["version"].get<std::uint64_t>();
  const auto later = wait_status(port, [v1](const nlohmann::json& s) {
    return s["map"]["version"].get<std::uint64_t>() > v1 && s["source"]["scan_rate_hz"].get<double>() > 0;
  });
  ASSERT_FALSE(later.is_null()) << refmapd->log();

  const HttpReply pgm = http_get(port, "/api/v1/map.pgm");
  const HttpReply yaml = http_get(port, "/api/v1/map.yaml");
  const HttpReply png = http_get(port, "/api/v1/map.png");
  ASSERT_EQ(pgm.status, 200);
  ASSERT_EQ(yaml.status, 200);
  ASSERT_EQ(png.status, 200);
  EXPECT_EQ(pgm.body.rfind("P5", 0), 0u);
  EXPECT_EQ(png.body.substr(1, 3), "PNG");
  EXPECT_THAT(yaml.body, HasSubstr("resolution: 0.025"));

  refmapd->signal(SIGTERM);
  const auto code = refmapd->wait(30s);
  ASSERT_TRUE(code.has_value()) << refmapd->log();
  EXPECT_EQ(*code, 0) << refmapd->log();
  EXPECT_THAT(refmapd->log(), HasSubstr("stopping (signal SIGTERM)"));
  EXPECT_TRUE(fs::exists(dir_ / "out/map.pgm"));
  const auto run = nlohmann::json::parse(read_file(dir_ / "out/run.json"));
  EXPECT_EQ(run["source"], "sim");
  EXPECT_GT(run["stats"]["processed"].get<std::uint64_t>(), 0u);
}

TEST_F(ServiceTest, ModeSimWithNoSceneFilesUsesTheBuiltInScene) {
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--mode", "sim", "--http", "127.0.0.1:" + std::to_string(port), "--duration", "60",
                                "--state-dir", (dir_ / "state").string()},
                               "refmapd.log", {"REFMAP_SCENES_DIR=" + (dir_ / "none").string()});
  // REFMAP_SCENES_DIR replaces the search path: with nothing there, the compiled-in copy of
  // corridor-glass is written to the state directory and mapped.
  const auto s = wait_status(port, [](const nlohmann::json& j) { return !j["map"].is_null(); });
  ASSERT_FALSE(s.is_null()) << refmapd->log();
  EXPECT_EQ(s["source"]["scene"], (dir_ / "state/sim/corridor-glass.yaml").string());
  EXPECT_EQ(read_file(dir_ / "state/sim/corridor-glass.yaml"), read_file(kScenes / "corridor-glass.yaml"));
  refmapd->signal(SIGINT);
  ASSERT_TRUE(refmapd->wait(30s).has_value());

  auto bad = start_refmapd({"--mode", "sim", "--scene", "no-such-scene", "--http", "off"}, "bad.log");
  const auto code = bad->wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  EXPECT_THAT(bad->log(), HasSubstr("sim.scene 'no-such-scene': no such scene (looked at"));
}

// One of refmap-sim's faults: refmapd keeps serving, recovers, and the status counts it.
struct Fault {
  std::string name;
  std::vector<std::string> sim_flags;
  std::string counter;  // in status.counters, must become > 0
};

class FaultTest : public ServiceTest, public ::testing::WithParamInterface<Fault> {};

TEST_P(FaultTest, RefmapdKeepsServingReconnectsAndCountsTheFault) {
  const Fault& fault = GetParam();
  unsigned short sim_port = 0;
  auto sim = start_sim(fault.sim_flags, sim_port);
  ASSERT_NE(sim_port, 0) << sim->log();
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--scanner", "127.0.0.1:" + std::to_string(sim_port), "--http",
                                "127.0.0.1:" + std::to_string(port), "--set", "scanner.stall_timeout_ms=500"},
                               "refmapd.log");
  const auto counted = wait_status(port, [&](const nlohmann::json& s) {
    return s["counters"][fault.counter].get<std::uint64_t>() > 0;
  });
  ASSERT_FALSE(counted.is_null()) << fault.name << "\n" << refmapd->log();
  // After the fault: streaming again, scans still being processed, the map still served.
  const auto processed = counted["counters"]["scans_processed"].get<std::uint64_t>();
  const auto recovered = wait_status(port, [&](const nlohmann::json& s) {
    return s["source"]["link"] == "streaming" && !s["map"].is_null() &&
           s["counters"]["scans_processed"].get<std::uint64_t>() > processed + 20;
  });
  ASSERT_FALSE(recovered.is_null()) << fault.name << "\n" << refmapd->log();
  EXPECT_EQ(http_get(port, "/api/v1/map.png").status, 200);
  EXPECT_TRUE(refmapd->running());
  refmapd->signal(SIGTERM);
  EXPECT_EQ(refmapd->wait(30s).value_or(-1), 0) << refmapd->log();
}

INSTANTIATE_TEST_SUITE_P(
    SimFaults, FaultTest,
    ::testing::Values(Fault{"drop", {"--drop-after", "60"}, "reconnects"},
                      Fault{"garbage", {"--garbage-every", "20"}, "resyncs"},
                      Fault{"corrupt", {"--corrupt-checks", "0.002"}, "check_errors"},
                      Fault{"stall", {"--stall-after", "60", "--stall-seconds", "2"}, "stalls"},
                      Fault{"reset", {"--refuse-seconds", "2"}, "handshake_failures"}),
    [](const ::testing::TestParamInfo<Fault>& param_info) { return param_info.param.name; });

TEST_F(ServiceTest, ScannerAbsentAtStartIsRetriedUntilItAppears) {
  const unsigned short sim_port = free_tcp_port();
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--scanner", "127.0.0.1:" + std::to_string(sim_port), "--http",
                                "127.0.0.1:" + std::to_string(port)},
                               "refmapd.log");
  const auto refused = wait_status(port, [](const nlohmann::json& s) {
    return s["counters"]["connect_failures"].get<std::uint64_t>() > 0 && s["source"]["link"] != "streaming";
  });
  ASSERT_FALSE(refused.is_null()) << refmapd->log();
  EXPECT_EQ(http_get(port, "/api/v1/map.png").status, 503);  // no map yet, but served
  ChildProcess sim({kBin + "/refmap-sim", "--scene", (kScenes / "corridor-glass.yaml").string(), "--listen",
                    "127.0.0.1:" + std::to_string(sim_port)},
                   dir_ / "sim.log");
  const auto streaming = wait_status(port, [](const nlohmann::json& s) {
    return s["source"]["link"] == "streaming" && !s["map"].is_null();
  });
  ASSERT_FALSE(streaming.is_null()) << refmapd->log();
  refmapd->signal(SIGTERM);
  EXPECT_EQ(refmapd->wait(30s).value_or(-1), 0);
}

TEST_F(ServiceTest, SighupAppliesReloadableKeysAndNamesTheOthers) {
  const fs::path config = dir_ / "refmap.yaml";
  std::ofstream(config) << "mode: sim\nlogging:\n  level: info\n";
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--config", config.string(), "--http", "127.0.0.1:" + std::to_string(port)},
                               "refmapd.log");
  ASSERT_FALSE(wait_status(port, [](const nlohmann::json& s) { return !s["map"].is_null(); }).is_null())
      << refmapd->log();

  std::ofstream(config, std::ios::trunc) << "mode: sim\nscanner:\n  port: 2000\nlogging:\n  level: debug\n";
  refmapd->signal(SIGHUP);
  EXPECT_TRUE(refmapd->wait_for_log(
      "reload: applied logging.level; need a restart (unchanged until then): scanner.port", 30s))
      << refmapd->log();

  std::ofstream(config, std::ios::trunc) << "mode: sim\nlogging:\n  levle: debug\n";
  refmapd->signal(SIGHUP);
  EXPECT_TRUE(refmapd->wait_for_log("unknown key 'logging.levle'", 30s)) << refmapd->log();
  EXPECT_TRUE(refmapd->wait_for_log("(the running configuration stays)", 5s));
  EXPECT_EQ(http_get(port, "/api/v1/status").status, 200);
  EXPECT_EQ(wait_status(port, [](const nlohmann::json& s) { return s["counters"]["reloads"] == 1; })
                .is_null(),
            false);
  refmapd->signal(SIGTERM);
  EXPECT_EQ(refmapd->wait(30s).value_or(-1), 0);
}

// A datagram socket standing in for systemd's notify socket.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    timeval tv{0, 200000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~NotifySocket() { ::close(fd_); }
  // Every datagram received until `text` arrives in one (or the timeout).
  bool wait_for(const std::string& text, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      char buffer[4096];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n > 0) {
        received_.emplace_back(buffer, static_cast<std::size_t>(n));
        if (received_.back().find(text) != std::string::npos) return true;
      }
    }
    return false;
  }
  const std::vector<std::string>& received() const { return received_; }

 private:
  fs::path path_;
  int fd_ = -1;
  std::vector<std::string> received_;
};

TEST_F(ServiceTest, NotifiesReadyStatusWatchdogAndStoppingThroughTheNotifySocket) {
  const fs::path socket_path = dir_ / "notify.sock";
  NotifySocket notify(socket_path);
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--mode", "sim", "--http", "127.0.0.1:" + std::to_string(port)}, "refmapd.log",
                               {"NOTIFY_SOCKET=" + socket_path.string(), "WATCHDOG_USEC=1000000"});
  ASSERT_TRUE(notify.wait_for("READY=1", 60s)) << refmapd->log();
  ASSERT_TRUE(notify.wait_for("WATCHDOG=1", 30s)) << refmapd->log();
  ASSERT_TRUE(notify.wait_for("STATUS=sim 127.0.0.1:", 30s)) << refmapd->log();
  refmapd->signal(SIGTERM);
  EXPECT_TRUE(notify.wait_for("STOPPING=1", 30s));
  EXPECT_EQ(refmapd->wait(30s).value_or(-1), 0);
}

// Latency percentiles of a sample, in ms.
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST_F(ServiceTest, LoadOf50MapPullersAnd10LiveFollowersLeavesTheMapUnchanged) {
  // A capture of refmap-sim's corridor at 4x: the same input for both runs.
  unsigned short sim_port = 0;
  auto sim = start_sim({"--speed", scaled_speed(4), "--quiet"}, sim_port);
  ASSERT_NE(sim_port, 0);
  const fs::path capture = dir_ / "corridor.rfcap";
  {
    ChildProcess cap({kBin + "/refmap-capture", "--scanner", "127.0.0.1:" + std::to_string(sim_port),
                      "--duration", "6", "--output", capture.string()},
                     dir_ / "capture.log");
    ASSERT_EQ(cap.wait(60s).value_or(-1), 0) << cap.log();
  }
  sim.reset();

  const auto replay = [&](const std::string& name, bool with_clients, std::string* report) {
    const unsigned short port = free_tcp_port();
    auto refmapd = start_refmapd(
        {"--replay", capture.string(), "--paced", "--speed", "1", "--keep-serving", "--output-dir",
         (dir_ / name).string(), "--http", "127.0.0.1:" + std::to_string(port), "--set",
         "http.rate_limit_per_s=1000000", "--set", "http.rate_burst=1000000", "--set",
         "http.max_connections=200", "--set",
         // 60 clients on one loopback address stand for clients on 60 hosts.
         "http.max_connections_per_address=200"},
        name + ".log");
    EXPECT_FALSE(wait_status(port, [](const nlohmann::json&) { return true; }, 30s).is_null());
    std::atomic<bool> done{false};
    std::vector<std::thread> clients;
    std::vector<std::vector<double>> latencies(50);
    std::atomic<int> bad{0}, maps_live{0};
    if (with_clients) {
      for (int i = 0; i < 50; ++i) {
        clients.emplace_back([&, i] {
          while (!done) {
            const auto t0 = std::chrono::steady_clock::now();
            const HttpReply r = http_get(port, "/api/v1/map.png");
            latencies[static_cast<std::size_t>(i)].push_back(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            if (r.status != 200 && r.status != 503) ++bad;
          }
        });
      }
      for (int i = 0; i < 10; ++i) {
        clients.emplace_back([&] {
          namespace beast = boost::beast;
          try {
            boost::asio::io_context io;
            beast::websocket::stream<beast::tcp_stream> ws(io);
            beast::get_lowest_layer(ws).connect(
                boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
            ws.handshake("127.0.0.1", "/api/v1/live");
            bool counted = false;
            while (!done) {
              beast::flat_buffer b;
              beast::get_lowest_layer(ws).expires_after(5s);
              ws.read(b);
              if (!counted && beast::buffers_to_string(b.data()).find("\"type\":\"map\"") != std::string::npos) {
                ++maps_live;
                counted = true;
              }
            }
          } catch (const std::exception&) {
          }
        });
      }
    }
    // The replay ends by itself; --keep-serving keeps the server up for the clients.
    const auto end = wait_status(port, [](const nlohmann::json& s) { return s["source"]["ended"] == true; },
                                 120s);
    EXPECT_FALSE(end.is_null()) << refmapd->log();
    done = true;
    for (auto& t : clients) t.join();
    refmapd->signal(SIGTERM);
    EXPECT_EQ(refmapd->wait(60s).value_or(-1), 0) << refmapd->log();
    if (with_clients) {
      std::vector<double> all;
      for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
      const double seconds = end["uptime_s"].get<double>();
      *report = std::to_string(all.size()) + " map.png requests in ~" + std::to_string(seconds) +
                " s (" + std::to_string(static_cast<double>(all.size()) / seconds) +
                " req/s); latency ms p50 " + std::to_string(percentile(all, 0.5)) + ", p90 " +
                std::to_string(percentile(all, 0.9)) + ", p99 " + std::to_string(percentile(all, 0.99)) +
                ", max " + std::to_string(percentile(all, 1.0)) + "; live clients that got a map: " +
                std::to_string(maps_live.load());
      EXPECT_EQ(bad.load(), 0);
      EXPECT_EQ(maps_live.load(), 10);
      EXPECT_GT(all.size(), 50u);
    }
  };
  std::string report;
  replay("quiet", false, nullptr);
  replay("loaded", true, &report);
  std::cout << "[ load     ] " << report << "\n";
  RecordProperty("load", report);

  const auto quiet = nlohmann::json::parse(read_file(dir_ / "quiet/run.json"));
  const auto loaded = nlohmann::json::parse(read_file(dir_ / "loaded/run.json"));
  EXPECT_GT(quiet["stats"]["processed"].get<std::uint64_t>(), 100u);
  EXPECT_EQ(quiet["stats"]["processed"], loaded["stats"]["processed"]);
  EXPECT_EQ(loaded["stats"]["dropped"], 0);
  EXPECT_EQ(read_file(dir_ / "quiet/map.pgm"), read_file(dir_ / "loaded/map.pgm"));
  EXPECT_EQ(read_file(dir_ / "quiet/map.yaml"), read_file(dir_ / "loaded/map.yaml"));
}

}  // namespace

namespace {

TEST_F(ServiceTest, CheckpointsOnShutdownAndResumesFromThemAndSetsDamagedOnesAside) {
  const fs::path state = dir_ / "state";
  const unsigned short port = free_tcp_port();
  const std::string http = "127.0.0.1:" + std::to_string(port);
  std::uint64_t scans_before = 0;
  {
    auto first = start_refmapd({"--mode", "sim", "--speed", scaled_speed(4), "--http", http, "--state-dir", state.string()},
                               "first.log");
    const auto s = wait_status(port, [](const nlohmann::json& j) {
      return !j["map"].is_null() && j["map"]["version"].get<int>() >= 3;
    });
    ASSERT_FALSE(s.is_null()) << first->log();
    EXPECT_EQ(http_request(port, "POST", "/api/v1/save").status, 202);
    const auto saved = wait_status(port, [](const nlohmann::json& j) {
      return j["checkpoint"]["written"].get<int>() >= 1;
    });
    EXPECT_FALSE(saved.is_null()) << first->log();
    first->signal(SIGTERM);
    ASSERT_EQ(first->wait(30s).value_or(-1), 0) << first->log();
  }
  ASSERT_TRUE(fs::exists(state / "checkpoint.rfmc"));
  {
    auto second = start_refmapd({"--mode", "sim", "--speed", scaled_speed(4), "--http", http, "--state-dir", state.string(),
                                 "--set", "checkpoint.resume=true"},
                                "second.log");
    ASSERT_TRUE(second->wait_for_log("resuming from", 30s)) << second->log();
    // The resumed map is served at once, and the scan count continues from the checkpoint's.
    const auto s = wait_status(port, [](const nlohmann::json& j) { return !j["map"].is_null(); });
    ASSERT_FALSE(s.is_null());
    scans_before = s["map"]["scans"].get<std::uint64_t>();
    EXPECT_GT(scans_before, 100u);
    second->signal(SIGTERM);
    ASSERT_EQ(second->wait(30s).value_or(-1), 0) << second->log();
  }
  // Damage both generations: refmapd says so, sets them aside and starts a new map.
  for (const fs::path& f : {state / "checkpoint.rfmc", state / "checkpoint.rfmc.prev"}) {
    if (fs::exists(f)) fs::resize_file(f, fs::file_size(f) / 2);
  }
  auto third = start_refmapd({"--mode", "sim", "--http", http, "--state-dir", state.string(), "--set",
                              "checkpoint.resume=true", "--duration", "3"},
                             "third.log");
  ASSERT_EQ(third->wait(60s).value_or(-1), 0) << third->log();
  EXPECT_THAT(third->log(), HasSubstr("set aside, starting a new map"));
  bool damaged_kept = false;
  for (const auto& entry : fs::directory_iterator(state)) {
    damaged_kept |= entry.path().filename().string().find("checkpoint.rfmc.damaged-") == 0;
  }
  EXPECT_TRUE(damaged_kept);
}

}  // namespace

namespace {

TEST_F(ServiceTest, RecordsTheLiveSessionAsACaptureThatReplaysToTheSameScanCount) {
  const fs::path state = dir_ / "state";
  auto live = start_refmapd({"--mode", "sim", "--speed", scaled_speed(2), "--http", "off", "--state-dir", state.string(),
                             "--set", "record=true", "--duration", "4", "--output-dir", (dir_ / "live").string()},
                            "live.log");
  ASSERT_EQ(live->wait(60s).value_or(-1), 0) << live->log();
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(state / "recordings")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  auto replay = start_refmapd({"--replay", files[0].string(), "--http", "off", "--output-dir",
                               (dir_ / "replay").string()},
                              "replay.log");
  ASSERT_EQ(replay->wait(60s).value_or(-1), 0) << replay->log();
  const auto a = nlohmann::json::parse(read_file(dir_ / "live/run.json"));
  const auto b = nlohmann::json::parse(read_file(dir_ / "replay/run.json"));
  EXPECT_GT(a["stats"]["scans_in"].get<std::uint64_t>(), 50u);
  EXPECT_EQ(a["stats"]["scans_in"], b["stats"]["scans_in"]);
  EXPECT_EQ(b["replay"]["parse_errors"], 0);
  EXPECT_EQ(b["replay"]["complete"], true);
}

}  // namespace

namespace {

TEST_F(ServiceTest, PostFilterFindsTheOfficeMirrorAndServesIt) {
  unsigned short sim_port = 0;
  auto sim = start_sim({"--speed", scaled_speed(4), "--once", "--quiet"}, sim_port, "office-mirror");
  ASSERT_NE(sim_port, 0);
  const unsigned short port = free_tcp_port();
  auto refmapd = start_refmapd({"--scanner", "127.0.0.1:" + std::to_string(sim_port), "--stop-on-disconnect",
                                "--http", "127.0.0.1:" + std::to_string(port), "--output-dir",
                                (dir_ / "out").string()},
                               "refmapd.log");
  ASSERT_FALSE(wait_status(port, [](const nlohmann::json& s) { return !s["map"].is_null(); }).is_null())
      << refmapd->log();
  const HttpReply trigger = refmap::testing::http_request(port, "POST", "/api/v1/postfilter");
  EXPECT_EQ(trigger.status, 202) << trigger.body;
  ASSERT_EQ(refmapd->wait(120s).value_or(-1), 0) << refmapd->log();

  // The scene's mirror: (5.42, 3.175) - (5.68, 3.625), 0.5197 m (the map frame is the first
  // pose's, so only the length and kind are compared here; refmap-eval aligns the ends).
  const auto objects = nlohmann::json::parse(read_file(dir_ / "out/objects.json"));
  ASSERT_EQ(objects["objects"].size(), 1u) << objects.dump(1);
  const auto& mirror = objects["objects"][0];
  EXPECT_EQ(mirror["kind"], "mirror");
  EXPECT_NEAR(mirror["length_m"].get<double>(), 0.5197, 0.02);
  EXPECT_EQ(mirror["votes"]["intensity_factor"]["vote"], "mirror");
  EXPECT_EQ(mirror["votes"]["backprojection"]["vote"], "mirror");
  EXPECT_GT(objects["runs"].get<int>(), 1);  // the request, a loop closure, the end
  EXPECT_FALSE(objects["backprojected_points"].empty());
  const auto run = nlohmann::json::parse(read_file(dir_ / "out/run.json"));
  EXPECT_GE(run["stats"]["object_updates"].get<int>(), 1);
}

}  // namespace
