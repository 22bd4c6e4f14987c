#include "tools/sim/beam_tracer.hpp"

#include <stdexcept>

namespace refmap::sim {

std::vector<MaterialTerms> material_terms(const std::vector<Material>& materials) {
  std::vector<MaterialTerms> out;
  for (const Material& m : materials)
    out.push_back({std::cos(deg_to_rad(m.echo_window_deg)), m.intensity_noise * m.intensity_noise});
  return out;
}

EchoLabel surface_label(MaterialKind kind) {
  switch (kind) {
    case MaterialKind::diffuse:
      return EchoLabel::real_surface;
    case MaterialKind::mirror:
      return EchoLabel::mirror_surface;
    case MaterialKind::glass:
      return EchoLabel::glass_surface;
    case MaterialKind::metal:
      return EchoLabel::metal_surface;
  }
  return EchoLabel::real_surface;
}

std::pair<int, int> resolve_steps(const ScannerConfig& sc, const ScanOptions& options) {
  const int first = options.first_step < 0 ? sc.amin : options.first_step;
  const int last = options.last_step < 0 ? sc.amax : options.last_step;
  if (first < sc.amin || last > sc.amax || first > last)
    throw std::out_of_range("render_scan: steps " + std::to_string(first) + ".." +
                            std::to_string(last) + " outside " + std::to_string(sc.amin) + ".." +
                            std::to_string(sc.amax));
  return {first, last};
}

void check_step(const ScannerConfig& sc, int step, const char* what) {
  if (step < sc.amin || step > sc.amax)
    throw std::out_of_range(std::string(what) + ": step " + std::to_string(step) + " outside " +
                            std::to_string(sc.amin) + ".." + std::to_string(sc.amax));
}

}  // namespace refmap::sim
