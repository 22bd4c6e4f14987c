// 2D multi-echo ray tracer of the simulated UTM-30LX-EW: mirrors, glass, metal, mixed pixels,
// noise, and beam timing across the 25 ms scan (docs/scene-format.md, "Physics").
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "tools/sim/geometry.hpp"
#include "tools/sim/scene.hpp"
#include "tools/sim/segment_grid.hpp"

namespace refmap::sim {

inline constexpr std::uint32_t kNoObject = 0xFFFFFFFFU;
inline constexpr std::uint32_t kSelfObject = 0xFFFFFFFEU;  // the robot/scanner body (self_radius)
inline constexpr std::uint32_t kMaxIntensity = (1U << 18U) - 1U;  // SCIP 3-character value

// SCIP distance error codes (values below DMIN = 23 mm; scip.md).
inline constexpr std::uint8_t kErrorNone = 0;
inline constexpr std::uint8_t kErrorNoObject = 1;  // nothing within max range, or too weak
inline constexpr std::uint8_t kErrorTooNear = 2;   // the nearest return is below min range

// What produced an echo (ground truth; the classifier must find this out by itself).
enum class EchoLabel : std::uint8_t {
  real_surface,      // a diffuse surface seen directly
  mirror_surface,    // the mirror itself (inside its echo window)
  glass_surface,     // the glass pane itself (inside its echo window)
  metal_surface,     // shiny metal itself
  mirrored_phantom,  // anything seen via a mirror/metal reflection: appears behind the reflector
  through_glass,     // anything seen through glass (not via a reflection)
  mixed_edge,        // jumping-edge mix of foreground and background: no real surface there
};

const char* to_string(EchoLabel label);
// One-letter code used by the truth file: r m g s p t j.
char label_code(EchoLabel label);

struct Echo {
  std::uint32_t range_mm = 0;   // along the original beam direction, total folded path
  std::uint32_t intensity = 0;  // raw, 0..kMaxIntensity
  EchoLabel label = EchoLabel::real_surface;
  std::uint32_t object = kNoObject;  // index into Scene::objects of the surface that echoed,
                                     // or kSelfObject
  Vec2 true_point;                   // world position of that surface point (m)
};

struct RenderedBeam {
  std::uint8_t echo_count = 0;      // 0..3, echoes sorted by range
  std::uint8_t error = kErrorNone;  // SCIP error code when echo_count == 0
  std::array<Echo, 3> echoes{};
};

struct RenderedScan {
  double start_time_s = 0.0;  // scene time of step 0
  Pose2 start_pose;           // world <- scanner at step 0
  double end_time_s = 0.0;    // scene time of the last rendered step
  Pose2 end_pose;             // world <- scanner at the last rendered step
  int first_step = 0;
  int last_step = -1;
  std::vector<RenderedBeam> beams;  // beams[i] is step first_step + i

  const RenderedBeam& at_step(int step) const {
    return beams[static_cast<std::size_t>(step - first_step)];
  }
};

// Steps to render; -1 means the scanner's AMIN / AMAX.
struct ScanOptions {
  int first_step = -1;
  int last_step = -1;
};

namespace detail {
// Per-material constants the tracer precomputes from Scene::materials (internal).
struct MaterialTerms {
  double cos_window = 0.0;  // cos(echo_window_deg)
  double noise_var = 0.0;   // intensity_noise^2
};
}  // namespace detail

class Simulator {
 public:
  explicit Simulator(Scene scene);

  // Renders one scan starting (step 0) at scene time scan_start_time_s. Beam s is cast from the
  // pose at scan_start_time_s + s * scan_period / ARES. `out` is resized on first use and reused
  // afterwards without allocating. The noise of a beam depends only on (seed, start time in us,
  // step), so a sub-range renders exactly the same beams as the full scan.
  // Throws std::out_of_range for steps outside [AMIN, AMAX] or first > last.
  void render_scan(double scan_start_time_s, const ScanOptions& options, RenderedScan& out) const;
  void render_scan(double scan_start_time_s, RenderedScan& out) const {
    render_scan(scan_start_time_s, ScanOptions{}, out);
  }

  // One beam of a scan, as render_scan would produce it.
  RenderedBeam render_beam(double scan_start_time_s, int step) const;

  Pose2 pose_at(double t_s) const { return scene_.trajectory.pose_at(t_s); }
  double trajectory_duration() const { return scene_.trajectory.duration(); }
  const Scene& scene() const { return scene_; }
  const SegmentGrid& grid() const { return grid_; }

 private:
  void render_beam_into(double scan_start_time_s, int step, RenderedBeam& out) const;

  Scene scene_;
  SegmentGrid grid_;
  std::vector<detail::MaterialTerms> terms_;
  std::vector<Vec2> step_dir_;  // (cos, sin) of the step angle, indexed by step - AMIN
};

}  // namespace refmap::sim
