// refmap-eval: offline evaluations of refmap's algorithms (docs/eval.md).
//   refmap-eval --truth TRUTH.json --run DIR [--baseline DIR] [--json] [--unmapped]
//                                      a refmapd run against refmap-sim's ground truth (2D, or
//                                      3D when TRUTH is a refmap-sim3d-truth file)
//   refmap-eval carmen FILE [--json] [--max-scans N] [--per-scan] [--size-exp N] ...
//                                      2D TSD-SLAM over a CARMEN log vs its reference poses
#include <boost/program_options.hpp>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/image/png.hpp"
#include "daemon/progress/terminal_progress.hpp"
#include "tools/eval/carmen.hpp"
#include "tools/eval/carmen_eval.hpp"
#include "tools/eval/plot.hpp"
#include "tools/eval/scene3d_eval.hpp"
#include "tools/eval/scene_eval.hpp"
#include "tools/eval/truth_reader.hpp"
#include "version/build_info.hpp"

namespace po = boost::program_options;

namespace {

struct CarmenArgs {
  std::string file;
  std::size_t max_scans = 0;
  bool wide_search = true;
  bool detect_no_return = true;
  refmap::slam::TsdSlam2dOptions slam = refmap::eval::carmen_slam_options();
};

// The carmen subcommand's flags (also listed by `refmap-eval --help`).
po::options_description carmen_options(CarmenArgs& a) {
  refmap::slam::TsdSlam2dOptions& slam = a.slam;
  po::options_description opts("refmap-eval carmen FILE [options]");
  opts.add_options()("help,h", "this help")("file", po::value(&a.file),
                                            "CARMEN log (.log or .log.gz)")(
      "json", "print the result as one JSON object")(
      "max-scans", po::value(&a.max_scans), "use only the first N scans of the log (0: all)")(
      "per-scan",
      "also print one line per scan: index, accepted, path (local, coarse, wide: the "
      "wide search ran, reloc: its pose was taken), inlier fraction, translation and "
      "rotation error of the motion ending there")(
      "size-exp", po::value(&slam.grid.size_exp),
      "map side 2^N cells (slam2d.size_exp; default 11)")(
      "wide-search", po::value(&a.wide_search),
      "wide search after a failed registration, 1 or 0 (slam2d.wide_search)")(
      "wide-window-translation", po::value(&slam.wide_search.window_translation),
      "m: wide search half-width (slam2d.wide_search_translation_m)")(
      "wide-window-rotation", po::value(&slam.wide_search.window_rotation),
      "rad: wide search half-width (slam2d.wide_search_rotation_rad)")(
      "max-correction-translation", po::value(&slam.max_correction_translation),
      "m: reject corrections of the prediction larger than this (thesis: 1.0)")(
      "max-correction-sin-rotation", po::value(&slam.max_correction_sin_rotation),
      "reject corrections whose |sin(yaw)| exceeds this (thesis: 0.5)")(
      "motion-damping", po::value(&slam.motion_damping),
      "constant-velocity prediction = pose * (damping * last motion)")(
      "free-score", po::value(&slam.registration.search.free_score),
      "coarse search: score of a scan point in known free space, -1..0")(
      "prior-translation", po::value(&slam.registration.search.prior_translation),
      "coarse search: motion prior, 1/m^2")(
      "weak-ratio", po::value(&slam.registration.icp.weak_ratio),
      "ICP: eigenvalue ratio below which a direction is held at the prediction, 0..1 (0: off)")(
      "max-range", po::value(&slam.max_range),
      "m: longer scan points are ignored (slam2d.max_range_m)")(
      "search-max-range", po::value(&slam.registration.search.max_range),
      "m: the coarse and wide searches ignore longer points")(
      "search-range-weight", po::value(&slam.registration.search.range_weight),
      "coarse and wide searches: weight each point by its range, 1 or 0")(
      "detect-no-return", po::value(&a.detect_no_return),
      "1: the log's largest reading (less 1 %) and longer are no returns; 0: 80 m")(
      "prior-rotation", po::value(&slam.registration.search.prior_rotation),
      "coarse search: motion prior, 1/rad^2");
  return opts;
}

const char* scan_path(const refmap::eval::CarmenScanRecord& s) {
  if (s.relocalised) return "reloc";
  if (s.wide_search) return "wide";
  return s.coarse_used ? "coarse" : "local";
}

int run_carmen(const std::vector<std::string>& args) {
  CarmenArgs a;
  const po::options_description opts = carmen_options(a);
  po::positional_options_description pos;
  pos.add("file", 1);
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(opts).positional(pos).run(), vm);
  if (vm.count("help") != 0U) {
    std::cout << opts << '\n';
    return 0;
  }
  po::notify(vm);
  if (a.file.empty()) throw std::runtime_error("a CARMEN log FILE is required");
  a.slam.wide_search.enabled = a.wide_search;
  const std::string& file = a.file;
  const std::size_t max_scans = a.max_scans;

