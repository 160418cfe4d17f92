#pragma once
// The Visual GPS particle filter: matches local landmark maps (what the rover's detectors see)
// against a global landmark map (from remote sensing) to estimate the rover's planar pose
// (x, y, heading) in the map frame, from no prior at all or from a GPS / compass prior.
//
// One update reads like the method (ParticleFilter::update(); the stages are held as values):
//
//   predict   (between updates) odometry (v, omega over dt, or a relative pose increment) moves
//             every particle, with noise proportional to the motion (MotionNoise); a per-particle
//             angular-rate scale absorbs the odometry's heading-rate scale error, and
//             TurnRateCalibration (optional) supplies the calibrated turn;
//   recover   PauseRecovery (optional): after a sighting pause, part of the cloud is spread by
//             what the odometry may have got wrong in it;
//   candidates CandidateSearch (optional): during the first global-search iterations, poses from
//             the local map's landmark pairs (or, with a LocalSubmap, those of the last metres of
//             driving) looked up in the map's pair index, verified, seeded into the cloud;
//   weight    each particle scores the local map against the global map (LandmarkLikelihood);
//             during the global search optionally on a tempered likelihood
//             (global_search_covariance_scale);
//   monitor   AmbiguityMonitor (optional): a self-similar alternative that has explained the
//             recent local maps clearly better -> a new global search around it;
//             KidnapMonitor: short- vs long-term average quality detects a kidnapped robot ->
//             re-initialize; either way the new particles are weighed on this local map;
//   global search (until the particles gather):
//             eliminate the particles below an evaluation threshold that rises with every
//             iteration, regenerate new ones around the survivors, and switch to tracking once
//             the spread is below the convergence threshold;
//   tracking  resample (scheme by name) when the effective sample size is low;
//   estimate  weighted mean, circular mean heading, 3x3 covariance; at the estimate the stages
//             learn: PauseRecovery's pivot, TurnRateCalibration's heading sample and
//             RangeBiasLearner's per-landmark range bias (optional, pushed into the likelihood);
//   judge     the evidence's verdict (LocalizationState): the cloud's modes while searching; while
//             tracking the matches' consistency at the estimate (local maps without sightings
//             count as misses), whether they have pinned the pose down since the search (their
//             Fisher information; one landmark never does) and the log-likelihood ratio over the
//             rival place (with a submap: the best other place a search of the area finds on it;
//             with shadow clouds: each tracked self-similar image; with require_evidence and no
//             other: the best other place a search of the area found on a local map); optionally
//             a new search when the estimate stopped fitting.
//
// Ownership: the filter owns its particles, its likelihood model (with its own copy of the map's
// geometry in a spatial index), its stages (plain values) and its random streams; it keeps no
// reference to the map.
// Determinism: the main random stream (derive_seed(seed, "particle_filter"): initialization,
// pause recovery, regeneration, resampling) and the shadow clouds' stream (the AmbiguityMonitor's)
// are used only in sequential code; the motion noise comes from per-block streams derived from
// (seed, step, block); weighting is per particle. Same seed => same results with any number of
// TBB threads.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/ambiguity_monitor.hpp"
#include "vtb/localization/candidate_search.hpp"
#include "vtb/localization/kidnap_monitor.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/local_submap.hpp"
#include "vtb/localization/likelihood.hpp"
#include "vtb/localization/motion_noise.hpp"
#include "vtb/localization/observation.hpp"
#include "vtb/localization/pause_recovery.hpp"
#include "vtb/localization/range_bias_learner.hpp"
#include "vtb/localization/resampling.hpp"
#include "vtb/localization/turn_rate_calibration.hpp"

