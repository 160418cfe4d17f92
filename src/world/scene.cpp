#include "vtb/world/scene.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "internal.hpp"

namespace vtb::world {

namespace {

struct MeshInfo {
  std::uint32_t id;
  ObjectClass cls;
  MaterialId material;
};

// Nearest intersection of a ray (origin o, unit direction d) with a vertical truncated cone, in
// double precision: lateral surface plus both caps. Returns false when nothing lies in (t_near, t_far).
bool intersect_cylinder(const CylinderObject& c, const Vec3& o, const Vec3& d, double t_near, double t_far,
                        double& t_out, Vec3& normal_out) {
  const double ox = o.x() - c.axis_xy.x();
  const double oy = o.y() - c.axis_xy.y();
  const double h = c.z_top - c.z_base;
  const double k = (c.radius_top - c.radius_base) / h;
  const double a0 = c.radius_base + k * (o.z() - c.z_base);  // radius at the ray's height, along the ray: a0 + b t
  const double b = k * d.z();
  const double qa = d.x() * d.x() + d.y() * d.y() - b * b;
  const double qb = 2.0 * (ox * d.x() + oy * d.y() - a0 * b);
  const double qc = ox * ox + oy * oy - a0 * a0;
  double best = t_far;
  bool found = false;
  auto try_lateral = [&](double t) {
    if (!(t > t_near && t < best)) return;
    const double z = o.z() + t * d.z();
    if (z < c.z_base || z > c.z_top) return;
    const double r = a0 + b * t;
    if (r < 0.0) return;
    best = t;
    found = true;
    normal_out = Vec3(ox + t * d.x(), oy + t * d.y(), -k * r);
  };
  if (std::abs(qa) > 1e-14) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      const double q = -0.5 * (qb + std::copysign(sq, qb));
      if (q != 0.0) {
        try_lateral(q / qa);
        try_lateral(qc / q);
      } else {
        try_lateral(0.0);
      }
    }
  } else if (std::abs(qb) > 1e-14) {
    try_lateral(-qc / qb);
  }
  if (d.z() != 0.0) {
    auto try_cap = [&](double z, double r, double nz) {
      const double t = (z - o.z()) / d.z();
      if (!(t > t_near && t < best)) return;
      const double px = ox + t * d.x();
      const double py = oy + t * d.y();
      if (px * px + py * py > r * r) return;
      best = t;
      found = true;
      normal_out = Vec3(0.0, 0.0, nz);
    };
    try_cap(c.z_top, c.radius_top, 1.0);
    try_cap(c.z_base, c.radius_base, -1.0);
  }
  if (found) t_out = best;
  return found;
}

void cylinder_bounds(const RTCBoundsFunctionArguments* args) {
  const CylinderObject& c = static_cast<const CylinderObject*>(args->geometryUserPtr)[args->primID];
  const double r = std::max(c.radius_base, c.radius_top) * (1.0 + 1e-6) + 1e-6;
  RTCBounds* b = args->bounds_o;
  b->lower_x = std::nextafter(static_cast<float>(c.axis_xy.x() - r), -INFINITY);
  b->lower_y = std::nextafter(static_cast<float>(c.axis_xy.y() - r), -INFINITY);
  b->lower_z = std::nextafter(static_cast<float>(c.z_base), -INFINITY);
  b->upper_x = std::nextafter(static_cast<float>(c.axis_xy.x() + r), INFINITY);
  b->upper_y = std::nextafter(static_cast<float>(c.axis_xy.y() + r), INFINITY);
  b->upper_z = std::nextafter(static_cast<float>(c.z_top), INFINITY);
}

void cylinder_intersect(const RTCIntersectFunctionNArguments* args) {
  const CylinderObject& c = static_cast<const CylinderObject*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const Vec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
    const Vec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
    double t = 0.0;
    Vec3 normal;
    if (!intersect_cylinder(c, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t, normal)) continue;
    RTCRayN_tfar(ray, n, i) = static_cast<float>(t);
    RTCHitN_Ng_x(hit, n, i) = static_cast<float>(normal.x());
    RTCHitN_Ng_y(hit, n, i) = static_cast<float>(normal.y());
    RTCHitN_Ng_z(hit, n, i) = static_cast<float>(normal.z());
    RTCHitN_u(hit, n, i) = 0.0F;
    RTCHitN_v(hit, n, i) = 0.0F;
    RTCHitN_primID(hit, n, i) = args->primID;
    RTCHitN_geomID(hit, n, i) = args->geomID;
    RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
  }
}

