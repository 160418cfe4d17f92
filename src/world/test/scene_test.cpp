#include "vtb/world/scene.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace vtb::world {
namespace {

// A tilted plane z = a x + b y + c (exact for both the triangles and the bilinear surface).
Heightfield tilted_plane(double a, double b, double c) {
  Heightfield hf(-20.0, -20.0, 0.5, 0.5, 81, 81);
  for (std::size_t j = 0; j < hf.ny(); ++j) {
    for (std::size_t i = 0; i < hf.nx(); ++i) hf.node(i, j) = static_cast<float>(a * hf.node_x(i) + b * hf.node_y(j) + c);
  }
  return hf;
}

struct TestScene {
  Heightfield hf;
  ObjectSet objects;
  MaterialTable materials;
};

TestScene make_test_scene() {
  TestScene s{tilted_plane(0.0, 0.0, 0.0), {}, {}};
  s.materials.add({"regolith", 0.25, 0.3});
  const MaterialId bark = s.materials.add({"bark", 0.2, 0.55});
  const MaterialId rock = s.materials.add({"rock", 0.15, 0.2});
  CylinderObject trunk;
  trunk.id = 7;
  trunk.cls = ObjectClass::tree;
  trunk.material = bark;
  trunk.axis_xy = Vec2(5.0, 0.0);
  trunk.z_base = -0.5;
  trunk.z_top = 10.0;
  trunk.radius_base = 0.3;
  trunk.radius_top = 0.3;
  s.objects.add_cylinder(trunk);
  CylinderObject cone = trunk;
  cone.id = 8;
  cone.axis_xy = Vec2(-5.0, 5.0);
  cone.radius_base = 0.4;
  cone.radius_top = 0.1;
  s.objects.add_cylinder(cone);
  BlobShape shape;
  shape.centre = Vec3(-3.0, -3.0, 0.1);
  shape.semi_axes = Vec3(0.5, 0.4, 0.3);
  shape.ground_z = 0.0;
  shape.irregularity = 0.0;
  shape.shape_seed = 1;
  s.objects.add_blob(9, ObjectClass::rock, rock, shape);
  return s;
}

Ray ray_towards(const Vec3& origin, const Vec3& target, double t_max = std::numeric_limits<double>::infinity()) {
  Ray r;
  r.origin = origin;
  r.direction = (target - origin).normalized();
  r.t_max = t_max;
  return r;
}

TEST(Scene, RayAgainstTiltedPlaneGivesAnalyticRange) {
  const double a = 0.15;
  const double b = -0.08;
  const double c = 1.0;
  const Scene scene(tilted_plane(a, b, c), {}, MaterialTable{});
  const Vec3 n = Vec3(-a, -b, 1.0).normalized();
  for (const Vec3& dir_raw : {Vec3(0.0, 0.0, -1.0), Vec3(0.7, 0.2, -0.4), Vec3(-0.3, 0.9, -0.5), Vec3(0.1, -1.0, -0.2)}) {
    const Vec3 o(0.3, -0.7, 4.0);
    const Vec3 d = dir_raw.normalized();
    // Plane: n . (p - p0) = 0 with p0 = (0, 0, c).
    const double t = n.dot(Vec3(0.0, 0.0, c) - o) / n.dot(d);
    Ray ray;
    ray.origin = o;
    ray.direction = d;
    const Hit hit = scene.cast(ray);
    ASSERT_TRUE(hit.valid);
    EXPECT_NEAR(hit.range_m, t, 1e-3);
    EXPECT_NEAR((hit.point - (o + t * d)).norm(), 0.0, 1e-3);
    EXPECT_EQ(hit.cls, ObjectClass::terrain);
    EXPECT_EQ(hit.object_id, kTerrainId);
    EXPECT_NEAR((hit.normal - n).norm(), 0.0, 1e-5);
    EXPECT_NEAR(hit.incidence_rad(), std::acos(-n.dot(d)), 1e-5);
    EXPECT_FLOAT_EQ(hit.reflectivity, 0.3F);  // default material
  }
}

TEST(Scene, RayAgainstCylinderGivesAnalyticRangeAndClass) {
  const TestScene s = make_test_scene();
  const Scene scene(s.hf, s.objects, s.materials);
  // Horizontal ray off the axis by 0.1 m: range = 5 - sqrt(r^2 - 0.1^2).
  {
    const Hit hit = scene.cast(ray_towards(Vec3(0.0, 0.1, 1.3), Vec3(1.0, 0.1, 1.3)));
    ASSERT_TRUE(hit.valid);
    EXPECT_NEAR(hit.range_m, 5.0 - std::sqrt(0.09 - 0.01), 1e-3);
    EXPECT_EQ(hit.cls, ObjectClass::tree);
    EXPECT_EQ(hit.object_id, 7u);
    EXPECT_FLOAT_EQ(hit.reflectivity, 0.55F);
    const Vec3 expected_normal = Vec3(-std::sqrt(0.08), 0.1, 0.0) / 0.3;
    EXPECT_NEAR((hit.normal - expected_normal).norm(), 0.0, 1e-5);
    EXPECT_NEAR(hit.incidence_rad(), std::asin(0.1 / 0.3), 1e-5);
  }
  // Oblique rays from several sides.
  for (double bearing : {0.0, 0.7, 2.0, 3.5, 5.5}) {
    const Vec3 o(5.0 - 8.0 * std::cos(bearing), -8.0 * std::sin(bearing), 0.5);
    const Vec3 target(5.0, 0.0, 2.5);
    const Ray ray = ray_towards(o, target);
    // Analytic: solve |(o + t d - axis)_xy| = r.
    const Vec2 oxy(o.x() - 5.0, o.y());
    const Vec2 dxy = ray.direction.head<2>();
    const double qa = dxy.squaredNorm();
    const double qb = 2.0 * oxy.dot(dxy);
    const double qc = oxy.squaredNorm() - 0.09;
    const double t = (-qb - std::sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
    const Hit hit = scene.cast(ray);
    ASSERT_TRUE(hit.valid);
    EXPECT_NEAR(hit.range_m, t, 1e-3) << bearing;
    EXPECT_EQ(hit.object_id, 7u);
  }
}

TEST(Scene, TaperedTrunkRadiusFollowsHeight) {
  const TestScene s = make_test_scene();
  const Scene scene(s.hf, s.objects, s.materials);
  const CylinderObject& cone = s.objects.cylinders[1];
  for (double z : {0.5, 3.0, 8.0}) {
    const Hit hit = scene.cast(ray_towards(Vec3(-15.0, 5.0, z), Vec3(-5.0, 5.0, z)));
    ASSERT_TRUE(hit.valid);
    EXPECT_EQ(hit.object_id, 8u);
    EXPECT_NEAR(hit.range_m, 10.0 - cone.radius_at(z), 1e-3) << z;
  }
  // Straight down onto the top cap.
  const Hit top = scene.cast(ray_towards(Vec3(-5.0, 5.0, 12.0), Vec3(-5.0, 5.0, 0.0)));
  ASSERT_TRUE(top.valid);
  EXPECT_NEAR(top.range_m, 2.0, 1e-3);
  EXPECT_NEAR(top.normal.z(), 1.0, 1e-6);
}

TEST(Scene, NothingBeyondMaxRangeAndNothingUpwards) {
  const TestScene s = make_test_scene();
  const Scene scene(s.hf, s.objects, s.materials);
  const Vec3 o(0.0, 0.1, 1.3);
  const Vec3 target(1.0, 0.1, 1.3);
  const double range = 5.0 - std::sqrt(0.08);
  EXPECT_TRUE(scene.cast(ray_towards(o, target, range + 0.01)).valid);
  const Hit miss = scene.cast(ray_towards(o, target, range - 0.01));
  EXPECT_FALSE(miss.valid);
  EXPECT_EQ(miss.object_id, kNoObjectId);
  EXPECT_EQ(miss.cls, ObjectClass::none);
  EXPECT_FALSE(scene.cast(ray_towards(Vec3(0.0, 0.0, 1.0), Vec3(0.3, 0.0, 2.0))).valid);
  // Ground at 1 m below, max range 0.9 m.
  EXPECT_FALSE(scene.cast(ray_towards(Vec3(1.0, 1.0, 1.0), Vec3(1.0, 1.0, 0.0), 0.9)).valid);
  EXPECT_TRUE(scene.occluded(ray_towards(o, target, range + 0.01)));
  EXPECT_FALSE(scene.occluded(ray_towards(o, target, range - 0.01)));
}

TEST(Scene, RockMeshHitReportsRock) {
  const TestScene s = make_test_scene();
  const Scene scene(s.hf, s.objects, s.materials);
  const Hit hit = scene.cast(ray_towards(Vec3(-3.0, -3.0, 5.0), Vec3(-3.0, -3.0, 0.0)));
  ASSERT_TRUE(hit.valid);
  EXPECT_EQ(hit.cls, ObjectClass::rock);
  EXPECT_EQ(hit.object_id, 9u);
  EXPECT_NEAR(hit.point.z(), 0.4, 0.01);  // top of the ellipsoid: centre 0.1 + c 0.3
  EXPECT_FLOAT_EQ(hit.reflectivity, 0.2F);
  EXPECT_EQ(scene.summary().cylinders, 2u);
  EXPECT_GT(scene.summary().object_triangles, 10u);
  EXPECT_EQ(scene.summary().terrain_triangles, 2u * 80u * 80u);
}

TEST(Scene, BatchEqualsSingleCastsWhateverTheThreadCount) {
  const TestScene s = make_test_scene();
  const Scene scene(s.hf, s.objects, s.materials);
  std::vector<Ray> rays;
  for (int k = 0; k < 5000; ++k) {
    const double azimuth = 2.0 * std::numbers::pi * k / 5000.0;
    const double elevation = -0.05 - 0.4 * ((k * 7) % 13) / 13.0;
    Ray r;
    r.origin = Vec3(0.0, 0.0, 1.5);
    r.direction = Vec3(std::cos(azimuth) * std::cos(elevation), std::sin(azimuth) * std::cos(elevation), std::sin(elevation));
    r.t_max = 30.0;
    rays.push_back(r);
  }
  std::vector<Hit> parallel(rays.size());
  scene.cast(rays, parallel);
  std::vector<Hit> single_thread(rays.size());
  {
    tbb::task_arena arena(1);
    arena.execute([&] { scene.cast(rays, single_thread); });
  }
  int trees = 0;
  for (std::size_t k = 0; k < rays.size(); ++k) {
    const Hit h = scene.cast(rays[k]);
    ASSERT_EQ(h.valid, parallel[k].valid);
    EXPECT_EQ(h.range_m, parallel[k].range_m);
    EXPECT_EQ(h.object_id, parallel[k].object_id);
    EXPECT_EQ(single_thread[k].range_m, parallel[k].range_m);
    trees += h.cls == ObjectClass::tree ? 1 : 0;
  }
  EXPECT_GT(trees, 0);
}

TEST(Scene, RawSceneMatchesCast) {
  const TestScene s = make_test_scene();
  const Scene scene(s.hf, s.objects, s.materials);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = 0.0F;
  rh.ray.org_y = 0.1F;
  rh.ray.org_z = 1.3F;
  rh.ray.dir_x = 1.0F;
  rh.ray.tnear = 0.0F;
  rh.ray.tfar = INFINITY;
  rh.ray.mask = 0xFFFFFFFFU;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene.raw(), &context, &rh);
  EXPECT_EQ(rh.hit.geomID, scene.cylinders_geometry_id());
  Hit hit;
  scene.resolve(rh, hit);
  EXPECT_EQ(hit.object_id, 7u);
  EXPECT_NEAR(hit.range_m, 5.0 - std::sqrt(0.08), 1e-3);
}

TEST(Scene, MovedSceneStillCasts) {
  const TestScene s = make_test_scene();
  Scene a(s.hf, s.objects, s.materials);
  Scene b(std::move(a));
  EXPECT_EQ(b.cast(ray_towards(Vec3(0.0, 0.1, 1.3), Vec3(1.0, 0.1, 1.3))).object_id, 7u);
}

}  // namespace
}  // namespace vtb::world
