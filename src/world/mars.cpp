#include "vtb/world/mars.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "internal.hpp"

namespace vtb::world {

using detail::finite_positive;
using detail::require;

void HillOptions::validate() const {
  require(count >= 0 && count <= 1000, "mars.hills.count", count, "in [0, 1000]");
  require(height_min_m >= 0.0, "mars.hills.height_min_m", height_min_m, ">= 0");
  require(height_max_m >= height_min_m, "mars.hills.height_max_m", height_max_m, ">= height_min_m");
  require(finite_positive(width_min_m), "mars.hills.width_min_m", width_min_m, "> 0");
  require(width_max_m >= width_min_m, "mars.hills.width_max_m", width_max_m, ">= width_min_m");
}

void CraterOptions::validate() const {
  require(density_per_m2 >= 0.0 && density_per_m2 <= 1.0, "mars.craters.density_per_m2", density_per_m2,
          "in [0, 1] (craters per m^2 larger than min_diameter_m)");
  require(finite_positive(min_diameter_m), "mars.craters.min_diameter_m", min_diameter_m, "> 0");
  require(max_diameter_m >= min_diameter_m, "mars.craters.max_diameter_m", max_diameter_m, ">= min_diameter_m");
  require(sfd_exponent > 0.0 && sfd_exponent <= 6.0, "mars.craters.sfd_exponent", sfd_exponent, "in (0, 6]");
  require(depth_ratio >= 0.0 && depth_ratio <= 0.5, "mars.craters.depth_ratio", depth_ratio, "in [0, 0.5]");
  require(rim_height_ratio >= 0.0 && rim_height_ratio <= 0.2, "mars.craters.rim_height_ratio", rim_height_ratio,
          "in [0, 0.2]");
  require(ejecta_extent >= 1.5 && ejecta_extent <= 10.0, "mars.craters.ejecta_extent", ejecta_extent, "in [1.5, 10]");
  require(min_freshness > 0.0 && min_freshness <= 1.0, "mars.craters.min_freshness", min_freshness, "in (0, 1]");
}

void RockOptions::validate() const {
  require(k >= 0.0 && k <= 0.5, "mars.rocks.k", k, "in [0, 0.5] (0.02-0.2 is typical for Mars)");
  require(finite_positive(min_diameter_m), "mars.rocks.min_diameter_m", min_diameter_m, "> 0");
  require(max_diameter_m >= min_diameter_m, "mars.rocks.max_diameter_m", max_diameter_m, ">= min_diameter_m");
  require(max_diameter_m <= 50.0, "mars.rocks.max_diameter_m", max_diameter_m, "<= 50");
  require(height_ratio > 0.0 && height_ratio <= 2.0, "mars.rocks.height_ratio", height_ratio, "in (0, 2]");
  require(burial_min >= 0.0 && burial_min < 0.9, "mars.rocks.burial_min", burial_min, "in [0, 0.9)");
  require(burial_max >= burial_min && burial_max < 0.9, "mars.rocks.burial_max", burial_max, "in [burial_min, 0.9)");
  require(elongation_max >= 0.0 && elongation_max <= 0.8, "mars.rocks.elongation_max", elongation_max, "in [0, 0.8]");
  require(irregularity >= 0.0 && irregularity <= 0.5, "mars.rocks.irregularity", irregularity, "in [0, 0.5]");
}

void MarsTerrainOptions::validate() const {
  require(finite_positive(resolution_m) && resolution_m <= 100.0, "mars.resolution_m", resolution_m, "in (0, 100]");
  require(finite_positive(size_x_m) && size_x_m >= 2.0 * resolution_m, "mars.size_x_m", size_x_m,
          ">= 2 * resolution_m");
  require(finite_positive(size_y_m) && size_y_m >= 2.0 * resolution_m, "mars.size_y_m", size_y_m,
          ">= 2 * resolution_m");
  const double nodes = (size_x_m / resolution_m + 1.0) * (size_y_m / resolution_m + 1.0);
  require(nodes <= 64e6, "mars grid nodes", nodes, "<= 64e6 (use a coarser resolution_m or a smaller size)");
  relief.validate("mars.relief");
  hills.validate();
  craters.validate();
  rocks.validate();
  try {
    regolith.validate();
    rock.validate();
  } catch (const InputError& e) {
    throw InputError("mars: " + e.message(), e.where(), e.suggestion());
  }
}

namespace golombek_rapp {
double q(double k) { return 1.79 + 0.152 / k; }
double cumulative_area_fraction(double k, double diameter_m) {
  return k <= 0.0 ? 0.0 : k * std::exp(-q(k) * diameter_m);
}
double number_density(double k, double diameter_m) {
  if (k <= 0.0) return 0.0;
  const double qk = q(k);
  return k * qk * std::exp(-qk * diameter_m) / (std::numbers::pi * diameter_m * diameter_m / 4.0);
}
double cumulative_number(double k, double d_min_m, double d_max_m) {
  if (k <= 0.0 || d_max_m <= d_min_m) return 0.0;
  // Simpson's rule in ln D: integrand n(D) * D.
  const int n = 2048;
  const double a = std::log(d_min_m);
  const double h = (std::log(d_max_m) - a) / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double d = std::exp(a + h * i);
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    sum += w * number_density(k, d) * d;
  }
  return sum * h / 3.0;
}
}  // namespace golombek_rapp

