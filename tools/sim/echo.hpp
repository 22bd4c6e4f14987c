// What a simulated beam returns, in 2D and 3D alike: labelled echoes with the true point that
// produced them, SCIP error codes, and a rendered scan. `Point` is Vec2 (2D) or Vec3 (3D).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "tools/sim/geometry.hpp"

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

inline constexpr std::array<EchoLabel, 7> kEchoLabels = {
    EchoLabel::real_surface,     EchoLabel::mirror_surface, EchoLabel::glass_surface,
    EchoLabel::metal_surface,    EchoLabel::mirrored_phantom, EchoLabel::through_glass,
    EchoLabel::mixed_edge};

const char* to_string(EchoLabel label);
// One-letter code used by the truth files: r m g s p t j.
char label_code(EchoLabel label);

template <class Point>
struct BasicEcho {
  std::uint32_t range_mm = 0;   // along the original beam direction, total folded path
  std::uint32_t intensity = 0;  // raw, 0..kMaxIntensity
  EchoLabel label = EchoLabel::real_surface;
  std::uint32_t object = kNoObject;  // index into the scene's objects of the surface that
                                     // echoed, or kSelfObject
  Point true_point;                  // world position of that surface point (m)
};

template <class Point>
struct BasicRenderedBeam {
  std::uint8_t echo_count = 0;      // 0..3, echoes sorted by range
  std::uint8_t error = kErrorNone;  // SCIP error code when echo_count == 0
  std::array<BasicEcho<Point>, 3> echoes{};
};

template <class Point>
struct BasicRenderedScan {
  double start_time_s = 0.0;  // scene time of step 0
  Pose2 start_pose;           // world <- robot (2D: the scanner) at step 0
  double end_time_s = 0.0;    // scene time of the last rendered step
  Pose2 end_pose;             // world <- robot at the last rendered step
  int first_step = 0;
  int last_step = -1;
  std::vector<BasicRenderedBeam<Point>> beams;  // beams[i] is step first_step + i

  const BasicRenderedBeam<Point>& at_step(int step) const {
    return beams[static_cast<std::size_t>(step - first_step)];
  }
};

// Steps to render; -1 means the scanner's AMIN / AMAX.
struct ScanOptions {
  int first_step = -1;
  int last_step = -1;
};

}  // namespace refmap::sim