void cylinder_occluded(const RTCOccludedFunctionNArguments* args) {
  const CylinderObject& c = static_cast<const CylinderObject*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = args->ray;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const Vec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
    const Vec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
    double t = 0.0;
    Vec3 normal;
    if (intersect_cylinder(c, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t, normal)) {
      RTCRayN_tfar(ray, n, i) = -INFINITY;
    }
  }
}

RTCRayHit make_rayhit(const Ray& ray) {
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(ray.origin.x());
  rh.ray.org_y = static_cast<float>(ray.origin.y());
  rh.ray.org_z = static_cast<float>(ray.origin.z());
  rh.ray.dir_x = static_cast<float>(ray.direction.x());
  rh.ray.dir_y = static_cast<float>(ray.direction.y());
  rh.ray.dir_z = static_cast<float>(ray.direction.z());
  rh.ray.tnear = static_cast<float>(std::max(0.0, ray.t_min));
  rh.ray.tfar = ray.t_max >= static_cast<double>(std::numeric_limits<float>::max()) ? INFINITY
                                                                                     : static_cast<float>(ray.t_max);
  rh.ray.time = 0.0F;
  rh.ray.mask = 0xFFFFFFFFU;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace

void SceneOptions::validate() const {
  detail::require(grain_rays >= 1, "scene.grain_rays", static_cast<double>(grain_rays), ">= 1");
}

struct Scene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  unsigned terrain_geom = RTC_INVALID_GEOMETRY_ID;
  unsigned objects_geom = RTC_INVALID_GEOMETRY_ID;
  unsigned cylinders_geom = RTC_INVALID_GEOMETRY_ID;
  std::size_t cells_x = 0;
  std::size_t cells_y = 0;
  double x0 = 0.0;
  double y0 = 0.0;
  double dx = 1.0;
  double dy = 1.0;
  std::vector<MaterialId> cell_material;  // empty: all 0
  std::vector<std::uint32_t> triangle_object;  // object triangle -> index into mesh_info
  std::vector<MeshInfo> mesh_info;
  std::vector<CylinderObject> cylinders;  // user data of the cylinder geometry (address stays fixed)
  std::vector<Material> materials;
  SceneOptions config;
  SceneSummary summary;
  std::mutex error_mutex;
  std::string errors;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  void check(const char* stage) {
    const RTCError code = rtcGetDeviceError(device);
    std::lock_guard lock(error_mutex);
    if (code != RTC_ERROR_NONE || !errors.empty()) {
      throw RuntimeError(fmt::format("Embree failed while {}: {} (code {})", stage, errors.empty() ? "unknown error" : errors,
                                     static_cast<int>(code)));
    }
  }
};