std::vector<double> sample_rock_diameters(const RockOptions& config, double area_m2, RandomStream& rng) {
  std::vector<double> diameters;
  if (config.k <= 0.0 || area_m2 <= 0.0) return diameters;
  // Tabulated CDF of n(D) over ln D (trapezoids), inverted by linear interpolation in ln D.
  const int bins = 4096;
  const double a = std::log(config.min_diameter_m);
  const double h = (std::log(config.max_diameter_m) - a) / bins;
  std::vector<double> cdf(static_cast<std::size_t>(bins) + 1, 0.0);
  double previous = golombek_rapp::number_density(config.k, config.min_diameter_m) * config.min_diameter_m;
  for (int i = 1; i <= bins; ++i) {
    const double d = std::exp(a + h * i);
    const double value = golombek_rapp::number_density(config.k, d) * d;
    cdf[static_cast<std::size_t>(i)] = cdf[static_cast<std::size_t>(i - 1)] + 0.5 * (previous + value) * h;
    previous = value;
  }
  const double per_m2 = cdf.back();
  if (!(per_m2 > 0.0)) return diameters;
  const std::uint64_t count = rng.poisson(per_m2 * area_m2);
  diameters.reserve(count);
  for (std::uint64_t n = 0; n < count; ++n) {
    const double target = rng.uniform() * per_m2;
    const auto it = std::upper_bound(cdf.begin(), cdf.end(), target);
    const auto i = static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(it - cdf.begin(), 1, bins));
    const double c0 = cdf[i - 1];
    const double c1 = cdf[i];
    const double f = c1 > c0 ? (target - c0) / (c1 - c0) : 0.0;
    diameters.push_back(std::exp(a + h * (static_cast<double>(i - 1) + f)));
  }
  return diameters;
}

std::vector<double> sample_crater_diameters(const CraterOptions& config, double area_m2, RandomStream& rng) {
  std::vector<double> diameters;
  if (config.density_per_m2 <= 0.0 || area_m2 <= 0.0) return diameters;
  const double b = config.sfd_exponent;
  const double ratio = std::pow(config.min_diameter_m / config.max_diameter_m, b);  // N(>Dmax)/N(>Dmin)
  const double mean = config.density_per_m2 * area_m2 * (1.0 - ratio);
  const std::uint64_t count = rng.poisson(mean);
  for (std::uint64_t n = 0; n < count; ++n) {
    const double u = rng.uniform();
    diameters.push_back(config.min_diameter_m * std::pow(1.0 - u * (1.0 - ratio), -1.0 / b));
  }
  return diameters;
}

double crater_profile(const CraterOptions& config, double d_m, double freshness, double r_m) {
  const double radius = 0.5 * d_m;
  const double depth = config.depth_ratio * d_m * freshness;
  const double rim = config.rim_height_ratio * d_m * freshness;
  const double s = r_m / radius;
  if (s < 1.0) return -depth + (depth + rim) * s * s;
  const double tail = std::pow(config.ejecta_extent, -3.0);
  if (s >= config.ejecta_extent) return 0.0;
  return rim * (1.0 / (s * s * s) - tail) / (1.0 - tail);
}

