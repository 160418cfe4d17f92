#pragma once
// InitPolicy: how the Visual GPS starts its particle filter.
//
//   uniform   over the area of interest (x, y, heading), at the start of the run;
//   compass   uniform over the area in x, y, the heading within 3 sigma of the first compass
//             reading (the search space shrinks by 2 pi / (6 sigma) without any position prior);
//   gps       around the first GPS fix (its covariance, or prior_sigma_xy_m) with the compass
//             heading (or the fix's own heading), else the heading unknown;
//   pose      around `initial_pose` (e.g. the last known position of a traverse), at the start.
//
// The area of interest is `area` [x_min, x_max, y_min, y_max], or the bounding box of the map's
// landmarks grown by area_margin_m; a map without landmarks and no `area` has none: uniform and
// compass then never initialize (the Visual GPS stays searching), gps and pose do.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/particle_filter.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::localization {

enum class InitMode { kUniform, kCompass, kGps, kPose };

struct InitOptions {
  InitMode mode = InitMode::kUniform;
  /// kPose: [x_m, y_m, heading_rad] in the map frame.
  std::vector<double> initial_pose;
  /// Global-init area [x_min, x_max, y_min, y_max] in the map frame [m]; empty = map bounding box
  /// + area_margin_m.
  std::vector<double> area;
  double area_margin_m = 1.5;  ///< margin around the map's bounding box [m], >= 0
  /// kGps / kPose position sigma [m]; 0 = from the fix's covariance (kGps) or 1 m (kPose). >= 0.
  double prior_sigma_xy_m = 0.0;
  /// kGps / kPose / kCompass heading sigma [rad]; 0 = from the compass (or fix) variance, else
  /// unknown (kGps) or 0.1 rad (kPose). >= 0.
  double prior_sigma_heading_rad = 0.0;

  /// Throws InputError naming the first bad field (the area's shape, initial_pose for kPose).
  void validate() const;
};

class InitPolicy {
 public:
  /// Works out the area of interest over `map` (InputError for a degenerate one; none for a map
  /// without landmarks and no `area`).
  InitPolicy(const InitOptions& options, const LandmarkMap& map);

  [[nodiscard]] const std::optional<AreaOfInterest>& area() const { return area_; }
  [[nodiscard]] InitMode mode() const { return options_.mode; }
  [[nodiscard]] bool needs_gps() const { return options_.mode == InitMode::kGps; }
  [[nodiscard]] bool needs_compass() const { return options_.mode == InitMode::kCompass; }

  /// At the start of the run: kUniform and kPose initialize `filter` now.
  void start(ParticleFilter& filter);
  /// Before a local map is used: initializes `filter` from the priors kCompass / kGps need, once
  /// they are there. True when the filter is initialized (now or before).
  bool try_initialize(ParticleFilter& filter, const GpsFix* gps, const CompassHeading* compass);

  [[nodiscard]] bool initialized() const { return !used_.empty(); }
  /// "uniform", "uniform+compass", "gps", "gps+compass", "pose"; empty before initialization.
  [[nodiscard]] const std::string& used() const { return used_; }

 private:
  bool from_compass(ParticleFilter& filter, const CompassHeading* compass);
  bool from_gps(ParticleFilter& filter, const GpsFix* gps, const CompassHeading* compass);

  InitOptions options_;
  std::optional<AreaOfInterest> area_;
  std::string used_;
};

}  // namespace vtb::localization
