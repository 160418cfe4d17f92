#include "vtb/world/forest.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "internal.hpp"

namespace vtb::world {

using detail::finite_positive;
using detail::require;

namespace {
constexpr double kBreastHeight = 1.3;
}

void ForestOptions::validate() const {
  require(finite_positive(resolution_m) && resolution_m <= 100.0, "forest.resolution_m", resolution_m, "in (0, 100]");
  require(finite_positive(size_x_m) && size_x_m >= 2.0 * resolution_m, "forest.size_x_m", size_x_m, ">= 2 * resolution_m");
  require(finite_positive(size_y_m) && size_y_m >= 2.0 * resolution_m, "forest.size_y_m", size_y_m, ">= 2 * resolution_m");
  const double nodes = (size_x_m / resolution_m + 1.0) * (size_y_m / resolution_m + 1.0);
  require(nodes <= 64e6, "forest grid nodes", nodes, "<= 64e6 (use a coarser resolution_m or a smaller size)");
  ground.validate("forest.ground");
  require(finite_positive(mean_spacing_m) && mean_spacing_m >= 0.3, "forest.mean_spacing_m", mean_spacing_m, ">= 0.3");
  require(jitter >= 0.0 && jitter <= 0.45, "forest.jitter", jitter, "in [0, 0.45]");
  require(edge_margin_m >= 0.0 && 2.0 * edge_margin_m < std::min(size_x_m, size_y_m), "forest.edge_margin_m",
          edge_margin_m, ">= 0 and less than half the terrain size");
  require(finite_positive(dbh_min_m), "forest.dbh_min_m", dbh_min_m, "> 0");
  require(dbh_max_m >= dbh_min_m, "forest.dbh_max_m", dbh_max_m, ">= dbh_min_m");
  require(dbh_max_m < mean_spacing_m, "forest.dbh_max_m", dbh_max_m, "< mean_spacing_m");
  if (dbh_distribution == DiameterDistribution::lognormal) {
    require(dbh_median_m >= dbh_min_m && dbh_median_m <= dbh_max_m, "forest.dbh_median_m", dbh_median_m,
            "within [dbh_min_m, dbh_max_m]");
    require(finite_positive(dbh_sigma_log) && dbh_sigma_log <= 3.0, "forest.dbh_sigma_log", dbh_sigma_log, "in (0, 3]");
  }
  require(trunk_height_min_m >= 2.0, "forest.trunk_height_min_m", trunk_height_min_m, ">= 2 (above breast height)");
  require(trunk_height_max_m >= trunk_height_min_m, "forest.trunk_height_max_m", trunk_height_max_m,
          ">= trunk_height_min_m");
  require(taper >= 0.0 && taper <= 0.1, "forest.taper", taper, "in [0, 0.1] (diameter loss per metre)");
  require(clutter_density_per_m2 >= 0.0 && clutter_density_per_m2 <= 10.0, "forest.clutter_density_per_m2",
          clutter_density_per_m2, "in [0, 10]");
  require(stump_fraction >= 0.0 && stump_fraction <= 1.0, "forest.stump_fraction", stump_fraction, "in [0, 1]");
  require(finite_positive(clutter_min_size_m), "forest.clutter_min_size_m", clutter_min_size_m, "> 0");
  require(clutter_max_size_m >= clutter_min_size_m && clutter_max_size_m <= 5.0, "forest.clutter_max_size_m",
          clutter_max_size_m, "in [clutter_min_size_m, 5]");
  try {
    ground_material.validate();
    bark.validate();
    vegetation.validate();
  } catch (const InputError& e) {
    throw InputError("forest: " + e.message(), e.where(), e.suggestion());
  }
}

double mean_nearest_neighbour_distance(const std::vector<Vec2>& points) {
  const std::size_t n = points.size();
  if (n < 2) return 0.0;
  double min_x = std::numeric_limits<double>::infinity();
  double min_y = min_x;
  double max_x = -min_x;
  double max_y = -min_x;
  for (const auto& p : points) {
    min_x = std::min(min_x, p.x());
    min_y = std::min(min_y, p.y());
    max_x = std::max(max_x, p.x());
    max_y = std::max(max_y, p.y());
  }
  const double extent = std::max({max_x - min_x, max_y - min_y, 1e-9});
  const double cell = std::max(extent / std::sqrt(static_cast<double>(n)), 1e-9);
  const auto cx = static_cast<long>((max_x - min_x) / cell) + 1;
  const auto cy = static_cast<long>((max_y - min_y) / cell) + 1;
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(cx * cy));
  auto cell_of = [&](const Vec2& p) {
    return std::pair<long, long>{static_cast<long>((p.x() - min_x) / cell), static_cast<long>((p.y() - min_y) / cell)};
  };
  for (std::size_t k = 0; k < n; ++k) {
    const auto [ix, iy] = cell_of(points[k]);
    grid[static_cast<std::size_t>(iy * cx + ix)].push_back(k);
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto [ix, iy] = cell_of(points[k]);
    double best2 = std::numeric_limits<double>::infinity();
    for (long ring = 0;; ++ring) {
      for (long y = iy - ring; y <= iy + ring; ++y) {
        for (long x = ix - ring; x <= ix + ring; ++x) {
          if (std::max(std::abs(x - ix), std::abs(y - iy)) != ring) continue;
          if (x < 0 || y < 0 || x >= cx || y >= cy) continue;
          for (std::size_t other : grid[static_cast<std::size_t>(y * cx + x)]) {
            if (other != k) best2 = std::min(best2, (points[other] - points[k]).squaredNorm());
          }
        }
      }
      const double reach = static_cast<double>(ring) * cell;
      if (best2 <= reach * reach || ring > cx + cy) break;
    }
    sum += std::sqrt(best2);
  }
  return sum / static_cast<double>(n);
}

