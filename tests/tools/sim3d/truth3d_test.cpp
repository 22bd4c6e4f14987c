// The 3D truth file (JSON lines) and the SCIP side: a 3D scene served through the simulated
// sensor's state machine decodes to the rendered echoes.
#include "tools/sim/world3d/truth3d.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/tools/sim/sim_server_support.hpp"
#include "tests/tools/sim3d/sim3d_test_util.hpp"
#include "tools/bench/allocation_counter.hpp"
#include "tools/sim/world3d/renderer3d.hpp"

namespace refmap::sim3d {
namespace {

using nlohmann::json;

using testing::bundled;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(Truth3d, HeaderThenOneLinePerScanWithRigAngleLabelsAndPhantoms) {
  const Simulator3d sim(bundled("room-mirror-3d.yaml"));
  const ConstantRateRig rig(sim.scene().rig);
  std::ostringstream out;
  RenderedScan3 scan;
  int phantom_letters = 0;
  std::size_t echoes = 0;
  {
    TruthWriter3d truth(out, sim.scene());
    for (int k = 0; k < 40; ++k) {
      sim.render_scan(k * 0.025, rig, scan);
      for (const RenderedBeam3& b : scan.beams) {
        echoes += b.echo_count;
        for (int i = 0; i < b.echo_count; ++i)
          phantom_letters +=
              b.echoes[static_cast<std::size_t>(i)].label == EchoLabel::mirrored_phantom;
      }
      truth.append(scan, static_cast<std::uint32_t>(1000 + 25 * k));
    }
    truth.finish();
    EXPECT_EQ(truth.scans_written(), 40u);
  }
  const auto lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), 41u);
  const json head = json::parse(lines[0]);
  EXPECT_EQ(head["format"], "refmap-sim3d-truth");
  EXPECT_EQ(head["version"], 1);
  EXPECT_EQ(head["objects"].size(), sim.scene().objects.size());
  EXPECT_EQ(head["objects"][0]["id"], "room");
  EXPECT_EQ(head["objects"][0]["faces"].size(), 5u);
  EXPECT_DOUBLE_EQ(head["rig"]["rpm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(head["rig"]["mount"][2].get<double>(), 0.5);
  EXPECT_EQ(head["labels"]["p"], "mirrored_phantom");
  int phantoms = 0;
  std::size_t objects = 0;
  for (int k = 0; k < 40; ++k) {
    const json j = json::parse(lines[static_cast<std::size_t>(k + 1)]);
    EXPECT_EQ(j["scan"], k);
    EXPECT_EQ(j["stamp_ms"], 1000 + 25 * k);
    // 10 rpm from angle 0: 60 degrees a second.
    EXPECT_NEAR(j["rig_angle"].get<double>(), std::numbers::pi / 3 * k * 0.025, 1e-6);
    EXPECT_NEAR(j["rig_angle_end"].get<double>(), std::numbers::pi / 3 * (k * 0.025 + 0.01875),
                1e-6);
    const std::string labels = j["labels"];
    EXPECT_EQ(std::count(labels.begin(), labels.end(), ' '), 1080);
    objects += j["objects"].size();
    for (const json& p : j["phantoms"]) {
      ASSERT_EQ(p.size(), 5u);  // step, echo, x, y, z
      ++phantoms;
    }
  }
  EXPECT_EQ(objects, echoes);
  EXPECT_EQ(phantoms, phantom_letters);
  EXPECT_GT(phantoms, 0);
}

TEST(Truth3d, SameSceneAndSeedWriteTheSameBytes) {
  auto render = [] {
    const Simulator3d sim(bundled("stairway-glass-3d.yaml"));
    const ConstantRateRig rig(sim.scene().rig);
    std::ostringstream out;
    TruthWriter3d truth(out, sim.scene());
    RenderedScan3 scan;
    std::string steps_bytes;
    std::vector<scip::StepEchoes> steps(1081);
    for (int k = 0; k < 20; ++k) {
      sim.render_scan(k * 0.1, rig, scan);
      truth.append(scan);
      to_scip_steps(scan, steps);
      for (const auto& s : steps)
        for (int e = 0; e < s.count; ++e)
          steps_bytes += std::to_string(s.echo[static_cast<std::size_t>(e)].range_mm) + "," +
                         std::to_string(s.echo[static_cast<std::size_t>(e)].intensity) + ";";
    }
    truth.finish();
    return out.str() + steps_bytes;
  };
  EXPECT_EQ(render(), render());
}

TEST(Renderer3d, SensorStateServesTheRenderedThreeDScans) {
  const Simulator3d sim(bundled("room-mirror-3d.yaml"));
  const ConstantRateRig rig(sim.scene().rig);
  std::ostringstream truth_text;
  TruthWriter3d truth(truth_text, sim.scene());
  Simulator3dRenderer renderer(sim, rig, &truth);
  sim::SensorState state(renderer);
  std::string out;
  state.handle_request("BM", out);
  out.clear();
  state.handle_request("ME0000108001002", out);  // two multi-echo scans with intensities
  state.scan_period(out);
  state.scan_period(out);
  const auto replies = sim::testing::decode(out);
  std::vector<const scip::Scan*> scans;
  for (const auto& r : replies)
    if (r.scan) scans.push_back(&*r.scan);
  ASSERT_EQ(scans.size(), 2u);
  // Independently rendered at the session's scene times 0 and 25 ms.
  RenderedScan3 expected;
  std::vector<scip::StepEchoes> steps(1081);
  for (int k = 0; k < 2; ++k) {
    sim.render_scan(k * 0.025, rig, expected);
    to_scip_steps(expected, steps);
    EXPECT_EQ(scans[static_cast<std::size_t>(k)]->steps, steps) << k;
  }
  EXPECT_EQ(truth.scans_written(), 2u);
  EXPECT_EQ(renderer.duration_s(), sim.trajectory_duration());
}

TEST(Allocation3d, RenderScanDoesNotAllocateAfterWarmUp) {
  const Simulator3d sim(bundled("room-mirror-3d.yaml"));
  const ConstantRateRig rig(sim.scene().rig);
  RenderedScan3 scan;
  sim.render_scan(0.0, rig, scan);  // sizes the buffer
  const std::size_t before = bench::g_allocations.load();
  for (int k = 1; k < 40; ++k) sim.render_scan(k * 0.025, rig, scan);
  sim.render_scan(2.0, rig, ScanOptions{100, 900}, scan);
  EXPECT_EQ(bench::g_allocations.load() - before, 0u);
}

}  // namespace
}  // namespace refmap::sim3d
