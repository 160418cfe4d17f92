#pragma once
// The observation model of the Visual GPS filter: how well a local landmark map, seen from a
// candidate pose, agrees with the global landmark map.
//
// For one observation j seen from pose x, transformed into the map frame:
//
//   p(z_j | x) = floor + (1 - clutter_probability) * max_k [ N(z_j; m_k, S_jk) * size_jk ]
//
// over the map landmarks k of the same class within the gate. S_jk = observation covariance
// + map sigma_k^2 I; N optionally a two-component (core + wide) Gaussian mixture, so biased
// ranges and wrong identities stay cheap; size_jk = exp(-0.5 * (diameter and height residuals
// / their sigmas)^2), 1 when either side's size is unknown; floor = clutter_probability *
// clutter_density, the "unmatched / clutter" term, so a false detection or a landmark missing
// from the map costs a bounded factor and never kills a pose. Observations are independent
// given the pose: log p(z | x) = sum_j log p(z_j | x).
//
// Evaluation is parallel over fixed blocks of particles with oneTBB; each particle's value is
// computed by one thread from its own data only, so the result does not depend on the number of
// threads.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/localization/landmark_index.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/observation.hpp"

namespace vtb::localization {

struct LikelihoodOptions {
  /// Probability that an observation is clutter (a false detection, a landmark missing from the
  /// map, a wrong identity). (0, 1).
  double clutter_probability = 0.1;
  /// Density of clutter over the detection area [1/m^2] (about 1 / detection area). > 0.
  double clutter_density_per_m2 = 0.01;
  /// Candidates farther than this many sigmas (of the widest component) are not considered. > 0.
  double gate_sigma = 4.0;
  /// Weight of the wide Gaussian component in the match density (heavy tail), [0, 1).
  double wide_weight = 0.0;
  /// Standard-deviation factor of the wide component, >= 1.
  double wide_inflation = 3.0;
  /// Relative sigma of the map's sizes (fraction of the map diameter / height), >= 0.
  double map_size_sigma_fraction = 0.2;
  /// Absolute floor of the size sigma [m], > 0.
  double size_sigma_min_m = 0.05;

  /// Throws InputError naming the first bad field.
  void validate() const;
};

/// Observations ready for the inner loop: non-finite and unknown-class ones removed and counted.
struct PreparedObservations {
  struct Item {
    double x, y;           // robot frame
    double ux, uy;         // unit radial direction (robot frame), for the range-bias correction
    double a, b, c;        // covariance xx, xy, yy
    double gate_radius_m;  // query radius in the map frame
    double diameter, sigma_diameter2, height, sigma_height2;
    // Inverse of S = covariance + sigma_map^2 I and 1/sqrt(det S) for the class's map sigma when
    // all landmarks of the class share it (the usual case): no division or sqrt per candidate.
    double cached_sigma_xy, inv_a, inv_b, inv_c, inv_sqrt_det;
    ClassId class_id;
  };
  std::vector<Item> items;
  std::size_t skipped_nonfinite = 0;
  std::size_t skipped_unknown_class = 0;  // includes classes absent from the map
  [[nodiscard]] bool empty() const { return items.empty(); }
  [[nodiscard]] std::size_t size() const { return items.size(); }
};

/// Fisher information of a planar pose (x, y, heading; map frame), symmetric 3 x 3.
struct PoseInformation {
  double xx = 0, xy = 0, xt = 0, yy = 0, yt = 0, tt = 0;
  PoseInformation& operator+=(const PoseInformation& o);
  /// The same information about a pose at `to` that was gathered at `from` (the two rigidly
  /// joined, as by odometry): a turn about `to` moves `from` sideways.
  [[nodiscard]] PoseInformation moved(const Pose2& from, const Pose2& to) const;
  struct Sigmas {
    double xy_m = std::numeric_limits<double>::infinity();  ///< sqrt of the trace of the x-y block of the inverse
    double heading_rad = std::numeric_limits<double>::infinity();
  };
  /// 1-sigma position and heading of the inverse; infinite where the information does not
  /// determine the pose (nothing or one landmark: a turn about it fits as well).
  [[nodiscard]] Sigmas sigmas() const;
};

class LandmarkLikelihood {
 public:
  /// Builds its own spatial index; keeps no reference to `map`.
  LandmarkLikelihood(const LandmarkMap& map, LikelihoodOptions options, double index_cell_size_m = 0.0);

