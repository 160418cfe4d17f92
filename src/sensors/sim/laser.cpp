#include "vtb/sensors/sim/laser.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vtb/core/error.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {

void BeamPattern::add(double azimuth, double elevation) {
  azimuth_rad.push_back(static_cast<float>(azimuth));
  elevation_rad.push_back(static_cast<float>(elevation));
  const double ce = std::cos(elevation);
  direction.emplace_back(ce * std::cos(azimuth), ce * std::sin(azimuth), std::sin(elevation));
}

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Azimuth of beam i of n over fov, centred on 0; a full circle does not repeat its ends.
double azimuth_of(std::size_t i, std::size_t n, double fov) {
  if (n == 1) return 0.0;
  const bool full = fov >= kTwoPi - 1e-9;
  const double step = full ? fov / static_cast<double>(n) : fov / static_cast<double>(n - 1);
  return -0.5 * fov + step * static_cast<double>(i);
}
}  // namespace

BeamPattern planar_pattern(double fov_rad, std::size_t beams) {
  BeamPattern p;
  for (std::size_t i = 0; i < beams; ++i) p.add(azimuth_of(i, beams, fov_rad), 0.0);
  return p;
}

std::vector<double> even_elevations(std::size_t layers, double min_rad, double max_rad) {
  std::vector<double> e;
  for (std::size_t k = 0; k < layers; ++k) {
    e.push_back(layers == 1 ? 0.5 * (min_rad + max_rad)
                            : min_rad + (max_rad - min_rad) * static_cast<double>(k) / static_cast<double>(layers - 1));
  }
  return e;
}

BeamPattern spinning_pattern(const std::vector<double>& elevations_rad, double fov_rad, std::size_t columns) {
  BeamPattern p;
  for (std::size_t c = 0; c < columns; ++c) {
    const double az = azimuth_of(c, columns, fov_rad);
    for (double el : elevations_rad) p.add(az, el);
  }
  return p;
}

HitClass hit_class_of(world::ObjectClass cls) {
  switch (cls) {
    case world::ObjectClass::none: return HitClass::kNone;
    case world::ObjectClass::terrain:
    case world::ObjectClass::crater:
    case world::ObjectClass::hill: return HitClass::kGround;
    case world::ObjectClass::rock: return HitClass::kRock;
    case world::ObjectClass::tree: return HitClass::kTree;
    case world::ObjectClass::clutter: return HitClass::kClutter;
  }
  return HitClass::kOther;
}

void LaserCaster::set_pattern(BeamPattern pattern) {
  pattern_ = std::move(pattern);
  cast_order_.resize(pattern_.size());
  for (std::size_t i = 0; i < cast_order_.size(); ++i) cast_order_[i] = static_cast<std::uint32_t>(i);
  std::stable_sort(cast_order_.begin(), cast_order_.end(), [&](std::uint32_t a, std::uint32_t b) {
    return pattern_.elevation_rad[a] < pattern_.elevation_rad[b];
  });
}

LaserScan LaserCaster::scan(const world::Scene& scene, const Isometry3& T_world_sensor, double min_range_m,
                            double max_range_m) {
  const std::size_t n = pattern_.size();
  LaserScan scan;
  scan.range_min_m = static_cast<float>(min_range_m);
  scan.range_max_m = static_cast<float>(max_range_m);
  scan.azimuth_rad = pattern_.azimuth_rad;
  scan.elevation_rad = pattern_.elevation_rad;
  scan.range_m.resize(n);
  scan.reflectivity.resize(n);
  scan.incidence_rad.resize(n);
  scan.object_id.resize(n);
  scan.hit_class.resize(n);
  rayhits_.resize(n);

  const Mat3 R = T_world_sensor.linear();
  const Vec3 o = T_world_sensor.translation();
  const auto ox = static_cast<float>(o.x());
  const auto oy = static_cast<float>(o.y());
  const auto oz = static_cast<float>(o.z());
  const auto tfar = static_cast<float>(max_range_m);
  RTCScene raw = scene.raw();
  auto chunk = [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const std::uint32_t i = cast_order_[k];
      const Vec3 d = R * pattern_.direction[i];
      RTCRayHit& rh = rayhits_[k];
      rh.ray.org_x = ox;
      rh.ray.org_y = oy;
      rh.ray.org_z = oz;
      rh.ray.tnear = 0.0F;
      rh.ray.dir_x = static_cast<float>(d.x());
      rh.ray.dir_y = static_cast<float>(d.y());
      rh.ray.dir_z = static_cast<float>(d.z());
      rh.ray.time = 0.0F;
      rh.ray.tfar = tfar;
      rh.ray.mask = 0xFFFFFFFFU;
      rh.ray.id = i;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect1M(raw, &context, rayhits_.data() + begin, static_cast<unsigned>(end - begin), sizeof(RTCRayHit));
    world::Hit h;
    for (std::size_t k = begin; k < end; ++k) {
      const RTCRayHit& rh = rayhits_[k];
      const std::uint32_t i = cast_order_[k];
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.ray.tfar < min_range_m) {
        scan.range_m[i] = LaserScan::kNoReturn;
        scan.reflectivity[i] = 0.0F;
        scan.incidence_rad[i] = 0.0F;
        scan.object_id[i] = 0;
        scan.hit_class[i] = HitClass::kNone;
        continue;
      }
      scene.resolve(rh, h);
      scan.range_m[i] = rh.ray.tfar;
      scan.reflectivity[i] = h.reflectivity;
      scan.incidence_rad[i] = static_cast<float>(acos_unit(h.cos_incidence));
      scan.object_id[i] = h.object_id == world::kNoObjectId ? 0U : h.object_id;
      scan.hit_class[i] = hit_class_of(h.cls);
    }
  };
  const std::size_t chunks = (n + chunk_rays - 1) / chunk_rays;
  auto run_chunk = [&](std::size_t c) { chunk(c * chunk_rays, std::min(n, (c + 1) * chunk_rays)); };
  if (n < parallel_min_rays) {
    for (std::size_t c = 0; c < chunks; ++c) run_chunk(c);
  } else {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t c = r.begin(); c < r.end(); ++c) run_chunk(c);
    });
  }
  return scan;
}

