// The 3D stage with its rig angle from the real Dynamixel driver over a real pseudo-terminal,
// against the XM430 emulator (tools/sim/motor): the scans are rendered in real time with the
// emulated shaft's angle, so the map only fits the scene if every beam got the motor's angle.
// Waits are generous (a loaded 2-core machine); nothing asserts speed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <thread>

#include "drivers/motor/dynamixel_motor.hpp"
#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "sim_scans.hpp"
#include "tools/sim/motor/pty_motor_server.hpp"

namespace refmap::pipeline {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// 10 rpm -> goal velocity 44 units x 0.229 rpm.
constexpr double kShaftRadPerSecond = 44 * 0.229 * 2.0 * std::numbers::pi / 60.0;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

class CountingSink final : public scip::ScanSink {
 public:
  void on_scan(const scip::TimedScan&) override { ++scans; }
  std::uint64_t scans = 0;
};

TEST(Pipeline3dMotor, BeamsTakeTheMotorsAngleOverARealPtyAcrossAnUnplug) {
  char pattern[] = "/tmp/refmap-p3d-motor-XXXXXX";
  ASSERT_NE(::mkdtemp(pattern), nullptr);
  const std::string dir = pattern;
  sim::motor::PtyMotorServerOptions so;
  so.link_path = dir + "/ttyMOTOR";
  auto server = std::make_unique<sim::motor::PtyMotorServer>(so);

  motor::DynamixelOptions mo;
  mo.device = so.link_path;
  mo.reply_timeout = 60ms;
  mo.backoff_initial = 50ms;
  mo.backoff_max = 200ms;
  mo.bus_watchdog = 2000ms;  // a starved thread must not stop the shaft under the test
  motor::DynamixelMotor rig_motor(mo);
  rig_motor.start(10.0);
  const auto until = Clock::now() + 15s;
  while (rig_motor.health().state != motor::MotorState::Running && Clock::now() < until) std::this_thread::sleep_for(5ms);
  ASSERT_EQ(rig_motor.health().state, motor::MotorState::Running);

  // The robot stands 3 m from the door for the whole test.
  const sim3d::Scene3d scene = testing::scene_with_trajectory(
      "room-mirror-3d", "trajectory:\n  poses:\n    - [0, 3.0, 2.5, 0]\n    - [60, 3.0, 2.5, 0]\n");
  const sim3d::Simulator3d simulator(scene);
  Pipeline3dOptions options;
  options.rig = testing::extrinsics_of(scene);
  options.angle_source = RigAngleSource::Motor;
  options.localisation = Localisation::Fixed;
  options.fixed_pose = {3.0, 2.5, 0.0};
  options.filters = false;
  options.snapshot_every_sweeps = 0;
  CountingSink two_d;
  Pipeline3d pipe(options, &rig_motor, &two_d, nullptr);

  // 3.5 s of scans at 40 Hz: more than a half turn of the shaft, wherever it started.
  constexpr int kScans = 140;
  const std::int64_t t0 = now_ns();
  scip::Scan scan;
  sim3d::RenderedScan3 rendered;
  int expected_horizontal = 0, scans_near_window_edge = 0;
  const double window = options.horizontal_window_deg * std::numbers::pi / 180.0;
  for (int k = 0; k < kScans; ++k) {
    std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(t0 + k * 25'000'000LL)));
    const std::int64_t host = now_ns();
    const double shaft = server->angle_rad();
    const double t = static_cast<double>(host - t0) * 1e-9;
    // The truth: the shaft's angle now, turning at its commanded rate during the scan's beams.
    const sim3d::FunctionRigAngle angle([&](double s) { return shaft + kShaftRadPerSecond * (s - t); });
    simulator.render_scan(t, angle, rendered);
    scan.echo.kind = scip::Measurement::NE;
    scan.echo.start_step = rendered.first_step;
    scan.echo.end_step = rendered.first_step + static_cast<int>(rendered.beams.size()) - 1;
    scan.steps.resize(rendered.beams.size());
    sim::to_scip_steps(rendered, std::span<scip::StepEchoes>(scan.steps));
    const double mid = std::abs(slam::wrap_angle(0.5 * (rendered.start_rig_angle + rendered.end_rig_angle)));
    const double off = std::min(mid, std::numbers::pi - mid);
    if (off <= window) ++expected_horizontal;
    if (std::abs(off - window) < 0.3 * std::numbers::pi / 180.0) ++scans_near_window_edge;
    pipe.on_scan(scip::TimedScan{scan, host, 5000 + 25 * static_cast<std::uint64_t>(k), 0});
    // Unplugged for 0.3 s (the shaft keeps turning: its bus watchdog is longer): the driver
    // reconnects with a new session, the stage restarts its angle track.
    if (k == 50) server->unplug(300ms);
  }
  std::this_thread::sleep_for(200ms);  // readings past the last scan's end
  pipe.finish();
  rig_motor.stop();

  const Pipeline3dStats s = pipe.stats();
  EXPECT_EQ(s.scans_in, static_cast<std::uint64_t>(kScans));
  EXPECT_GT(s.motor_readings, 100u) << "50 Hz for 3.5 s";
  EXPECT_EQ(s.motor_readings_dropped, 0u);
  EXPECT_GE(s.motor_sessions, 1u) << "the reconnect";
  EXPECT_GE(rig_motor.health().reconnects, 1u);
  // Scans in the gap have no angle (counted); all others are placed.
  EXPECT_LT(s.scans_without_angle + s.sweep_counters.beams_without_angle / 1081, 40u);
  EXPECT_GT(s.sweep_counters.scans, 100u);
  EXPECT_GE(s.sweeps, 2u) << "more than a half turn crosses a cut";
  // The lines near horizontal by the truth, to within the scans whose angle lies at the window's
  // edge (the driver judges from readings up to a poll period old).
  EXPECT_GT(expected_horizontal, 0);
  EXPECT_NEAR(static_cast<double>(two_d.scans), expected_horizontal, scans_near_window_edge + 1.0);

  const auto snap = pipe.snapshot();
  ASSERT_TRUE(snap);
  ASSERT_GT(snap->occupied.value->size(), 10000u);
  std::size_t off_wall = 0, inside = 0;
  for (const Eigen::Vector3f& v : *snap->occupied.value) {
    if (v.x() > 6.02f) continue;  // unfiltered: the mirror's phantoms, behind the door
    ++inside;
    // The room's walls, floor and ceiling (the door and the mirrors are within 6 cm of a wall).
    const double d = std::min({std::abs(v.x()), std::abs(6.0f - v.x()), std::abs(v.y()), std::abs(5.0f - v.y()),
                               std::abs(v.z()), std::abs(2.6f - v.z())});
    if (d > 0.08) ++off_wall;
  }
  ASSERT_GT(inside, 10000u);
  // The scan planes really turned: floor and ceiling are mapped, not just a horizontal ring.
  const auto floor = std::count_if(snap->occupied.value->begin(), snap->occupied.value->end(), [](const Eigen::Vector3f& v) { return v.z() < 0.05f; });
  const auto ceiling = std::count_if(snap->occupied.value->begin(), snap->occupied.value->end(), [](const Eigen::Vector3f& v) { return v.z() > 2.55f; });
  RecordProperty("inside", static_cast<int>(inside));
  RecordProperty("off_wall", static_cast<int>(off_wall));
  RecordProperty("readings", static_cast<int>(s.motor_readings));
  RecordProperty("sessions", static_cast<int>(s.motor_sessions));
  RecordProperty("beams_without_angle", static_cast<int>(s.sweep_counters.beams_without_angle));
  RecordProperty("scans_without_angle", static_cast<int>(s.scans_without_angle));
  RecordProperty("forwarded", static_cast<int>(two_d.scans));
  RecordProperty("expected_horizontal", expected_horizontal);
  EXPECT_GT(floor, 1000);
  EXPECT_GT(ceiling, 1000);
  EXPECT_LT(static_cast<double>(off_wall), 0.02 * static_cast<double>(inside)) << off_wall << " of " << inside;

  server.reset();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

}  // namespace
}  // namespace refmap::pipeline
