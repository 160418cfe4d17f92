#pragma once
// Solid objects standing on the terrain: irregular meshes (rocks, bushes) and vertical, slightly
// tapered cylinders (tree trunks, stumps). Each object carries the catalogue id and class that a
// ray hit reports.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"
#include "vtb/world/heightfield.hpp"
#include "vtb/world/landmarks.hpp"

namespace vtb::world {

/// A triangle mesh in single precision (the ray tracer's format).
struct TriangleMesh {
  struct Vertex {
    float x = 0.0F;
    float y = 0.0F;
    float z = 0.0F;
    friend bool operator==(const Vertex&, const Vertex&) = default;
  };
  std::vector<Vertex> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise seen from outside

  [[nodiscard]] std::size_t triangle_count() const { return triangles.size(); }
  friend bool operator==(const TriangleMesh&, const TriangleMesh&) = default;
};

/// Shape parameters of an irregular, partly buried blob (rock or bush): an ellipsoid with a smooth
/// random radial perturbation, cut just below the ground. The mesh is made from these.
struct BlobShape {
  Vec3 centre = Vec3::Zero();  // ellipsoid centre (world frame); may be below the ground
  Vec3 semi_axes{0.5, 0.5, 0.5};  // a (along yaw), b, c (vertical), metres
  double yaw_rad = 0.0;
  double ground_z = 0.0;       // ground height under the centre; the mesh stops slightly below it
  double irregularity = 0.15;  // relative radial perturbation amplitude
  std::uint64_t shape_seed = 0;  // seeds the perturbation (so a blob can be re-meshed identically)

  friend bool operator==(const BlobShape&, const BlobShape&) = default;
};

struct MeshObject {
  std::uint32_t id = 0;
  ObjectClass cls = ObjectClass::rock;
  MaterialId material = 0;
  BlobShape shape;
  std::uint32_t first_triangle = 0;  // range in ObjectSet::mesh
  std::uint32_t triangle_count = 0;

  friend bool operator==(const MeshObject&, const MeshObject&) = default;
};

/// A vertical truncated cone (a cylinder when radius_base == radius_top).
struct CylinderObject {
  std::uint32_t id = 0;
  ObjectClass cls = ObjectClass::tree;
  MaterialId material = 0;
  Vec2 axis_xy = Vec2::Zero();
  double z_base = 0.0;  // below the ground, so that slopes leave no gap
  double z_top = 1.0;
  double radius_base = 0.2;
  double radius_top = 0.2;

  [[nodiscard]] double radius_at(double z) const {
    return radius_base + (radius_top - radius_base) * (z - z_base) / (z_top - z_base);
  }
  friend bool operator==(const CylinderObject&, const CylinderObject&) = default;
};

/// All objects of a world; mesh objects share one merged mesh.
struct ObjectSet {
  std::vector<MeshObject> meshes;
  std::vector<CylinderObject> cylinders;
  TriangleMesh mesh;

  /// Meshes `shape` and appends it as an object (fills first_triangle / triangle_count).
  void add_blob(std::uint32_t id, ObjectClass cls, MaterialId material, const BlobShape& shape);
  void add_cylinder(const CylinderObject& cylinder) { cylinders.push_back(cylinder); }

  friend bool operator==(const ObjectSet&, const ObjectSet&) = default;
};

/// Appends the mesh of a blob to `mesh`; the resolution grows with the blob's size.
void append_blob_mesh(const BlobShape& shape, TriangleMesh& mesh);

}  // namespace vtb::world
