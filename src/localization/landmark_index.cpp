#include "vtb/localization/landmark_index.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace vtb::localization {

LandmarkIndex::LandmarkIndex(const LandmarkMap& map, double cell_size_m) {
  grids_.resize(map.class_count());
  std::vector<std::vector<std::uint32_t>> members(map.class_count());
  for (std::size_t i = 0; i < map.size(); ++i) members[map[i].class_id].push_back(static_cast<std::uint32_t>(i));

  for (std::size_t c = 0; c < members.size(); ++c) {
    const auto& ids = members[c];
    Grid& g = grids_[c];
    if (ids.empty()) continue;
    double xmin = map[ids[0]].x, xmax = xmin, ymin = map[ids[0]].y, ymax = ymin;
    g.min_sigma_xy = map[ids[0]].sigma_xy;
    for (const auto i : ids) {
      const auto& l = map[i];
      xmin = std::min(xmin, l.x);
      xmax = std::max(xmax, l.x);
      ymin = std::min(ymin, l.y);
      ymax = std::max(ymax, l.y);
      g.max_sigma_xy = std::max(g.max_sigma_xy, l.sigma_xy);
      g.min_sigma_xy = std::min(g.min_sigma_xy, l.sigma_xy);
    }
    const double width = std::max(xmax - xmin, 1e-9);
    const double height = std::max(ymax - ymin, 1e-9);
    const double n = static_cast<double>(ids.size());
    double cell = cell_size_m;
    if (!(cell > 0.0)) cell = std::max(0.5, std::sqrt(2.0 * width * height / n));
    const double max_cells = std::max(4096.0, 4.0 * n);
    // Grow the cell until the dense grid is small enough.
    while ((std::floor(width / cell) + 1.0) * (std::floor(height / cell) + 1.0) > max_cells) cell *= 1.5;
    g.x0 = xmin;
    g.y0 = ymin;
    g.inv_cell = 1.0 / cell;
    g.nx = static_cast<int>(std::floor(width / cell)) + 1;
    g.ny = static_cast<int>(std::floor(height / cell)) + 1;
    g.nx_d = static_cast<double>(g.nx);
    g.ny_d = static_cast<double>(g.ny);
    const std::size_t cells = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
    auto cell_of = [&](const Landmark& l) {
      const int ix = std::clamp(static_cast<int>((l.x - g.x0) * g.inv_cell), 0, g.nx - 1);
      const int iy = std::clamp(static_cast<int>((l.y - g.y0) * g.inv_cell), 0, g.ny - 1);
      return static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(ix);
    };
    g.cell_start.assign(cells + 1, 0);
    for (const auto i : ids) ++g.cell_start[cell_of(map[i]) + 1];
    for (std::size_t k = 0; k < cells; ++k) g.cell_start[k + 1] += g.cell_start[k];
    std::vector<std::uint32_t> fill(g.cell_start.begin(), g.cell_start.end() - 1);
    g.entries.resize(ids.size());
    for (const auto i : ids) {  // ascending map index within each cell
      const auto& l = map[i];
      g.entries[fill[cell_of(l)]++] = Entry{l.x, l.y, l.sigma_xy, l.diameter, l.height, i};
    }
  }
}

std::vector<std::size_t> LandmarkIndex::within_radius(ClassId class_id, double x, double y, double radius_m) const {
  std::vector<std::size_t> out;
  if (!(radius_m >= 0.0)) return out;
  const double r2 = radius_m * radius_m;
  for_each_near(class_id, x, y, radius_m, [&](const Entry& e) {
    const double dx = e.x - x;
    const double dy = e.y - y;
    if (dx * dx + dy * dy <= r2) out.push_back(e.index);
  });
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<LandmarkIndex::Neighbour> LandmarkIndex::nearest(ClassId class_id, double x, double y,
                                                               double max_distance_m) const {
  if (class_id >= grids_.size() || !std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
  const Grid& g = grids_[class_id];
  if (g.entries.empty()) return std::nullopt;
  const double cell = 1.0 / g.inv_cell;
  const int cx = std::clamp(static_cast<int>(std::floor((x - g.x0) * g.inv_cell)), 0, g.nx - 1);
  const int cy = std::clamp(static_cast<int>(std::floor((y - g.y0) * g.inv_cell)), 0, g.ny - 1);
  double best2 = max_distance_m * max_distance_m;
  std::optional<Neighbour> best;
  auto scan_cell = [&](int ix, int iy) {
    const std::size_t k = static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(ix);
    for (std::uint32_t e = g.cell_start[k]; e < g.cell_start[k + 1]; ++e) {
      const Entry& en = g.entries[e];
      const double d2 = (en.x - x) * (en.x - x) + (en.y - y) * (en.y - y);
      if (d2 < best2 || (d2 == best2 && best && en.index < best->index) || (d2 <= best2 && !best)) {
        best2 = d2;
        best = Neighbour{en.index, 0.0};
      }
    }
  };
  const int max_ring = std::max(g.nx, g.ny);
  for (int k = 0; k <= max_ring; ++k) {
    if (k > 0) {
      // Every cell of ring k lies outside the block of cells [c - (k-1), c + (k-1)]; the query
      // point is at least `bound` from it (negative if the point is outside the grid).
      const double bx = std::min(x - (g.x0 + (cx - k + 1) * cell), (g.x0 + (cx + k) * cell) - x);
      const double by = std::min(y - (g.y0 + (cy - k + 1) * cell), (g.y0 + (cy + k) * cell) - y);
      const double bound = std::min(bx, by);
      if (bound > 0.0 && bound * bound > best2) break;
    }
    const int x0 = cx - k, x1 = cx + k, y0 = cy - k, y1 = cy + k;
    for (int iy = std::max(y0, 0); iy <= std::min(y1, g.ny - 1); ++iy) {
      const bool edge_row = (iy == y0 || iy == y1);
      if (edge_row) {
        for (int ix = std::max(x0, 0); ix <= std::min(x1, g.nx - 1); ++ix) scan_cell(ix, iy);
      } else {
        if (x0 >= 0) scan_cell(x0, iy);
        if (x1 <= g.nx - 1 && x1 != x0) scan_cell(x1, iy);
      }
    }
  }
  if (best) best->distance_m = std::sqrt(best2);
  return best;
}

}  // namespace vtb::localization