namespace {

// Mean nearest-neighbour distance of a jittered unit grid (displacements U(-j, j) per axis),
// measured on the interior of a 40x40 pattern with a fixed internal seed: a property of the
// pattern, the same for every world.
double unit_grid_nn_spacing(double jitter) {
  if (jitter == 0.0) return 1.0;
  RandomStream rng(0x5eed'f0e5'7000ULL);
  const int n = 40;
  std::vector<Vec2> points;
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) points.emplace_back(ix + rng.uniform(-jitter, jitter), iy + rng.uniform(-jitter, jitter));
  }
  // Interior only: edge points have fewer neighbours.
  double sum = 0.0;
  int count = 0;
  for (int iy = 2; iy < n - 2; ++iy) {
    for (int ix = 2; ix < n - 2; ++ix) {
      const Vec2& p = points[static_cast<std::size_t>(iy * n + ix)];
      double best2 = std::numeric_limits<double>::infinity();
      for (int y = iy - 2; y <= iy + 2; ++y) {
        for (int x = ix - 2; x <= ix + 2; ++x) {
          if (x == ix && y == iy) continue;
          best2 = std::min(best2, (points[static_cast<std::size_t>(y * n + x)] - p).squaredNorm());
        }
      }
      sum += std::sqrt(best2);
      ++count;
    }
  }
  return sum / count;
}

double draw_dbh(const ForestOptions& config, RandomStream& rng) {
  if (config.dbh_distribution == DiameterDistribution::uniform) return rng.uniform(config.dbh_min_m, config.dbh_max_m);
  // Truncated lognormal by rejection (the bounds hold most of the mass for sensible parameters).
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const double d = config.dbh_median_m * std::exp(config.dbh_sigma_log * rng.normal());
    if (d >= config.dbh_min_m && d <= config.dbh_max_m) return d;
  }
  return config.dbh_median_m;
}

}  // namespace