LaserSensor::LaserSensor(const ComponentContext& ctx, double default_rate_hz, double default_max_range_m)
    : MountedSensor(ctx, default_rate_hz, 1.0),
      min_range_(param<double>("min_range_m", 0.1).unit("m").range(0.0, 1e5).doc("nearer hits give no return")),
      max_range_(param<double>("max_range_m", default_max_range_m).unit("m").range(1e-3, 1e5)
                     .doc("farthest return; nothing beyond is hit")) {}

void LaserSensor::configure() {
  MountedSensor::configure();
  if (!(max_range_.value() > min_range_.value())) {
    throw InputError(fmt::format("max_range_m ({}) must be larger than min_range_m ({})", max_range_.value(),
                                 min_range_.value()));
  }
  world_ = &require_world();
  caster_.set_pattern(make_pattern());
  if (caster_.pattern().size() == 0) throw InputError("the beam pattern has no beams");
}

LaserScan LaserSensor::scan_from(const Isometry3& T_world_sensor) {
  return caster_.scan(world_->scene(), T_world_sensor, min_range_.value(), max_range_.value());
}

void LaserSensor::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  LaserScan scan = scan_from(*pose);
  beams_ += scan.size();
  for (float r : scan.range_m) returns_ += std::isfinite(r) ? 1 : 0;
  scan_.publish(now, std::move(scan));
}

nlohmann::json LaserSensor::report() const {
  return {{"beams_per_scan", caster_.pattern().size()},
          {"beams", beams_},
          {"returns", returns_},
          {"return_fraction", beams_ > 0 ? static_cast<double>(returns_) / static_cast<double>(beams_) : 0.0}};
}

Laser2D::Laser2D(const ComponentContext& ctx) : LaserSensor(ctx, 10.0, 30.0) {}

BeamPattern Laser2D::make_pattern() const {
  return planar_pattern(fov_.value(), static_cast<std::size_t>(beams_.value()));
}

Laser3D::Laser3D(const ComponentContext& ctx) : LaserSensor(ctx, 10.0, 100.0) {}

BeamPattern Laser3D::make_pattern() const {
  if (pattern_.value() == "directions") {
    const auto& d = directions_.value();
    if (d.empty() || d.size() % 2 != 0) {
      throw InputError(fmt::format("pattern 'directions' needs azimuth, elevation pairs in directions_rad (got {} numbers)",
                                   d.size()));
    }
    BeamPattern p;
    for (std::size_t i = 0; i + 1 < d.size(); i += 2) p.add(d[i], d[i + 1]);
    return p;
  }
  std::vector<double> elevations = elevations_.value();
  if (elevations.empty()) {
    if (elevation_max_.value() < elevation_min_.value()) {
      throw InputError(fmt::format("elevation_max_rad ({}) is below elevation_min_rad ({})", elevation_max_.value(),
                                   elevation_min_.value()));
    }
    elevations = even_elevations(static_cast<std::size_t>(layers_.value()), elevation_min_.value(), elevation_max_.value());
  }
  return spinning_pattern(elevations, fov_.value(), static_cast<std::size_t>(columns_.value()));
}

}  // namespace vtb::sim