  refmap::eval::CarmenLog log = refmap::eval::read_carmen_file(file);
  if (max_scans > 0 && log.scans.size() > max_scans) log.scans.resize(max_scans);
  if (log.scans.empty()) {
    std::cerr << "refmap-eval carmen: no FLASER scans in " << file << '\n';
    return 1;
  }
  // On a terminal: scans mapped of the log's, rate and time left (docs/eval.md).
  refmap::daemon::progress::TerminalProgress progress("carmen",
                                                      refmap::daemon::progress::ProgressUnit::Scans,
                                                      static_cast<double>(log.scans.size()));
  const float no_return = a.detect_no_return ? refmap::eval::carmen_no_return_range(log)
                                             : refmap::eval::kCarmenNoReturnRange;
  const auto r =
      refmap::eval::evaluate_carmen(log, a.slam, no_return, [&progress](std::size_t done) {
        progress.update({static_cast<double>(done), done});
      });
  progress.finish({static_cast<double>(log.scans.size()), log.scans.size()});
  if (vm.count("per-scan") != 0U) {
    for (std::size_t i = 0; i < r.per_scan.size(); ++i) {
      const auto& s = r.per_scan[i];
      std::fprintf(stderr,
                   "scan %zu accepted %d path %s inliers %.3f trans_err %.4f rot_err %.3f "
                   "motion %.3f %.3f %.2f reference %.3f %.3f %.2f\n",
                   i, s.accepted ? 1 : 0, scan_path(s), s.inlier_fraction, s.trans_err_m,
                   s.rot_err_deg, s.motion.x, s.motion.y, s.motion.yaw * 180.0 / M_PI,
                   s.reference_motion.x, s.reference_motion.y,
                   s.reference_motion.yaw * 180.0 / M_PI);
    }
  }
  if (vm.count("json") != 0U) {
    const nlohmann::json j = {{"scans", r.scans},
                              {"rejected", r.rejected},
                              {"relocalisations", r.relocalisations},
                              {"wide_searches", r.wide_searches},
                              {"map_extent_m", r.map_extent_m},
                              {"peak_map_bytes", r.peak_map_bytes},
                              {"trans_err_mean_m", r.trans_m.mean},
                              {"trans_err_median_m", r.trans_m.median},
                              {"trans_err_max_m", r.trans_m.max},
                              {"rot_err_mean_deg", r.rot_deg.mean},
                              {"rot_err_median_deg", r.rot_deg.median},
                              {"rot_err_max_deg", r.rot_deg.max},
                              {"malformed_lines", log.malformed},
                              {"mean_scan_us", r.mean_scan_us}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf(
        "scans %lld, rejected %lld, relocalisations %lld, wide searches %lld, malformed lines %d, "
        "%.0f us per scan\n",
        static_cast<long long>(r.scans), static_cast<long long>(r.rejected),
        static_cast<long long>(r.relocalisations), static_cast<long long>(r.wide_searches),
        log.malformed, r.mean_scan_us);
    std::printf("map extent [m]: x %.2f .. %.2f, y %.2f .. %.2f; peak map bytes %zu\n",
                r.map_extent_m[0], r.map_extent_m[2], r.map_extent_m[1], r.map_extent_m[3],
                r.peak_map_bytes);
    std::printf("relative translation error [m]:   mean %.4f  median %.4f  max %.4f\n",
                r.trans_m.mean, r.trans_m.median, r.trans_m.max);
    std::printf("relative rotation error [deg]:    mean %.4f  median %.4f  max %.4f\n",
                r.rot_deg.mean, r.rot_deg.median, r.rot_deg.max);
  }
  return 0;
}

void print_scores(const std::string& title, const nlohmann::json& r) {
  auto fraction = [](const nlohmann::json& v) {
    return v.is_null() ? std::string("-") : std::to_string(v.get<double>());
  };
  std::printf(
      "%s: ATE rmse %.4f m, max %.4f m (%zu poses); phantom fraction %.4f (%zu of %zu cells)\n",
      title.c_str(), r["ate_rmse_m"].get<double>(), r["ate_max_m"].get<double>(),
      r["poses_matched"].get<std::size_t>(), r["phantom_fraction"].get<double>(),
      r["phantom_cells"].get<std::size_t>(), r["occupied_cells"].get<std::size_t>());
  const auto& c = r["coverage"];
  std::printf("  coverage: mirror %s, glass %s, behind_glass %s, walls %s\n",
              fraction(c["mirror"]).c_str(), fraction(c["glass"]).c_str(),
              fraction(c["behind_glass"]).c_str(), fraction(c["walls"]).c_str());
  const auto& s = r["coverage_seen"];
  std::printf("  coverage of the seen parts: mirror %s, glass %s, behind_glass %s, walls %s\n",
              fraction(s["mirror"]).c_str(), fraction(s["glass"]).c_str(),
              fraction(s["behind_glass"]).c_str(), fraction(s["walls"]).c_str());
  if (!r.contains("unmapped_seen")) return;
  for (const auto& p : r["unmapped_seen"]) {
    std::printf("  unmapped seen part: %s (%s) (%.3f, %.3f) - (%.3f, %.3f), %.3f m\n",
                p["truth_id"].get<std::string>().c_str(), p["category"].get<std::string>().c_str(),
                p["a"][0].get<double>(), p["a"][1].get<double>(), p["b"][0].get<double>(),
                p["b"][1].get<double>(), p["length_m"].get<double>());
  }
}

void print_scores3d(const std::string& title, const nlohmann::json& r) {
  std::printf(
      "%s: %zu occupied voxels, phantom fraction %.4f; mirror coverage %.3f; behind glass kept "
      "%.3f (%zu "
      "samples); %d false objects\n",
      title.c_str(), r["occupied_voxels"].get<std::size_t>(), r["phantom_fraction"].get<double>(),
      r["mirror_coverage"].get<double>(), r["behind_glass_kept"].get<double>(),
      r["behind_glass_samples"].get<std::size_t>(), r["false_objects"].get<int>());
  for (const auto& o : r["objects"]) {
    if (o["found_index"].get<int>() < 0) {
      std::printf("  %s (%s): not found\n", o["truth_id"].get<std::string>().c_str(),
                  o["kind"].get<std::string>().c_str());
      continue;
    }
    std::printf("  %s (%s): found %s, width error %+.3f m, height error %+.3f m\n",
                o["truth_id"].get<std::string>().c_str(), o["kind"].get<std::string>().c_str(),
                o["found_kind"].get<std::string>().c_str(), o["width_err_m"].get<double>(),
                o["height_err_m"].get<double>());
  }
}

// The picture of refmap-eval --plot, written whole or not at all.
bool write_plot(const std::string& file, const refmap::eval::RunArtifacts& run) {
  const refmap::eval::Plot plot = refmap::eval::plot_run(run);
  const std::string png = refmap::daemon::image::encode_rgb_png(plot.width, plot.height, plot.rgb);
  const std::string temporary = file + ".tmp";
  std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
  out.write(png.data(), static_cast<std::streamsize>(png.size()));
  out.close();
  if (png.empty() || !out || std::rename(temporary.c_str(), file.c_str()) != 0) {
    std::remove(temporary.c_str());
    std::cerr << "refmap-eval: cannot write the plot " << file << '\n';
    return false;
  }
  return true;
}

int run_truth(const std::vector<std::string>& args) {
  std::string truth_file, run_dir, baseline_dir, plot_file;
  po::options_description opts("refmap-eval --truth TRUTH.json --run DIR [options]");
  opts.add_options()("help,h", "this help")(
      "truth", po::value(&truth_file)->required(),
      "refmap-sim ground truth (--truth of refmap-sim; 2D or 3D)")(
      "run", po::value(&run_dir)->required(),
      "refmapd output directory (3D: its map3d.bt and objects.json)")(
      "baseline", po::value(&baseline_dir), "a second run (e.g. --filters off) to compare with")(
      "json", "print the result as one JSON object")(
      "unmapped",
      "2D: also list the seen parts of the truth no occupied cell covers (unmapped_seen)")(
      "plot", po::value(&plot_file),
      "2D: also draw the run against the truth into this PNG (docs/eval.md, \"Pictures\")");
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(opts).run(), vm);
  if (vm.count("help") != 0U) {
    std::cout << opts << '\n';
    return 0;
  }
  po::notify(vm);
  if (refmap::eval::is_truth3d_file(truth_file)) {  // the 3D mode (docs/eval.md, "3D")
    if (!plot_file.empty()) {
      std::cerr << "refmap-eval: --plot draws 2D runs only (" << truth_file << " is a 3D truth)\n";
      return 2;
    }
    const refmap::sim3d::Scene3d scene = refmap::eval::read_truth3d(truth_file);
    nlohmann::json result = refmap::eval::evaluate_run3d(
        scene, run_dir, refmap::eval::scene_from_run_frame(truth_file, run_dir));
    if (!baseline_dir.empty()) {
      result["baseline"] = refmap::eval::evaluate_run3d(
          scene, baseline_dir, refmap::eval::scene_from_run_frame(truth_file, baseline_dir));
    }
    if (vm.count("json") != 0U) {
      std::cout << result.dump(2) << '\n';
    } else {
      print_scores3d("run", result);
      if (result.contains("baseline")) print_scores3d("baseline", result["baseline"]);
    }
    return 0;
  }
  const refmap::eval::Truth truth = refmap::eval::read_truth(truth_file);
  const refmap::eval::RunEvalOptions options{vm.count("unmapped") != 0U};
  refmap::eval::RunArtifacts artifacts;
  nlohmann::json result =
      refmap::eval::evaluate_run(truth, run_dir, options, plot_file.empty() ? nullptr : &artifacts);
  if (!plot_file.empty() && !write_plot(plot_file, artifacts)) return 1;
  if (!baseline_dir.empty())
    result["baseline"] = refmap::eval::evaluate_run(truth, baseline_dir, options);
  if (vm.count("json") != 0U) {
    std::cout << result.dump(2) << '\n';
  } else {
    print_scores("run", result);
    if (result.contains("baseline")) print_scores("baseline", result["baseline"]);
  }
  return 0;
}

