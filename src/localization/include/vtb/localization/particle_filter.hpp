#pragma once
// The Visual GPS particle filter: matches local landmark maps (what the rover's detectors see)
// against a global landmark map (from remote sensing) to estimate the rover's planar pose
// (x, y, heading) in the map frame, from no prior at all or from a GPS / compass prior.
//
// One update reads like the method:
//
//   predict   odometry (v, omega over dt, or a relative pose increment) moves every particle,
//             with noise proportional to the motion; a per-particle angular-rate scale absorbs
//             the odometry's heading-rate scale error;
//   recover   (optional) after a sighting pause, part of the cloud is spread by what the odometry
//             may have got wrong in it (PauseRecoveryOptions);
//   weight    each particle scores the local map against the global map (LandmarkLikelihood);
//             during the global search optionally on a tempered likelihood
//             (global_search_covariance_scale);
//   monitor   short- vs long-term average likelihood detects a kidnapped robot -> re-initialize;
//   global search (until the particles gather):
//             eliminate the particles below an evaluation threshold that rises with every
//             iteration, regenerate new ones around the survivors, and switch to tracking once
//             the spread is below the convergence threshold;
//   tracking  resample (scheme by name) when the effective sample size is low;
//   estimate  weighted mean, circular mean heading, 3x3 covariance.
//
// Ownership: the filter owns its particles, its likelihood model (with its own copy of the map's
// geometry in a spatial index) and its random stream; it keeps no reference to the map.
// Determinism: the random stream is used only in sequential code or in per-block streams derived
// from (seed, step, block); weighting is per particle. Same seed => same results with any number
// of TBB threads.

#include <cstddef>
#include <cstdint>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/likelihood.hpp"
#include "vtb/localization/observation.hpp"
#include "vtb/localization/resampling.hpp"

