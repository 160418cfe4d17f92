#pragma once
// Procedural managed forest: gently undulating ground, tree trunks on a jittered grid whose mean
// nearest-neighbour distance equals the configured spacing, optional undergrowth clutter (bushes
// and stumps, class "clutter"). Centred on the world origin. Random choices come from named forks
// of the given stream ("ground", "trees", "clutter").

#include <cstddef>

#include "vtb/core/random.hpp"
#include "vtb/world/content.hpp"
#include "vtb/world/noise.hpp"

namespace vtb::world {

enum class DiameterDistribution { uniform, lognormal };

struct ForestOptions {
  double size_x_m = 100.0;     // terrain extent along x, centred on the origin
  double size_y_m = 100.0;     // terrain extent along y
  double resolution_m = 0.25;  // grid spacing
  FractalReliefOptions ground{0.4, 40.0, 4, 0.7};  // gentle undulation
  double mean_spacing_m = 2.5;  // mean nearest-neighbour distance between trunks
  double jitter = 0.35;         // position jitter as a fraction of the grid spacing, in [0, 0.45]
  double edge_margin_m = 1.0;   // no trunk closer than this to the terrain edge
  DiameterDistribution dbh_distribution = DiameterDistribution::uniform;  // breast-height diameter law
  double dbh_min_m = 0.2;       // diameters are kept in [dbh_min_m, dbh_max_m]
  double dbh_max_m = 0.6;
  double dbh_median_m = 0.35;   // lognormal only: median
  double dbh_sigma_log = 0.3;   // lognormal only: sigma of ln(D)
  double trunk_height_min_m = 6.0;  // trunk height above the ground, U(min, max)
  double trunk_height_max_m = 12.0;
  double taper = 0.01;          // diameter loss per metre of height (m/m); 0 = cylinder
  double clutter_density_per_m2 = 0.05;  // bushes and stumps per m^2 (0 = none)
  double stump_fraction = 0.3;  // share of clutter that is stumps (the rest are bushes)
  double clutter_min_size_m = 0.2;  // clutter diameter U(min, max); bushes are 0.4-0.8 D high, stumps 0.2-0.5 m
  double clutter_max_size_m = 0.8;
  Material ground_material{"litter", 0.15, 0.35};
  Material bark{"bark", 0.20, 0.45};
  Material vegetation{"vegetation", 0.30, 0.60};

  /// Throws vtb::InputError naming the offending field and the valid range.
  void validate() const;
};

struct ForestSummary {
  std::size_t nodes = 0;
  std::size_t trees = 0;
  std::size_t clutter = 0;
  double grid_spacing_m = 0.0;       // jittered-grid spacing chosen to reach the mean NN spacing
  double mean_nn_spacing_m = 0.0;    // measured on the placed trunks
  double total_s = 0.0;
};

struct ForestTerrain {
  WorldContent content;
  ForestSummary summary;
};

[[nodiscard]] ForestTerrain generate_forest(const ForestOptions& config, const RandomStream& rng);

/// Mean nearest-neighbour distance of a point set (brute force over a hash grid); 0 for < 2 points.
[[nodiscard]] double mean_nearest_neighbour_distance(const std::vector<Vec2>& points);

}  // namespace vtb::world