const std::map<std::string, std::function<int(const std::vector<std::string>&)>>& subcommands() {
  static const std::map<std::string, std::function<int(const std::vector<std::string>&)>> m = {
      {"carmen", run_carmen}};
  return m;
}

int usage(std::ostream& out) {
  out << "usage: refmap-eval --truth TRUTH.json --run DIR [--baseline DIR] [--json] [--unmapped]\n"
         "                   [--plot FILE.png]\n"
         "       refmap-eval carmen FILE [options]\n"
         "       refmap-eval --version\n"
         "  --truth/--run         a refmapd run against refmap-sim's ground truth (2D or 3D)\n"
         "  carmen FILE           2D TSD-SLAM over a CARMEN log against its reference poses\n\n";
  CarmenArgs a;
  out << carmen_options(a) << '\n';
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage(std::cerr);
  const std::string name = argv[1];
  if (name == "-h" || name == "--help") {
    usage(std::cout);
    return 0;
  }
  if (name == "--version") {
    std::cout << refmap::build::version_line("refmap-eval") << '\n';
    return 0;
  }
  if (name.starts_with("--")) {  // the default mode: a run against ground truth
    try {
      return run_truth(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const std::exception& e) {
      std::cerr << "refmap-eval: " << e.what() << '\n';
      return 1;
    }
  }
  const auto it = subcommands().find(name);
  if (it == subcommands().end()) {
    std::cerr << "refmap-eval: unknown subcommand '" << name << "'\n";
    return usage(std::cerr);
  }
  try {
    return it->second(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const std::exception& e) {
    std::cerr << "refmap-eval " << name << ": " << e.what() << '\n';
    return 1;
  }
}
