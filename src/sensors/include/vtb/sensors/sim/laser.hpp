#pragma once
// Ideal laser scanners. Beam directions are fixed in the sensor frame and computed once; every
// scan transforms them by the sensor's pose, casts them as one batch through the world's Embree
// scene (split over oneTBB workers for large scans), and fills the LaserScan arrays directly.
// Each beam reports range, the hit's catalogue id and class, the surface reflectivity and the
// incidence angle. Hits nearer than min_range_m, and beams without a hit within max_range_m,
// report no return. All beams of a scan use one pose (no motion during the sweep).

#include <vector>

#include "vtb/sensors/sim/mounted.hpp"
#include "vtb/sensors/types.hpp"
#include "vtb/world/scene.hpp"

namespace vtb::sim {

/// Beam directions in the sensor frame (unit vectors) with their azimuth and elevation.
struct BeamPattern {
  std::vector<float> azimuth_rad;
  std::vector<float> elevation_rad;
  std::vector<Vec3> direction;
  [[nodiscard]] std::size_t size() const { return direction.size(); }
  void add(double azimuth, double elevation);
};

/// `beams` beams spread evenly over `fov_rad` centred on +x (a full circle does not repeat its ends).
[[nodiscard]] BeamPattern planar_pattern(double fov_rad, std::size_t beams);
/// A spinning multi-layer scanner: `columns` azimuth steps over `fov_rad`, each firing all layers
/// at `elevations_rad` (column-major order, as the scanner fires).
[[nodiscard]] BeamPattern spinning_pattern(const std::vector<double>& elevations_rad, double fov_rad, std::size_t columns);
/// `layers` elevations evenly from min to max (inclusive).
[[nodiscard]] std::vector<double> even_elevations(std::size_t layers, double min_rad, double max_rad);

/// acos on [0, 1] (Abramowitz & Stegun 4.4.46, |error| <= 2e-8 rad): incidence angles for
/// millions of beams without the cost of std::acos.
[[nodiscard]] inline double acos_unit(double x) {
  x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
  const double p = 1.5707963050 +
                   x * (-0.2145988016 +
                        x * (0.0889789874 +
                             x * (-0.0501743046 +
                                  x * (0.0308918810 + x * (-0.0170881256 + x * (0.0066700901 + x * -0.0012624911))))));
  return std::sqrt(1.0 - x) * p;
}

/// HitClass of a world hit.
[[nodiscard]] HitClass hit_class_of(world::ObjectClass cls);

/// Casts a pattern from a pose and fills a scan (the reusable core of both scanners). The beams of
/// one scan share their origin and sweep neighbouring directions, so they go to Embree as coherent
/// ray streams (rtcIntersect1M) in fixed chunks of `chunk_rays`; chunks run on oneTBB workers when
/// the scan has at least `parallel_min_rays` beams. Chunking does not depend on the thread count,
/// so neither do the results.
class LaserCaster {
 public:
  /// Sets the pattern; beams are cast in elevation-then-azimuth order (neighbours in a stream are
  /// neighbours on the sky), results land at their pattern index.
  void set_pattern(BeamPattern pattern);
  [[nodiscard]] const BeamPattern& pattern() const { return pattern_; }
  /// One scan from T_world_sensor.
  [[nodiscard]] LaserScan scan(const world::Scene& scene, const Isometry3& T_world_sensor, double min_range_m,
                               double max_range_m);

  static constexpr std::size_t chunk_rays = 256;
  static constexpr std::size_t parallel_min_rays = 1024;

 private:
  BeamPattern pattern_;
  std::vector<std::uint32_t> cast_order_;
  std::vector<RTCRayHit> rayhits_;
};

/// What both scanners share: ranges, the caster, tick().
class LaserSensor : public MountedSensor {
 public:
  LaserSensor(const ComponentContext& ctx, double default_rate_hz, double default_max_range_m);
  void configure() override;
  void tick(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

  /// One scan from an explicit sensor pose (benchmarks, tests).
  [[nodiscard]] LaserScan scan_from(const Isometry3& T_world_sensor);
  [[nodiscard]] const BeamPattern& pattern() const { return caster_.pattern(); }

 protected:
  /// The beam pattern from the derived class's parameters (throws InputError on bad ones).
  [[nodiscard]] virtual BeamPattern make_pattern() const = 0;

 private:
  Output<LaserScan>& scan_ = output<LaserScan>("scan", "one scan per run, in the sensor frame");
  Param<double>& min_range_;
  Param<double>& max_range_;
  LaserCaster caster_;
  const world::World* world_ = nullptr;
  std::uint64_t beams_ = 0;
  std::uint64_t returns_ = 0;
};

/// sim.laser_2d: a planar scanner (field of view, beams).
class Laser2D final : public LaserSensor {
 public:
  explicit Laser2D(const ComponentContext& ctx);

 private:
  [[nodiscard]] BeamPattern make_pattern() const override;
  Param<double>& fov_ = param<double>("fov_rad", 4.71238898038469).unit("rad").range(1e-3, 6.283185307179586)
                            .doc("field of view, centred on the sensor's x axis");
  Param<std::int64_t>& beams_ = param<std::int64_t>("beams", 721).range(1, 1e6).doc("beams per scan");
};

/// sim.laser_3d: a multi-layer spinning scanner, or an arbitrary list of beam directions.
class Laser3D final : public LaserSensor {
 public:
  explicit Laser3D(const ComponentContext& ctx);

 private:
  [[nodiscard]] BeamPattern make_pattern() const override;
  Param<std::string>& pattern_ = param<std::string>("pattern", "spinning").one_of({"spinning", "directions"})
                                     .doc("spinning: layers x columns; directions: the list in directions_rad");
  Param<std::int64_t>& layers_ = param<std::int64_t>("layers", 16).range(1, 4096).doc("spinning: number of layers");
  Param<double>& elevation_min_ = param<double>("elevation_min_rad", -0.2617993877991494).unit("rad")
                                      .range(-1.5707963267948966, 1.5707963267948966).doc("spinning: lowest layer");
  Param<double>& elevation_max_ = param<double>("elevation_max_rad", 0.2617993877991494).unit("rad")
                                      .range(-1.5707963267948966, 1.5707963267948966).doc("spinning: highest layer");
  Param<std::vector<double>>& elevations_ = param<std::vector<double>>("elevations_rad", {}).unit("rad")
                                                .doc("spinning: explicit layer elevations (overrides layers and the min/max)");
  Param<std::int64_t>& columns_ = param<std::int64_t>("columns", 900).range(1, 1e6)
                                      .doc("spinning: azimuth steps per revolution (per field of view)");
  Param<double>& fov_ = param<double>("fov_rad", 6.283185307179586).unit("rad").range(1e-3, 6.283185307179586)
                            .doc("spinning: horizontal field of view, centred on x");
  Param<std::vector<double>>& directions_ = param<std::vector<double>>("directions_rad", {}).unit("rad")
                                                .doc("directions: azimuth, elevation pairs of every beam");
};

}  // namespace vtb::sim
