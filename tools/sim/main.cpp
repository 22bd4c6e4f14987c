// refmap-sim: a simulated UTM-30LX-EW on a TCP port (docs/simulator.md).
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/program_options.hpp>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "tools/sim/motor/pty_motor_server.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/server.hpp"
#include "tools/sim/simulator_renderer.hpp"
#include "tools/sim/truth.hpp"
#include "tools/sim/world3d/motor_rig_angle.hpp"
#include "tools/sim/world3d/raytracer3d.hpp"
#include "tools/sim/world3d/renderer3d.hpp"
#include "tools/sim/world3d/scene3d.hpp"
#include "tools/sim/world3d/truth3d.hpp"
#include "version/build_info.hpp"

namespace {

namespace po = boost::program_options;
using refmap::sim::kStepCount;

bool parse_listen(const std::string& text, refmap::sim::ServerConfig& config) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) return false;
  config.address = text.substr(0, colon);
  try {
    const int port = std::stoi(text.substr(colon + 1));
    if (port < 0 || port > 65535) return false;
    config.port = static_cast<std::uint16_t>(port);
  } catch (const std::exception&) {
    return false;
  }
  return !config.address.empty();
}

// Written to a temporary name and renamed, so a reader never sees a partial number.
bool write_port_file(const std::string& path, unsigned port) {
  const std::string temp = path + ".tmp";
  {
    std::ofstream out(temp, std::ios::trunc);
    if (!(out << port << '\n')) return false;
  }
  return std::rename(temp.c_str(), path.c_str()) == 0;
}

// One run of the simulator: the scene (2D or 3D) rendered into the SCIP server, with the
// optional rig motor beside it.
struct Run {
  refmap::sim::ServerConfig& config;
  refmap::sim::motor::PtyMotorServerOptions& motor;
  const std::string& scene_file;
  const std::string& truth_file;
  const std::string& port_file;
  std::optional<std::uint64_t> seed;
  double intensity_scale;  // --intensity-scale: multiplies the scene's scanner.intensity_scale
  bool quiet;

  // The emulated rig motor serves its pty from its own thread (docs/motor.md, "Emulator").
  std::unique_ptr<refmap::sim::motor::PtyMotorServer> start_motor() {
    if (motor.link_path.empty()) return nullptr;
    if (!quiet)
      motor.log = [](std::string_view line) { std::cerr << "refmap-sim: " << line << '\n'; };
    return std::make_unique<refmap::sim::motor::PtyMotorServer>(motor);
  }

  void stop_motor(refmap::sim::motor::PtyMotorServer* rig_motor) const {
    if (!rig_motor) return;
    rig_motor->stop();
    if (!quiet)
      std::cerr << "refmap-sim: motor: " << rig_motor->counters().packets.load()
                << " packets, rig angle " << rig_motor->angle_rad() << " rad\n";
  }

  // Serves `renderer` until a signal or the end of the trajectory (--once). Returns the exit
  // status.
  int serve(refmap::sim::ScanRenderer& renderer) {
    boost::asio::io_context io;
    refmap::sim::Server server(io, renderer, config);
    server.on_finished([&io] { io.stop(); });
    boost::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code& ec, int) {
      if (!ec) io.stop();
    });
    if (!port_file.empty() && !write_port_file(port_file, server.port())) {
      std::cerr << "refmap-sim: cannot write --port-file " << port_file << '\n';
      return 1;
    }
    if (!quiet)
      std::cerr << "refmap-sim: serving " << scene_file << " on " << config.address << ':'
                << server.port() << " (speed " << config.speed << ")\n";
    io.run();
    const refmap::sim::ServerCounters& c = server.counters();
    if (!quiet)
      std::cerr << "refmap-sim: " << c.sessions << " session(s), " << c.scans_sent << " scans, "
                << c.bytes_sent << " bytes\n";
    return 0;
  }

  int serve_2d() {
    refmap::sim::Scene scene = refmap::sim::load_scene(scene_file);
    scene.scanner.intensity_scale *= intensity_scale;
    const refmap::sim::Simulator simulator(std::move(scene));
    config.faults.seed = seed.value_or(simulator.scene().seed);
    std::unique_ptr<refmap::sim::TruthWriter> truth;
    if (!truth_file.empty())
      truth = std::make_unique<refmap::sim::TruthWriter>(truth_file, simulator.scene());
    refmap::sim::SimulatorRenderer renderer(simulator, truth.get());
    // A 2D scene has no rig: the emulated motor only serves its pty.
    const auto rig_motor = start_motor();
    const int status = serve(renderer);
    if (truth) truth->finish();
    stop_motor(rig_motor.get());
    return status;
  }

  // The spun scanner (docs/simulator-3d.md): with --motor-pty the rig turns with the emulated
  // motor (MotorRigAngle), otherwise at the scene's rpm.
  int serve_3d() {
    refmap::sim3d::Scene3d scene = refmap::sim3d::load_scene3d(scene_file);
    scene.scanner.intensity_scale *= intensity_scale;
    const refmap::sim3d::Simulator3d simulator(std::move(scene));
    config.faults.seed = seed.value_or(simulator.scene().seed);
    std::unique_ptr<refmap::sim3d::TruthWriter3d> truth;
    if (!truth_file.empty())
      truth = std::make_unique<refmap::sim3d::TruthWriter3d>(truth_file, simulator.scene());
    const auto rig_motor = start_motor();
    int status = 0;
    if (rig_motor) {
      refmap::sim3d::MotorRigAngle rig([&m = *rig_motor] { return m.angle_rad(); },
                                       simulator.scene().rig.start_angle);
      refmap::sim3d::Simulator3dRenderer renderer(simulator, rig, truth.get());
      status = serve(renderer);
    } else {
      const refmap::sim3d::ConstantRateRig rig(simulator.scene().rig);
      refmap::sim3d::Simulator3dRenderer renderer(simulator, rig, truth.get());
      status = serve(renderer);
    }
    if (truth) truth->finish();
    stop_motor(rig_motor.get());
    return status;
  }
};

}  // namespace

