#include "slam/tsd_edit.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace refmap::slam {

namespace {

struct CellRange {
  int x0, y0, x1, y1;
};

CellRange cells_around(const TsdGrid& grid, Eigen::Vector2f lo, Eigen::Vector2f hi) {
  const Eigen::Vector2f g0 = grid.to_grid(lo), g1 = grid.to_grid(hi);
  return {static_cast<int>(std::floor(g0.x())), static_cast<int>(std::floor(g0.y())),
          static_cast<int>(std::floor(g1.x())), static_cast<int>(std::floor(g1.y()))};
}

// Within the allocated partitions: nothing beyond them is known (a clear to unknown has nothing
// to do there; a clear to free or a forced surface only writes where the map was seen).
CellRange clamp_to_map(const TsdGrid& grid, CellRange r) {
  const CellBox b = grid.allocated_bounds();
  return {std::max(r.x0, b.min_x), std::max(r.y0, b.min_y), std::min(r.x1, b.max_x),
          std::min(r.y1, b.max_y)};
}

// The unit normal of a surface along `u`, towards the side it was seen from.
Eigen::Vector2f front_normal(const Eigen::Vector2f& u, const Eigen::Vector2f& side_normal) {
  const Eigen::Vector2f n(-u.y(), u.x());
  return n.dot(side_normal) < 0.0f ? Eigen::Vector2f(-n) : n;
}

// Even-odd rule.
bool inside_polygon(std::span<const Eigen::Vector2f> poly, const Eigen::Vector2f& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2f& a = poly[i];
    const Eigen::Vector2f& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

}  // namespace

void force_surface(TsdGrid& grid, const Eigen::Vector2f& a, const Eigen::Vector2f& b,
                   const Eigen::Vector2f& side_normal, const ForceSurfaceOptions& options) {
  std::vector<Eigen::Vector2i> remnants;
  force_surface(grid, ForcedSurface{a, b, side_normal, options}, remnants);
}

void force_surface(TsdGrid& grid, const ForcedSurface& surface,
                   std::vector<Eigen::Vector2i>& remnants) {
  const Eigen::Vector2f& a = surface.a;
  const Eigen::Vector2f& b = surface.b;
  const Eigen::Vector2f& side_normal = surface.side_normal;
  const ForceSurfaceOptions& options = surface.options;
  const Eigen::Vector2f ab = b - a;
  const float length = ab.norm();
  if (length < 1e-6f) return;
  const Eigen::Vector2f u = ab / length;
  const Eigen::Vector2f n = front_normal(u, side_normal);
  const float rho = grid.truncation();
  const float cell = grid.cell_size();
  const float core = options.core_cells * cell;
  const float weight = options.weight < 0.0f ? grid.options().max_weight : options.weight;
  const Eigen::Vector2f margin = Eigen::Vector2f::Constant(2.0f * rho + cell);
  const CellRange r = cells_around(grid, a.cwiseMin(b) - margin, a.cwiseMax(b) + margin);

  // Pass 1: behind the band (s in [-2 rho, -rho)), negative cells whose normal line is still
  // negative at the band's edge belong to an old crossing inside the band: clear them.
  remnants.clear();
  const float front_m = options.front_cells > 0.0f ? options.front_cells * cell : rho;
  const float back_m = options.back_cells > 0.0f ? options.back_cells * cell : rho;
  const bool whole_back = options.back_face && options.back_cells <= 0.0f;
  for (int iy = r.y0; iy <= r.y1 && whole_back; ++iy) {
    for (int ix = r.x0; ix <= r.x1; ++ix) {
      const Eigen::Vector2f c = grid.cell_centre(ix, iy);
      const float along = u.dot(c - a);
      const float s = n.dot(c - a);
      if (along < 0.0f || along > length || s >= -rho || s < -2.0f * rho) continue;
      const TsdCell* old = grid.cell(ix, iy);
      if (old == nullptr || old->weight <= 0.0f || old->tsd >= 0.0f) continue;
      const Eigen::Vector2f edge = grid.to_grid(c + n * (-rho - 0.5f * cell - s));
      const TsdCell* e =
          grid.cell(static_cast<int>(std::floor(edge.x())), static_cast<int>(std::floor(edge.y())));
      if (e != nullptr && e->weight > 0.0f && e->tsd < 0.0f) remnants.emplace_back(ix, iy);
    }
  }
  if (!options.remnants_after_band) {
    for (const auto& k : remnants) *grid.mutable_cell(k.x(), k.y()) = TsdCell{};
  }

  // Pass 2: the band of one thin two-sided surface.
  for (int iy = r.y0; iy <= r.y1; ++iy) {
    for (int ix = r.x0; ix <= r.x1; ++ix) {
      const Eigen::Vector2f c = grid.cell_centre(ix, iy);
      const float along = u.dot(c - a);
      const float s = n.dot(c - a);
      if (along < 0.0f || along > length || std::abs(s) > rho) continue;
      if (s > front_m || s < -core - back_m) continue;
      // Front face at s = 0; one-sided, the field falls on behind the core as behind a wall.
      float tsd = s / rho;
      if (s < -core && options.back_face) tsd = (-s - core) / rho;  // back face at s = -core
      if (s <= 0.0f && s >= -core) tsd = std::min(tsd, -0.5f * cell / rho);  // core < 0
      TsdCell* cell_ptr = grid.mutable_cell(ix, iy);
      cell_ptr->tsd = tsd;
      cell_ptr->weight = weight;
    }
  }
}

std::size_t clear_unjoined_remnants(TsdGrid& grid, const ForcedSurface& surface,
                                    std::span<const Eigen::Vector2i> remnants) {
  const Eigen::Vector2f n = front_normal((surface.b - surface.a).normalized(), surface.side_normal);
  const float rho = grid.truncation();
  const float cell = grid.cell_size();
  std::size_t cleared = 0;
  for (const Eigen::Vector2i& k : remnants) {
    const Eigen::Vector2f c = grid.cell_centre(k.x(), k.y());
    const float s = n.dot(c - surface.a);
    const Eigen::Vector2f last = grid.to_grid(c + n * (-rho + 0.5f * cell - s));  // the band's
    const TsdCell* band =
        grid.cell(static_cast<int>(std::floor(last.x())), static_cast<int>(std::floor(last.y())));
    if (band != nullptr && band->weight > 0.0f && band->tsd < 0.0f) continue;  // joined
    *grid.mutable_cell(k.x(), k.y()) = TsdCell{};
    ++cleared;
  }
  return cleared;
}

void clear_region(TsdGrid& grid, std::span<const Eigen::Vector2f> polygon, ClearTo to) {
  if (polygon.size() < 3) return;
  Eigen::Vector2f lo = polygon[0], hi = polygon[0];
  for (const auto& p : polygon) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const CellRange r = clamp_to_map(grid, cells_around(grid, lo, hi));
  const TsdCell value = to == ClearTo::kFree ? TsdCell{1.0f, grid.options().max_weight} : TsdCell{};
  for (int iy = r.y0; iy <= r.y1; ++iy) {
    for (int ix = r.x0; ix <= r.x1; ++ix) {
      if (!inside_polygon(polygon, grid.cell_centre(ix, iy))) continue;
      if (to == ClearTo::kUnknown && grid.cell(ix, iy) == nullptr) continue;  // already unknown
      *grid.mutable_cell(ix, iy) = value;
    }
  }
}

}  // namespace refmap::slam
