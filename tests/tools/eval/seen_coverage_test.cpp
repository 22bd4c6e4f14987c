// Coverage of what was seen (refmap-eval's coverage_seen) over real files: refmap-sim's truth
// writer renders a wall half hidden by a box, and constructed maps cover known parts of it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "tests/tools/sim/sim_test_util.hpp"
#include "tools/eval/scene_eval.hpp"
#include "tools/eval/truth_reader.hpp"
#include "tools/sim/raytracer.hpp"
#include "tools/sim/truth.hpp"

namespace refmap::eval {
namespace {

namespace fs = std::filesystem;

// The wall x = 3, y -2..2, and a box (x 1.5..2, y 0.1..1.5); the scanner drives from (0, 0) to
// (0.1, 0) looking along +x. The box's shadow starts at y = 3 * 0.1 / 2 = 0.15 on the wall (0.153
// from x = 0.1): the wall is seen from y = -2 to about 0.15, 2.15 of its 4 m.
sim::Scene half_hidden_wall() {
  sim::Scene s = sim::testing::tiny_scene({{0.0, {0.0, 0.0, 0.0}}, {1.0, {0.1, 0.0, 0.0}}});
  sim::testing::add_object(s, "wall", "paper", {{3.0, -2.0}, {3.0, 2.0}});
  sim::testing::add_object(s, "box", "paper", {{1.5, 0.1}, {2.0, 0.1}, {2.0, 1.5}, {1.5, 1.5}, {1.5, 0.1}});
  return s;
}

constexpr double kScanTimes[] = {0.0, 0.5, 1.0};
constexpr std::uint32_t kStamps[] = {1000, 1500, 2000};

class SeenCoverage : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / ("refmap_seen_coverage_" + test + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const sim::Simulator simulator(half_hidden_wall());
    {
      sim::TruthWriter writer(dir_ / "truth.json", simulator.scene());
      sim::RenderedScan scan;
      for (std::size_t i = 0; i < 3; ++i) {
        simulator.render_scan(kScanTimes[i], scan);
        writer.append(scan, kStamps[i]);
      }
      writer.finish();
    }
    // refmapd's trajectory: exactly the true poses, so the alignment is the identity.
    nlohmann::json poses = nlohmann::json::array();
    for (std::size_t i = 0; i < 3; ++i)
      poses.push_back({{"x", 0.1 * kScanTimes[i]}, {"y", 0.0}, {"yaw", 0.0}, {"sensor_time_ms", kStamps[i]}});
    std::ofstream(dir_ / "trajectory.json") << nlohmann::json{{"poses", poses}}.dump();
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A 5 cm map over x -1..4, y -3..3 with the cells on the wall from y = -2 to wall_top, and
  // (optionally) on the whole box outline.
  void write_map(double wall_top, bool with_box) const {
    constexpr int kWidth = 100, kHeight = 120;
    std::vector<unsigned char> pixels(kWidth * kHeight, 254);
    const auto mark = [&](double x, double y) {
      const int cx = static_cast<int>(std::floor((x + 1.0) / 0.05));
      const int cy = static_cast<int>(std::floor((y + 3.0) / 0.05));
      pixels[static_cast<std::size_t>((kHeight - 1 - cy) * kWidth + cx)] = 0;
    };
    for (double y = -1.975; y < wall_top; y += 0.05) mark(3.01, y);  // column centred at x = 3.025
    if (with_box) {
      const std::vector<Eigen::Vector2d> box{{1.5, 0.1}, {2.0, 0.1}, {2.0, 1.5}, {1.5, 1.5}, {1.5, 0.1}};
      for (std::size_t k = 1; k < box.size(); ++k)
        for (double t = 0.0; t <= 1.0; t += 0.005) {
          const Eigen::Vector2d p = box[k - 1] + t * (box[k] - box[k - 1]);
          mark(p.x(), p.y());
        }
    }
    std::ofstream pgm(dir_ / "map.pgm", std::ios::binary);
    pgm << "P5\n" << kWidth << ' ' << kHeight << "\n255\n";
    pgm.write(reinterpret_cast<const char*>(pixels.data()), static_cast<std::streamsize>(pixels.size()));
    std::ofstream(dir_ / "map.yaml") << "image: map.pgm\nresolution: 0.05\norigin: [-1.0, -3.0, 0.0]\n"
                                        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  }

  static const nlohmann::json& entry(const nlohmann::json& result, const std::string& id) {
    for (const auto& o : result.at("coverage_objects"))
      if (o.at("truth_id") == id) return o;
    throw std::runtime_error("no coverage entry for " + id);
  }

  fs::path dir_;
};

TEST_F(SeenCoverage, AMapOfExactlyTheSeenHalfScoresOneSeenAndAboutHalfWhole) {
  write_map(0.15, true);
  const Truth truth = read_truth((dir_ / "truth.json").string());
  ASSERT_TRUE(truth.has_seen_parts);
  const nlohmann::json r = evaluate_run(truth, dir_.string(), {.list_unmapped_seen = true});
  EXPECT_NEAR(r.at("ate_rmse_m").get<double>(), 0.0, 1e-6);
  EXPECT_EQ(r.at("phantom_cells"), 0);
  const auto& wall = entry(r, "wall");
  EXPECT_NEAR(wall.at("seen_length_m").get<double>(), 2.15, 0.02);
  // Whole length: the 2.15 m mapped (plus the 5 cm tolerance past the last cell) of 4 m.
  EXPECT_NEAR(wall.at("coverage").get<double>(), 2.15 / 4.0, 0.02);
  EXPECT_NEAR(wall.at("coverage_seen").get<double>(), 1.0, 1e-9);
  const auto& box = entry(r, "box");
  EXPECT_NEAR(box.at("coverage").get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(box.at("coverage_seen").get<double>(), 1.0, 1e-9);
  // The category sums wall and box: the whole-length figure misses the hidden 1.85 m of 7.8 m.
  EXPECT_NEAR(r.at("coverage").at("walls").get<double>(), 1.0 - 1.85 / 7.8, 0.01);
  EXPECT_NEAR(r.at("coverage_seen").at("walls").get<double>(), 1.0, 1e-9);
  EXPECT_TRUE(r.at("coverage_seen").at("mirror").is_null());
  EXPECT_TRUE(r.at("unmapped_seen").empty());
}

TEST_F(SeenCoverage, ListsTheSeenPartsLeftUnmapped) {
  write_map(-1.0, true);  // the wall mapped up to y = -1 only
  const Truth truth = read_truth((dir_ / "truth.json").string());
  const nlohmann::json r = evaluate_run(truth, dir_.string(), {.list_unmapped_seen = true});
  // Mapped: up to the cell centred at y = -1.025 and 4.33 cm on (5 cm from the centre, 2.5 cm
  // off the wall), y -2 .. -0.982; seen: y -2 .. 0.15.
  EXPECT_NEAR(entry(r, "wall").at("coverage_seen").get<double>(), 1.018 / 2.15, 0.01);
  ASSERT_EQ(r.at("unmapped_seen").size(), 1U);
  const auto& part = r.at("unmapped_seen")[0];
  EXPECT_EQ(part.at("truth_id"), "wall");
  EXPECT_EQ(part.at("category"), "walls");
  EXPECT_NEAR(part.at("a")[0].get<double>(), 3.0, 1e-9);
  EXPECT_NEAR(part.at("a")[1].get<double>(), -0.982, 0.01);
  EXPECT_NEAR(part.at("b")[1].get<double>(), 0.15, 0.02);
  EXPECT_NEAR(part.at("length_m").get<double>(), 0.15 + 0.982, 0.02);
  EXPECT_FALSE(evaluate_run(truth, dir_.string()).contains("unmapped_seen"));  // only on request
}

TEST_F(SeenCoverage, ATruthWithoutSeenPartsKeepsTheWholeLengthFiguresAlone) {
  write_map(0.15, true);
  nlohmann::json doc;
  std::ifstream(dir_ / "truth.json") >> doc;
  const Truth with = read_truth((dir_ / "truth.json").string());
  doc.erase("seen_parts");  // as written before the key existed
  std::ofstream(dir_ / "old_truth.json") << doc.dump();
  const Truth without = read_truth((dir_ / "old_truth.json").string());
  EXPECT_FALSE(without.has_seen_parts);
  const nlohmann::json r_old = evaluate_run(without, dir_.string());
  const nlohmann::json r_new = evaluate_run(with, dir_.string());
  EXPECT_EQ(r_old.at("coverage"), r_new.at("coverage"));
  for (const char* category : {"mirror", "glass", "behind_glass", "walls"})
    EXPECT_TRUE(r_old.at("coverage_seen").at(category).is_null()) << category;
  EXPECT_FALSE(entry(r_old, "wall").contains("coverage_seen"));
  EXPECT_EQ(entry(r_old, "wall").at("coverage"), entry(r_new, "wall").at("coverage"));
}

}  // namespace
}  // namespace refmap::eval
