#pragma once
// A regular height grid: the ground of every world. Heights live on grid nodes; node (i, j) is at
// (x0 + i*dx, y0 + j*dy) in the world frame (x east, y north, z up, metres). Between nodes the
// surface is bilinear for queries (height_at, normal_at) and two triangles per cell for ray casting.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "vtb/core/geometry.hpp"

namespace vtb::world {

using MaterialId = std::uint8_t;

/// Optical properties of a surface class.
struct Material {
  std::string name = "regolith";  // shown in hits and reports
  double albedo = 0.25;           // broadband visible albedo in [0, 1] (cameras)
  double reflectivity = 0.3;      // laser (near-IR) diffuse reflectivity in [0, 1] (range sensors)

  /// Throws vtb::InputError when albedo or reflectivity is outside [0, 1] or the name is empty.
  void validate() const;
};

/// Materials of one world, indexed by MaterialId (at most 256).
class MaterialTable {
 public:
  /// Adds a material (or returns the id of an existing one with the same name, which is replaced).
  MaterialId add(const Material& material);
  [[nodiscard]] const Material& operator[](MaterialId id) const { return materials_.at(id); }
  [[nodiscard]] std::size_t size() const { return materials_.size(); }
  [[nodiscard]] const std::vector<Material>& all() const { return materials_; }

 private:
  std::vector<Material> materials_;
};

/// Axis-aligned rectangle in the world frame.
struct Extents2 {
  double min_x = 0.0;
  double min_y = 0.0;
  double max_x = 0.0;
  double max_y = 0.0;

  [[nodiscard]] double width() const { return max_x - min_x; }
  [[nodiscard]] double height() const { return max_y - min_y; }
  [[nodiscard]] double area() const { return width() * height(); }
  [[nodiscard]] bool contains(double x, double y) const {
    return x >= min_x && x <= max_x && y >= min_y && y <= max_y;
  }
};

class Heightfield {
 public:
  Heightfield() = default;
  /// nx, ny >= 2 nodes; dx_m, dy_m > 0 (square cells: dx == dy). Heights start at `height_m`.
  Heightfield(double x0_m, double y0_m, double dx_m, double dy_m, std::size_t nx, std::size_t ny,
              float height_m = 0.0F);

  [[nodiscard]] double x0() const { return x0_; }
  [[nodiscard]] double y0() const { return y0_; }
  [[nodiscard]] double dx() const { return dx_; }
  [[nodiscard]] double dy() const { return dy_; }
  /// Cell size for square grids (all procedural terrains); equals dx().
  [[nodiscard]] double resolution() const { return dx_; }
  [[nodiscard]] std::size_t nx() const { return nx_; }
  [[nodiscard]] std::size_t ny() const { return ny_; }
  [[nodiscard]] std::size_t cell_count() const { return (nx_ - 1) * (ny_ - 1); }
  [[nodiscard]] Extents2 extents() const {
    return {x0_, y0_, x0_ + dx_ * static_cast<double>(nx_ - 1), y0_ + dy_ * static_cast<double>(ny_ - 1)};
  }
  [[nodiscard]] bool empty() const { return nx_ < 2 || ny_ < 2; }

  /// Node access (i along x, j along y).
  [[nodiscard]] float node(std::size_t i, std::size_t j) const { return heights_[j * nx_ + i]; }
  float& node(std::size_t i, std::size_t j) { return heights_[j * nx_ + i]; }
  [[nodiscard]] double node_x(std::size_t i) const { return x0_ + dx_ * static_cast<double>(i); }
  [[nodiscard]] double node_y(std::size_t j) const { return y0_ + dy_ * static_cast<double>(j); }
  [[nodiscard]] const std::vector<float>& heights() const { return heights_; }
  std::vector<float>& heights() { return heights_; }

  /// True when (x, y) lies on the terrain (edges included).
  [[nodiscard]] bool contains(double x, double y) const { return extents().contains(x, y); }
  /// Bilinear height; points outside are clamped to the nearest edge (check contains() first).
  [[nodiscard]] double height_at(double x, double y) const;
  /// Upward unit normal of the bilinear surface (same clamping as height_at).
  [[nodiscard]] Vec3 normal_at(double x, double y) const;
  /// Lowest and highest node.
  [[nodiscard]] std::pair<float, float> height_range() const;

  /// Material of cell (ci, cj) (cells between nodes ci..ci+1, cj..cj+1); 0 when never set.
  [[nodiscard]] MaterialId cell_material(std::size_t ci, std::size_t cj) const {
    return cell_material_.empty() ? MaterialId{0} : cell_material_[cj * (nx_ - 1) + ci];
  }
  void set_cell_material(std::size_t ci, std::size_t cj, MaterialId id);
  /// Per-cell material ids, row-major ((nx-1) per row); empty means "all material 0".
  [[nodiscard]] const std::vector<MaterialId>& cell_materials() const { return cell_material_; }

  friend bool operator==(const Heightfield&, const Heightfield&) = default;

 private:
  double x0_ = 0.0;
  double y0_ = 0.0;
  double dx_ = 1.0;
  double dy_ = 1.0;
  std::size_t nx_ = 0;
  std::size_t ny_ = 0;
  std::vector<float> heights_;
  std::vector<MaterialId> cell_material_;
};

}  // namespace vtb::world
