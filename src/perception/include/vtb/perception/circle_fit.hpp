#pragma once
// Circle fitting for tree trunks seen by a 2D laser: an algebraic fit (Kåsa) for the start, then a
// geometric Gauss–Newton refinement of (centre, radius) that minimises the orthogonal distances
// |‖p − c‖ − r|. A laser sees only the near arc of a trunk (at most half the circle, usually
// less), where the radius is weakly determined; the refinement therefore keeps the centre on the
// far side of the points (seen from the sensor) and reports the covariance of (cx, cy, r) from the
// Jacobian, so callers can judge how well the fit is determined.

#include <array>
#include <cstddef>
#include <vector>

#include "vtb/core/geometry.hpp"

namespace vtb::perception {

struct CircleFit {
  bool ok = false;          ///< false: too few points or a degenerate (collinear) configuration
  Vec2 centre = Vec2::Zero();
  double radius_m = 0.0;
  double rms_residual_m = 0.0;  ///< RMS of the orthogonal distances of the points to the circle
  /// Covariance of (cx, cy, r), row-major 3x3, from σ²(JᵀJ)⁻¹ with σ² the residual variance
  /// (floored by the caller's noise floor).
  std::array<double, 9> covariance{};
  std::size_t iterations = 0;
};

/// Kåsa's algebraic fit (least squares on x² + y² + Dx + Ey + F = 0). Needs 3 non-collinear points.
[[nodiscard]] CircleFit fit_circle_algebraic(const std::vector<Vec2>& points);

/// Algebraic start, then Gauss–Newton on the geometric distances (at most `max_iterations`).
/// `noise_floor_m` bounds σ from below in the covariance (an exact fit would otherwise claim zero
/// uncertainty). If `viewpoint` is given, a start whose centre lies on the viewpoint's side of the
/// points is mirrored to the far side (a trunk is convex towards the sensor).
[[nodiscard]] CircleFit fit_circle(const std::vector<Vec2>& points, double noise_floor_m = 0.0,
                                   const Vec2* viewpoint = nullptr, std::size_t max_iterations = 20);

}  // namespace vtb::perception