namespace vtb::localization {

enum class FilterMode { uninitialized, global_search, tracking };
[[nodiscard]] std::string_view to_string(FilterMode mode);

/// What the evidence says about the estimate (the filter's answer, beside its mechanics' mode):
/// searching (no supported place yet, or the estimate stopped fitting), ambiguous (two or more
/// places remain plausible: the candidates, never one confident pose), converged (one place, its
/// matches consistent with their covariances and clearly better than any rival).
enum class LocalizationState { searching, ambiguous, converged };
[[nodiscard]] std::string_view to_string(LocalizationState state);

/// One place the belief holds: a cluster of particles (or a rival hypothesis) and its mass.
struct BeliefMode {
  Pose2 pose;
  double mass = 0.0;  ///< share of the particle weight (0 for a rival outside the cloud)
};

/// When the evidence calls the estimate converged (EvidenceOptions of ParticleFilterOptions).
struct EvidenceOptions {
  /// The estimate is given as a fix only when converged (else: whenever the filter tracks). The
  /// state is computed and published either way. Off by default: the consistency thresholds
  /// below are calibrated on the forest's laser tree detections (NIS ~1.5-2 at the truth, 4-5 at
  /// a wrong place); the Mars rock detections fit their covariances less well (NIS often above 3
  /// at the truth: the Mars traverse is converged 80 % of the time with it on).
  bool require_evidence = false;
  double mode_radius_m = 2.0;          ///< particles within this of a mode's first particle join it [m], > 0
  double min_mode_mass = 0.05;         ///< a mode with this share of the weight is plausible, (0, 1]
  std::size_t window = 5;              ///< local maps of the consistency averages, > 0
  double min_matched_fraction = 0.3;   ///< of the used observations, matched at the estimate, [0, 1]
  /// Mean NIS of the matched ones: about 2 where the model holds (2 degrees of freedom, a little
  /// less for the gate), 4-5 for chance neighbours at a wrong place in a dense stand. > 0.
  double max_mean_nis = 3.0;
  /// Evidence over the rival place [nats], > 0; with require_evidence a rival that wins by as much
  /// takes over (a new search around it).
  double min_log_ratio = 10.0;
  /// Tracking and inconsistent for this many local maps in a row: a new global search over the
  /// area reachable since the last converged estimate (0 = never).
  std::size_t lost_after = 0;
  double reachable_margin_m = 5.0;     ///< added to the distance driven since the last converged estimate [m], >= 0

  /// Throws InputError naming the first bad field ("evidence.<field>").
  void validate() const;
};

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

struct ParticleFilterOptions {
  // --- Particles
  std::size_t global_particle_count = 20000;  ///< particles during global search, > 0
  std::size_t tracking_particle_count = 3000;  ///< particles during tracking, > 0
  std::uint64_t seed = 0;                      ///< random stream seed (configuration)

  // --- Observation model
  LikelihoodOptions likelihood;  ///< see LikelihoodOptions
  double index_cell_size_m = 0.0;  ///< spatial index cell, 0 = automatic, >= 0

  // --- Motion model
  MotionNoise motion;                        ///< see MotionNoise
  bool estimate_omega_scale = true;          ///< angular-rate scale as part of each particle
  double omega_scale_mean = 1.0;             ///< initial mean of the scale, > 0
  double omega_scale_sigma = 0.03;           ///< initial spread of the scale, >= 0
  double omega_scale_walk_per_sqrt_s = 0.001;  ///< random walk of the scale [1/sqrt(s)], >= 0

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
  /// Pose candidates from the local map's landmark constellations, seeded into the cloud during
  /// the first global-search iterations (see CandidateSearch; off by default).
  CandidateSearchOptions candidates;
  EvidenceOptions evidence;  ///< see LocalizationState

  // --- Tracking
  ResamplingScheme resampling = ResamplingScheme::systematic;  ///< parse_resampling_scheme()
  double resample_ess_fraction = 0.5;  ///< resample when ESS < fraction * N, in (0, 1]
  double roughening_sigma_xy_m = 0.005;        ///< jitter after resampling, >= 0
  double roughening_sigma_heading_rad = 0.002;  ///< jitter after resampling, >= 0

  // --- Stages
  KidnapOptions kidnap;                                ///< see KidnapMonitor
  PauseRecoveryOptions pause_recovery;                 ///< see PauseRecovery (off by default)
  RangeBiasOptions range_bias;                         ///< see RangeBiasLearner (off by default)
  TurnRateCalibrationOptions turn_rate_calibration;    ///< see TurnRateCalibration (off by default)
  AmbiguityOptions ambiguity;                          ///< see AmbiguityMonitor (off by default)

