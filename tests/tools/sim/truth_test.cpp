#include "tools/sim/truth.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "sim_test_util.hpp"

namespace refmap::sim {
namespace {

using testing::add_object;
using testing::tiny_scene;

TEST(Truth, DocumentHoldsObjectsPosesAndLabels) {
  Scene s = tiny_scene({{0.0, {0, 0, 0}}, {1.0, {0.1, 0, 0}}});
  add_object(s, "mirror", "mirror", {{1.7, -0.3}, {2.3, 0.3}});
  add_object(s, "wall", "paper", {{-5.0, 3.0}, {5.0, 3.0}});
  s.objects.back().zmin = 0.0;
  s.objects.back().zmax = 2.5;
  const Simulator sim(s);
  std::ostringstream os;
  {
    TruthWriter w(os, sim.scene());
    RenderedScan scan;
    for (int k = 0; k < 3; ++k) {
      sim.render_scan(k * 0.025, scan);
      w.append(scan);
    }
    sim.render_scan(0.1, ScanOptions{540, 560}, scan);
    w.append(scan);
    EXPECT_EQ(w.scans_written(), 4U);
  }  // destructor closes the document
  const auto j = nlohmann::json::parse(os.str());
  EXPECT_EQ(j["format"], "refmap-sim-truth");
  EXPECT_EQ(j["version"], 1);
  ASSERT_EQ(j["objects"].size(), 2U);
  EXPECT_EQ(j["objects"][0]["kind"], "mirror");
  EXPECT_EQ(j["objects"][0]["z"], nullptr);
  EXPECT_EQ(j["objects"][1]["z"][1], 2.5);
  EXPECT_EQ(j["labels"]["p"], "mirrored_phantom");
  ASSERT_EQ(j["scans"].size(), 4U);
  const auto& s0 = j["scans"][0];
  EXPECT_EQ(s0["scan"], 0);
  EXPECT_EQ(s0["pose"].size(), 3U);
  // One label group per beam; one object index per echo.
  const std::string labels = s0["labels"];
  std::size_t groups = 1;
  std::size_t letters = 0;
  for (char c : labels) {
    groups += c == ' ';
    letters += c >= 'a' && c <= 'z';
  }
  EXPECT_EQ(groups, 1081U);
  EXPECT_EQ(letters, s0["objects"].size());
  // The beam along +x is the phantom of (2, 3).
  bool found = false;
  for (const auto& p : s0["phantoms"])
    if (p[0] == 540) {
      found = true;
      EXPECT_EQ(p[1], 0);
      EXPECT_NEAR(p[2].get<double>(), 2.0, 1e-4);
      EXPECT_NEAR(p[3].get<double>(), 3.0, 1e-4);
    }
  EXPECT_TRUE(found);
  EXPECT_EQ(j["scans"][3]["first_step"], 540);
  EXPECT_EQ(j["scans"][3]["last_step"], 560);
  EXPECT_EQ(labels.find("-1") != std::string::npos, true);  // beams into the void
}

}  // namespace
}  // namespace refmap::sim