namespace vtb::localization {

enum class FilterMode { uninitialized, global_search, tracking };
[[nodiscard]] std::string_view to_string(FilterMode mode);

/// Rectangle (map frame) and heading interval for a global initialization.
struct AreaOfInterest {
  double x_min = 0.0, x_max = 0.0;  ///< [m]
  double y_min = 0.0, y_max = 0.0;  ///< [m]
  double heading_min_rad = -std::numbers::pi;
  double heading_max_rad = std::numbers::pi;
};

/// A prior pose, e.g. a GPS fix and a compass heading.
struct PosePrior {
  Pose2 pose;
  double sigma_xy_m = 1.0;  ///< > 0
  /// > 0; infinity = heading unknown (uniform).
  double sigma_heading_rad = 0.1;
};

/// Odometry noise: variances grow with the motion (so they do not depend on how finely the
/// motion is cut into steps), plus a small time-proportional floor.
struct MotionNoise {
  double forward_var_per_m = 0.002;        ///< forward variance per metre travelled [m^2/m]
  double forward_var_per_rad = 0.0002;     ///< forward variance per radian turned [m^2/rad]
  double lateral_var_per_m = 0.0005;       ///< lateral variance per metre travelled [m^2/m]
  double heading_var_per_rad = 0.002;      ///< heading variance per radian turned [rad^2/rad]
  double heading_var_per_m = 0.002;        ///< heading variance per metre travelled [rad^2/m]
  double xy_var_per_s = 1e-5;              ///< position diffusion even when still [m^2/s]
  double heading_var_per_s = 1e-6;         ///< heading diffusion even when still [rad^2/s]
};

/// Online self-calibration of a per-landmark range bias (e.g. a camera's size-based range that is
/// off for one landmark): while tracking with a tight spread, each sighting's range residual
/// against the filter's own posterior estimate (the landmark it matches best there) feeds a
/// running mean per landmark, which the likelihood then subtracts from later sightings of that
/// landmark. Uses only the sightings and the estimate; never ground truth.
struct RangeBiasOptions {
  bool estimate = false;
  double gain = 0.02;           ///< EMA rate per matched sighting (a running mean until then), in (0, 1]
  double max_abs_m = 0.5;       ///< clamp of the estimate [m], >= 0
  double max_spread_m = 0.15;   ///< learn only while the position spread is below this [m], > 0
  double max_residual_m = 0.5;  ///< sightings with a larger residual are not used [m], > 0
  double min_ratio = 3.0;       ///< the match must explain the sighting this much better than clutter, > 0
};

/// Self-similar maps (e.g. a nearly point-symmetric layout with hidden identities): the filter
/// finds the rigid transforms that map the global map onto itself (up to a tolerance) and, while
/// tracking, scores the pose each transform maps its estimate to (a small grid around it, a
/// diffuse second mode) against its own particle cloud on every local map. When such an
/// alternative has explained the recent local maps better by `switch_margin` nats (an
/// exponentially forgetting log-likelihood ratio), a new global search starts around it.
struct AmbiguityOptions {
  bool check = false;
  double match_tolerance_m = 0.7;      ///< a transformed landmark matches within this [m], > 0
  double min_matched_fraction = 0.6;   ///< of the map's landmarks, in (0, 1]
  std::size_t max_hypotheses = 4;      ///< strongest self-similarities kept
  std::size_t max_map_size = 100;      ///< larger maps are not analysed (O(n^3))
  double switch_margin = 15.0;         ///< [nats], > 0
  double forgetting = 0.98;            ///< per local map, in (0, 1]
  double grid_step_m = 0.15;           ///< alternative: 5 x 5 positions ...
  double grid_step_rad = 0.05;         ///< ... x 5 headings around the transformed estimate
  double reinit_sigma_xy_m = 0.4;      ///< global search around the alternative [m]
  double reinit_sigma_heading_rad = 0.2;
  /// > 0: instead of the fixed grid, each alternative is a tracked particle cloud of this many
  /// particles (spawned around the transformed estimate with the reinit sigmas, moved by the
  /// same odometry, weighted and resampled on every local map), so the alternative is scored
  /// as fairly as the main cloud. 0 = the grid.
  std::size_t shadow_particles = 0;
};

/// Online calibration of the odometry's turn rate, omega_true = scale * omega + bias: recursive
/// least squares (with forgetting) of the filter's own heading change between two confident
/// tracking updates against the odometry turn integrated over the same interval. Uses only the
/// odometry and the filter's estimates; never ground truth. The calibrated rate then drives the
/// motion model (a per-particle scale, if estimated too, acts relative to it).
struct OmegaCalibrationOptions {
  bool estimate = false;
  double min_turn_rad = 1.0;              ///< a sample spans at least this |odometry turn| ... , > 0
  double max_interval_s = 20.0;           ///< ... or this long, whichever comes first [s], > 0
  double max_heading_spread_rad = 0.05;   ///< samples start and end only below this spread, > 0
  double measurement_sigma_rad = 0.06;    ///< heading-change noise of one sample, > 0
  double prior_scale_sigma = 0.05;        ///< prior 1-sigma of the scale (mean omega_scale_mean), > 0
  double prior_bias_sigma_radps = 0.003;  ///< prior 1-sigma of the bias (mean 0) [rad/s], > 0
  double forgetting = 0.995;              ///< information kept per sample, in (0, 1]
  double max_innovation_rad = 0.4;        ///< samples further off the prediction are skipped, > 0
  double max_scale_change = 0.2;          ///< clamp of |scale - omega_scale_mean|, > 0
  double max_abs_bias_radps = 0.02;       ///< clamp of |bias| [rad/s], > 0
};

/// Recovery after a sighting pause: while tracking, the first local map after at least
/// `min_pause_s` of odometry only spreads a fraction of the particles before they are weighted,
/// so that the cloud covers what the odometry got wrong in the pause. Each chosen particle is
/// rotated about the estimate of the last update (the pause's start) by a heading error drawn
/// with sigma = sigma_heading_per_s * pause (the heading error of odometry grows about linearly
/// with time, and a heading error at the start swings the whole driven path about that point),
/// and shifted by sigma = sigma_xy_per_m * distance driven in the pause. The rest keep their
/// place (the odometry may have been right). Uses only the filter's own estimate and the
/// odometry, never ground truth. Off when min_pause_s = 0.
struct PauseRecoveryOptions {
  double min_pause_s = 0.0;               ///< pauses at least this long trigger it [s]; 0 = off, >= 0
  double sigma_heading_per_s = 0.003;     ///< heading-error sigma per second of pause [rad/s], >= 0
  double max_sigma_heading_rad = 0.3;     ///< clamp of that sigma [rad], >= 0
  double sigma_xy_per_m = 0.03;           ///< position sigma per metre driven in the pause [m/m], >= 0
  double max_sigma_xy_m = 0.5;            ///< clamp of that sigma [m], >= 0
  double fraction = 0.5;                  ///< of the particles spread, in [0, 1]
};

struct ParticleFilterOptions {
  // --- Particles
  std::size_t global_particle_count = 20000;  ///< particles during global search, > 0
  std::size_t tracking_particle_count = 3000;  ///< particles during tracking, > 0
  std::uint64_t seed = 0;                      ///< random stream seed (configuration)

