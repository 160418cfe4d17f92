#include "vtb/world/objects.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vtb::world {

void append_blob_mesh(const BlobShape& shape, TriangleMesh& mesh) {
  // Smooth radial perturbation: three random plane waves over the unit sphere.
  RandomStream rng(shape.shape_seed);
  struct Wave {
    Vec3 direction;
    double frequency;
    double phase;
    double weight;
  };
  std::array<Wave, 3> waves{};
  const std::array<double, 3> weights{0.55, 0.3, 0.15};
  for (std::size_t k = 0; k < waves.size(); ++k) {
    Vec3 d(rng.normal(), rng.normal(), rng.normal());
    if (d.norm() < 1e-9) d = Vec3::UnitX();
    waves[k] = {d.normalized(), rng.uniform(1.5, 3.5), rng.uniform(0.0, 2.0 * std::numbers::pi), weights[k]};
  }
  auto radial = [&](const Vec3& u) {
    double p = 0.0;
    for (const auto& w : waves) p += w.weight * std::sin(w.frequency * u.dot(w.direction) + w.phase);
    return std::max(0.5, 1.0 + shape.irregularity * p);
  };

  const double a = shape.semi_axes.x();
  const double b = shape.semi_axes.y();
  const double c = shape.semi_axes.z();
  const double diameter = a + b;
  const int n_lon = std::clamp(static_cast<int>(std::lround(6.0 + 9.0 * diameter)), 6, 24);
  const int n_rings = std::max(2, n_lon / 3);
  // Stop a little below the ground: the buried part is never seen.
  const double cut_z = shape.ground_z - 0.1 * c;
  const double cos_max = std::clamp((cut_z - shape.centre.z()) / c, -1.0, 1.0);
  const double theta_max = std::acos(cos_max);
  const double cy = std::cos(shape.yaw_rad);
  const double sy = std::sin(shape.yaw_rad);

  auto add_vertex = [&](double theta, double phi) {
    const Vec3 u(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    const double rho = radial(u);
    const double lx = a * u.x() * rho;
    const double ly = b * u.y() * rho;
    const double lz = c * u.z() * rho;
    mesh.vertices.push_back({static_cast<float>(shape.centre.x() + cy * lx - sy * ly),
                             static_cast<float>(shape.centre.y() + sy * lx + cy * ly),
                             static_cast<float>(shape.centre.z() + lz)});
  };

  // Fully above the cut (e.g. a blob lying on a surface): a closed ellipsoid with a bottom pole.
  const bool closed = cos_max <= -1.0 + 1e-12;
  const auto top = static_cast<std::uint32_t>(mesh.vertices.size());
  add_vertex(0.0, 0.0);
  for (int k = 1; k <= n_rings; ++k) {
    const double theta = closed ? std::numbers::pi * k / (n_rings + 1) : theta_max * k / n_rings;
    for (int m = 0; m < n_lon; ++m) add_vertex(theta, 2.0 * std::numbers::pi * m / n_lon);
  }
  const auto lon = static_cast<std::uint32_t>(n_lon);
  auto ring = [&](int k, std::uint32_t m) { return top + 1 + static_cast<std::uint32_t>(k - 1) * lon + (m % lon); };
  for (std::uint32_t m = 0; m < lon; ++m) mesh.triangles.push_back({top, ring(1, m), ring(1, m + 1)});
  for (int k = 1; k < n_rings; ++k) {
    for (std::uint32_t m = 0; m < lon; ++m) {
      mesh.triangles.push_back({ring(k, m), ring(k + 1, m), ring(k + 1, m + 1)});
      mesh.triangles.push_back({ring(k, m), ring(k + 1, m + 1), ring(k, m + 1)});
    }
  }
  if (closed) {
    const auto bottom = static_cast<std::uint32_t>(mesh.vertices.size());
    add_vertex(std::numbers::pi, 0.0);
    for (std::uint32_t m = 0; m < lon; ++m) mesh.triangles.push_back({ring(n_rings, m), bottom, ring(n_rings, m + 1)});
  }
}

void ObjectSet::add_blob(std::uint32_t id, ObjectClass cls, MaterialId material, const BlobShape& shape) {
  MeshObject object;
  object.id = id;
  object.cls = cls;
  object.material = material;
  object.shape = shape;
  object.first_triangle = static_cast<std::uint32_t>(mesh.triangles.size());
  append_blob_mesh(shape, mesh);
  object.triangle_count = static_cast<std::uint32_t>(mesh.triangles.size()) - object.first_triangle;
  meshes.push_back(object);
}

}  // namespace vtb::world
