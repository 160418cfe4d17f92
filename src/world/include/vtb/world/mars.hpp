#pragma once
// Procedural Mars terrain: fractal relief, a few broad hills, craters with a power-law size-frequency
// distribution (bowl + raised rim + ejecta), and rocks following the Golombek-Rapp model.
// The terrain is centred on the world origin. Every random choice comes from named forks of the
// given stream ("relief", "hills", "craters", "rocks"), so changing the crater parameters does not
// move the rocks.

#include <cstddef>
#include <vector>

#include "vtb/core/random.hpp"
#include "vtb/world/content.hpp"
#include "vtb/world/noise.hpp"

namespace vtb::world {

struct HillOptions {
  int count = 3;               // number of broad Gaussian hills (catalogued as class "hill")
  double height_min_m = 2.0;   // summit height above the surroundings, drawn uniformly
  double height_max_m = 6.0;
  double width_min_m = 20.0;   // full width at half height, drawn uniformly
  double width_max_m = 60.0;
  void validate() const;
};

struct CraterOptions {
  double density_per_m2 = 2e-3;  // areal density of craters with diameter >= min_diameter_m (1/m^2)
  double min_diameter_m = 1.0;   // smallest crater (rim to rim)
  double max_diameter_m = 40.0;  // largest crater
  double sfd_exponent = 2.0;     // b in the cumulative size-frequency law N(>D) ∝ D^-b
  double depth_ratio = 0.2;      // depth / diameter of a fresh crater (bowl depth below the surroundings)
  double rim_height_ratio = 0.04;  // rim height / diameter of a fresh crater
  double ejecta_extent = 3.0;    // ejecta blanket reaches this many radii from the centre (>= 1.5)
  double min_freshness = 0.4;    // degradation: depth and rim scale by U(min_freshness, 1); 1 = all fresh
  void validate() const;
};

struct RockOptions {
  double k = 0.06;               // Golombek-Rapp total fractional area covered by rocks (0.02-0.2 typical; 0 = none)
  double min_diameter_m = 0.1;   // smallest rock placed
  double max_diameter_m = 3.0;   // largest rock placed
  double height_ratio = 0.5;     // exposed height / diameter
  double burial_min = 0.1;       // buried fraction of the ellipsoid's vertical extent, U(min, max)
  double burial_max = 0.4;
  double elongation_max = 0.3;   // horizontal axes are D/2 * (1 ± e), e ~ U(0, elongation_max)
  double irregularity = 0.15;    // relative radial perturbation of the ellipsoid surface
  void validate() const;
};

struct MarsTerrainOptions {
  double size_x_m = 256.0;       // terrain extent along x (east), centred on the origin
  double size_y_m = 256.0;       // terrain extent along y (north)
  double resolution_m = 0.25;    // grid spacing
  FractalReliefOptions relief{};  // multi-scale background relief
  HillOptions hills{};
  CraterOptions craters{};
  RockOptions rocks{};
  Material regolith{"regolith", 0.25, 0.30};  // ground material
  Material rock{"rock", 0.15, 0.22};          // rock material

  /// Throws vtb::InputError naming the offending field ("mars.rocks.k ...") and the valid range.
  void validate() const;
};

struct MarsSummary {
  std::size_t nodes = 0;
  std::size_t hills = 0;
  std::size_t craters = 0;
  std::size_t rocks = 0;
  std::size_t rock_triangles = 0;
  double rock_area_fraction = 0.0;  // placed rock cross-section area / terrain area
  double relief_s = 0.0;            // wall-clock timings of the stages
  double craters_s = 0.0;
  double rocks_s = 0.0;
  double total_s = 0.0;
};

struct MarsTerrain {
  WorldContent content;
  MarsSummary summary;
};

/// Generates a Mars terrain (validates the config first).
[[nodiscard]] MarsTerrain generate_mars(const MarsTerrainOptions& config, const RandomStream& rng);

/// The Golombek-Rapp rock abundance model: cumulative fractional area F_k(D) = k exp(-q(k) D)
/// covered by rocks of diameter >= D, q(k) = 1.79 + 0.152 / k.
namespace golombek_rapp {
[[nodiscard]] double q(double k);
/// F_k(D): fraction of the area covered by rocks with diameter >= D (m).
[[nodiscard]] double cumulative_area_fraction(double k, double diameter_m);
/// n(D) = -dF/dD / (pi D^2 / 4): rocks per m^2 per metre of diameter.
[[nodiscard]] double number_density(double k, double diameter_m);
/// Rocks per m^2 with diameter in [d_min, d_max].
[[nodiscard]] double cumulative_number(double k, double d_min_m, double d_max_m);
}  // namespace golombek_rapp

/// Diameters of the rocks on `area_m2` (Poisson count, inverse-CDF sampling of n(D) between the
/// configured diameters). Used by generate_mars; public so the statistics can be tested directly.
[[nodiscard]] std::vector<double> sample_rock_diameters(const RockOptions& config, double area_m2, RandomStream& rng);

/// Crater diameters on `area_m2` from the truncated power law.
[[nodiscard]] std::vector<double> sample_crater_diameters(const CraterOptions& config, double area_m2,
                                                          RandomStream& rng);

/// Height change (m) of a crater profile at distance r_m from the centre of a crater of diameter
/// d_m at the given freshness (1 = fresh): bowl, raised rim, ejecta decaying as (r/R)^-3.
[[nodiscard]] double crater_profile(const CraterOptions& config, double d_m, double freshness, double r_m);

}  // namespace vtb::world