namespace {

struct Crater {
  Vec2 centre;
  double diameter;
  double freshness;
};

// Adds per-node height changes from round features in a fixed order per row (deterministic in
// parallel: every node sums its contributions in the same order whatever the thread count).
template <typename Feature, typename Radius, typename Profile>
void apply_features(Heightfield& hf, const std::vector<Feature>& features, Radius reach, Profile profile) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hf.ny(), 8), [&](const tbb::blocked_range<std::size_t>& rows) {
    for (std::size_t j = rows.begin(); j != rows.end(); ++j) {
      const double y = hf.node_y(j);
      for (const Feature& f : features) {
        const double r_max = reach(f);
        const double dy = y - f.centre.y();
        if (std::abs(dy) >= r_max) continue;
        const double half = std::sqrt(r_max * r_max - dy * dy);
        const double i_lo = std::ceil((f.centre.x() - half - hf.x0()) / hf.dx());
        const double i_hi = std::floor((f.centre.x() + half - hf.x0()) / hf.dx());
        if (i_hi < 0.0 || i_lo > static_cast<double>(hf.nx() - 1)) continue;
        const auto i0 = static_cast<std::size_t>(std::max(0.0, i_lo));
        const auto i1 = static_cast<std::size_t>(std::min(static_cast<double>(hf.nx() - 1), i_hi));
        for (std::size_t i = i0; i <= i1; ++i) {
          const double dx = hf.node_x(i) - f.centre.x();
          hf.node(i, j) += static_cast<float>(profile(f, std::sqrt(dx * dx + dy * dy)));
        }
      }
    }
  });
}

struct Hill {
  Vec2 centre;
  double height;
  double sigma;
};

}  // namespace