  [[nodiscard]] PreparedObservations prepare(std::span<const LocalLandmark> local_map) const;

  /// log p(z | pose) for one pose.
  [[nodiscard]] double log_likelihood(const PreparedObservations& z, double x, double y, double theta) const;

  /// log p(z | pose_i) for every pose (structure of arrays), in parallel (oneTBB, fixed blocks).
  void log_likelihoods(const PreparedObservations& z, std::span<const double> x, std::span<const double> y,
                       std::span<const double> theta, std::span<double> out) const;

  /// The map landmark that best explains observation `o` from a pose (index into the map) and its
  /// ratio against clutter; nullopt when no landmark is within the gate.
  struct Match {
    std::size_t landmark = 0;
    double ratio = 0.0;
  };
  [[nodiscard]] std::optional<Match> best_match(const PreparedObservations::Item& o, double x, double y,
                                                double theta) const;

  /// Per-landmark range bias [m] (index = map index): an observation matched against landmark k
  /// is taken as seen `bias[k]` closer along its line of sight (range - bias). Empty = none.
  /// Set between evaluations only (not thread-safe against a running evaluation).
  void set_range_bias(std::vector<double> bias);
  [[nodiscard]] std::span<const double> range_bias() const { return range_bias_; }
  [[nodiscard]] std::size_t landmark_count() const { return landmark_count_; }
  /// Map position (x, y) of landmark `k` (map index).
  [[nodiscard]] std::pair<double, double> landmark_position(std::size_t k) const { return landmark_xy_.at(k); }

  /// Number of observations that a pose explains better than clutter (matched landmarks).
  [[nodiscard]] std::size_t matched(const PreparedObservations& z, double x, double y, double theta) const;

  /// How a pose's matches fit their covariances: the matched observations (as matched()) and the
  /// mean of their normalized innovation squared (position Mahalanobis distance squared to the
  /// landmark that explains them best, against S = observation + map covariance; about 2 where
  /// the model holds, larger where the matches are chance neighbours within the gate).
  /// With them, the Fisher information of the pose (x, y, heading in the map frame) from the
  /// matched positions: how closely the matches pin the pose down (PoseInformation::sigmas).
  struct Consistency {
    std::size_t matched = 0;
    double mean_nis = 0.0;  ///< 0 when nothing matched
    PoseInformation information;
  };
  [[nodiscard]] Consistency consistency(const PreparedObservations& z, double x, double y, double theta) const;

  /// log(floor): the value of one unmatched observation.
  [[nodiscard]] double log_floor() const { return log_floor_; }
  [[nodiscard]] const LikelihoodOptions& options() const { return options_; }
  [[nodiscard]] const LandmarkIndex& index() const { return index_; }

 private:
  // Best (1 - clutter) * density / floor of one observation at map point (mx, my); c, s = cos, sin.
  [[nodiscard]] double best_ratio(const PreparedObservations::Item& o, double mx, double my, double c, double s,
                                  std::uint32_t* best_index = nullptr) const;

  struct Scorer;
  void log_likelihoods_block(const PreparedObservations& z, std::span<const double> x, std::span<const double> y,
                             std::span<const double> theta, std::span<double> out, std::size_t begin,
                             std::size_t end) const;

  LikelihoodOptions options_;
  LandmarkIndex index_;
  double log_floor_ = 0.0;
  double match_scale_ = 0.0;  // (1 - clutter_probability) / (2 pi floor)
  // Per-candidate constants of best_ratio(), computed once from the options.
  double inv_k2_ = 1.0;        // 1 / wide_inflation^2
  double size_frac2_ = 0.0;    // map_size_sigma_fraction^2
  double size_min2_ = 0.0;     // size_sigma_min_m^2
  double m2_cutoff_ = 0.0;     // squared Mahalanobis gate
  std::size_t landmark_count_ = 0;
  std::vector<double> range_bias_;  // empty or landmark_count_
  std::vector<std::pair<double, double>> landmark_xy_;
};

}  // namespace vtb::localization
