// The issue-2 client pointed at refmap-sim (real loopback TCP): decoded ranges equal the ray
// tracer's ground truth for the same scan and beam, exactly with noise off and within the
// configured noise with noise on.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "drivers/scip/client.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/server.hpp"
#include "tools/sim/simulator_renderer.hpp"

namespace refmap::sim {
namespace {

using namespace std::chrono_literals;

// Keeps the first scans as decoded by the driver, with their sensor stamps.
class Collect : public scip::ScanSink {
 public:
  explicit Collect(std::size_t wanted) : wanted_(wanted) {}
  void on_scan(const scip::TimedScan& s) override {
    std::lock_guard lock(mutex_);
    if (scans_.size() < wanted_) scans_.push_back({s.raw_stamp_ms, s.scan.steps});
    if (scans_.size() >= wanted_) done_ = true;
  }
  bool done() const { return done_; }
  std::vector<std::pair<std::uint32_t, std::vector<scip::StepEchoes>>> scans() {
    std::lock_guard lock(mutex_);
    return scans_;
  }

 private:
  std::size_t wanted_;
  std::mutex mutex_;
  std::atomic<bool> done_{false};
  std::vector<std::pair<std::uint32_t, std::vector<scip::StepEchoes>>> scans_;
};

// Streams `count` NE scans of `scene` through refmap-sim's server into the real client.
std::vector<std::pair<std::uint32_t, std::vector<scip::StepEchoes>>> stream(const Simulator& simulator,
                                                                           std::size_t count) {
  SimulatorRenderer renderer(simulator, nullptr);
  boost::asio::io_context io;
  ServerConfig config;
  config.port = 0;
  config.speed = 0.0;  // as fast as the client reads
  Server server(io, renderer, config);
  std::thread server_thread([&] { io.run(); });

  scip::ClientOptions options;
  options.host = "127.0.0.1";
  options.port = server.port();
  Collect sink(count);
  scip::Client client(options, sink);
  std::thread client_thread([&] { client.run(); });
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!sink.done() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(5ms);
  client.stop();
  client_thread.join();
  server.stop();
  server_thread.join();
  return sink.scans();
}

Scene office(bool noise) {
  Scene scene = load_scene(std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes/office-mirror.yaml");
  scene.noise = noise;
  return scene;
}

TEST(DriverAgainstTruth, NoiseOffRangesAreExactlyTheRayTracersRanges) {
  const Simulator simulator(office(false));
  const auto scans = stream(simulator, 40);
  ASSERT_EQ(scans.size(), 40u);
  RenderedScan truth;
  for (const auto& [stamp, steps] : scans) {
    // The simulated sensor clock runs with scene time (docs/simulator.md): stamp = scene ms.
    simulator.render_scan(stamp * 1e-3, truth);
    ASSERT_EQ(steps.size(), truth.beams.size());
    for (std::size_t b = 0; b < steps.size(); ++b) {
      const RenderedBeam& beam = truth.beams[b];
      if (beam.echo_count == 0) {
        ASSERT_EQ(steps[b].count, 1);
        EXPECT_EQ(steps[b].echo[0].range_mm, beam.error);  // the SCIP error code
        continue;
      }
      ASSERT_EQ(steps[b].count, beam.echo_count) << "stamp " << stamp << " step " << b;
      for (int e = 0; e < beam.echo_count; ++e) {
        EXPECT_EQ(steps[b].echo[static_cast<std::size_t>(e)].range_mm,
                  beam.echoes[static_cast<std::size_t>(e)].range_mm);
        EXPECT_EQ(steps[b].echo[static_cast<std::size_t>(e)].intensity,
                  beam.echoes[static_cast<std::size_t>(e)].intensity);
      }
    }
  }
}

TEST(DriverAgainstTruth, NoisyRangesStayWithinTheConfiguredNoiseOfTheTruth) {
  const Scene noisy = office(true);
  const double sigma_mm = noisy.scanner.range_noise_m * 1000.0;
  const Simulator with_noise(noisy);
  const Simulator exact(office(false));
  const auto scans = stream(with_noise, 40);
  ASSERT_EQ(scans.size(), 40u);
  RenderedScan truth;
  std::size_t compared = 0, outside = 0;
  double sum_sq = 0;
  for (const auto& [stamp, steps] : scans) {
    exact.render_scan(stamp * 1e-3, truth);
    for (std::size_t b = 0; b < steps.size(); ++b) {
      const RenderedBeam& beam = truth.beams[b];
      // Compare first echoes of plain surfaces (noise may also drop or mix echoes at edges).
      if (beam.echo_count == 0 || steps[b].count != beam.echo_count ||
          beam.echoes[0].label != EchoLabel::real_surface) {
        continue;
      }
      const double d = static_cast<double>(steps[b].echo[0].range_mm) - beam.echoes[0].range_mm;
      if (std::abs(d) > 200.0) continue;  // a mixed edge or a drop-out, not range noise
      ++compared;
      sum_sq += d * d;
      if (std::abs(d) > 5.0 * sigma_mm + 1.0) ++outside;
    }
  }
  ASSERT_GT(compared, 20000u);
  const double rms = std::sqrt(sum_sq / static_cast<double>(compared));
  EXPECT_NEAR(rms, sigma_mm, 0.15 * sigma_mm) << "range noise seen by the driver";
  // Beyond 5 sigma (p = 6e-7 for the Gaussian alone) only a few beams whose noisy echoes merged
  // differently at close surfaces remain.
  EXPECT_LT(static_cast<double>(outside) / static_cast<double>(compared), 1e-3);
}

}  // namespace
}  // namespace refmap::sim