  // --- Observation model
  LikelihoodOptions likelihood;  ///< see LikelihoodOptions
  double index_cell_size_m = 0.0;  ///< spatial index cell, 0 = automatic

  RangeBiasOptions range_bias;    ///< see RangeBiasOptions
  AmbiguityOptions ambiguity;     ///< see AmbiguityOptions

  // --- Motion model
  MotionNoise motion;
  bool estimate_omega_scale = true;          ///< angular-rate scale as part of each particle
  double omega_scale_mean = 1.0;             ///< initial mean of the scale, > 0
  double omega_scale_sigma = 0.03;           ///< initial spread of the scale, >= 0
  double omega_scale_walk_per_sqrt_s = 0.001;  ///< random walk of the scale [1/sqrt(s)], >= 0
  OmegaCalibrationOptions omega_calibration;   ///< see OmegaCalibrationOptions
  PauseRecoveryOptions pause_recovery;          ///< see PauseRecoveryOptions

  // --- Global search
  /// Evaluation threshold as a log-weight margin below the best particle: particles further
  /// below are eliminated. It starts at `threshold_start` and shrinks by `threshold_decay` per
  /// iteration down to `threshold_end` (the threshold *rises*).
  double threshold_start = 20.0;   ///< > 0
  double threshold_end = 6.0;      ///< in (0, threshold_start]
  double threshold_decay = 0.8;    ///< in (0, 1]
  /// Regenerated particles scatter around their parent with sigma = fraction * survivor spread,
  /// clamped to [min, max].
  double regenerate_spread_fraction = 0.25;    ///< > 0
  double regenerate_sigma_xy_min_m = 0.02;     ///< > 0
  double regenerate_sigma_xy_max_m = 1.0;      ///< >= min
  double regenerate_sigma_heading_min_rad = 0.01;  ///< > 0
  double regenerate_sigma_heading_max_rad = 0.5;   ///< >= min
  /// Gathered (-> tracking) when the position spread and the heading spread fall below these.
  double convergence_spread_xy_m = 0.3;          ///< > 0
  double convergence_spread_heading_rad = 0.15;  ///< > 0
  std::size_t min_global_iterations = 3;         ///< iterations before convergence is accepted
  /// During the global search every observation covariance is multiplied by this (>= 1): a
  /// tempered likelihood, so that a sharp sighting model does not eliminate a mode whose
  /// particles are merely a little off before the regeneration has refined it (with hidden
  /// identities, the true mode against a well-placed mirror image). Tracking uses the covariances
  /// as given. 1 = off.
  double global_search_covariance_scale = 1.0;

  // --- Tracking
  ResamplingScheme resampling = ResamplingScheme::systematic;  ///< parse_resampling_scheme()
  double resample_ess_fraction = 0.5;  ///< resample when ESS < fraction * N, in (0, 1]
  double roughening_sigma_xy_m = 0.005;        ///< jitter after resampling, >= 0
  double roughening_sigma_heading_rad = 0.002;  ///< jitter after resampling, >= 0

