#pragma once
// ObservationAdapter: turns a detector's local landmark map (vtb.LandmarkObservations: class names,
// robot-frame positions, ranges and bearings, covariances, identities) into the particle filter's
// LocalLandmarkMap (map class ids, robot-frame positions and covariances), and the global map into
// the map the filter matches against. Per observation, in this order:
//
//   ignore     classes in `ignore_classes` are dropped (another robot seen by the camera);
//   class      with `use_identity` the observation's identity selects the map landmark of that id
//              (every map landmark is its own class "id:<id>"), else the observation's class,
//              renamed by `class_map` ("landmark=tube,boulder=rock"; unlisted classes as they are),
//              is looked up among the map's classes;
//   range      `range_correction_bearing` [c0, c2, c4] corrects apparent-size ranging that depends
//              on where the landmark is in the image: range_true = range / (1 + c0 + c2 b^2 + c4 b^4),
//              b = |bearing| clamped to 1 rad (a lens calibration); position and covariance scale
//              with it, the bearing is unchanged;
//   noise      with sigma_range_m > 0 the covariance comes from the range / bearing model
//              (sigma_range_m + sigma_range_per_m * range, sigma_bearing_rad; the one range / bearing
//              constructor, vtb::LandmarkObservation::from_range_bearing), else the observation's own;
//   checks     non-finite positions or sizes, or a covariance that is not positive definite, are
//              skipped and counted; so are classes (identities) the map does not have.
//
// The filter's map: the global map's landmarks with `map_sigma_min_m` as the floor of their
// position sigma, and per-identity classes with `use_identity`.

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/observation.hpp"
#include "vtb/sensors/landmarks.hpp"

namespace vtb::localization {

struct ObservationAdapterOptions {
  /// The observation's identity selects the map landmark of that id (else class-based, anonymous).
  bool use_identity = false;
  /// "observation_class=map_class,..." (comma separated); unlisted classes are used as they are.
  std::string class_map;
  /// Observation classes dropped before the filter, comma separated (e.g. "robot").
  std::string ignore_classes;
  /// > 0: every observation's covariance from range / bearing sigmas (range sigma at 0 m) [m];
  /// 0 = the observation's own covariance. >= 0.
  double sigma_range_m = 0.0;
  /// Range sigma growth per metre of range (with sigma_range_m), >= 0.
  double sigma_range_per_m = 0.0;
  /// Bearing sigma (with sigma_range_m) [rad], > 0.
  double sigma_bearing_rad = 0.01;
  /// [c0, c2, c4] (up to three); empty = no correction. 1 + c0 + c2 b^2 + c4 b^4 > 0.05 for |b| <= 1.
  std::vector<double> range_correction_bearing;
  /// Floor of the map landmarks' position sigma [m], >= 0.
  double map_sigma_min_m = 0.0;

  /// Throws InputError naming the first bad field.
  void validate() const;
};

class ObservationAdapter {
 public:
  /// Builds the filter's map from `global` and checks the class map against it (InputError, with
  /// a suggestion, for a map class the map does not have).
  ObservationAdapter(const ObservationAdapterOptions& options, const LandmarkMap& global);

  /// The map as the filter sees it (per-identity classes with use_identity, sigma floor).
  [[nodiscard]] const LandmarkMap& filter_map() const { return map_; }
  /// Mean sigma_xy^2 of the filter map's landmarks [m^2] (the map's own error).
  [[nodiscard]] double map_variance_m2() const { return map_variance_m2_; }

  struct Result {
    LocalLandmarkMap local;       ///< the usable observations, in input order
    std::uint64_t ignored = 0;    ///< ignore_classes
    std::uint64_t nonfinite = 0;  ///< non-finite or not positive definite
    std::uint64_t unknown = 0;    ///< class or identity not in the map
    [[nodiscard]] std::uint64_t skipped() const { return ignored + nonfinite + unknown; }
  };
  [[nodiscard]] Result convert(const LandmarkObservations& observations) const;

  /// 1 / (1 + c0 + c2 b^2 + c4 b^4) for a bearing (1 without a correction).
  [[nodiscard]] double range_factor(double bearing_rad) const;

 private:
  [[nodiscard]] ClassId class_of(const LandmarkObservation& o) const;

  ObservationAdapterOptions options_;
  LandmarkMap map_;
  double map_variance_m2_ = 0.0;
  std::unordered_map<std::string, std::string> class_map_;
  std::vector<std::string> ignored_;
};

}  // namespace vtb::localization
