#include "vtb/world/heightfield.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>

#include "vtb/core/error.hpp"

namespace vtb::world {

void Material::validate() const {
  if (name.empty()) throw InputError("material name is empty", std::nullopt, "give every material a name");
  if (!(albedo >= 0.0 && albedo <= 1.0)) {
    throw InputError(fmt::format("material '{}': albedo {} is outside [0, 1]", name, albedo));
  }
  if (!(reflectivity >= 0.0 && reflectivity <= 1.0)) {
    throw InputError(fmt::format("material '{}': reflectivity {} is outside [0, 1]", name, reflectivity));
  }
}

MaterialId MaterialTable::add(const Material& material) {
  for (std::size_t i = 0; i < materials_.size(); ++i) {
    if (materials_[i].name == material.name) {
      materials_[i] = material;
      return static_cast<MaterialId>(i);
    }
  }
  if (materials_.size() >= 256) throw InputError("more than 256 materials in one world");
  materials_.push_back(material);
  return static_cast<MaterialId>(materials_.size() - 1);
}

Heightfield::Heightfield(double x0_m, double y0_m, double dx_m, double dy_m, std::size_t nx, std::size_t ny,
                         float height_m)
    : x0_(x0_m), y0_(y0_m), dx_(dx_m), dy_(dy_m), nx_(nx), ny_(ny), heights_(nx * ny, height_m) {
  if (nx < 2 || ny < 2) throw InputError(fmt::format("heightfield needs at least 2x2 nodes, got {}x{}", nx, ny));
  if (!(dx_m > 0.0) || !(dy_m > 0.0)) {
    throw InputError(fmt::format("heightfield cell size must be positive, got {} x {} m", dx_m, dy_m));
  }
}

namespace {
struct CellCoord {
  std::size_t i;
  std::size_t j;
  double fx;
  double fy;
};

CellCoord locate(double x, double y, double x0, double y0, double dx, double dy, std::size_t nx, std::size_t ny) {
  const double gx = std::clamp((x - x0) / dx, 0.0, static_cast<double>(nx - 1));
  const double gy = std::clamp((y - y0) / dy, 0.0, static_cast<double>(ny - 1));
  auto i = static_cast<std::size_t>(gx);
  auto j = static_cast<std::size_t>(gy);
  if (i >= nx - 1) i = nx - 2;
  if (j >= ny - 1) j = ny - 2;
  return {i, j, gx - static_cast<double>(i), gy - static_cast<double>(j)};
}
}  // namespace

double Heightfield::height_at(double x, double y) const {
  assert(!empty());
  const CellCoord c = locate(x, y, x0_, y0_, dx_, dy_, nx_, ny_);
  const double h00 = node(c.i, c.j);
  const double h10 = node(c.i + 1, c.j);
  const double h01 = node(c.i, c.j + 1);
  const double h11 = node(c.i + 1, c.j + 1);
  return (1.0 - c.fy) * ((1.0 - c.fx) * h00 + c.fx * h10) + c.fy * ((1.0 - c.fx) * h01 + c.fx * h11);
}

Vec3 Heightfield::normal_at(double x, double y) const {
  assert(!empty());
  const CellCoord c = locate(x, y, x0_, y0_, dx_, dy_, nx_, ny_);
  const double h00 = node(c.i, c.j);
  const double h10 = node(c.i + 1, c.j);
  const double h01 = node(c.i, c.j + 1);
  const double h11 = node(c.i + 1, c.j + 1);
  const double dhdx = ((1.0 - c.fy) * (h10 - h00) + c.fy * (h11 - h01)) / dx_;
  const double dhdy = ((1.0 - c.fx) * (h01 - h00) + c.fx * (h11 - h10)) / dy_;
  return Vec3(-dhdx, -dhdy, 1.0).normalized();
}

std::pair<float, float> Heightfield::height_range() const {
  if (heights_.empty()) return {0.0F, 0.0F};
  const auto [lo, hi] = std::minmax_element(heights_.begin(), heights_.end());
  return {*lo, *hi};
}

void Heightfield::set_cell_material(std::size_t ci, std::size_t cj, MaterialId id) {
  assert(ci + 1 < nx_ && cj + 1 < ny_);
  if (cell_material_.empty()) {
    if (id == 0) return;
    cell_material_.assign(cell_count(), MaterialId{0});
  }
  cell_material_[cj * (nx_ - 1) + ci] = id;
}

}  // namespace vtb::world