MarsTerrain generate_mars(const MarsTerrainOptions& config, const RandomStream& rng) {
  config.validate();
  const detail::Stopwatch total;
  MarsTerrain out;
  MarsSummary& summary = out.summary;
  WorldContent& content = out.content;

  const auto nx = static_cast<std::size_t>(std::llround(config.size_x_m / config.resolution_m)) + 1;
  const auto ny = static_cast<std::size_t>(std::llround(config.size_y_m / config.resolution_m)) + 1;
  const double width = config.resolution_m * static_cast<double>(nx - 1);
  const double height = config.resolution_m * static_cast<double>(ny - 1);
  content.heightfield = Heightfield(-0.5 * width, -0.5 * height, config.resolution_m, config.resolution_m, nx, ny);
  Heightfield& hf = content.heightfield;
  const Extents2 ext = hf.extents();
  summary.nodes = nx * ny;
  const MaterialId regolith = content.materials.add(config.regolith);
  const MaterialId rock_material = content.materials.add(config.rock);
  (void)regolith;

  // 1. Fractal relief.
  {
    const detail::Stopwatch watch;
    RandomStream relief_rng = rng.fork("relief");
    add_fractal_relief(config.relief, relief_rng(), hf);
    summary.relief_s = watch.seconds();
  }

  std::uint32_t next_id = 1;
  // 2. Hills.
  std::vector<Hill> hills;
  {
    RandomStream hill_rng = rng.fork("hills");
    for (int n = 0; n < config.hills.count; ++n) {
      Hill hill;
      hill.centre = Vec2(hill_rng.uniform(ext.min_x, ext.max_x), hill_rng.uniform(ext.min_y, ext.max_y));
      hill.height = hill_rng.uniform(config.hills.height_min_m, config.hills.height_max_m);
      hill.sigma = hill_rng.uniform(config.hills.width_min_m, config.hills.width_max_m) / (2.0 * std::sqrt(2.0 * std::log(2.0)));
      hills.push_back(hill);
    }
    apply_features(hf, hills, [](const Hill& h) { return 4.0 * h.sigma; },
                   [](const Hill& h, double r) { return h.height * std::exp(-0.5 * r * r / (h.sigma * h.sigma)); });
  }

  // 3. Craters.
  std::vector<Crater> craters;
  {
    const detail::Stopwatch watch;
    RandomStream crater_rng = rng.fork("craters");
    const std::vector<double> diameters = sample_crater_diameters(config.craters, ext.area(), crater_rng);
    for (double d : diameters) {
      Crater c;
      c.diameter = d;
      c.centre = Vec2(crater_rng.uniform(ext.min_x, ext.max_x), crater_rng.uniform(ext.min_y, ext.max_y));
      c.freshness = crater_rng.uniform(config.craters.min_freshness, 1.0);
      craters.push_back(c);
    }
    // Larger (older on average) craters first, so small fresh craters sit on top of them.
    std::stable_sort(craters.begin(), craters.end(), [](const Crater& a, const Crater& b) { return a.diameter > b.diameter; });
    const CraterOptions& cc = config.craters;
    apply_features(hf, craters, [&cc](const Crater& c) { return 0.5 * c.diameter * cc.ejecta_extent; },
                   [&cc](const Crater& c, double r) { return crater_profile(cc, c.diameter, c.freshness, r); });
    summary.craters_s = watch.seconds();
  }

  for (const Hill& h : hills) {
    Landmark l;
    l.id = next_id++;
    l.cls = ObjectClass::hill;
    l.position = Vec3(h.centre.x(), h.centre.y(), hf.height_at(h.centre.x(), h.centre.y()));
    l.diameter_m = 2.0 * std::sqrt(2.0 * std::log(2.0)) * h.sigma;
    l.height_m = h.height;
    content.catalogue.add(l);
  }
  for (const Crater& c : craters) {
    Landmark l;
    l.id = next_id++;
    l.cls = ObjectClass::crater;
    l.position = Vec3(c.centre.x(), c.centre.y(), hf.height_at(c.centre.x(), c.centre.y()));
    l.diameter_m = c.diameter;
    l.height_m = (config.craters.depth_ratio + config.craters.rim_height_ratio) * c.diameter * c.freshness;
    content.catalogue.add(l);
  }
  summary.hills = hills.size();
  summary.craters = craters.size();

  // 4. Rocks.
  {
    const detail::Stopwatch watch;
    RandomStream rock_rng = rng.fork("rocks");
    const RockOptions& rc = config.rocks;
    const std::vector<double> diameters = sample_rock_diameters(rc, ext.area(), rock_rng);
    double rock_area = 0.0;
    content.objects.meshes.reserve(diameters.size());
    for (double d : diameters) {
      const double half = 0.5 * d;
      const double x = rock_rng.uniform(std::min(ext.min_x + half, 0.0), std::max(ext.max_x - half, 0.0));
      const double y = rock_rng.uniform(std::min(ext.min_y + half, 0.0), std::max(ext.max_y - half, 0.0));
      const double burial = rock_rng.uniform(rc.burial_min, rc.burial_max);
      const double elongation = rock_rng.uniform(0.0, rc.elongation_max);
      const double yaw = rock_rng.uniform(0.0, 2.0 * std::numbers::pi);
      const std::uint64_t shape_seed = rock_rng();
      const double exposed = rc.height_ratio * d;
      const double c = exposed / (2.0 * (1.0 - burial));
      const double ground = hf.height_at(x, y);
      BlobShape shape;
      shape.semi_axes = Vec3(half * (1.0 + elongation), half * (1.0 - elongation), c);
      shape.centre = Vec3(x, y, ground + exposed - c);
      shape.yaw_rad = yaw;
      shape.irregularity = rc.irregularity;
      shape.shape_seed = shape_seed;
      // Cut below the lowest ground point of the footprint, so slopes show no gap under the rock.
      double lowest = ground;
      for (int s = 0; s < 8; ++s) {
        const double phi = 2.0 * std::numbers::pi * s / 8.0;
        lowest = std::min(lowest, hf.height_at(x + half * 1.3 * std::cos(phi), y + half * 1.3 * std::sin(phi)));
      }
      shape.ground_z = lowest;
      Landmark l;
      l.id = next_id++;
      l.cls = ObjectClass::rock;
      l.position = Vec3(x, y, ground);
      l.diameter_m = d;
      l.height_m = exposed;
      content.catalogue.add(l);
      content.objects.add_blob(l.id, ObjectClass::rock, rock_material, shape);
      rock_area += std::numbers::pi * d * d / 4.0;
    }
    summary.rocks = diameters.size();
    summary.rock_triangles = content.objects.mesh.triangle_count();
    summary.rock_area_fraction = rock_area / ext.area();
    summary.rocks_s = watch.seconds();
  }
  summary.total_s = total.seconds();
  return out;
}

}  // namespace vtb::world