  // --- Kidnapped robot (augmented-MCL style averages of the per-observation log-likelihood
  // ratio against clutter)
  bool kidnap_detection = true;
  double quality_fast_rate = 0.2;    ///< EMA rate of the short-term average, in (0, 1]
  double quality_slow_rate = 0.02;   ///< EMA rate of the long-term average, in (0, fast]
  /// Kidnapped when, for `kidnap_patience` updates in a row, the short-term average is below
  /// `kidnap_min_quality` or more than `kidnap_drop` below the long-term average.
  double kidnap_min_quality = 0.3;
  double kidnap_drop = 3.0;
  std::size_t kidnap_patience = 15;
  /// Re-initialization when no area of interest is known: around the last estimate.
  double reinit_sigma_xy_m = 5.0;

  /// Throws InputError naming the first bad field (zero particles included).
  void validate() const;
};

/// Pose estimate with covariance (x, y, heading), heading a circular mean.
struct PoseEstimate {
  Pose2 pose;
  Mat3 covariance = Mat3::Identity();
  double omega_scale = 1.0;  ///< weighted mean angular-rate scale (calibrated scale included)
  double omega_bias_radps = 0.0;  ///< calibrated angular-rate bias (OmegaCalibrationOptions)
  FilterMode mode = FilterMode::uninitialized;
};

/// What one update did.
struct UpdateReport {
  std::size_t observations = 0;            ///< given
  std::size_t used = 0;                    ///< weighted
  std::size_t skipped_nonfinite = 0;       ///< NaN / inf / non-positive covariance
  std::size_t skipped_unknown_class = 0;   ///< class not in the map
  std::size_t matched = 0;                 ///< explained better than clutter at the estimate
  double quality = 0.0;  ///< per-observation log-likelihood ratio vs clutter (predictive)
  double ess = 0.0;      ///< effective sample size after weighting
  bool resampled = false;
  bool eliminated = false;    ///< global search elimination happened
  bool converged = false;     ///< switched global search -> tracking in this update
  bool kidnapped = false;     ///< re-initialized in this update
  FilterMode mode = FilterMode::uninitialized;  ///< after the update
};

/// Running statistics (Ceres-style summary).
struct FilterStatistics {
  FilterMode mode = FilterMode::uninitialized;
  std::size_t particle_count = 0;
  double ess = 0.0;
  double ess_fraction = 0.0;
  double spread_xy_m = 0.0;
  double spread_heading_rad = 0.0;
  std::size_t predictions = 0;
  std::size_t skipped_predictions = 0;  ///< non-finite motion inputs
  std::size_t updates = 0;
  std::size_t global_search_iterations = 0;
  std::size_t resamplings = 0;
  std::size_t convergences = 0;
  std::size_t kidnaps = 0;
  std::size_t mode_switches = 0;  ///< re-initializations around a self-similar alternative
  std::size_t pause_recoveries = 0;  ///< updates after a sighting pause that spread the cloud
  std::size_t omega_calibration_samples = 0;  ///< used by the turn-rate calibration
  std::size_t observations_used = 0;
  std::size_t observations_nonfinite = 0;
  std::size_t observations_unknown_class = 0;
  std::size_t last_matched = 0;
  double quality_fast = 0.0;
  double quality_slow = 0.0;
  double last_update_time_s = 0.0;
  double total_update_time_s = 0.0;

  [[nodiscard]] double mean_update_time_s() const {
    return updates ? total_update_time_s / static_cast<double>(updates) : 0.0;
  }
  /// One line.
  [[nodiscard]] std::string brief() const;
};

class ParticleFilter {
 public:
  /// Throws InputError for invalid options or an empty map.
  ParticleFilter(const LandmarkMap& map, ParticleFilterOptions options);

  // --- Initialization
  /// Global search: particles uniform over the area (x, y, heading).
  void initialize_uniform(const AreaOfInterest& area);
  /// Around a prior (GPS + compass); still a global search until the particles gather, which
  /// is immediate when the prior is tighter than the convergence thresholds.
  void initialize_around(const PosePrior& prior);

  // --- Stages
  /// Odometry: forward speed [m/s] and turn rate [rad/s] held for dt [s]. Non-finite inputs are
  /// counted and skipped; dt < 0 is an InputError.
  void predict(double v_mps, double omega_radps, double dt_s);
  /// Odometry as a relative pose increment in the robot frame over dt [s].
  void predict(const Pose2& delta_robot, double dt_s);
  /// Weights the particles on one local landmark map, then global search or resampling.
  UpdateReport update(std::span<const LandmarkObservation> local_map);

