#include "vtb/perception/circle_fit.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace vtb::perception {

namespace {

Vec2 mean_of(const std::vector<Vec2>& points) {
  Vec2 m = Vec2::Zero();
  for (const Vec2& p : points) m += p;
  return m / static_cast<double>(points.size());
}

// Residuals and the Gauss–Newton normal matrix at (c, r).
struct Linearization {
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
  double sum_sq = 0.0;
};

Linearization linearize(const std::vector<Vec2>& points, const Vec2& c, double r) {
  Linearization L;
  for (const Vec2& p : points) {
    const Vec2 d = p - c;
    const double dist = d.norm();
    const double res = dist - r;
    Eigen::Vector3d J;
    if (dist > 1e-12) {
      J << -d.x() / dist, -d.y() / dist, -1.0;
    } else {
      J << 0.0, 0.0, -1.0;
    }
    L.JtJ += J * J.transpose();
    L.Jtr += J * res;
    L.sum_sq += res * res;
  }
  return L;
}

}  // namespace

CircleFit fit_circle_algebraic(const std::vector<Vec2>& points) {
  CircleFit fit;
  if (points.size() < 3) return fit;
  // Centre the coordinates for conditioning.
  const Vec2 m = mean_of(points);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double scale = 0.0;
  for (const Vec2& p : points) scale = std::max(scale, (p - m).norm());
  if (!(scale > 1e-9) || !std::isfinite(scale)) return fit;
  for (const Vec2& p : points) {
    const Vec2 q = (p - m) / scale;
    const Eigen::Vector3d row(q.x(), q.y(), 1.0);
    const double rhs = -(q.x() * q.x() + q.y() * q.y());
    A += row * row.transpose();
    b += row * rhs;
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (lu.rank() < 3) return fit;
  const Eigen::Vector3d s = lu.solve(b);
  const Vec2 centre_q(-0.5 * s.x(), -0.5 * s.y());
  const double r2 = centre_q.squaredNorm() - s.z();
  if (!(r2 > 0.0) || !std::isfinite(r2)) return fit;
  fit.centre = m + centre_q * scale;
  fit.radius_m = std::sqrt(r2) * scale;
  double sum_sq = 0.0;
  for (const Vec2& p : points) {
    const double res = (p - fit.centre).norm() - fit.radius_m;
    sum_sq += res * res;
  }
  fit.rms_residual_m = std::sqrt(sum_sq / static_cast<double>(points.size()));
  fit.ok = std::isfinite(fit.centre.x()) && std::isfinite(fit.centre.y()) && std::isfinite(fit.radius_m);
  return fit;
}

CircleFit fit_circle(const std::vector<Vec2>& points, double noise_floor_m, const Vec2* viewpoint,
                     std::size_t max_iterations) {
  CircleFit fit = fit_circle_algebraic(points);
  if (!fit.ok) return fit;
  const Vec2 m = mean_of(points);
  if (viewpoint != nullptr) {
    const Vec2 view = m - *viewpoint;
    if (view.norm() > 1e-9 && (fit.centre - m).dot(view) < 0.0) {
      fit.centre = m + view.normalized() * fit.radius_m;
    }
  }
  Vec2 c = fit.centre;
  double r = fit.radius_m;
  Linearization L = linearize(points, c, r);
  double lambda = 1e-6;
  std::size_t it = 0;
  for (; it < max_iterations; ++it) {
    Eigen::Matrix3d H = L.JtJ;
    H.diagonal() += lambda * (L.JtJ.diagonal().array() + 1e-12).matrix();
    const Eigen::Vector3d delta = H.ldlt().solve(-L.Jtr);
    if (!delta.allFinite()) break;
    const Vec2 c_new = c + delta.head<2>();
    const double r_new = r + delta.z();
    const Linearization L_new = linearize(points, c_new, r_new);
    if (r_new > 0.0 && L_new.sum_sq <= L.sum_sq) {
      c = c_new;
      r = r_new;
      L = L_new;
      lambda = std::max(lambda * 0.1, 1e-9);
      if (delta.norm() < 1e-9) break;  // metres: far below any range noise
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  fit.iterations = it;
  fit.centre = c;
  fit.radius_m = r;
  const double n = static_cast<double>(points.size());
  fit.rms_residual_m = std::sqrt(L.sum_sq / n);
  const double dof = n - 3.0;
  const double sigma2 = std::max(dof > 0.0 ? L.sum_sq / dof : 0.0, noise_floor_m * noise_floor_m);
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(L.JtJ);
  if (lu.rank() < 3) {
    fit.ok = false;
    return fit;
  }
  const Eigen::Matrix3d cov = sigma2 * lu.inverse();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) fit.covariance[static_cast<std::size_t>(3 * i + j)] = cov(i, j);
  }
  fit.ok = std::isfinite(r) && c.allFinite() && cov.allFinite();
  return fit;
}

}  // namespace vtb::perception
