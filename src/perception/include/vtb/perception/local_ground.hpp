#pragma once
// The local ground under a set of 3D points (base_link), as the laser rock detector (step 2 of
// rock_detector.hpp) and the stereo rock detector estimate it: the lowest point (or a low
// quantile) of every cell of a square grid; for each cell a local plane z = a + b·dx + c·dy fitted by least squares to the
// cell minima within radius_m, refitted `iterations` times on the minima no higher than 5 cm
// above the previous plane (a lower envelope: rocks lift cell minima, never lower them). The
// slopes carry a weak prior towards level ground, so a single line of minima still gives a plane.
// Planes are fitted on first use: only the cells that are asked for need one.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "vtb/core/geometry.hpp"

namespace vtb::perception {

/// A dense square grid of cells around a centre (points outside it are clamped to its border cells).
struct Grid {
  Vec2 origin = Vec2::Zero();  // corner of cell (0, 0)
  double cell = 1.0;
  std::int64_t n = 0;          // cells per side
  Grid(const Vec2& centre, double half_width, double cell_m)
      : origin(centre - Vec2(half_width, half_width)),
        cell(cell_m),
        n(static_cast<std::int64_t>(std::ceil(2.0 * half_width / cell_m)) + 1) {}
  [[nodiscard]] std::int64_t ix(double x) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x - origin.x()) / cell)), 0, n - 1);
  }
  [[nodiscard]] std::int64_t iy(double y) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((y - origin.y()) / cell)), 0, n - 1);
  }
  [[nodiscard]] std::size_t index(std::int64_t x, std::int64_t y) const { return static_cast<std::size_t>(x + n * y); }
  [[nodiscard]] std::size_t size() const { return static_cast<std::size_t>(n * n); }
  [[nodiscard]] Vec2 centre(std::int64_t x, std::int64_t y) const {
    return origin + Vec2((static_cast<double>(x) + 0.5) * cell, (static_cast<double>(y) + 0.5) * cell);
  }
};

struct GroundOptions {
  double cell_m = 0.5;          ///< cell of the lowest-point grid
  double radius_m = 2.0;        ///< neighbourhood of a cell's plane fit
  std::int64_t iterations = 3;  ///< lower-envelope refits
  /// A cell's height: its lowest point (0) or the point at this quantile of its heights (for
  /// noisy points, as stereo's, whose minimum lies several σ below the surface).
  double cell_quantile = 0.0;
};

class LocalGround {
 public:
  /// The grid covers `half_width_m` around `centre_xy`; `points` must outlive this object.
  LocalGround(const std::vector<Vec3>& points, const Vec2& centre_xy, double half_width_m, const GroundOptions& options);

  /// The height of the local ground plane at `xy` (the plane of the cell that holds it; 0 where no
  /// cell within radius_m holds a point).
  [[nodiscard]] double height_at(const Vec2& xy);

 private:
  struct Cell {
    bool occupied = false;
    double z_min = 0.0;
    Vec2 xy_min = Vec2::Zero();  // where the lowest point lies
    bool fitted = false;
    Eigen::Vector3d plane = Eigen::Vector3d::Zero();  // z = a + b (x - cx) + c (y - cy), about the cell centre
  };
  [[nodiscard]] Eigen::Vector3d fit_plane(std::int64_t ix, std::int64_t iy) const;

  GroundOptions options_;
  Grid grid_;
  std::vector<Cell> cells_;
};

}  // namespace vtb::perception
