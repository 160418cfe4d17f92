#pragma once
// The least-squares rigid transform between two matched planar point sets (2-D Procrustes): the
// one fit used wherever vtb aligns landmarks (the map's self-similarities, the candidate search's
// refinement of a pose hypothesis).

#include <cmath>
#include <span>

#include "vtb/core/geometry.hpp"

namespace vtb::localization {

/// A point `from` that should land on `to`.
struct PointPair {
  double from_x = 0.0, from_y = 0.0;
  double to_x = 0.0, to_y = 0.0;
};

/// The rigid transform T minimizing sum |T * from - to|^2; the identity for no pairs. One pair
/// gives the translation only (heading 0 change is as good as any).
[[nodiscard]] inline Pose2 fit_rigid(std::span<const PointPair> pairs) {
  if (pairs.empty()) return Pose2{};
  double sx = 0, sy = 0, dx = 0, dy = 0;
  for (const auto& p : pairs) {
    sx += p.from_x;
    sy += p.from_y;
    dx += p.to_x;
    dy += p.to_y;
  }
  const double n = static_cast<double>(pairs.size());
  sx /= n, sy /= n, dx /= n, dy /= n;
  double sxx = 0, sxy = 0;
  for (const auto& p : pairs) {
    const double ux = p.from_x - sx, uy = p.from_y - sy, vx = p.to_x - dx, vy = p.to_y - dy;
    sxx += ux * vx + uy * vy;
    sxy += ux * vy - uy * vx;
  }
  Pose2 t;
  t.theta = (sxx == 0.0 && sxy == 0.0) ? 0.0 : std::atan2(sxy, sxx);
  const double c = std::cos(t.theta), s = std::sin(t.theta);
  t.x = dx - (c * sx - s * sy);
  t.y = dy - (s * sx + c * sy);
  return t;
}

}  // namespace vtb::localization
