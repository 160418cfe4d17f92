#pragma once
// Spatial index over a LandmarkMap for the particle filter's inner loop: one uniform grid per
// landmark class (dense over the class's bounding box, cells in CSR layout, the landmark data
// copied next to each other in cell order), so a same-class neighbourhood query touches a few
// contiguous cache lines. Built once per map; immutable and thread-safe to query afterwards.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "vtb/localization/landmark_map.hpp"

namespace vtb::localization {

class LandmarkIndex {
 public:
  /// What a query hands to its visitor: a copy of the landmark's geometry and its map index.
  struct Entry {
    double x;
    double y;
    double sigma_xy;
    double diameter;
    double height;
    std::uint32_t index;  ///< index into LandmarkMap::landmarks()
  };

  struct Neighbour {
    std::size_t index = 0;  ///< index into LandmarkMap::landmarks()
    double distance_m = 0.0;
  };

  /// `cell_size_m` <= 0 picks a cell size per class from the class's density (about two
  /// landmarks per occupied cell, at least 0.5 m), capped so a grid never has more than
  /// max(4096, 4 * landmarks) cells.
  explicit LandmarkIndex(const LandmarkMap& map, double cell_size_m = 0.0);

  /// Indices (into the map) of the landmarks of `class_id` within `radius_m` of (x, y),
  /// ascending. Unknown class ids give an empty result.
  [[nodiscard]] std::vector<std::size_t> within_radius(ClassId class_id, double x, double y, double radius_m) const;

  /// The nearest landmark of `class_id` to (x, y) not farther than `max_distance_m`.
  [[nodiscard]] std::optional<Neighbour> nearest(ClassId class_id, double x, double y,
                                                 double max_distance_m = std::numeric_limits<double>::infinity()) const;

  /// Calls `visit(const Entry&)` for every landmark of `class_id` in the grid cells overlapping
  /// the square [x - r, x + r] x [y - r, y + r] (a superset of the disc; the visitor does its own
  /// distance test). The hot path of the likelihood: inline, no allocation.
  template <class Visitor>
  void for_each_near(ClassId class_id, double x, double y, double r, Visitor&& visit) const {
    if (class_id >= grids_.size()) return;
    const Grid& g = grids_[class_id];
    if (g.entries.empty()) return;
    const double fx0 = (x - r - g.x0) * g.inv_cell;
    const double fx1 = (x + r - g.x0) * g.inv_cell;
    const double fy0 = (y - r - g.y0) * g.inv_cell;
    const double fy1 = (y + r - g.y0) * g.inv_cell;
    if (!(fx1 >= 0.0 && fy1 >= 0.0 && fx0 < g.nx_d && fy0 < g.ny_d)) return;  // also rejects NaN
    const int ix0 = fx0 > 0.0 ? static_cast<int>(fx0) : 0;
    const int iy0 = fy0 > 0.0 ? static_cast<int>(fy0) : 0;
    const int ix1 = fx1 < g.nx_d - 1.0 ? static_cast<int>(fx1) : g.nx - 1;
    const int iy1 = fy1 < g.ny_d - 1.0 ? static_cast<int>(fy1) : g.ny - 1;
    for (int iy = iy0; iy <= iy1; ++iy) {
      const std::size_t row = static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.nx);
      const std::uint32_t begin = g.cell_start[row + static_cast<std::size_t>(ix0)];
      const std::uint32_t end = g.cell_start[row + static_cast<std::size_t>(ix1) + 1];
      for (std::uint32_t k = begin; k < end; ++k) visit(g.entries[k]);
    }
  }

  /// Number of grid cells of `class_id` that the rectangle [x0, x1] x [y0, y1] overlaps (0 when
  /// it misses the grid or the class is unknown): lets a caller decide whether collecting the
  /// rectangle's landmarks once is cheaper than one query per point.
  [[nodiscard]] std::size_t cells_overlapping(ClassId class_id, double x0, double y0, double x1, double y1) const {
    if (class_id >= grids_.size()) return 0;
    const Grid& g = grids_[class_id];
    if (g.entries.empty()) return 0;
    const double fx0 = (x0 - g.x0) * g.inv_cell;
    const double fx1 = (x1 - g.x0) * g.inv_cell;
    const double fy0 = (y0 - g.y0) * g.inv_cell;
    const double fy1 = (y1 - g.y0) * g.inv_cell;
    if (!(fx1 >= 0.0 && fy1 >= 0.0 && fx0 < g.nx_d && fy0 < g.ny_d)) return 0;
    const double cx0 = fx0 > 0.0 ? std::floor(fx0) : 0.0;
    const double cy0 = fy0 > 0.0 ? std::floor(fy0) : 0.0;
    const double cx1 = fx1 < g.nx_d - 1.0 ? std::floor(fx1) : g.nx_d - 1.0;
    const double cy1 = fy1 < g.ny_d - 1.0 ? std::floor(fy1) : g.ny_d - 1.0;
    return static_cast<std::size_t>(cx1 - cx0 + 1.0) * static_cast<std::size_t>(cy1 - cy0 + 1.0);
  }

  /// Largest sigma_xy of any landmark of the class (0 for unknown classes); lets callers size
  /// their query radius.
  /// Smallest sigma_xy of any landmark of the class (0 for unknown classes).
  [[nodiscard]] double min_sigma_xy(ClassId class_id) const {
    return class_id < grids_.size() ? grids_[class_id].min_sigma_xy : 0.0;
  }
  [[nodiscard]] double max_sigma_xy(ClassId class_id) const {
    return class_id < grids_.size() ? grids_[class_id].max_sigma_xy : 0.0;
  }
  [[nodiscard]] std::size_t class_count() const { return grids_.size(); }
  [[nodiscard]] double cell_size(ClassId class_id) const {
    return class_id < grids_.size() ? 1.0 / grids_[class_id].inv_cell : 0.0;
  }

 private:
  struct Grid {
    double x0 = 0.0, y0 = 0.0, inv_cell = 1.0;
    int nx = 0, ny = 0;
    double nx_d = 0.0, ny_d = 0.0;
    double min_sigma_xy = 0.0;
    double max_sigma_xy = 0.0;
    std::vector<std::uint32_t> cell_start;  // nx * ny + 1, row-major (y rows)
    std::vector<Entry> entries;             // sorted by cell
  };
  std::vector<Grid> grids_;
};

}  // namespace vtb::localization
