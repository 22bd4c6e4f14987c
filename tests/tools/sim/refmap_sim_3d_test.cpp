// refmap-sim serving a 3D scene (real process, loopback TCP, pseudo-terminal): the issue-2 SCIP
// client decodes multi-echo scans (NE) whose echoes are the 3D truth file's (labels, error codes, ranges of
// the tracer at the truth's pose and rig angle, real echoes on the room's walls); with
// --motor-pty the truth's rig angle follows the emulated motor driven by the real Dynamixel
// driver, and stands still while the shaft is stalled or stopped.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <tuple>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "drivers/motor/dynamixel_motor.hpp"
#include "drivers/scip/client.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/rig.hpp"
#include "tools/sim/world3d/scene3d.hpp"

extern char** environ;

namespace refmap::sim3d {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

const std::string kSim = std::string(REFMAP_BIN_DIR) + "/refmap-sim";
const std::string kRoom = std::string(REFMAP_SOURCE_DIR) + "/config/scenes/room-mirror-3d.yaml";

bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds limit = 15s) {
  const auto end = Clock::now() + limit;
  while (!done()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// A refmap-sim process on a temporary directory; SIGTERM and reaped at the end.
class SimProcess {
 public:
  SimProcess() {
    char pattern[] = "/tmp/refmap-sim3d-XXXXXX";
    if (::mkdtemp(pattern) != nullptr) dir_ = pattern;
  }
  ~SimProcess() {
    terminate();
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  std::string path(const std::string& name) const { return dir_ + "/" + name; }

  // Starts refmap-sim on port 0 with --port-file and --truth in the directory.
  bool start(std::vector<std::string> extra) {
    std::vector<std::string> args{kSim,          "--scene", kRoom, "--listen", "127.0.0.1:0",
                                  "--port-file", path("port"), "--truth", path("truth.jsonl"),
                                  "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (::posix_spawn(&pid_, kSim.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
      return false;
    return wait_for([&] {
      std::ifstream in(path("port"));
      unsigned p = 0;
      if (!(in >> p) || p == 0) return false;
      port_ = static_cast<std::uint16_t>(p);
      return true;
    });
  }

  // SIGTERM, then the exit status (-1 if not started or not a normal exit).
  int terminate() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = 0;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::uint16_t port() const { return port_; }

  // The truth file: header line, then the scan lines by stamp_ms.
  std::pair<json, std::map<std::uint32_t, json>> truth() const {
    std::ifstream in(path("truth.jsonl"));
    std::string line;
    json header;
    std::map<std::uint32_t, json> scans;
    if (std::getline(in, line)) header = json::parse(line);
    while (std::getline(in, line)) {
      json j = json::parse(line);
      const auto stamp = j.at("stamp_ms").get<std::uint32_t>();
      scans[stamp] = std::move(j);
    }
    return {header, scans};
  }

 private:
  std::string dir_;
  pid_t pid_ = 0;
  std::uint16_t port_ = 0;
};

// Decoded scans with their host receive time.
struct Received {
  std::uint32_t stamp = 0;
  Clock::time_point at;
  Clock::time_point host_time;  // the client's: from the sensor stamp and the TM offset
  std::vector<scip::StepEchoes> steps;
};

class Collect final : public scip::ScanSink {
 public:
  void on_scan(const scip::TimedScan& s) override {
    std::lock_guard lock(mutex_);
    scans_.push_back({s.raw_stamp_ms, Clock::now(),
                      Clock::time_point{std::chrono::nanoseconds(s.host_time_ns)}, s.scan.steps});
    count_ = scans_.size();
  }
  std::size_t count() const { return count_; }
  std::vector<Received> scans() {
    std::lock_guard lock(mutex_);
    return scans_;
  }

 private:
  std::mutex mutex_;
  std::atomic<std::size_t> count_{0};
  std::vector<Received> scans_;
};

// The real SCIP client streaming NE (multi-echo with intensities: SCIP's ME is single-echo)
// in its own thread.
class MultiEchoClient {
 public:
  explicit MultiEchoClient(std::uint16_t port) {
    scip::ClientOptions o;
    o.host = "127.0.0.1";
    o.port = port;
    o.measurement.kind = scip::Measurement::NE;
    o.stall_timeout = 5s;  // a loaded CI machine
    client_ = std::make_unique<scip::Client>(o, sink);
    thread_ = std::thread([this] { client_->run(); });
  }
  ~MultiEchoClient() { stop(); }
  MultiEchoClient(const MultiEchoClient&) = delete;
  MultiEchoClient& operator=(const MultiEchoClient&) = delete;
  void stop() {
    if (!thread_.joinable()) return;
    client_->stop();
    thread_.join();
  }
  Collect sink;

 private:
  std::unique_ptr<scip::Client> client_;
  std::thread thread_;
};

// Letter groups of a truth `labels` string, one per beam.
std::vector<std::string> label_groups(const std::string& labels) {
  std::vector<std::string> out(1);
  for (char c : labels) {
    if (c == ' ')
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

// refmap-sim at --speed 0 streams to the real client until `scans` scans have come, then ends:
// what the client received, and the truth file.
struct Served {
  std::vector<Received> scans;
  json header;
  std::map<std::uint32_t, json> truth;
};

void serve(std::size_t scans, std::chrono::seconds timeout, Served& out) {
  SimProcess sim;
  ASSERT_TRUE(sim.start({"--speed", "0"}));
  MultiEchoClient client(sim.port());
  ASSERT_TRUE(wait_for([&] { return client.sink.count() >= scans; }, timeout));
  client.stop();
  ASSERT_EQ(sim.terminate(), 0);
  out.scans = client.sink.scans();
  std::tie(out.header, out.truth) = sim.truth();
}

TEST(RefmapSim3d, ServesMultiEchoScansThatMatchTheTruthFile) {
  if (::access(kSim.c_str(), X_OK) != 0) GTEST_SKIP() << "refmap-sim not built: " << kSim;
  Served served;
  ASSERT_NO_FATAL_FAILURE(serve(60, 30s, served));
  const json& header = served.header;
  const std::map<std::uint32_t, json>& truth = served.truth;
  ASSERT_EQ(header.at("format"), "refmap-sim3d-truth");

  const Simulator3d tracer(load_scene3d(kRoom));
  const ConstantRateRig rig(tracer.scene().rig);
  ASSERT_EQ(header.at("objects").at(0).at("id"), "room");
  const json& room_faces = header.at("objects").at(0).at("faces");
  RenderedScan3 expected;
  std::size_t scans = 0, echoes = 0, room_echoes = 0, on_walls = 0;
  for (const Received& r : served.scans) {
    const auto it = truth.find(r.stamp);
    ASSERT_NE(it, truth.end()) << "a served scan without truth, stamp " << r.stamp;
    const json& t = it->second;
    ++scans;
    const double t0 = t.at("t").get<double>();
    // The truth's rig angle is the scene's constant rpm without a motor.
    EXPECT_NEAR(t.at("rig_angle").get<double>(), rig.angle_at(t0), 1e-6);
    const auto groups = label_groups(t.at("labels").get<std::string>());
    ASSERT_EQ(groups.size(), r.steps.size());
    // Ranges as the tracer renders them at the truth's time (noise is keyed by time and step).
    tracer.render_scan(t0, rig, expected);
    std::size_t object_index = 0;
    for (std::size_t s = 0; s < r.steps.size(); ++s) {
      const scip::StepEchoes& got = r.steps[s];
      const std::string& g = groups[s];
      if (g.front() == '-') {  // no echo: the SCIP error code in the range field
        ASSERT_EQ(got.count, 1);
        EXPECT_EQ(got.echo[0].range_mm, static_cast<std::uint32_t>(std::stoi(g.substr(1))));
        continue;
      }
      ASSERT_EQ(got.count, g.size()) << "stamp " << r.stamp << " step " << s;
      const RenderedBeam3& beam = expected.beams[s];
      for (std::size_t e = 0; e < g.size(); ++e, ++object_index) {
        ++echoes;
        EXPECT_EQ(got.echo[e].range_mm, beam.echoes[e].range_mm);
        EXPECT_EQ(got.echo[e].intensity, beam.echoes[e].intensity);
        if (g[e] != 'r' || t.at("objects").at(object_index) != 0) continue;
        // Independently of the tracer: a real echo of the room lies on one of its faces.
        ++room_echoes;
        const double tb = t0 + tracer.scene().scanner.step_time(static_cast<int>(s));
        const Ray3 ray = tracer.beam_ray(tb, rig.angle_at(tb), static_cast<int>(s));
        const Vec3 p = ray.origin + (got.echo[e].range_mm * 1e-3) * ray.direction;
        double nearest = 1e9;
        for (const json& face : room_faces) {
          const auto c = face.get<std::vector<std::array<double, 3>>>();
          const Vec3 a{c[0][0], c[0][1], c[0][2]}, b{c[1][0], c[1][1], c[1][2]},
              d{c[2][0], c[2][1], c[2][2]};
          nearest = std::min(nearest, std::abs(dot(p - a, normalized(cross(b - a, d - a)))));
        }
        if (nearest < 0.05) ++on_walls;  // 5 sigma of the range noise
      }
    }
    EXPECT_EQ(object_index, t.at("objects").size());
  }
  EXPECT_GE(scans, 60U);
  EXPECT_GT(echoes, 50000U);
  ASSERT_GT(room_echoes, 30000U);
  EXPECT_GT(static_cast<double>(on_walls) / static_cast<double>(room_echoes), 0.995);
}

// Past the trajectory's end (neither --once nor --loop) the robot holds its last pose while the
// rig keeps turning at the scene's rate: a robot standing still with its rig running (issue 15;
// before, scene time stopped there and the rig froze at one tilted scan plane).
TEST(RefmapSim3d, PastTheTrajectorysEndTheRobotStandsAndTheRigKeepsTurning) {
  if (::access(kSim.c_str(), X_OK) != 0) GTEST_SKIP() << "refmap-sim not built: " << kSim;
  // room-mirror-3d's path ends at 14 s (560 scans); 3 s more is a whole half turn at 10 rpm.
  Served served;
  ASSERT_NO_FATAL_FAILURE(serve(700, 120s, served));
  const Simulator3d tracer(load_scene3d(kRoom));
  const ConstantRateRig rig(tracer.scene().rig);
  const double end = tracer.trajectory_duration();
  ASSERT_NEAR(end, 14.0, 1e-9);
  std::size_t past = 0;
  double first_angle = 0.0, last_angle = 0.0;
  for (const auto& [stamp, t] : served.truth) {
    const double t0 = t.at("t").get<double>();
    if (t0 <= end + 0.1) continue;
    if (past++ == 0) first_angle = t.at("rig_angle").get<double>();
    last_angle = t.at("rig_angle").get<double>();
    EXPECT_NEAR(t.at("rig_angle").get<double>(), rig.angle_at(t0), 1e-6);
    EXPECT_NEAR(t.at("pose").at(0).get<double>(), 3.8, 1e-4) << "the last pose: [14, 3.8, 2.5, 0]";
    EXPECT_NEAR(t.at("pose").at(1).get<double>(), 2.5, 1e-4);
  }
  EXPECT_GT(past, 100u);
  EXPECT_GT(last_angle - first_angle, 1.0) << "the rig turned on (rad)";
}

// The driver's readings as a host-time -> shaft angle line.
class MotorTrack {
 public:
  // At the middle of its request's round trip, as refmapd takes it (sweep::RigAngleTrack).
  void add(const motor::MotorReading& r) {
    const std::int64_t mid = r.host_send_ns + (r.host_receive_ns - r.host_send_ns) / 2;
    points_.push_back({std::chrono::nanoseconds(mid), r.angle_rad});
  }
  bool empty() const { return points_.empty(); }
  Clock::duration first_time() const { return points_.front().first; }
  Clock::duration last_time() const { return points_.back().first; }
  // Linear between readings, held beyond them.
  double at(Clock::time_point t) const {
    const auto d = t.time_since_epoch();
    if (d <= points_.front().first) return points_.front().second;
    for (std::size_t i = 1; i < points_.size(); ++i) {
      if (d > points_[i].first) continue;
      const auto& [t0, a0] = points_[i - 1];
      const auto& [t1, a1] = points_[i];
      const double u = std::chrono::duration<double>(d - t0) / std::chrono::duration<double>(t1 - t0);
      return a0 + u * (a1 - a0);
    }
    return points_.back().second;
  }
  // Host intervals where the shaft did not move for at least `min_length`.
  std::vector<std::pair<Clock::duration, Clock::duration>> still(Clock::duration min_length) const {
    std::vector<std::pair<Clock::duration, Clock::duration>> out;
    std::size_t begin = 0;
    for (std::size_t i = 1; i <= points_.size(); ++i) {
      if (i < points_.size() && std::abs(points_[i].second - points_[begin].second) < 1e-9)
        continue;
      if (points_[i - 1].first - points_[begin].first >= min_length)
        out.emplace_back(points_[begin].first, points_[i - 1].first);
      begin = i;
    }
    return out;
  }

 private:
  std::vector<std::pair<Clock::duration, double>> points_;
};

TEST(RefmapSim3d, RigAngleFollowsTheEmulatedMotor) {
  if (::access(kSim.c_str(), X_OK) != 0) GTEST_SKIP() << "refmap-sim not built: " << kSim;
  SimProcess sim;
  const std::string link = sim.path("ttyMOTOR");
  // Real time (the emulator runs on host time), a 0.7 s stall of the shaft 1.9 s after start.
  ASSERT_TRUE(sim.start({"--speed", "1", "--motor-pty", link, "--motor-stall-after", "1.9",
                         "--motor-stall-seconds", "0.7"}));
  ASSERT_TRUE(wait_for([&] { return ::access(link.c_str(), F_OK) == 0; }));
  MultiEchoClient client(sim.port());
  // Before anyone drives the motor, the rig stands at its start angle.
  ASSERT_TRUE(wait_for([&] { return client.sink.count() >= 15; }));
  const Clock::time_point motor_start = Clock::now();

  motor::DynamixelOptions o;
  o.device = link;
  o.rpm = 10.0;
  o.bus_watchdog = 2000ms;  // the emulator judges it on its own, possibly starved, thread
  o.stall_timeout = 5000ms;
  MotorTrack track;
  std::optional<Clock::time_point> motor_stopped;
  {
    motor::DynamixelMotor driver(o);
    driver.start(o.rpm);
    motor::MotorReading reading;
    const auto drain = [&] {
      while (driver.pop_reading(reading)) track.add(reading);
    };
    ASSERT_TRUE(wait_for([&] { return driver.health().state == motor::MotorState::Running; }));
    // Through the stall (1.9-2.6 s after the process started) and a little beyond it.
    ASSERT_TRUE(wait_for([&] {
      drain();
      return !track.empty() && track.last_time() - track.first_time() > 2500ms;
    }));
    drain();
    driver.stop();
    drain();
    motor_stopped = Clock::now();
  }
  // Stopped (torque off): 0.6 s more of scans.
  const std::size_t before = client.sink.count();
  ASSERT_TRUE(wait_for([&] { return client.sink.count() >= before + 24; }));
  client.stop();
  ASSERT_EQ(sim.terminate(), 0);
  const auto [header, truth] = sim.truth();
  const auto received = client.sink.scans();
  ASSERT_FALSE(track.empty());

  struct Entry {
    Clock::time_point at;
    double angle, angle_end;
  };
  std::vector<Entry> entries;
  for (const Received& r : received) {
    const auto it = truth.find(r.stamp);
    ASSERT_NE(it, truth.end()) << "stamp " << r.stamp;
    entries.push_back({r.at, it->second.at("rig_angle").get<double>(),
                       it->second.at("rig_angle_end").get<double>()});
  }
  // Not driven yet: exactly the scene's start angle (0), within each scan too.
  std::size_t idle = 0;
  for (const Entry& e : entries) {
    if (e.at >= motor_start) break;
    ++idle;
    EXPECT_EQ(e.angle, 0.0);
    EXPECT_EQ(e.angle_end, 0.0);
  }
  EXPECT_GE(idle, 10U);
  // While driven: the rig turns by what the motor's readings turn, from the first scan received
  // after the first reading on (the render precedes the receipt by a few ms: 0.15 rad = 140 ms
  // of rotation at 10 rpm, generous for a loaded machine).
  const Clock::time_point first_reading{track.first_time()};
  const auto ref = std::find_if(entries.begin(), entries.end(),
                                [&](const Entry& e) { return e.at > first_reading + 100ms; });
  ASSERT_NE(ref, entries.end());
  const double motor_ref = track.at(ref->at);
  std::size_t followed = 0;
  for (auto e = ref; e != entries.end(); ++e) {
    if (e->at > Clock::time_point{track.last_time()}) break;
    ++followed;
    EXPECT_NEAR(e->angle - ref->angle, track.at(e->at) - motor_ref, 0.15);
  }
  EXPECT_GE(followed, 60U);
  EXPECT_GT(entries.back().angle - ref->angle, 1.5) << "10 rpm for ~2 s turns the rig ~2 rad";
  // Stalled, as the readings show, and stopped after the driver's stop: the rig stands still,
  // each scan's start and end included, once the 100 ms rate window has passed.
  const auto stills = track.still(400ms);
  ASSERT_EQ(stills.size(), 1U) << "the 0.7 s stall";
  std::vector<std::pair<Clock::time_point, Clock::time_point>> standing{
      {Clock::time_point{stills[0].first} + 200ms, Clock::time_point{stills[0].second}},
      {*motor_stopped + 200ms, Clock::time_point::max()}};
  for (const auto& [from, to] : standing) {
    std::optional<double> angle;
    std::size_t n = 0;
    for (const Entry& e : entries) {
      if (e.at < from || e.at > to) continue;
      ++n;
      if (!angle) angle = e.angle;
      EXPECT_EQ(e.angle, *angle);
      EXPECT_EQ(e.angle_end, *angle);
    }
    EXPECT_GE(n, 8U);
  }
}

// A client places each scan's beams at the motor's angle at the scan's host time, which it gets
// from the sensor stamp and TM (refmapd's sweep assembly). That must be the angle the scan was
// rendered with. A sensor clock that stood still between scans (--clock scene, the default
// without a motor) put each stamp behind its render by the time from TM to the first scan, at
// least one period: 0.026 rad at 10 rpm, 11 % phantom voxels in room-mirror-3d.
TEST(RefmapSim3d, WithTheMotorEachScansHostTimeHasTheRigAngleItWasRenderedWith) {
  if (::access(kSim.c_str(), X_OK) != 0) GTEST_SKIP() << "refmap-sim not built: " << kSim;
  SimProcess sim;
  const std::string link = sim.path("ttyMOTOR");
  ASSERT_TRUE(sim.start({"--speed", "1", "--motor-pty", link}));
  ASSERT_TRUE(wait_for([&] { return ::access(link.c_str(), F_OK) == 0; }));
  MultiEchoClient client(sim.port());
  ASSERT_TRUE(wait_for([&] { return client.sink.count() >= 5; }));

  motor::DynamixelOptions o;
  o.device = link;
  o.rpm = 10.0;
  o.bus_watchdog = 2000ms;
  o.stall_timeout = 5000ms;
  MotorTrack track;
  {
    motor::DynamixelMotor driver(o);
    driver.start(o.rpm);
    motor::MotorReading reading;
    ASSERT_TRUE(wait_for([&] {
      while (driver.pop_reading(reading)) track.add(reading);
      return !track.empty() && track.last_time() - track.first_time() > 2000ms;
    }));
    driver.stop();
  }
  client.stop();
  ASSERT_EQ(sim.terminate(), 0);
  const auto [header, truth] = sim.truth();
  ASSERT_FALSE(track.empty());

  // Scans well inside the readings (the track is linear between them).
  std::vector<double> errors;
  for (const Received& r : client.sink.scans()) {
    if (r.host_time < Clock::time_point{track.first_time()} + 200ms) continue;
    if (r.host_time > Clock::time_point{track.last_time()} - 100ms) continue;
    const auto it = truth.find(r.stamp);
    ASSERT_NE(it, truth.end()) << "stamp " << r.stamp;
    // The rig's start angle is 0 in this scene: the rig angle is the shaft's.
    errors.push_back(it->second.at("rig_angle").get<double>() - track.at(r.host_time));
  }
  ASSERT_GE(errors.size(), 40U) << "about 1.7 s of scans at 40 Hz";
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2];
  // 0.01 rad is 9.5 ms of rotation at 10 rpm; one 4096-tick position unit is 0.0015 rad.
  EXPECT_NEAR(median, 0.0, 0.01) << "rig angle at render minus the motor's at the scan's host time";
}

}  // namespace
}  // namespace refmap::sim3d