  // --- Results
  [[nodiscard]] PoseEstimate estimate() const;
  [[nodiscard]] const FilterStatistics& statistics() const { return stats_; }
  [[nodiscard]] FilterMode mode() const { return mode_; }
  [[nodiscard]] const ParticleFilterOptions& options() const { return options_; }
  [[nodiscard]] const LandmarkLikelihood& likelihood() const { return likelihood_; }
  /// Rigid transforms (map frame) that map the global map onto itself; see AmbiguityOptions.
  [[nodiscard]] std::span<const Pose2> self_similarities() const { return self_similar_; }

  /// Read-only particle view (structure of arrays) for tests and viewers.
  struct ParticlesView {
    std::span<const double> x, y, theta, omega_scale, log_weight;
  };
  [[nodiscard]] ParticlesView particles() const { return {x_, y_, theta_, omega_scale_, log_weight_}; }

 private:
  void resize(std::size_t n);
  void weigh(const PreparedObservations& z, UpdateReport& report);
  bool monitor_kidnapping(double quality);
  void reinitialize();
  void eliminate_and_regenerate(UpdateReport& report);
  bool particles_gathered() const;
  void enter_tracking();
  void resample_to(std::size_t count, ResamplingScheme scheme, bool roughen);
  void refresh_statistics();
  std::vector<double> normalized_weights() const;
  void learn_range_bias(const PreparedObservations& z);
  void calibrate_omega(bool restart);
  void recover_after_pause();
  void find_self_similarities(const LandmarkMap& map);
  /// Index of the alternative that now wins (and should replace the estimate), or none.
  std::optional<std::size_t> check_alternatives(const PreparedObservations& z, const Pose2& prior_pose);

  ParticleFilterOptions options_;
  LandmarkLikelihood likelihood_;
  RandomStream rng_;
  std::uint64_t motion_seed_ = 0;
  std::uint64_t step_ = 0;

  FilterMode mode_ = FilterMode::uninitialized;
  std::optional<AreaOfInterest> area_;
  std::vector<double> x_, y_, theta_, omega_scale_, log_weight_, log_likelihood_;
  std::size_t global_iteration_ = 0;  // iterations since the last (re)initialization
  std::size_t low_quality_run_ = 0;
  std::vector<double> range_bias_;             // per map landmark [m]
  std::vector<Pose2> self_similar_;            // transforms of the map onto itself (not identity)
  std::vector<double> alternative_evidence_;   // log-likelihood ratio per transform
  struct Shadow {                              // AmbiguityOptions::shadow_particles
    std::vector<double> x, y, theta, log_weight, log_likelihood;
  };
  std::vector<Shadow> shadows_;                // per transform; empty = not spawned
  RandomStream shadow_rng_;
  void move_shadows(const Pose2& delta, double dt_s);
  [[nodiscard]] Pose2 shadow_mean(const Shadow& s) const;
  double last_predictive_ = 0.0;               // log p(z | belief) of the last weighting
  std::vector<std::size_t> range_bias_count_;  // sightings used per landmark
  bool quality_initialized_ = false;
  // Turn-rate calibration (OmegaCalibrationOptions): estimate (scale, bias), its covariance, and
  // the odometry turn / time integrated since the anchor heading.
  double omega_cal_scale_ = 1.0, omega_cal_bias_ = 0.0;
  double omega_cal_p_[3] = {0.0, 0.0, 0.0};  // covariance ss, sb, bb
  bool omega_anchor_valid_ = false;
  double omega_anchor_heading_ = 0.0, omega_acc_turn_ = 0.0, omega_acc_time_ = 0.0;
  // Pause recovery (PauseRecoveryOptions): odometry time and distance since the last update, and
  // the estimate at that update.
  double since_update_s_ = 0.0, since_update_m_ = 0.0;
  bool pivot_valid_ = false;
  Pose2 pivot_;
  PoseEstimate estimate_;
  FilterStatistics stats_;
};

}  // namespace vtb::localization
