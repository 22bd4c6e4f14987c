// Scene format version 1 (docs/scene-format.md): materials, 2D objects, the scanner, the
// trajectory and the seed of a simulated world. Loaded once, validated, then read-only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tools/sim/geometry.hpp"
#include "tools/sim/trajectory.hpp"

namespace refmap::sim {

enum class MaterialKind : std::uint8_t { diffuse, mirror, glass, metal };

std::string_view to_string(MaterialKind kind);

// Reflection model of one surface (thesis eq. 7.4: I = I_in * k * cos^n(alpha), eq. 7.5: 1/d^2).
struct Material {
  std::string name;
  MaterialKind kind = MaterialKind::diffuse;
  // Echo intensity at normal incidence relative to white paper at the same range (k of eq. 7.4;
  // the key is `albedo` for diffuse materials, `peak` for the others).
  double peak = 1.0;
  double exponent = 0.5;          // n of cos^n(alpha); small for paper, large for specular
  double echo_window_deg = 90.0;  // specular kinds: surface echoes only if alpha <= window
  double echo_probability = 1.0;  // specular kinds: chance of a surface echo inside the window
  double reflectance = 0.0;       // mirror/metal: one-way power fraction of the reflected beam
  double transmittance = 0.0;     // glass: one-way power fraction passing through
  double intensity_noise = 0.0;   // extra multiplicative sigma for echoes from or via it
};

// Defaults of each kind (docs/scene-format.md, physics.md).
Material default_material(MaterialKind kind);

// A free-standing polyline (walls, furniture, mirrors, glass panes) in the world frame.
struct Object {
  std::string id;
  std::size_t material = 0;  // index into Scene::materials
  std::vector<Vec2> points;  // m, at least two; consecutive points form segments
  double zmin = -std::numeric_limits<double>::infinity();  // m; the 2D tracer only sees objects
  double zmax = std::numeric_limits<double>::infinity();   // whose [zmin, zmax] holds the beam
};

// The simulated UTM-30LX-EW (defaults: SCIP PP reply, data sheet, thesis appendix A.1).
struct ScannerConfig {
  double height_m = 0.30;         // scan plane above the floor
  double range_noise_m = 0.01;    // Gaussian sigma (data sheet: sigma < 10 mm to 10 m)
  double intensity_noise = 0.05;  // multiplicative Gaussian sigma
  double min_range_m = 0.1;       // reported range limits (data sheet 0.1-60 m)
  double max_range_m = 60.0;
  int amin = 0;                         // first measurable step
  int amax = 1080;                      // last measurable step
  int ares = 1440;                      // steps per revolution
  int afrt = 540;                       // step looking along scanner +x
  double scan_period_s = 0.025;         // one revolution (2400 rpm)
  double echo_separation_m = 0.10;      // closer echoes merge into one
  int max_echoes = 3;                   // SCIP multi-echo: at most 3
  int max_bounces = 4;                  // specular reflections followed per beam
  double beam_divergence_deg = 0.25;    // full footprint angle; 0 disables mixed pixels
  double mixed_probability = 0.5;       // chance that a beam straddling an edge returns a mix
  // Echo intensity I = reference_intensity * k * cos^n(alpha) * L^-p (L the path in m). The
  // defaults are still the thesis' eq. 7.5 (p = 2); the real captures give p = 0 and 5000
  // (docs/simulator.md, "Intensity model", which says why the default is not switched yet).
  double reference_intensity = 4000.0;     // white paper (k = 1), normal incidence, 1 m
  double intensity_range_exponent = 2.0;   // p
  double intensity_scale = 1.0;            // multiplies reported intensities (units only)
  double min_intensity = 2.0;              // weaker returns (before the scale) are not detected
  // The robot and scanner body in the scan plane, a disc around the scanner that only reflected
  // beams can hit: a mirror faced squarely shows the robot itself (thesis fig. 7.8). 0 disables.
  double self_radius_m = 0.15;
  double self_albedo = 0.5;

  // Angle of step s in the scanner frame (rad): (s - AFRT) * 2 pi / ARES.
  double step_angle(int step) const;
  // Offset of step s from the start of the scan (s): s * scan_period / ARES.
  double step_time(int step) const;
  int step_count() const { return amax - amin + 1; }
  // L^-p for a path of L m.
  double range_falloff(double path_m) const;
};

struct Scene {
  std::string source;  // file name (for messages and the truth file)
  std::uint64_t seed = 0;
  bool noise = true;  // false: no range/intensity noise, no random drop-outs, no mixed pixels
  ScannerConfig scanner;
  std::vector<Material> materials;
  std::vector<Object> objects;
  Trajectory trajectory;
};

// A scene that cannot be loaded; the message names the file, the line, the key and the value.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Scene load_scene(const std::filesystem::path& file);
// source_name only labels messages.
Scene parse_scene(const std::string& yaml_text, const std::string& source_name);

}  // namespace refmap::sim
