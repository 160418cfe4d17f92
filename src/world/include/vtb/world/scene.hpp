#pragma once
// The ray-cast scene: one Embree scene holding the terrain (two triangles per cell), all mesh objects
// (rocks, bushes) and analytic trunk cylinders (user geometry, exact in double precision). A committed
// scene is immutable and may be cast against from any number of threads at once.

#include <embree3/rtcore.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include "vtb/core/geometry.hpp"
#include "vtb/world/heightfield.hpp"
#include "vtb/world/landmarks.hpp"
#include "vtb/world/objects.hpp"

namespace vtb::world {

struct Ray {
  Vec3 origin = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();  // unit vector (not checked in release builds)
  double t_min = 0.0;              // nearest accepted range (m)
  double t_max = std::numeric_limits<double>::infinity();  // max range (m): nothing farther is hit
};

struct Hit {
  bool valid = false;  // false: nothing within [t_min, t_max]; the other fields are then defaults
  double range_m = std::numeric_limits<double>::infinity();
  Vec3 point = Vec3::Zero();         // world frame
  Vec3 normal = Vec3::UnitZ();       // unit surface normal facing the ray
  std::uint32_t object_id = kNoObjectId;  // catalogue id; kTerrainId for the ground
  ObjectClass cls = ObjectClass::none;
  MaterialId material = 0;
  float reflectivity = 0.0F;         // laser reflectivity of the surface material
  float albedo = 0.0F;
  double cos_incidence = 1.0;        // cosine of the angle between the reversed ray and the normal

  /// Incidence angle in [0, pi/2] (computed on demand: acos is not free at millions of rays/s).
  [[nodiscard]] double incidence_rad() const { return std::acos(cos_incidence); }
  explicit operator bool() const { return valid; }
};

struct SceneOptions {
  bool robust = true;            // RTC_SCENE_FLAG_ROBUST: watertight terrain at a small speed cost
  bool high_quality_bvh = false; // RTC_BUILD_QUALITY_HIGH (slower build, slightly faster casts)
  bool terrain_as_grid = true;   // terrain as an Embree grid geometry (two triangles per cell, much
                                 // faster build, less memory); false: an explicit triangle mesh
  std::size_t parallel_min_rays = 1024;  // batches at least this large are split over TBB workers
  std::size_t grain_rays = 256;  // rays per TBB task
  void validate() const;
};

struct SceneSummary {
  std::size_t terrain_triangles = 0;
  std::size_t object_triangles = 0;
  std::size_t cylinders = 0;
  double build_s = 0.0;   // total
  double commit_s = 0.0;  // of which the BVH build (rtcCommitScene)
};

class Scene {
 public:
  /// Builds and commits the scene (copies what it needs: the inputs may be dropped afterwards).
  Scene(const Heightfield& heightfield, const ObjectSet& objects, const MaterialTable& materials,
        const SceneOptions& config = {});
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// The nearest hit along the ray (thread-safe).
  [[nodiscard]] Hit cast(const Ray& ray) const;
  /// Casts a batch (hits.size() must equal rays.size()); large batches run in parallel in the
  /// caller's TBB arena (honours tbb::global_control / task_arena limits). Results do not depend
  /// on the thread count.
  void cast(std::span<const Ray> rays, std::span<Hit> hits) const;
  /// True when something lies within [t_min, t_max] (cheaper than cast; for shadows, visibility).
  [[nodiscard]] bool occluded(const Ray& ray) const;

  /// The committed Embree scene (for benchmarks against bare rtcIntersect1 loops). Geometry ids:
  /// terrain_geometry_id(), objects_geometry_id(), cylinders_geometry_id() (RTC_INVALID_GEOMETRY_ID if absent).
  [[nodiscard]] RTCScene raw() const;
  [[nodiscard]] unsigned terrain_geometry_id() const;
  [[nodiscard]] unsigned objects_geometry_id() const;
  [[nodiscard]] unsigned cylinders_geometry_id() const;
  /// Fills a Hit from an Embree result (what cast() does after rtcIntersect1).
  void resolve(const RTCRayHit& rayhit, Hit& hit) const;

  [[nodiscard]] const SceneSummary& summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vtb::world