  /// Throws InputError naming the first bad field (zero particles included); each stage's
  /// options are checked by their own validate().
  void validate() const;
};

/// Pose estimate with covariance (x, y, heading), heading a circular mean.
struct PoseEstimate {
  Pose2 pose;
  Mat3 covariance = Mat3::Identity();
  double omega_scale = 1.0;  ///< weighted mean angular-rate scale (calibrated scale included)
  double omega_bias_radps = 0.0;  ///< calibrated angular-rate bias (TurnRateCalibration)
  FilterMode mode = FilterMode::uninitialized;
  LocalizationState state = LocalizationState::searching;
  /// Given as a pose (a fix): converged with EvidenceOptions::require_evidence, else tracking.
  bool confident = false;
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
  bool kidnapped = false;     ///< re-initialized in this update (kidnap, rival or self-similar alternative)
  FilterMode mode = FilterMode::uninitialized;  ///< after the update
  LocalizationState state = LocalizationState::searching;  ///< after the update
  double matched_fraction = 0.0;  ///< matched / used at the estimate
  double mean_nis = 0.0;          ///< of the matched observations at the estimate
};

/// The filter's running summary (Ceres-style): counts, the state after the latest update, timings.
/// (The recorded payload vtb::FilterStatistics is made from it by the Visual GPS component.)
struct ParticleFilterSummary {
  FilterMode mode = FilterMode::uninitialized;
  LocalizationState state = LocalizationState::searching;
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
  std::size_t mode_switches = 0;  ///< re-initializations around a self-similar alternative or a rival
  std::size_t lost = 0;           ///< new searches after the estimate stopped fitting (EvidenceOptions::lost_after)
  double rival_evidence = 0.0;    ///< log-likelihood ratio of the estimate over its strongest rival (a rival place or, with the ambiguity check, a self-similar alternative) [nats], 0 = none
  std::size_t pause_recoveries = 0;  ///< updates after a sighting pause that spread the cloud
  std::size_t turn_rate_calibration_samples = 0;  ///< used by the turn-rate calibration
  std::size_t observations_used = 0;
  std::size_t observations_nonfinite = 0;
  std::size_t observations_unknown_class = 0;
  std::size_t last_matched = 0;
  double quality_fast = 0.0;  ///< KidnapMonitor's short-term average quality
  double quality_slow = 0.0;  ///< KidnapMonitor's long-term average quality
  double last_update_time_s = 0.0;   ///< wall time
  double total_update_time_s = 0.0;  ///< wall time

  [[nodiscard]] double mean_update_time_s() const {
    return updates ? total_update_time_s / static_cast<double>(updates) : 0.0;
  }
  /// One line.
  [[nodiscard]] std::string brief() const;
};

class ParticleFilter {
 public:
  /// Throws InputError for invalid options. Any map, also an empty one: then nothing matches and
  /// the state stays searching.
  ParticleFilter(const LandmarkMap& map, ParticleFilterOptions options);

  // --- Initialization
  /// Global search: particles uniform over the area (x, y, heading).
  void initialize_uniform(const AreaOfInterest& area);
  /// Around a prior (GPS + compass); still a global search until the particles gather, which
  /// is immediate when the prior is tighter than the convergence thresholds.
  void initialize_around(const PosePrior& prior);

  // --- Steps
  /// Odometry: forward speed [m/s] and turn rate [rad/s] held for dt [s]. Non-finite inputs are
  /// counted and skipped; dt < 0 is an InputError.
  void predict(double v_mps, double omega_radps, double dt_s);
  /// Odometry as a relative pose increment in the robot frame over dt [s].
  void predict(const Pose2& delta_robot, double dt_s);
  /// One local landmark map: recover, weight, monitor, then a global search iteration or
  /// tracking, and the estimate (see the outline at the top).
  UpdateReport update(std::span<const LocalLandmark> local_map);

  // --- Results
  [[nodiscard]] PoseEstimate estimate() const;
  [[nodiscard]] const ParticleFilterSummary& summary() const { return summary_; }
  [[nodiscard]] FilterMode mode() const { return mode_; }
  [[nodiscard]] const ParticleFilterOptions& options() const { return options_; }
  [[nodiscard]] const LandmarkLikelihood& likelihood() const { return likelihood_; }

  // --- Stages (read-only)
  [[nodiscard]] const KidnapMonitor& kidnap_monitor() const { return kidnap_; }
  [[nodiscard]] const PauseRecovery& pause_recovery() const { return pause_; }
  [[nodiscard]] const RangeBiasLearner& range_bias_learner() const { return range_bias_; }
  [[nodiscard]] const TurnRateCalibration& turn_rate_calibration() const { return turn_rate_; }
  [[nodiscard]] const AmbiguityMonitor& ambiguity_monitor() const { return ambiguity_; }
  [[nodiscard]] const CandidateSearch& candidate_search() const { return candidates_; }
  /// The candidates of the latest search (best first; empty when none ran in the latest update).
  [[nodiscard]] std::span<const PoseCandidate> candidates() const { return last_candidates_; }
  /// The landmarks of the last metres of driving (empty unless options.candidates.submap is on).
  [[nodiscard]] const LocalSubmap& submap() const { return submap_; }
  /// The evidence's verdict after the latest update.
  [[nodiscard]] LocalizationState state() const { return state_; }
  /// The estimate is given as a pose (PoseEstimate::confident).
  [[nodiscard]] bool confident() const;
  /// The places the belief holds, heaviest first (the cloud's clusters; while tracking with a
  /// rival, the rival follows with mass 0).
  [[nodiscard]] std::span<const BeliefMode> modes() const { return modes_; }

  /// Read-only particle view (structure of arrays) for tests and viewers.
  struct ParticlesView {
    std::span<const double> x, y, theta, omega_scale, log_weight;
  };
  [[nodiscard]] ParticlesView particles() const { return {x_, y_, theta_, omega_scale_, log_weight_}; }