Scene::Scene(const Heightfield& heightfield, const ObjectSet& objects, const MaterialTable& materials,
             const SceneOptions& config)
    : impl_(std::make_unique<Impl>()) {
  config.validate();
  const detail::Stopwatch watch;
  Impl& im = *impl_;
  im.config = config;
  im.materials = materials.all();
  if (im.materials.empty()) im.materials.push_back(Material{});
  im.device = rtcNewDevice(nullptr);
  if (im.device == nullptr) throw RuntimeError("cannot create an Embree device (unsupported CPU?)");
  auto embree_error = [](void* user, RTCError code, const char* message) {
    auto* impl = static_cast<Impl*>(user);
    std::lock_guard lock(impl->error_mutex);
    if (!impl->errors.empty()) impl->errors += "; ";
    impl->errors += fmt::format("{} ({})", message != nullptr ? message : "", static_cast<int>(code));
  };
  rtcSetDeviceErrorFunction(im.device, embree_error, &im);
  im.scene = rtcNewScene(im.device);
  rtcSetSceneFlags(im.scene, config.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(im.scene, config.high_quality_bvh ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);

  // Terrain: one vertex per node, two triangles per cell.
  if (!heightfield.empty()) {
    const std::size_t nx = heightfield.nx();
    const std::size_t ny = heightfield.ny();
    RTCGeometry geom = rtcNewGeometry(im.device, config.terrain_as_grid ? RTC_GEOMETRY_TYPE_GRID : RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nx * ny));
    im.check("allocating the terrain vertices");
    unsigned* indices = nullptr;
    if (config.terrain_as_grid) {
      // Tiles of at most kTile x kTile vertices (Embree's limit is 32767), sharing their edge rows.
      constexpr std::size_t kTile = 4096;
      std::vector<RTCGrid> grids;
      for (std::size_t j0 = 0; j0 + 1 < ny; j0 += kTile - 1) {
        for (std::size_t i0 = 0; i0 + 1 < nx; i0 += kTile - 1) {
          RTCGrid g{};
          g.startVertexID = static_cast<unsigned>(j0 * nx + i0);
          g.stride = static_cast<unsigned>(nx);
          g.width = static_cast<unsigned short>(std::min(kTile, nx - i0));
          g.height = static_cast<unsigned short>(std::min(kTile, ny - j0));
          grids.push_back(g);
        }
      }
      auto* grid_buffer = static_cast<RTCGrid*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_GRID, 0, RTC_FORMAT_GRID, sizeof(RTCGrid), grids.size()));
      im.check("allocating the terrain grid");
      std::copy(grids.begin(), grids.end(), grid_buffer);
    } else {
      indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), 2 * heightfield.cell_count()));
      im.check("allocating the terrain mesh");
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ny, 16), [&](const tbb::blocked_range<std::size_t>& rows) {
      for (std::size_t j = rows.begin(); j != rows.end(); ++j) {
        const auto y = static_cast<float>(heightfield.node_y(j));
        for (std::size_t i = 0; i < nx; ++i) {
          float* v = vertices + 3 * (j * nx + i);
          v[0] = static_cast<float>(heightfield.node_x(i));
          v[1] = y;
          v[2] = heightfield.node(i, j);
        }
        if (indices != nullptr && j + 1 < ny) {
          for (std::size_t i = 0; i + 1 < nx; ++i) {
            const auto v00 = static_cast<unsigned>(j * nx + i);
            const auto v10 = v00 + 1;
            const auto v01 = static_cast<unsigned>(v00 + nx);
            const auto v11 = v01 + 1;
            unsigned* t = indices + 6 * (j * (nx - 1) + i);
            t[0] = v00, t[1] = v10, t[2] = v11;
            t[3] = v00, t[4] = v11, t[5] = v01;
          }
        }
      }
    });
    rtcCommitGeometry(geom);
    im.terrain_geom = rtcAttachGeometry(im.scene, geom);
    rtcReleaseGeometry(geom);
    im.cells_x = nx - 1;
    im.cells_y = ny - 1;
    im.x0 = heightfield.x0();
    im.y0 = heightfield.y0();
    im.dx = heightfield.dx();
    im.dy = heightfield.dy();
    im.cell_material = heightfield.cell_materials();
    im.summary.terrain_triangles = 2 * heightfield.cell_count();
  }

  // Mesh objects (rocks, bushes): one merged mesh.
  if (!objects.mesh.triangles.empty()) {
    const TriangleMesh& mesh = objects.mesh;
    RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.vertices.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(unsigned), mesh.triangles.size()));
    im.check("allocating the object mesh");
    for (std::size_t k = 0; k < mesh.vertices.size(); ++k) {
      vertices[3 * k] = mesh.vertices[k].x;
      vertices[3 * k + 1] = mesh.vertices[k].y;
      vertices[3 * k + 2] = mesh.vertices[k].z;
    }
    for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
      indices[3 * k] = mesh.triangles[k][0];
      indices[3 * k + 1] = mesh.triangles[k][1];
      indices[3 * k + 2] = mesh.triangles[k][2];
    }
    im.triangle_object.assign(mesh.triangles.size(), 0);
    im.mesh_info.reserve(objects.meshes.size());
    for (std::size_t m = 0; m < objects.meshes.size(); ++m) {
      const MeshObject& object = objects.meshes[m];
      im.mesh_info.push_back({object.id, object.cls, object.material});
      std::fill_n(im.triangle_object.begin() + object.first_triangle, object.triangle_count, static_cast<std::uint32_t>(m));
    }
    rtcCommitGeometry(geom);
    im.objects_geom = rtcAttachGeometry(im.scene, geom);
    rtcReleaseGeometry(geom);
    im.summary.object_triangles = mesh.triangles.size();
  }

  // Analytic cylinders (trunks, stumps).
  if (!objects.cylinders.empty()) {
    im.cylinders = objects.cylinders;
    RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(im.cylinders.size()));
    rtcSetGeometryUserData(geom, im.cylinders.data());
    rtcSetGeometryBoundsFunction(geom, cylinder_bounds, nullptr);
    rtcSetGeometryIntersectFunction(geom, cylinder_intersect);
    rtcSetGeometryOccludedFunction(geom, cylinder_occluded);
    rtcCommitGeometry(geom);
    im.cylinders_geom = rtcAttachGeometry(im.scene, geom);
    rtcReleaseGeometry(geom);
    im.summary.cylinders = im.cylinders.size();
  }

  const detail::Stopwatch commit_watch;
  rtcCommitScene(im.scene);
  im.summary.commit_s = commit_watch.seconds();
  im.check("building the scene");
  im.summary.build_s = watch.seconds();
}

Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

