#include "vtb/world/heightfield.hpp"

#include <gtest/gtest.h>

#include "vtb/core/error.hpp"

namespace vtb::world {
namespace {

Heightfield plane(double a, double b, double c) {
  Heightfield hf(-5.0, -4.0, 0.5, 0.25, 21, 33);
  for (std::size_t j = 0; j < hf.ny(); ++j) {
    for (std::size_t i = 0; i < hf.nx(); ++i) hf.node(i, j) = static_cast<float>(a * hf.node_x(i) + b * hf.node_y(j) + c);
  }
  return hf;
}

TEST(Heightfield, GridGeometry) {
  const Heightfield hf(-5.0, -4.0, 0.5, 0.25, 21, 33);
  const Extents2 e = hf.extents();
  EXPECT_DOUBLE_EQ(e.min_x, -5.0);
  EXPECT_DOUBLE_EQ(e.max_x, 5.0);
  EXPECT_DOUBLE_EQ(e.min_y, -4.0);
  EXPECT_DOUBLE_EQ(e.max_y, 4.0);
  EXPECT_EQ(hf.cell_count(), 20u * 32u);
  EXPECT_TRUE(hf.contains(0.0, 0.0));
  EXPECT_TRUE(hf.contains(5.0, -4.0));
  EXPECT_FALSE(hf.contains(5.01, 0.0));
  EXPECT_FALSE(hf.contains(0.0, -4.01));
}

TEST(Heightfield, BilinearIsExactOnAPlaneAndNormalMatches) {
  const Heightfield hf = plane(0.2, -0.1, 3.0);
  for (double x : {-4.9, -1.23, 0.0, 2.71, 4.99}) {
    for (double y : {-3.9, -0.4, 1.11, 3.99}) {
      EXPECT_NEAR(hf.height_at(x, y), 0.2 * x - 0.1 * y + 3.0, 1e-5);
      const Vec3 n = hf.normal_at(x, y);
      const Vec3 expected = Vec3(-0.2, 0.1, 1.0).normalized();
      EXPECT_NEAR((n - expected).norm(), 0.0, 1e-5);
    }
  }
}

TEST(Heightfield, BilinearBetweenNodesAndClampOutside) {
  Heightfield hf(0.0, 0.0, 1.0, 1.0, 2, 2);
  hf.node(0, 0) = 0.0F;
  hf.node(1, 0) = 1.0F;
  hf.node(0, 1) = 2.0F;
  hf.node(1, 1) = 5.0F;
  EXPECT_DOUBLE_EQ(hf.height_at(0.5, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(hf.height_at(1.0, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(hf.height_at(10.0, 10.0), 5.0);  // clamped to the corner
  EXPECT_DOUBLE_EQ(hf.height_at(-3.0, 0.0), 0.0);
}

TEST(Heightfield, CellMaterialsDefaultToZero) {
  Heightfield hf(0.0, 0.0, 1.0, 1.0, 4, 3);
  EXPECT_EQ(hf.cell_material(2, 1), 0);
  hf.set_cell_material(2, 1, 3);
  EXPECT_EQ(hf.cell_material(2, 1), 3);
  EXPECT_EQ(hf.cell_material(0, 0), 0);
}

TEST(Heightfield, BadSizesAreInputErrors) {
  EXPECT_THROW(Heightfield(0.0, 0.0, 1.0, 1.0, 1, 5), InputError);
  EXPECT_THROW(Heightfield(0.0, 0.0, 0.0, 1.0, 5, 5), InputError);
}

TEST(Material, Validate) {
  EXPECT_NO_THROW((Material{"rock", 0.1, 0.2}.validate()));
  EXPECT_THROW((Material{"rock", 1.5, 0.2}.validate()), InputError);
  EXPECT_THROW((Material{"", 0.1, 0.2}.validate()), InputError);
  MaterialTable table;
  EXPECT_EQ(table.add({"a", 0.1, 0.1}), 0);
  EXPECT_EQ(table.add({"b", 0.1, 0.1}), 1);
  EXPECT_EQ(table.add({"a", 0.3, 0.3}), 0);
  EXPECT_DOUBLE_EQ(table[0].albedo, 0.3);
}

}  // namespace
}  // namespace vtb::world