ForestTerrain generate_forest(const ForestOptions& config, const RandomStream& rng) {
  config.validate();
  const detail::Stopwatch total;
  ForestTerrain out;
  WorldContent& content = out.content;
  ForestSummary& summary = out.summary;

  const auto nx = static_cast<std::size_t>(std::llround(config.size_x_m / config.resolution_m)) + 1;
  const auto ny = static_cast<std::size_t>(std::llround(config.size_y_m / config.resolution_m)) + 1;
  const double width = config.resolution_m * static_cast<double>(nx - 1);
  const double height = config.resolution_m * static_cast<double>(ny - 1);
  content.heightfield = Heightfield(-0.5 * width, -0.5 * height, config.resolution_m, config.resolution_m, nx, ny);
  Heightfield& hf = content.heightfield;
  summary.nodes = nx * ny;
  const Extents2 ext = hf.extents();
  content.materials.add(config.ground_material);
  const MaterialId bark = content.materials.add(config.bark);
  const MaterialId vegetation = content.materials.add(config.vegetation);

  {
    RandomStream ground_rng = rng.fork("ground");
    add_fractal_relief(config.ground, ground_rng(), hf);
  }

  // Trees on a jittered grid whose spacing gives the requested mean nearest-neighbour distance.
  const double grid = config.mean_spacing_m / unit_grid_nn_spacing(config.jitter);
  summary.grid_spacing_m = grid;
  const double usable_x = ext.width() - 2.0 * config.edge_margin_m;
  const double usable_y = ext.height() - 2.0 * config.edge_margin_m;
  const double jitter_m = config.jitter * grid;
  const long cols = std::max(0L, static_cast<long>(std::floor((usable_x - 2.0 * jitter_m) / grid)) + 1);
  const long rows = std::max(0L, static_cast<long>(std::floor((usable_y - 2.0 * jitter_m) / grid)) + 1);
  const double start_x = -0.5 * grid * static_cast<double>(cols - 1);
  const double start_y = -0.5 * grid * static_cast<double>(rows - 1);
  std::uint32_t next_id = 1;
  RandomStream tree_rng = rng.fork("trees");
  std::vector<Vec2> tree_xy;
  std::vector<double> tree_radius;
  for (long r = 0; r < rows; ++r) {
    for (long c = 0; c < cols; ++c) {
      const double x = start_x + grid * static_cast<double>(c) + tree_rng.uniform(-jitter_m, jitter_m);
      const double y = start_y + grid * static_cast<double>(r) + tree_rng.uniform(-jitter_m, jitter_m);
      const double dbh = draw_dbh(config, tree_rng);
      const double trunk_height = tree_rng.uniform(config.trunk_height_min_m, config.trunk_height_max_m);
      const double ground = hf.height_at(x, y);
      const double taper = std::min(config.taper, 0.75 * dbh / (trunk_height - kBreastHeight));
      CylinderObject trunk;
      trunk.id = next_id++;
      trunk.cls = ObjectClass::tree;
      trunk.material = bark;
      trunk.axis_xy = Vec2(x, y);
      trunk.z_base = ground - 0.5;
      trunk.z_top = ground + trunk_height;
      trunk.radius_base = 0.5 * dbh + 0.5 * taper * (kBreastHeight + 0.5);
      trunk.radius_top = 0.5 * dbh - 0.5 * taper * (trunk_height - kBreastHeight);
      content.objects.add_cylinder(trunk);
      content.catalogue.add({trunk.id, ObjectClass::tree, Vec3(x, y, ground), dbh, trunk_height, 0.0});
      tree_xy.emplace_back(x, y);
      tree_radius.push_back(0.5 * dbh);
    }
  }
  summary.trees = tree_xy.size();
  summary.mean_nn_spacing_m = mean_nearest_neighbour_distance(tree_xy);

  // Undergrowth: bushes (irregular blobs) and stumps (short cylinders), kept clear of the trunks.
  if (config.clutter_density_per_m2 > 0.0) {
    RandomStream clutter_rng = rng.fork("clutter");
    const std::uint64_t count = clutter_rng.poisson(config.clutter_density_per_m2 * ext.area());
    auto near_tree = [&](double x, double y, double clearance) {
      if (tree_xy.empty()) return false;
      const long c0 = static_cast<long>(std::lround((x - start_x) / grid));
      const long r0 = static_cast<long>(std::lround((y - start_y) / grid));
      for (long r = std::max(0L, r0 - 1); r <= std::min(rows - 1, r0 + 1); ++r) {
        for (long c = std::max(0L, c0 - 1); c <= std::min(cols - 1, c0 + 1); ++c) {
          const auto k = static_cast<std::size_t>(r * cols + c);
          if ((tree_xy[k] - Vec2(x, y)).norm() < tree_radius[k] + clearance) return true;
        }
      }
      return false;
    };
    for (std::uint64_t n = 0; n < count; ++n) {
      const double size = clutter_rng.uniform(config.clutter_min_size_m, config.clutter_max_size_m);
      const double x = clutter_rng.uniform(ext.min_x + size, ext.max_x - size);
      const double y = clutter_rng.uniform(ext.min_y + size, ext.max_y - size);
      const bool stump = clutter_rng.bernoulli(config.stump_fraction);
      const double shape_height = stump ? clutter_rng.uniform(0.2, 0.5) : clutter_rng.uniform(0.4, 0.8) * size;
      const double elongation = clutter_rng.uniform(0.0, 0.3);
      const double yaw = clutter_rng.uniform(0.0, 2.0 * std::numbers::pi);
      const std::uint64_t shape_seed = clutter_rng();
      if (near_tree(x, y, 0.5 * size + 0.2)) continue;
      const double ground = hf.height_at(x, y);
      const std::uint32_t id = next_id++;
      if (stump) {
        CylinderObject cyl;
        cyl.id = id;
        cyl.cls = ObjectClass::clutter;
        cyl.material = bark;
        cyl.axis_xy = Vec2(x, y);
        cyl.z_base = ground - 0.3;
        cyl.z_top = ground + shape_height;
        cyl.radius_base = 0.5 * size;
        cyl.radius_top = 0.5 * size;
        content.objects.add_cylinder(cyl);
      } else {
        const double burial = 0.2;
        const double c = shape_height / (2.0 * (1.0 - burial));
        BlobShape shape;
        shape.semi_axes = Vec3(0.5 * size * (1.0 + elongation), 0.5 * size * (1.0 - elongation), c);
        shape.centre = Vec3(x, y, ground + shape_height - c);
        shape.yaw_rad = yaw;
        shape.irregularity = 0.25;
        shape.shape_seed = shape_seed;
        double lowest = ground;
        for (int s = 0; s < 8; ++s) {
          const double phi = 2.0 * std::numbers::pi * s / 8.0;
          lowest = std::min(lowest, hf.height_at(x + 0.65 * size * std::cos(phi), y + 0.65 * size * std::sin(phi)));
        }
        shape.ground_z = lowest;
        content.objects.add_blob(id, ObjectClass::clutter, vegetation, shape);
      }
      content.catalogue.add({id, ObjectClass::clutter, Vec3(x, y, ground), size, shape_height, 0.0});
      ++summary.clutter;
    }
  }
  summary.total_s = total.seconds();
  return out;
}

}  // namespace vtb::world