RTCScene Scene::raw() const { return impl_->scene; }
unsigned Scene::terrain_geometry_id() const { return impl_->terrain_geom; }
unsigned Scene::objects_geometry_id() const { return impl_->objects_geom; }
unsigned Scene::cylinders_geometry_id() const { return impl_->cylinders_geom; }
const SceneSummary& Scene::summary() const { return impl_->summary; }

void Scene::resolve(const RTCRayHit& rh, Hit& hit) const {
  const Impl& im = *impl_;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
    hit = Hit{};
    return;
  }
  // Ray directions are unit vectors (Ray's contract), so t is the range in metres.
  const Vec3 origin(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z);
  const Vec3 direction(rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z);
  const double t = rh.ray.tfar;
  hit.valid = true;
  hit.range_m = t;
  hit.point = origin + t * direction;
  Vec3 normal(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  const double norm2 = normal.squaredNorm();
  normal = norm2 > 0.0 ? Vec3(normal / std::sqrt(norm2)) : Vec3(-direction);
  double cos_incidence = -normal.dot(direction);
  if (cos_incidence < 0.0) {
    normal = -normal;
    cos_incidence = -cos_incidence;
  }
  hit.normal = normal;
  hit.cos_incidence = std::min(cos_incidence, 1.0);
  const unsigned geom = rh.hit.geomID;
  const unsigned prim = rh.hit.primID;
  if (geom == im.terrain_geom) {
    hit.object_id = kTerrainId;
    hit.cls = ObjectClass::terrain;
    if (!im.cell_material.empty()) {
      // The cell under the hit point (grid primitives are whole tiles, so use the position).
      const double gx = std::clamp((hit.point.x() - im.x0) / im.dx, 0.0, static_cast<double>(im.cells_x) - 0.5);
      const double gy = std::clamp((hit.point.y() - im.y0) / im.dy, 0.0, static_cast<double>(im.cells_y) - 0.5);
      hit.material = im.cell_material[static_cast<std::size_t>(gy) * im.cells_x + static_cast<std::size_t>(gx)];
    } else {
      hit.material = 0;
    }
    (void)prim;
  } else if (geom == im.objects_geom) {
    const MeshInfo& info = im.mesh_info[im.triangle_object[prim]];
    hit.object_id = info.id;
    hit.cls = info.cls;
    hit.material = info.material;
  } else {
    assert(geom == im.cylinders_geom);
    const CylinderObject& c = im.cylinders[prim];
    hit.object_id = c.id;
    hit.cls = c.cls;
    hit.material = c.material;
  }
  const Material& m = hit.material < im.materials.size() ? im.materials[hit.material] : im.materials.front();
  hit.reflectivity = static_cast<float>(m.reflectivity);
  hit.albedo = static_cast<float>(m.albedo);
}

Hit Scene::cast(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh = make_rayhit(ray);
  rtcIntersect1(impl_->scene, &context, &rh);
  Hit hit;
  resolve(rh, hit);
  return hit;
}

void Scene::cast(std::span<const Ray> rays, std::span<Hit> hits) const {
  assert(rays.size() == hits.size());
  const std::size_t n = std::min(rays.size(), hits.size());
  RTCScene scene = impl_->scene;
  auto body = [&](std::size_t begin, std::size_t end) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (std::size_t i = begin; i < end; ++i) {
      RTCRayHit rh = make_rayhit(rays[i]);
      rtcIntersect1(scene, &context, &rh);
      resolve(rh, hits[i]);
    }
  };
  if (n < impl_->config.parallel_min_rays) {
    body(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, impl_->config.grain_rays),
                    [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

bool Scene::occluded(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh = make_rayhit(ray);
  rtcOccluded1(impl_->scene, &context, &rh.ray);
  return rh.ray.tfar < 0.0F;
}

}  // namespace vtb::world
