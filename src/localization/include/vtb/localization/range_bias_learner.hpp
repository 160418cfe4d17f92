#pragma once
// RangeBiasLearner: online self-calibration of a per-landmark range bias (e.g. a camera's
// size-based range that is off for one landmark). While tracking with a tight spread, each
// sighting that the landmark k explains best at the filter's own estimate (by at least
// `min_ratio` against clutter) gives a range residual
//
//   r = |z| - bias_k - |landmark_k - estimate|   (in the robot frame at the estimate)
//
// which, when |r| < max_residual_m, updates bias_k += max(gain, 1/n_k) * r (a running mean over
// the first 1/gain sightings, then an EMA), clamped to +-max_abs_m. The likelihood then
// subtracts bias_k from later sightings of k (LandmarkLikelihood::set_range_bias). Uses only the
// sightings and the estimate; never ground truth.

#include <cstddef>
#include <span>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/localization/likelihood.hpp"

namespace vtb::localization {

struct RangeBiasOptions {
  bool estimate = false;        ///< learn the bias at all
  double gain = 0.02;           ///< EMA rate per matched sighting (a running mean until then), in (0, 1]
  double max_abs_m = 0.5;       ///< clamp of the estimate [m], >= 0
  double max_spread_m = 0.15;   ///< learn only while the position spread is below this [m], > 0
  double max_residual_m = 0.5;  ///< sightings with a larger residual are not used [m], > 0
  double min_ratio = 3.0;       ///< the match must explain the sighting this much better than clutter, > 0

  /// Throws InputError naming the first bad field ("range_bias.<field>").
  void validate() const;
};

class RangeBiasLearner {
 public:
  /// Throws InputError for invalid options.
  explicit RangeBiasLearner(RangeBiasOptions options = {});

  /// Learns from one local map at the estimate `pose` whose position spread is `spread_xy_m`
  /// (nothing when `estimate` is off or the spread is too wide) and pushes a changed bias into
  /// `likelihood`. True = the bias changed.
  bool learn(const PreparedObservations& z, const Pose2& pose, double spread_xy_m, LandmarkLikelihood& likelihood);

  /// Per map landmark [m] (empty until the first learning step).
  [[nodiscard]] std::span<const double> bias() const { return bias_m_; }
  /// Sightings used per map landmark.
  [[nodiscard]] std::span<const std::size_t> sightings() const { return count_; }
  [[nodiscard]] const RangeBiasOptions& options() const { return options_; }

 private:
  RangeBiasOptions options_;
  std::vector<double> bias_m_;
  std::vector<std::size_t> count_;
};

}  // namespace vtb::localization
