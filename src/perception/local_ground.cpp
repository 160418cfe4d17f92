#include "vtb/perception/local_ground.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace vtb::perception {

LocalGround::LocalGround(const std::vector<Vec3>& points, const Vec2& centre_xy, double half_width_m,
                         const GroundOptions& options)
    : options_(options), grid_(centre_xy, half_width_m, options.cell_m), cells_(grid_.size()) {
  if (options.cell_quantile <= 0.0) {
    for (const Vec3& p : points) {
      Cell& c = cells_[grid_.index(grid_.ix(p.x()), grid_.iy(p.y()))];
      if (!c.occupied || p.z() < c.z_min) {
        c.occupied = true;
        c.z_min = p.z();
        c.xy_min = p.head<2>();
      }
    }
    return;
  }
  // The point at the quantile of each cell's heights: the points sorted by cell, then by height.
  std::vector<std::pair<std::size_t, std::size_t>> by_cell(points.size());  // (cell, point)
  for (std::size_t k = 0; k < points.size(); ++k) {
    by_cell[k] = {grid_.index(grid_.ix(points[k].x()), grid_.iy(points[k].y())), k};
  }
  std::sort(by_cell.begin(), by_cell.end(), [&](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : points[a.second].z() < points[b.second].z();
  });
  for (std::size_t a = 0; a < by_cell.size();) {
    std::size_t b = a;
    while (b < by_cell.size() && by_cell[b].first == by_cell[a].first) ++b;
    const auto pick = a + static_cast<std::size_t>(options.cell_quantile * static_cast<double>(b - a - 1));
    const Vec3& p = points[by_cell[pick].second];
    Cell& c = cells_[by_cell[a].first];
    c.occupied = true;
    c.z_min = p.z();
    c.xy_min = p.head<2>();
    a = b;
  }
}

double LocalGround::height_at(const Vec2& xy) {
  const auto ix = grid_.ix(xy.x());
  const auto iy = grid_.iy(xy.y());
  Cell& cell = cells_[grid_.index(ix, iy)];
  if (!cell.fitted) {
    cell.plane = fit_plane(ix, iy);
    cell.fitted = true;
  }
  const Vec2 d = xy - grid_.centre(ix, iy);
  return cell.plane[0] + cell.plane[1] * d.x() + cell.plane[2] * d.y();
}

// The local plane for one cell from the minima of the cells around it.
Eigen::Vector3d LocalGround::fit_plane(std::int64_t ix, std::int64_t iy) const {
  const Grid& grid = grid_;
  const auto reach = static_cast<std::int64_t>(std::ceil(options_.radius_m / options_.cell_m));
  const Vec2 centre = grid.centre(ix, iy);
  struct Sample {
    double dx, dy, z;
  };
  thread_local std::vector<Sample> samples;
  samples.clear();
  const double r2 = options_.radius_m * options_.radius_m;
  for (std::int64_t jy = std::max<std::int64_t>(0, iy - reach); jy <= std::min(grid.n - 1, iy + reach); ++jy) {
    for (std::int64_t jx = std::max<std::int64_t>(0, ix - reach); jx <= std::min(grid.n - 1, ix + reach); ++jx) {
      const Cell& c = cells_[grid.index(jx, jy)];
      if (!c.occupied) continue;
      const Vec2 d = c.xy_min - centre;
      if (d.squaredNorm() > r2) continue;
      samples.push_back({d.x(), d.y(), c.z_min});
    }
  }
  Eigen::Vector3d plane(0.0, 0.0, 0.0);
  if (samples.empty()) return plane;
  // Prior on the slopes: as if there were samples pulling b and c to zero at ±0.5 m.
  constexpr double kSlopePrior_m2 = 0.25;
  thread_local std::vector<char> use;
  use.assign(samples.size(), 1);
  const auto iterations = std::max<std::int64_t>(1, options_.iterations);
  for (std::int64_t it = 0; it <= iterations; ++it) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    double n = 0.0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (use[k] == 0) continue;
      const Eigen::Vector3d row(1.0, samples[k].dx, samples[k].dy);
      A += row * row.transpose();
      b += row * samples[k].z;
      n += 1.0;
    }
    if (n == 0.0) break;
    A(1, 1) += kSlopePrior_m2 * std::max(1.0, n * 0.1);
    A(2, 2) += kSlopePrior_m2 * std::max(1.0, n * 0.1);
    plane = A.ldlt().solve(b);
    if (it == iterations) break;
    // Lower envelope: keep the minima near or below the plane.
    std::size_t kept = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const double res = samples[k].z - (plane[0] + plane[1] * samples[k].dx + plane[2] * samples[k].dy);
      use[k] = res < 0.05 ? 1 : 0;
      kept += static_cast<std::size_t>(use[k]);
    }
    if (kept < 3) std::fill(use.begin(), use.end(), 1);
  }
  return plane;
}


}  // namespace vtb::perception