int main(int argc, char** argv) {
  refmap::sim::ServerConfig config;
  refmap::sim::FaultConfig& f = config.faults;
  std::string scene_file, listen = "127.0.0.1:10940", truth_file, clock;
  bool once = false, loop = false, quiet = false;
  double intensity_scale = 1.0;
  std::string port_file;
  std::optional<std::uint64_t> seed;
  // The rig's servo (docs/motor.md, "Emulator"): off unless --motor-pty is given.
  refmap::sim::motor::PtyMotorServerOptions motor;
  unsigned motor_id = 1, motor_temperature = 35;
  po::options_description options("refmap-sim: a simulated Hokuyo UTM-30LX-EW (SCIP 2.0 over TCP)");
  options.add_options()("help,h", "show this help")("version",
                                                    "print the version and build, then exit")(
      "scene", po::value(&scene_file)->required(), "scene file (YAML, docs/scene-format.md)")(
      "listen", po::value(&listen)->default_value(listen), "address:port to serve (port 0: any)")(
      "speed", po::value(&config.speed)->default_value(1.0),
      "scene seconds per host second; 0 = as fast as the client reads")(
      "once", po::bool_switch(&once), "close the link and exit when the trajectory ends")(
      "loop", po::bool_switch(&loop), "repeat the trajectory")(
      "truth", po::value(&truth_file), "ground-truth JSON file (docs/scene-format.md)")(
      "seed", po::value<std::uint64_t>(), "fault seed (default: the scene's seed)")(
      "clock", po::value(&clock),
      "sensor clock: scene | host (default scene; host with --motor-pty)")(
      "clock-start", po::value(&config.sensor.clock_start_ms)->default_value(0),
      "sensor clock at start (ms)")("drop-after", po::value(&f.drop_after)->default_value(0),
                                    "drop the link after N scans")(
      "corrupt-checks", po::value(&f.corrupt_checks)->default_value(0.0),
      "fraction of data-line check characters to corrupt")(
      "garbage-every", po::value(&f.garbage_every)->default_value(0),
      "a garbage burst every N scans")("stall-after", po::value(&f.stall_after)->default_value(0),
                                       "stall after N scans")(
      "stall-seconds", po::value(&f.stall_seconds)->default_value(0.0), "stall length (s)")(
      "refuse-seconds", po::value(&f.refuse_seconds)->default_value(0.0),
      "reset connections for the first T seconds")(
      "tm0-fail-seconds", po::value(&f.tm0_fail_seconds)->default_value(0.0),
      "TM0 answers status 10 for T seconds after a connection")(
      "port-file", po::value(&port_file),
      "once listening, write the bound port to this file (atomically; for --listen ...:0)")(
      "motor-pty", po::value(&motor.link_path),
      "also emulate the rig's Dynamixel XM430 on a pseudo-terminal, its slave linked at PATH")(
      "motor-id", po::value(&motor_id)->default_value(motor_id), "the emulated servo's ID")(
      "motor-temperature", po::value(&motor_temperature)->default_value(motor_temperature),
      "the emulated servo's temperature (degC)")(
      "motor-drop-every", po::value(&motor.faults.drop_every)->default_value(0),
      "drop every N-th motor reply")("motor-bad-crc-every",
                                     po::value(&motor.faults.bad_crc_every)->default_value(0),
                                     "corrupt the CRC of every N-th motor reply")(
      "motor-stall-after", po::value(&motor.faults.stall_after_s)->default_value(0.0),
      "block the motor's shaft S seconds after start ...")(
      "motor-stall-seconds", po::value(&motor.faults.stall_seconds)->default_value(0.0),
      "... for S seconds")("motor-unplug-after",
                           po::value(&motor.faults.unplug_after_s)->default_value(0.0),
                           "unplug the motor's pty S seconds after start ...")(
      "motor-replug-seconds", po::value(&motor.faults.replug_seconds)->default_value(1.0),
      "... and re-plug it (same symlink) S seconds later")(
      "intensity-scale", po::value(&intensity_scale)->default_value(1.0),
      "multiply every reported intensity by F (units only; docs/simulator.md)")(
      "quiet,q", po::bool_switch(&quiet), "no event log on stderr");
  try {
    po::variables_map vm;
    po::store(po::parse_command_line(argc, argv, options), vm);
    if (vm.count("help")) {
      std::cout << options << '\n';
      return 0;
    }
    if (vm.count("version")) {
      std::cout << refmap::build::version_line("refmap-sim") << '\n';
      return 0;
    }
    po::notify(vm);
    if (vm.count("seed")) seed = vm["seed"].as<std::uint64_t>();
  } catch (const std::exception& e) {
    std::cerr << "refmap-sim: " << e.what() << "\n" << options << '\n';
    return 2;
  }
  if (!parse_listen(listen, config)) {
    std::cerr << "refmap-sim: --listen wants address:port, got '" << listen << "'\n";
    return 2;
  }
  if (once && loop) {
    std::cerr << "refmap-sim: --once and --loop exclude each other\n";
    return 2;
  }
  // The emulated motor runs on host time. A client places each scan's beams at the motor angle
  // of the scan's host time, which it gets from the sensor clock and TM; a sensor clock that
  // stands still between scans (scene) puts every stamp behind the host time it was rendered
  // at by the time from TM to the first scan, a rig angle error of about 1.5 degrees at 10 rpm.
  // A real sensor's clock runs on; so does the host clock.
  if (clock.empty()) clock = motor.link_path.empty() ? "scene" : "host";
  if (clock != "scene" && clock != "host") {
    std::cerr << "refmap-sim: --clock is scene or host\n";
    return 2;
  }
  if (!(intensity_scale >= 1e-3 && intensity_scale <= 1e3)) {
    std::cerr << "refmap-sim: --intensity-scale must be in [0.001, 1000]\n";
    return 2;
  }
  if (config.speed < 0.0 || f.corrupt_checks < 0.0 || f.corrupt_checks > 1.0 ||
      f.stall_seconds < 0.0 || f.refuse_seconds < 0.0 || f.tm0_fail_seconds < 0.0) {
    std::cerr << "refmap-sim: --speed and the fault durations must be >= 0, "
                 "--corrupt-checks in [0, 1]\n";
    return 2;
  }
  if (motor_id > refmap::motor::kMaxId || motor_temperature > 100 ||
      motor.faults.stall_after_s < 0.0 || motor.faults.stall_seconds < 0.0 ||
      motor.faults.unplug_after_s < 0.0 || motor.faults.replug_seconds < 0.0) {
    std::cerr << "refmap-sim: --motor-id is 0..252, --motor-temperature 0..100, "
                 "the motor fault times >= 0\n";
    return 2;
  }
  motor.servo.id = static_cast<std::uint8_t>(motor_id);
  motor.servo.temperature_c = static_cast<std::uint8_t>(motor_temperature);
  config.clock = clock == "host" ? refmap::sim::ClockMode::host : refmap::sim::ClockMode::scene;
  config.sensor.trajectory_end = once   ? refmap::sim::TrajectoryEnd::once
                                 : loop ? refmap::sim::TrajectoryEnd::loop
                                        : refmap::sim::TrajectoryEnd::hold;
  if (!quiet)
    config.log = [](std::string_view line) { std::cerr << "refmap-sim: " << line << '\n'; };

  try {
    Run run{config, motor, scene_file, truth_file, port_file, seed, intensity_scale, quiet};
    return refmap::sim3d::is_scene3d_file(scene_file) ? run.serve_3d() : run.serve_2d();
  } catch (const std::exception& e) {
    std::cerr << "refmap-sim: " << e.what() << '\n';
    return 1;
  }
}
