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

#include "cylinder_geometry.hpp"
#include "internal.hpp"

namespace vtb::world {

namespace {

struct MeshInfo {
  std::uint32_t id;
  ObjectClass cls;
  MaterialId material;
};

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

  /// The Embree device (its errors collected in `errors`) and the empty scene.
  void create_scene();
  /// Terrain: one vertex per node, two triangles per cell (as a grid geometry or a triangle mesh).
  void add_terrain(const Heightfield& heightfield);
  /// Mesh objects (rocks, bushes): one merged triangle mesh.
  void add_meshes(const ObjectSet& objects);
  /// Analytic cylinders (trunks, stumps): a user geometry.
  void add_cylinders(const ObjectSet& objects);
  /// Builds the BVH.
  void commit();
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
  im.create_scene();
  if (!heightfield.empty()) im.add_terrain(heightfield);
  if (!objects.mesh.triangles.empty()) im.add_meshes(objects);
  if (!objects.cylinders.empty()) im.add_cylinders(objects);
  im.commit();
  im.summary.build_s = watch.seconds();
}

void Scene::Impl::create_scene() {
  device = rtcNewDevice(nullptr);
  if (device == nullptr) throw RuntimeError("cannot create an Embree device (unsupported CPU?)");
  auto embree_error = [](void* user, RTCError code, const char* message) {
    auto* impl = static_cast<Impl*>(user);
    std::lock_guard lock(impl->error_mutex);
    if (!impl->errors.empty()) impl->errors += "; ";
    impl->errors += fmt::format("{} ({})", message != nullptr ? message : "", static_cast<int>(code));
  };
  rtcSetDeviceErrorFunction(device, embree_error, this);
  scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, config.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(scene, config.high_quality_bvh ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
}

void Scene::Impl::add_terrain(const Heightfield& heightfield) {
  const std::size_t nx = heightfield.nx();
  const std::size_t ny = heightfield.ny();
  RTCGeometry geom = rtcNewGeometry(device, config.terrain_as_grid ? RTC_GEOMETRY_TYPE_GRID : RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nx * ny));
  check("allocating the terrain vertices");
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
    check("allocating the terrain grid");
    std::copy(grids.begin(), grids.end(), grid_buffer);
  } else {
    indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), 2 * heightfield.cell_count()));
    check("allocating the terrain mesh");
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
  terrain_geom = rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  cells_x = nx - 1;
  cells_y = ny - 1;
  x0 = heightfield.x0();
  y0 = heightfield.y0();
  dx = heightfield.dx();
  dy = heightfield.dy();
  cell_material = heightfield.cell_materials();
  summary.terrain_triangles = 2 * heightfield.cell_count();
}

void Scene::Impl::add_meshes(const ObjectSet& objects) {
  const TriangleMesh& mesh = objects.mesh;
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertices.size()));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.triangles.size()));
  check("allocating the object mesh");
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
  triangle_object.assign(mesh.triangles.size(), 0);
  mesh_info.reserve(objects.meshes.size());
  for (std::size_t m = 0; m < objects.meshes.size(); ++m) {
    const MeshObject& object = objects.meshes[m];
    mesh_info.push_back({object.id, object.cls, object.material});
    std::fill_n(triangle_object.begin() + object.first_triangle, object.triangle_count, static_cast<std::uint32_t>(m));
  }
  rtcCommitGeometry(geom);
  objects_geom = rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  summary.object_triangles = mesh.triangles.size();
}

void Scene::Impl::add_cylinders(const ObjectSet& objects) {
  cylinders = objects.cylinders;
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(cylinders.size()));
  rtcSetGeometryUserData(geom, cylinders.data());
  detail::set_cylinder_functions(geom);
  rtcCommitGeometry(geom);
  cylinders_geom = rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  summary.cylinders = cylinders.size();
}

void Scene::Impl::commit() {
  const detail::Stopwatch commit_watch;
  rtcCommitScene(scene);
  summary.commit_s = commit_watch.seconds();
  check("building the scene");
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