 private:
  // --- Initialization
  void resize(std::size_t n);
  void start_global_search();
  // --- Predict
  void move_particles(const Pose2& delta, double dt_s, double scale_norm);
  void move_block(std::size_t block, std::uint64_t step, const Pose2& delta, double dt_s, double scale_norm);
  // --- Update
  PreparedObservations prepare(std::span<const LocalLandmark> local_map, UpdateReport& report) const;
  double weigh(const PreparedObservations& z, UpdateReport& report);
  void monitor(const PreparedObservations& z, const std::optional<Pose2>& estimate_before, double predictive,
               UpdateReport& report);
  void switch_to_alternative(const Pose2& alternative);
  void reinitialize();
  void seed_candidates(const PreparedObservations& z);
  // Observations as the global search weighs them (covariances x global_search_covariance_scale).
  [[nodiscard]] PreparedObservations prepare_for_search(std::span<const LocalLandmark> local_map) const;
  void global_search_iteration(UpdateReport& report);
  void eliminate_and_regenerate(UpdateReport& report);
  [[nodiscard]] bool particles_gathered() const;
  void enter_tracking();
  void tracking_step(UpdateReport& report);
  void resample_to(std::size_t count, ResamplingScheme scheme, bool roughen);
  void estimate_and_learn(const PreparedObservations& z, UpdateReport& report);
  void judge(const PreparedObservations& z, UpdateReport& report);  // sets report.matched
  void cluster_modes();
  [[nodiscard]] bool tracked_images() const;  // the ambiguity check follows each image with a shadow cloud
  void remember_fit(double matched_fraction, std::size_t matched, double mean_nis, const PoseInformation& information,
                    const Pose2& pose);
  [[nodiscard]] PoseInformation window_information(const Pose2& pose) const;
  [[nodiscard]] bool pins_down(const PoseInformation& information) const;
  [[nodiscard]] bool searches_submap() const;  // candidate search on the submap (also while tracking)
  LandmarkLikelihood::Consistency judge_on_submap(const Pose2& pose);
  void find_rival(const PreparedObservations& z, const Pose2& pose);
  std::vector<PoseCandidate> best_rival(const PreparedObservations& z, const Pose2& main,
                                        CandidateSearch::Ranking ranking);
  // --- Estimate
  [[nodiscard]] std::vector<double> normalized_weights() const;
  void refresh_summary();

  ParticleFilterOptions options_;
  LandmarkLikelihood likelihood_;
  RandomStream rng_;                // initialization, recovery, regeneration, resampling
  std::uint64_t motion_seed_ = 0;   // per (step, block) motion streams
  std::uint64_t step_ = 0;

  // Stages.
  KidnapMonitor kidnap_;
  PauseRecovery pause_;
  RangeBiasLearner range_bias_;
  TurnRateCalibration turn_rate_;
  AmbiguityMonitor ambiguity_;  // owns the shadow clouds' stream
  CandidateSearch candidates_;
  LocalSubmap submap_;  // the candidate search's view (options.candidates.submap)

  // Belief.
  FilterMode mode_ = FilterMode::uninitialized;
  std::optional<AreaOfInterest> area_;
  SearchWindow window_;  // where the candidate search looks (the initialization's area or prior)
  std::vector<PoseCandidate> last_candidates_;
  // Evidence.
  LocalizationState state_ = LocalizationState::searching;
  std::vector<BeliefMode> modes_;
  std::optional<Pose2> rival_;           // while tracking: the strongest other place, moved by odometry
  double rival_evidence_ = 0.0;          // sum of log p(z | estimate) - log p(z | rival)
  bool rival_found_by_search_ = false;   // by find_rival: keeps the state ambiguous, never takes over
  double lead_evidence_ = std::numeric_limits<double>::infinity();  // the estimate over its strongest rival (incl. images)
  std::vector<double> window_matched_, window_nis_;  // last EvidenceOptions::window local maps
  struct WindowInformation {
    PoseInformation information;  // of the local map's matches at the estimate ...
    Pose2 at;                     // ... which was here
  };
  std::vector<WindowInformation> window_information_;  // of the same local maps
  bool pinned_down_ = false;  // the window's (or submap's) matches pinned the pose down since the search
  std::size_t inconsistent_run_ = 0;     // local maps in a row that did not fit
  std::optional<Pose2> last_converged_;  // estimate at the latest converged update
  double driven_since_converged_m_ = 0.0;
  std::vector<double> x_, y_, theta_, omega_scale_, log_weight_, log_likelihood_;
  std::size_t global_iteration_ = 0;  // iterations since the last (re)initialization
  PoseEstimate estimate_;             // at the latest update / initialization
  ParticleFilterSummary summary_;
};

}  // namespace vtb::localization
