#include "vtb/localization/particle_filter.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "option_checks.hpp"
#include "vtb/core/error.hpp"

namespace vtb::localization {
namespace {

constexpr std::size_t kMotionBlock = 1024;  // particles per motion task, each with its own stream
constexpr double kInf = std::numeric_limits<double>::infinity();

// Seed of the motion stream of (step, block): splitmix64 finalizer over a mix of the three.
std::uint64_t block_seed(std::uint64_t base, std::uint64_t step, std::uint64_t block) {
  std::uint64_t z = base ^ (step * 0x9E3779B97F4A7C15ULL) ^ (block * 0xD1B54A32D192ED03ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

const ParticleFilterOptions& validated(const ParticleFilterOptions& options) {
  options.validate();
  return options;
}

// Within radius_m and kSamePlaceHeadingRad: one place (a rival must be a place of its own).
bool same_place(const Pose2& a, const Pose2& b, double radius_m) {
  return std::hypot(a.x - b.x, a.y - b.y) <= radius_m && std::abs(wrap_angle(a.theta - b.theta)) <= kSamePlaceHeadingRad;
}

// The candidate index: for the global search's candidates and, with require_evidence, for the
// rival check (ParticleFilter::find_rival).
CandidateSearchOptions search_options(const ParticleFilterOptions& o) {
  CandidateSearchOptions c = o.candidates;
  c.enabled = c.enabled || o.evidence.require_evidence;
  return c;
}

ShadowMotion shadow_motion(const ParticleFilterOptions& o) {
  return ShadowMotion{o.motion, o.roughening_sigma_xy_m, o.roughening_sigma_heading_rad};
}

}  // namespace

std::string_view to_string(FilterMode mode) {
  switch (mode) {
    case FilterMode::uninitialized: return "uninitialized";
    case FilterMode::global_search: return "global search";
    case FilterMode::tracking: return "tracking";
  }
  return "?";
}

std::string_view to_string(LocalizationState state) {
  switch (state) {
    case LocalizationState::searching: return "searching";
    case LocalizationState::ambiguous: return "ambiguous";
    case LocalizationState::converged: return "converged";
  }
  return "?";
}

// --- Options ----------------------------------------------------------------------------------------

void MotionNoise::validate() const {
  using detail::require_nonnegative;
  require_nonnegative("motion.forward_var_per_m", forward_var_per_m);
  require_nonnegative("motion.forward_var_per_rad", forward_var_per_rad);
  require_nonnegative("motion.lateral_var_per_m", lateral_var_per_m);
  require_nonnegative("motion.heading_var_per_rad", heading_var_per_rad);
  require_nonnegative("motion.heading_var_per_m", heading_var_per_m);
  require_nonnegative("motion.xy_var_per_s", xy_var_per_s);
  require_nonnegative("motion.heading_var_per_s", heading_var_per_s);
}

void EvidenceOptions::validate() const {
  using detail::bad_option, detail::require_count, detail::require_nonnegative, detail::require_positive;
  require_positive("evidence.mode_radius_m", mode_radius_m);
  if (!(min_mode_mass > 0.0 && min_mode_mass <= 1.0)) throw bad_option("evidence.min_mode_mass", min_mode_mass, "in (0, 1]");
  require_count("evidence.window", window);
  if (!(min_matched_fraction >= 0.0 && min_matched_fraction <= 1.0))
    throw bad_option("evidence.min_matched_fraction", min_matched_fraction, "in [0, 1]");
  require_positive("evidence.max_mean_nis", max_mean_nis);
  require_positive("evidence.min_log_ratio", min_log_ratio);
  require_nonnegative("evidence.reachable_margin_m", reachable_margin_m);
}

void ParticleFilterOptions::validate() const {
  using detail::bad_option, detail::require_nonnegative, detail::require_positive, detail::require_rate;
  detail::require_count("global_particle_count", global_particle_count);
  detail::require_count("tracking_particle_count", tracking_particle_count);
  likelihood.validate();
  require_nonnegative("index_cell_size_m", index_cell_size_m);
  motion.validate();
  require_positive("omega_scale_mean", omega_scale_mean);
  require_nonnegative("omega_scale_sigma", omega_scale_sigma);
  require_nonnegative("omega_scale_walk_per_sqrt_s", omega_scale_walk_per_sqrt_s);
  require_positive("threshold_start", threshold_start);
  require_positive("threshold_end", threshold_end);
  if (threshold_end > threshold_start) throw bad_option("threshold_end", threshold_end, "<= threshold_start");
  require_rate("threshold_decay", threshold_decay);
  require_positive("regenerate_spread_fraction", regenerate_spread_fraction);
  require_positive("regenerate_sigma_xy_min_m", regenerate_sigma_xy_min_m);
  require_positive("regenerate_sigma_heading_min_rad", regenerate_sigma_heading_min_rad);
  if (!(regenerate_sigma_xy_max_m >= regenerate_sigma_xy_min_m) || !std::isfinite(regenerate_sigma_xy_max_m))
    throw bad_option("regenerate_sigma_xy_max_m", regenerate_sigma_xy_max_m, ">= regenerate_sigma_xy_min_m");
  if (!(regenerate_sigma_heading_max_rad >= regenerate_sigma_heading_min_rad) ||
      !std::isfinite(regenerate_sigma_heading_max_rad))
    throw bad_option("regenerate_sigma_heading_max_rad", regenerate_sigma_heading_max_rad,
                     ">= regenerate_sigma_heading_min_rad");
  if (!(global_search_covariance_scale >= 1.0) || !std::isfinite(global_search_covariance_scale))
    throw bad_option("global_search_covariance_scale", global_search_covariance_scale, ">= 1 and finite");
  require_positive("convergence_spread_xy_m", convergence_spread_xy_m);
  require_positive("convergence_spread_heading_rad", convergence_spread_heading_rad);
  require_rate("resample_ess_fraction", resample_ess_fraction);
  require_nonnegative("roughening_sigma_xy_m", roughening_sigma_xy_m);
  require_nonnegative("roughening_sigma_heading_rad", roughening_sigma_heading_rad);
  kidnap.validate();
  pause_recovery.validate();
  range_bias.validate();
  turn_rate_calibration.validate();
  ambiguity.validate();
  candidates.validate();
  evidence.validate();
}

std::string ParticleFilterSummary::brief() const {
  return fmt::format(
      "{}, mode {}, N {}, ESS {:.0f} ({:.0f}%), spread {:.3f} m / {:.3f} rad, updates {}, global iterations {}, "
      "resamplings {}, kidnaps {}, matched {}, quality {:.2f}/{:.2f}, {:.2f} ms/update",
      to_string(state), to_string(mode), particle_count, ess, 100.0 * ess_fraction, spread_xy_m, spread_heading_rad, updates,
      global_search_iterations, resamplings, kidnaps, last_matched, quality_fast, quality_slow,
      1e3 * mean_update_time_s());
}

ParticleFilter::ParticleFilter(const LandmarkMap& map, ParticleFilterOptions options)
    : options_(validated(options)),
      likelihood_(map, options_.likelihood, options_.index_cell_size_m),
      rng_(derive_seed(options_.seed, "particle_filter")),
      motion_seed_(derive_seed(options_.seed, "motion")),
      kidnap_(options_.kidnap),
      pause_(options_.pause_recovery),
      range_bias_(options_.range_bias),
      turn_rate_(options_.turn_rate_calibration, options_.omega_scale_mean),
      ambiguity_(map, options_.ambiguity, derive_seed(options_.seed, "ambiguity_shadows"), shadow_motion(options_)),
      candidates_(map, search_options(options_)),
      submap_(options_.candidates.submap) {}

// --- Initialization -------------------------------------------------------------------------------

void ParticleFilter::resize(std::size_t n) {
  x_.assign(n, 0.0);
  y_.assign(n, 0.0);
  theta_.assign(n, 0.0);
  omega_scale_.assign(n, options_.omega_scale_mean);
  log_weight_.assign(n, 0.0);
  log_likelihood_.assign(n, 0.0);
}

void ParticleFilter::initialize_uniform(const AreaOfInterest& a) {
  for (double v : {a.x_min, a.x_max, a.y_min, a.y_max, a.heading_min_rad, a.heading_max_rad}) {
    if (!std::isfinite(v)) throw InputError("area of interest: non-finite bound");
  }
  if (!(a.x_min < a.x_max) || !(a.y_min < a.y_max) || !(a.heading_min_rad <= a.heading_max_rad))
    throw InputError(fmt::format("area of interest is empty: x [{}, {}], y [{}, {}], heading [{}, {}]", a.x_min,
                                 a.x_max, a.y_min, a.y_max, a.heading_min_rad, a.heading_max_rad));
  const std::size_t n = options_.global_particle_count;
  resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    x_[i] = rng_.uniform(a.x_min, a.x_max);
    y_[i] = rng_.uniform(a.y_min, a.y_max);
    theta_[i] = wrap_angle(rng_.uniform(a.heading_min_rad, a.heading_max_rad));
    if (options_.estimate_omega_scale) omega_scale_[i] = options_.omega_scale_mean + options_.omega_scale_sigma * rng_.normal();
  }
  area_ = a;
  window_ = SearchWindow{a.x_min, a.x_max, a.y_min, a.y_max, 0.5 * (a.heading_min_rad + a.heading_max_rad),
                         0.5 * (a.heading_max_rad - a.heading_min_rad)};
  start_global_search();
}

void ParticleFilter::initialize_around(const PosePrior& prior) {
  if (!std::isfinite(prior.pose.x) || !std::isfinite(prior.pose.y) || !std::isfinite(prior.pose.theta))
    throw InputError("pose prior: non-finite pose");
  if (!(prior.sigma_xy_m > 0.0) || !std::isfinite(prior.sigma_xy_m))
    throw InputError(fmt::format("pose prior: sigma_xy_m = {} (must be > 0 and finite)", prior.sigma_xy_m));
  if (!(prior.sigma_heading_rad > 0.0))
    throw InputError(fmt::format("pose prior: sigma_heading_rad = {} (must be > 0)", prior.sigma_heading_rad));
  const std::size_t n = options_.global_particle_count;
  resize(n);
  const bool heading_known = std::isfinite(prior.sigma_heading_rad);
  for (std::size_t i = 0; i < n; ++i) {
    x_[i] = prior.pose.x + prior.sigma_xy_m * rng_.normal();
    y_[i] = prior.pose.y + prior.sigma_xy_m * rng_.normal();
    theta_[i] = heading_known ? wrap_angle(prior.pose.theta + prior.sigma_heading_rad * rng_.normal())
                              : rng_.uniform(-std::numbers::pi, std::numbers::pi);
    if (options_.estimate_omega_scale) omega_scale_[i] = options_.omega_scale_mean + options_.omega_scale_sigma * rng_.normal();
  }
  area_.reset();
  const double r = 4.0 * prior.sigma_xy_m;
  window_ = SearchWindow{prior.pose.x - r, prior.pose.x + r, prior.pose.y - r, prior.pose.y + r, prior.pose.theta,
                         heading_known ? 4.0 * prior.sigma_heading_rad : std::numbers::pi};
  start_global_search();
}

// A new belief: the stages that judge the belief over time start again.
void ParticleFilter::start_global_search() {
  ambiguity_.reset();
  mode_ = FilterMode::global_search;
  state_ = LocalizationState::searching;
  modes_.clear();
  rival_.reset();
  rival_evidence_ = 0.0;
  rival_found_by_search_ = false;
  lead_evidence_ = kInf;
  window_matched_.clear();
  window_nis_.clear();
  window_information_.clear();
  inconsistent_run_ = 0;
  pinned_down_ = false;
  global_iteration_ = 0;
  kidnap_.reset();
  turn_rate_.restart();
  refresh_summary();
}

// --- Predict ----------------------------------------------------------------------------------------

void ParticleFilter::predict(double v_mps, double omega_radps, double dt_s) {
  if (!std::isfinite(v_mps) || !std::isfinite(omega_radps) || !std::isfinite(dt_s)) {
    ++summary_.skipped_predictions;
    return;
  }
  if (dt_s < 0.0) throw InputError(fmt::format("predict: dt = {} s is negative", dt_s));
  predict(arc_increment(v_mps, omega_radps, dt_s), dt_s);  // the arc driven at constant (v, omega)
}

void ParticleFilter::predict(const Pose2& delta_odometry, double dt_s) {
  const Pose2& d = delta_odometry;
  if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.theta) || !std::isfinite(dt_s)) {
    ++summary_.skipped_predictions;
    return;
  }
  if (dt_s < 0.0) throw InputError(fmt::format("predict: dt = {} s is negative", dt_s));
  ++summary_.predictions;
  submap_.move(delta_odometry);
  if (mode_ == FilterMode::uninitialized || x_.empty()) return;
  pause_.on_motion(delta_odometry, dt_s);
  turn_rate_.integrate(delta_odometry, dt_s);
  // Turn-rate calibration: the calibrated turn replaces the raw one; per-particle scales then act
  // relative to omega_scale_mean.
  const bool calibrated = turn_rate_.enabled();
  const Pose2 delta = calibrated ? turn_rate_.calibrated(delta_odometry, dt_s) : delta_odometry;
  ambiguity_.move(delta, dt_s);
  if (rival_) rival_ = *rival_ * delta;
  for (auto& c : last_candidates_) c.pose = c.pose * delta;
  driven_since_converged_m_ += std::hypot(delta.x, delta.y);
  move_particles(delta, dt_s, calibrated ? 1.0 / options_.omega_scale_mean : 1.0);
}

void ParticleFilter::move_particles(const Pose2& delta, double dt_s, double scale_norm) {
  const std::uint64_t step = step_++;
  const std::size_t blocks = (x_.size() + kMotionBlock - 1) / kMotionBlock;
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, blocks, 1),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t b = r.begin(); b < r.end(); ++b) move_block(b, step, delta, dt_s, scale_norm);
      },
      tbb::simple_partitioner());
}

// The particles of one block, with the block's own stream of (step, block).
void ParticleFilter::move_block(std::size_t b, std::uint64_t step, const Pose2& delta, double dt_s,
                                double scale_norm) {
  RandomStream rng(block_seed(motion_seed_, step, b));
  const bool scale = options_.estimate_omega_scale;
  const double walk = options_.omega_scale_walk_per_sqrt_s * std::sqrt(dt_s);
  const std::size_t end = std::min(x_.size(), (b + 1) * kMotionBlock);
  for (std::size_t i = b * kMotionBlock; i < end; ++i) {
    const double s = omega_scale_[i] * scale_norm;
    const double dtheta = delta.theta * s;
    // A scaled turn also turns the chord by half the extra rotation.
    const double extra = 0.5 * (s - 1.0) * delta.theta;
    const double ce = std::cos(extra), se = std::sin(extra);
    const double tx = ce * delta.x - se * delta.y;
    const double ty = se * delta.x + ce * delta.y;
    const double dist = std::hypot(tx, ty);
    const auto var = options_.motion.variances(dist, std::abs(dtheta), dt_s);
    const double ux = dist > 1e-12 ? tx / dist : 1.0;
    const double uy = dist > 1e-12 ? ty / dist : 0.0;
    const double nf = std::sqrt(var.forward_m2) * rng.normal();
    const double nl = std::sqrt(var.lateral_m2) * rng.normal();
    const double nh = std::sqrt(var.heading_rad2) * rng.normal();
    const double mx = tx + nf * ux - nl * uy;
    const double my = ty + nf * uy + nl * ux;
    const double c = std::cos(theta_[i]), sn = std::sin(theta_[i]);
    x_[i] += c * mx - sn * my;
    y_[i] += sn * mx + c * my;
    theta_[i] = wrap_angle(theta_[i] + dtheta + nh);
    if (scale && walk > 0.0) omega_scale_[i] = std::clamp(omega_scale_[i] + walk * rng.normal(), 0.5, 1.5);
  }
}

// --- Update -----------------------------------------------------------------------------------------

UpdateReport ParticleFilter::update(std::span<const LocalLandmark> local_map) {
  if (mode_ == FilterMode::uninitialized)
    throw InputError("particle filter update before initialization",
                     std::nullopt, "call initialize_uniform() or initialize_around() first");
  const auto t0 = std::chrono::steady_clock::now();
  UpdateReport report;
  const PreparedObservations z = prepare(local_map, report);
  submap_.add(local_map);
  if (!z.empty()) {
    // The self-similar alternatives are judged around the estimate before this local map.
    const std::optional<Pose2> estimate_before =
        mode_ == FilterMode::tracking && ambiguity_.active() ? std::optional(estimate().pose) : std::nullopt;
    // recover
    if (pause_.recover(x_, y_, theta_, mode_ == FilterMode::tracking, rng_)) ++summary_.pause_recoveries;
    // candidates (the first global-search iterations)
    if (mode_ == FilterMode::global_search && options_.candidates.enabled &&
        global_iteration_ < options_.candidates.search_iterations)
      seed_candidates(z);
    // weight
    const double predictive = weigh(z, report);
    // monitor
    monitor(z, estimate_before, predictive, report);
    // global search / tracking
    if (mode_ == FilterMode::global_search) {
      global_search_iteration(report);
    } else {
      tracking_step(report);
    }
  }
  // estimate
  estimate_and_learn(z, report);
  summary_.last_update_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary_.total_update_time_s += summary_.last_update_time_s;
  return report;
}

// Usable observations (counted); during the global search with covariances scaled by
// global_search_covariance_scale (a tempered likelihood).
PreparedObservations ParticleFilter::prepare(std::span<const LocalLandmark> local_map,
                                             UpdateReport& report) const {
  report.observations = local_map.size();
  PreparedObservations z = mode_ == FilterMode::global_search ? prepare_for_search(local_map) : likelihood_.prepare(local_map);
  report.used = z.size();
  report.skipped_nonfinite = z.skipped_nonfinite;
  report.skipped_unknown_class = z.skipped_unknown_class;
  return z;
}

PreparedObservations ParticleFilter::prepare_for_search(std::span<const LocalLandmark> local_map) const {
  if (options_.global_search_covariance_scale == 1.0) return likelihood_.prepare(local_map);
  std::vector<LocalLandmark> tempered(local_map.begin(), local_map.end());
  for (auto& o : tempered) {
    o.cov_xx *= options_.global_search_covariance_scale;
    o.cov_xy *= options_.global_search_covariance_scale;
    o.cov_yy *= options_.global_search_covariance_scale;
  }
  return likelihood_.prepare(tempered);
}

// Posterior log-weights; returns log p(z | belief), the predictive likelihood of the local map.
double ParticleFilter::weigh(const PreparedObservations& z, UpdateReport& report) {
  const std::size_t n = x_.size();
  log_likelihood_.resize(n);
  likelihood_.log_likelihoods(z, x_, y_, theta_, log_likelihood_);
  // Predictive likelihood of the local map under the current belief, per observation, relative
  // to "everything is clutter".
  const double prior_norm = log_sum_exp(log_weight_);
  std::vector<double> joint(n);
  for (std::size_t i = 0; i < n; ++i) joint[i] = log_weight_[i] + log_likelihood_[i];
  const double predictive = log_sum_exp(joint) - prior_norm;
  const double count = static_cast<double>(z.size());
  report.quality = (predictive - count * likelihood_.log_floor()) / count;
  // Posterior log-weights, shifted so the best is 0 (bounded; never NaN as every term >= floor).
  double best = -kInf;
  for (std::size_t i = 0; i < n; ++i) best = std::max(best, joint[i]);
  for (std::size_t i = 0; i < n; ++i) log_weight_[i] = joint[i] - best;
  report.ess = effective_sample_size_from_log(log_weight_);
  return predictive;
}

// A self-similar alternative that explains the recent local maps clearly better, or a kidnapped
// robot: a new global search, weighed on this local map.
void ParticleFilter::monitor(const PreparedObservations& z, const std::optional<Pose2>& estimate_before,
                             double predictive, UpdateReport& report) {
  if (estimate_before) {
    if (const auto alternative = ambiguity_.check(z, *estimate_before, predictive, likelihood_)) {
      switch_to_alternative(*alternative);
      report.kidnapped = true;
      weigh(z, report);
    }
  }
  const bool kidnapped = kidnap_.observe(report.quality, mode_ == FilterMode::tracking);
  summary_.quality_fast = kidnap_.quality_fast();
  summary_.quality_slow = kidnap_.quality_slow();
  if (kidnapped) {
    reinitialize();
    report.kidnapped = true;
    weigh(z, report);
  }
}

void ParticleFilter::switch_to_alternative(const Pose2& alternative) {
  const AmbiguityOptions& o = options_.ambiguity;
  const auto area = area_;  // a later kidnap still searches the whole area
  initialize_around(PosePrior{alternative, o.reinit_sigma_xy_m, o.reinit_sigma_heading_rad});
  area_ = area;
  ++summary_.mode_switches;
}

void ParticleFilter::reinitialize() {
  ++summary_.kidnaps;
  if (area_) {
    initialize_uniform(*area_);
  } else {
    initialize_around(PosePrior{estimate_.pose, options_.kidnap.reinit_sigma_xy_m, kInf});
  }
}

// The candidate search's poses seeded into the cloud: seed_fraction of the particles, shared
// equally among the candidates, replace the least likely ones (before the first local map, when
// all are equal, the last ones) and start at the best particle's log-weight; the local map then
// weighs them with the rest.
void ParticleFilter::seed_candidates(const PreparedObservations& z) {
  last_candidates_ = submap_.enabled() ? candidates_.search(prepare_for_search(submap_.landmarks()), likelihood_, window_,
                                                            CandidateSearch::Ranking::given)
                                       : candidates_.search(z, likelihood_, window_);
  if (last_candidates_.empty()) return;
  const CandidateSearchOptions& o = options_.candidates;
  const std::size_t n = x_.size();
  const auto count = std::min(n, static_cast<std::size_t>(std::ceil(o.seed_fraction * static_cast<double>(n))));
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = n - 1 - i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return log_weight_[a] < log_weight_[b]; });
  const double top = *std::max_element(log_weight_.begin(), log_weight_.end());
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = order[k];
    const Pose2& c = last_candidates_[k % last_candidates_.size()].pose;
    x_[i] = c.x + o.seed_sigma_xy_m * rng_.normal();
    y_[i] = c.y + o.seed_sigma_xy_m * rng_.normal();
    theta_[i] = wrap_angle(c.theta + o.seed_sigma_heading_rad * rng_.normal());
    log_weight_[i] = top;
  }
}

// Eliminate below the rising threshold, regenerate around the survivors, until the particles
// gather in one place.
void ParticleFilter::global_search_iteration(UpdateReport& report) {
  eliminate_and_regenerate(report);
  ++global_iteration_;
  ++summary_.global_search_iterations;
  if (global_iteration_ >= options_.min_global_iterations && particles_gathered()) {
    enter_tracking();
    report.converged = true;
  }
}

void ParticleFilter::eliminate_and_regenerate(UpdateReport& report) {
  const std::size_t n = x_.size();
  // The evaluation threshold rises with every iteration: the margin below the best shrinks.
  const double margin = std::max(options_.threshold_end,
                                 options_.threshold_start *
                                     std::pow(options_.threshold_decay, static_cast<double>(global_iteration_)));
  // log_weight_ is shifted so that the best particle has 0.
  std::vector<std::size_t> survivors;
  std::vector<std::size_t> eliminated;
  survivors.reserve(n);
  for (std::size_t i = 0; i < n; ++i) (log_weight_[i] >= -margin ? survivors : eliminated).push_back(i);
  if (eliminated.empty()) return;
  report.eliminated = true;

  // Spread of the survivors sets the scatter of the new particles.
  std::vector<double> w(survivors.size());
  double sw = 0.0, mx = 0.0, my = 0.0, sc = 0.0, ss = 0.0;
  for (std::size_t k = 0; k < survivors.size(); ++k) {
    const std::size_t i = survivors[k];
    w[k] = std::exp(log_weight_[i]);
    sw += w[k];
    mx += w[k] * x_[i];
    my += w[k] * y_[i];
    sc += w[k] * std::cos(theta_[i]);
    ss += w[k] * std::sin(theta_[i]);
  }
  mx /= sw;
  my /= sw;
  const double mean_heading = std::atan2(ss, sc);
  double vxy = 0.0, vh = 0.0;
  for (std::size_t k = 0; k < survivors.size(); ++k) {
    const std::size_t i = survivors[k];
    vxy += w[k] * ((x_[i] - mx) * (x_[i] - mx) + (y_[i] - my) * (y_[i] - my));
    const double dh = wrap_angle(theta_[i] - mean_heading);
    vh += w[k] * dh * dh;
  }
  const double f = options_.regenerate_spread_fraction;
  const double sigma_xy = std::clamp(f * std::sqrt(vxy / sw), options_.regenerate_sigma_xy_min_m,
                                     options_.regenerate_sigma_xy_max_m);
  const double sigma_h = std::clamp(f * std::sqrt(vh / sw), options_.regenerate_sigma_heading_min_rad,
                                    options_.regenerate_sigma_heading_max_rad);

  // New particles around survivors drawn in proportion to their weights; they inherit the
  // parent's evidence (its log-weight) until the next local map judges them.
  const auto parents = resample(w, eliminated.size(), ResamplingScheme::systematic, rng_);
  for (std::size_t k = 0; k < eliminated.size(); ++k) {
    const std::size_t dst = eliminated[k];
    const std::size_t src = survivors[parents[k]];
    x_[dst] = x_[src] + sigma_xy * rng_.normal();
    y_[dst] = y_[src] + sigma_xy * rng_.normal();
    theta_[dst] = wrap_angle(theta_[src] + sigma_h * rng_.normal());
    omega_scale_[dst] = omega_scale_[src];
    log_weight_[dst] = log_weight_[src];
  }
}

bool ParticleFilter::particles_gathered() const {
  const PoseEstimate e = estimate();
  const double spread_xy = std::sqrt(std::max(0.0, e.covariance(0, 0) + e.covariance(1, 1)));
  const double spread_h = std::sqrt(std::max(0.0, e.covariance(2, 2)));
  return spread_xy < options_.convergence_spread_xy_m && spread_h < options_.convergence_spread_heading_rad;
}

void ParticleFilter::enter_tracking() {
  // The rival: the strongest other place the search saw, the cloud's second mode or a candidate
  // (moved with the odometry since its search), else the estimate's image in a self-similar map;
  // scored against the estimate from now on.
  cluster_modes();
  const Pose2 here = estimate().pose;
  const auto distinct = [&](const Pose2& p) {
    return std::hypot(p.x - here.x, p.y - here.y) > options_.evidence.mode_radius_m;
  };
  rival_.reset();
  for (std::size_t k = 1; k < modes_.size() && !rival_; ++k)
    if (distinct(modes_[k].pose)) rival_ = modes_[k].pose;
  for (const auto& c : last_candidates_)
    if (!rival_ && distinct(c.pose)) rival_ = c.pose;
  // A self-similar map (find_self_similarities): the estimate's strongest image is the rival, so
  // the state stays ambiguous until the motion shows the two apart. When the ambiguity check
  // tracks each image with a cloud of its own (shadow particles), those are the rivals (judge).
  if (!tracked_images())
    for (const Pose2& t : ambiguity_.self_similarities())
      if (!rival_ && distinct(t * here)) rival_ = t * here;
  rival_evidence_ = 0.0;
  rival_found_by_search_ = false;
  resample_to(options_.tracking_particle_count, ResamplingScheme::systematic, false);
  mode_ = FilterMode::tracking;
  kidnap_.reset();
  ++summary_.convergences;
}

// Tracking: resample on a low effective sample size.
void ParticleFilter::tracking_step(UpdateReport& report) {
  if (effective_sample_size_from_log(log_weight_) < options_.resample_ess_fraction * static_cast<double>(x_.size())) {
    resample_to(x_.size(), options_.resampling, true);
    report.resampled = true;
  }
}

void ParticleFilter::resample_to(std::size_t count, ResamplingScheme scheme, bool roughen) {
  const std::vector<double> w = normalized_weights();
  const auto parents = resample(w, count, scheme, rng_);
  std::vector<double> nx(count), ny(count), nt(count), ns(count);
  const double rxy = roughen ? options_.roughening_sigma_xy_m : 0.0;
  const double rh = roughen ? options_.roughening_sigma_heading_rad : 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t p = parents[k];
    nx[k] = x_[p];
    ny[k] = y_[p];
    nt[k] = theta_[p];
    ns[k] = omega_scale_[p];
    if (rxy > 0.0) {
      nx[k] += rxy * rng_.normal();
      ny[k] += rxy * rng_.normal();
    }
    if (rh > 0.0) nt[k] = wrap_angle(nt[k] + rh * rng_.normal());
  }
  x_ = std::move(nx);
  y_ = std::move(ny);
  theta_ = std::move(nt);
  omega_scale_ = std::move(ns);
  log_weight_.assign(count, 0.0);
  log_likelihood_.assign(count, 0.0);
  ++summary_.resamplings;
}

// The estimate after the update; at it (after a local map) the stages learn: the next pause
// starts here, the turn-rate calibration takes a heading sample, the range bias learns.
void ParticleFilter::estimate_and_learn(const PreparedObservations& z, UpdateReport& report) {
  refresh_summary();
  if (!z.empty()) {
    const bool tracking = mode_ == FilterMode::tracking;
    const bool new_belief = report.converged || report.kidnapped;
    const Pose2& pose = estimate_.pose;
    pause_.on_update(pose, tracking);
    if (turn_rate_.update(new_belief, tracking, pose.theta, summary_.spread_heading_rad))
      ++summary_.turn_rate_calibration_samples;
    if (tracking && !new_belief) range_bias_.learn(z, pose, summary_.spread_xy_m, likelihood_);
    judge(z, report);
  } else if (mode_ == FilterMode::tracking) {
    // A local map without usable sightings is no evidence: it enters the consistency window as a
    // miss, so that after `evidence.window` of them the estimate is no longer called converged
    // (dead reckoning alone), without counting towards lost_after (seeing nothing is not a misfit).
    const EvidenceOptions& o = options_.evidence;
    remember_fit(0.0, 0, 0.0, PoseInformation{}, estimate_.pose);
    if (std::all_of(window_matched_.begin(), window_matched_.end(), [](double m) { return m == 0.0; }) &&
        window_matched_.size() >= o.window) {
      if (state_ == LocalizationState::converged) state_ = LocalizationState::searching;
      pinned_down_ = false;  // dead reckoning alone for a window: pinned down afresh by what comes
    }
  }
  report.ess = summary_.ess;
  report.mode = mode_;
  report.state = state_;
  summary_.state = state_;
  summary_.rival_evidence = std::isfinite(lead_evidence_) ? lead_evidence_ : 0.0;
  estimate_.state = state_;
  estimate_.confident = confident();
  summary_.observations_used += report.used;
  summary_.observations_nonfinite += report.skipped_nonfinite;
  summary_.observations_unknown_class += report.skipped_unknown_class;
  summary_.last_matched = report.matched;
  ++summary_.updates;
}

// The evidence's verdict on this local map (see LocalizationState): consistency at the estimate
// over the window, the rival's log-likelihood ratio while tracking, the cloud's modes during the
// search; an estimate that stopped fitting for lost_after maps starts a search over the area
// reachable since the last converged estimate.
void ParticleFilter::judge(const PreparedObservations& z, UpdateReport& report) {
  const EvidenceOptions& o = options_.evidence;
  const Pose2 pose = estimate_.pose;
  const auto fit = likelihood_.consistency(z, pose.x, pose.y, pose.theta);
  report.matched = fit.matched;
  report.matched_fraction = static_cast<double>(fit.matched) / static_cast<double>(z.size());
  report.mean_nis = fit.mean_nis;
  const bool fits = report.matched_fraction >= o.min_matched_fraction && fit.matched > 0 && fit.mean_nis <= o.max_mean_nis;
  remember_fit(report.matched_fraction, fit.matched, fit.mean_nis, fit.information, pose);
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  };
  const bool consistent = mean(window_matched_) >= o.min_matched_fraction && mean(window_nis_) <= o.max_mean_nis;

  if (mode_ != FilterMode::tracking) {
    cluster_modes();
    const auto plausible = std::count_if(modes_.begin(), modes_.end(),
                                         [&](const BeliefMode& m) { return m.mass >= o.min_mode_mass; });
    state_ = plausible >= 2 ? LocalizationState::ambiguous : LocalizationState::searching;
    return;
  }
  std::optional<PoseInformation> submap_information;
  if (searches_submap()) {
    // The submap holds the last metres of driving: the estimate against the best other place the
    // search finds anywhere in the area on it, afresh on every local map (not accumulated: the
    // submap already is the recent evidence).
    submap_information = judge_on_submap(pose).information;
  } else {
    // No rival from the search's cloud or candidates (a cloud gathers on one of several equal
    // places: a lattice, two alike landmarks) and none tracked: with require_evidence the best
    // other place a search of the whole area finds on this local map, until there is one.
    if (!rival_ && o.require_evidence && !tracked_images()) find_rival(z, pose);
  }
  if (!searches_submap() && rival_) {
    const Pose2 main = CandidateSearch::refine(z, likelihood_, pose, 2);
    rival_ = CandidateSearch::refine(z, likelihood_, *rival_, 2);
    rival_evidence_ += likelihood_.log_likelihood(z, main.x, main.y, main.theta) -
                       likelihood_.log_likelihood(z, rival_->x, rival_->y, rival_->theta);
  }
  modes_.assign(1, BeliefMode{pose, 1.0});
  if (rival_) modes_.push_back(BeliefMode{*rival_, 0.0});
  // The estimate over its strongest rival [nats]: the rival place's ratio and each tracked
  // self-similar alternative's that is a place of its own (the monitor's evidence is the
  // alternative's over the estimate, with its forgetting; a cloud that has drifted onto the
  // estimate is no rival).
  double lead = rival_ ? rival_evidence_ : kInf;
  if (tracked_images()) {
    const auto evidence = ambiguity_.evidence();
    for (std::size_t h = 0; h < evidence.size(); ++h) {
      const Pose2 alternative = ambiguity_.alternative(h, pose);
      if (same_place(alternative, pose, o.mode_radius_m)) continue;
      lead = std::min(lead, -evidence[h]);
      modes_.push_back(BeliefMode{alternative, 0.0});
    }
  }
  lead_evidence_ = lead;
  inconsistent_run_ = fits ? 0 : inconsistent_run_ + 1;
  // The rival explains the maps clearly better: it takes over (with require_evidence; else the
  // AmbiguityMonitor alone switches, as before the evidence state). Not the submap's rival: a
  // best-of-the-whole-area place found afresh on every local map beats the truth now and then by
  // chance (Mars rocks: by 10-15 nats on a submap of 40 rocks), so it only keeps the state
  // ambiguous; a wrong estimate is left when its sightings stop fitting (lost_after). (Taking
  // over while the estimate's sightings do not fit was tried: converged on wrong poses for up to
  // 7.6 s on the Mars sweep, none without; so was taking over until the first convergence after
  // a search: 17 of 20 fixed, faster, but seed 2 left the truth for a chance place at 2 s and was
  // converged 130 m off for 4.6 s.)
  if (o.require_evidence && rival_ && !searches_submap() && !rival_found_by_search_ &&
      rival_evidence_ < -o.min_log_ratio) {
    switch_to_alternative(*rival_);
    report.kidnapped = true;
    refresh_summary();
    return;
  }
  if (o.lost_after > 0 && inconsistent_run_ >= o.lost_after) {
    ++summary_.lost;
    report.kidnapped = true;
    if (last_converged_) {
      const double r = driven_since_converged_m_ + o.reachable_margin_m;
      AreaOfInterest reach{last_converged_->x - r, last_converged_->x + r, last_converged_->y - r, last_converged_->y + r};
      if (area_) {
        reach.x_min = std::max(reach.x_min, area_->x_min);
        reach.x_max = std::min(reach.x_max, area_->x_max);
        reach.y_min = std::max(reach.y_min, area_->y_min);
        reach.y_max = std::min(reach.y_max, area_->y_max);
        reach.heading_min_rad = area_->heading_min_rad;
        reach.heading_max_rad = area_->heading_max_rad;
        if (!(reach.x_min < reach.x_max) || !(reach.y_min < reach.y_max)) reach = *area_;
      }
      const auto area = area_;
      initialize_uniform(reach);
      area_ = area;
    } else {
      reinitialize();
    }
    refresh_summary();
    return;
  }
  // Pinned down once since the search, the odometry carries it (a stretch of single sightings
  // does not undo it; seeing nothing for evidence.window local maps does, above).
  pinned_down_ = pinned_down_ || pins_down(submap_information ? *submap_information : window_information(pose));
  if (!consistent) {
    state_ = LocalizationState::searching;
  } else if (lead < o.min_log_ratio || !pinned_down_) {
    state_ = LocalizationState::ambiguous;
  } else {
    state_ = LocalizationState::converged;
    last_converged_ = pose;
    driven_since_converged_m_ = 0.0;
  }
}

// One local map's fit into the consistency window (the last evidence.window); no match counts as
// twice the NIS limit; with the pose information of its matches at the estimate then.
void ParticleFilter::remember_fit(double matched_fraction, std::size_t matched, double mean_nis,
                                  const PoseInformation& information, const Pose2& pose) {
  const EvidenceOptions& o = options_.evidence;
  window_matched_.push_back(matched_fraction);
  window_nis_.push_back(matched > 0 ? mean_nis : 2.0 * o.max_mean_nis);
  window_information_.push_back({information, pose});
  if (window_matched_.size() > o.window) {
    window_matched_.erase(window_matched_.begin());
    window_nis_.erase(window_nis_.begin());
    window_information_.erase(window_information_.begin());
  }
}

// The window's local maps' information about the estimate `pose` now, each moved from the estimate
// it was gathered at (the robot's motion since then, as the estimates say).
PoseInformation ParticleFilter::window_information(const Pose2& pose) const {
  PoseInformation sum;
  for (const auto& [information, at] : window_information_) sum += information.moved(at, pose);
  return sum;
}

// The information pins the pose down to one place: 2 sigma within mode_radius_m and
// kSamePlaceHeadingRad. One landmark never does (a turn about it fits as well), nor do landmarks
// seen from far along one line; the same landmark seen from several places of the window does.
bool ParticleFilter::pins_down(const PoseInformation& information) const {
  const PoseInformation::Sigmas s = information.sigmas();
  return 2.0 * s.xy_m <= options_.evidence.mode_radius_m && 2.0 * s.heading_rad <= kSamePlaceHeadingRad;
}

bool ParticleFilter::searches_submap() const { return options_.candidates.enabled && submap_.enabled(); }

// The rival on the submap: the best other place of a search over the whole area on it (best_rival),
// its evidence the submap's log-likelihood ratio at the estimate (refined) over it; returns how
// the submap's matches at the estimate fit and pin it down.
LandmarkLikelihood::Consistency ParticleFilter::judge_on_submap(const Pose2& pose) {
  const PreparedObservations zs = likelihood_.prepare(submap_.landmarks());
  rival_.reset();
  if (zs.empty()) return {};
  const Pose2 main = CandidateSearch::refine(zs, likelihood_, pose, 2);
  last_candidates_ = best_rival(zs, main, CandidateSearch::Ranking::given);
  return likelihood_.consistency(zs, main.x, main.y, main.theta);
}

// With require_evidence and no rival known: the best other place of a search of the whole area on
// this local map (evidence from now on, as a rival from the global search). Like the submap's
// rival it keeps the state ambiguous but never takes over: picked as the best of the whole area
// on one local map, it is a chance fit now and then. (With the take-over, global_bench's uniform
// search found the dense 1 km stand in 6 local maps, where it now finds none in 20, but on sparse
// rocks over 1 km it was confident and wrong on 32 local maps; without it on none.)
void ParticleFilter::find_rival(const PreparedObservations& z, const Pose2& pose) {
  (void)best_rival(z, CandidateSearch::refine(z, likelihood_, pose, 2), CandidateSearch::Ranking::precision);
  if (rival_) rival_evidence_ = 0.0;
  rival_found_by_search_ = rival_.has_value();
}

// rival_: the best candidate of a search over the whole area on `z` that is a place of its own
// (not the same_place as `main`), rival_evidence_ the log-likelihood ratio of `z` at `main` over
// it; no such candidate, no rival. Returns the search's candidates.
std::vector<PoseCandidate> ParticleFilter::best_rival(const PreparedObservations& z, const Pose2& main,
                                                      CandidateSearch::Ranking ranking) {
  SearchWindow w = window_;
  if (area_) {
    w.x_min = area_->x_min, w.x_max = area_->x_max, w.y_min = area_->y_min, w.y_max = area_->y_max;
  }
  std::vector<PoseCandidate> found = candidates_.search(z, likelihood_, w, ranking);
  const double main_ll = likelihood_.log_likelihood(z, main.x, main.y, main.theta);
  for (const PoseCandidate& c : found) {
    if (same_place(c.pose, main, options_.evidence.mode_radius_m)) continue;
    rival_ = c.pose;
    rival_evidence_ = main_ll - c.log_likelihood;
    break;
  }
  return found;
}

// The cloud's places: particles by weight (the heaviest 4096), each joining the first mode whose
// first particle is within mode_radius_m, at most 32 modes; heaviest first.
void ParticleFilter::cluster_modes() {
  constexpr std::size_t kTop = 4096, kMaxModes = 32;
  modes_.clear();
  const std::size_t n = x_.size();
  if (n == 0) return;
  const std::vector<double> w = normalized_weights();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  const auto heavier = [&](std::size_t a, std::size_t b) { return w[a] != w[b] ? w[a] > w[b] : a < b; };
  const std::size_t top = std::min(n, kTop);
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(top), order.end(), heavier);
  struct Acc {
    double x0, y0, sw, sx, sy, sc, ss;
  };
  std::vector<Acc> acc;
  const double r2 = options_.evidence.mode_radius_m * options_.evidence.mode_radius_m;
  for (std::size_t k = 0; k < top; ++k) {
    const std::size_t i = order[k];
    Acc* into = nullptr;
    for (auto& a : acc) {
      if ((x_[i] - a.x0) * (x_[i] - a.x0) + (y_[i] - a.y0) * (y_[i] - a.y0) <= r2) {
        into = &a;
        break;
      }
    }
    if (!into) {
      if (acc.size() >= kMaxModes) continue;
      acc.push_back({x_[i], y_[i], 0, 0, 0, 0, 0});
      into = &acc.back();
    }
    into->sw += w[i];
    into->sx += w[i] * x_[i];
    into->sy += w[i] * y_[i];
    into->sc += w[i] * std::cos(theta_[i]);
    into->ss += w[i] * std::sin(theta_[i]);
  }
  for (const auto& a : acc)
    if (a.sw > 0.0) modes_.push_back(BeliefMode{Pose2{a.sx / a.sw, a.sy / a.sw, std::atan2(a.ss, a.sc)}, a.sw});
  std::stable_sort(modes_.begin(), modes_.end(), [](const BeliefMode& a, const BeliefMode& b) { return a.mass > b.mass; });
}

// --- Estimate ---------------------------------------------------------------------------------------

std::vector<double> ParticleFilter::normalized_weights() const {
  const std::size_t n = log_weight_.size();
  std::vector<double> w(n, n ? 1.0 / static_cast<double>(n) : 0.0);
  const double lse = log_sum_exp(log_weight_);
  if (!std::isfinite(lse)) return w;  // all -inf: uniform (cannot happen with a clutter floor)
  for (std::size_t i = 0; i < n; ++i) w[i] = std::exp(log_weight_[i] - lse);
  return w;
}

bool ParticleFilter::tracked_images() const {
  return ambiguity_.active() && options_.ambiguity.shadow_particles > 0;
}

bool ParticleFilter::confident() const {
  return options_.evidence.require_evidence ? state_ == LocalizationState::converged : mode_ == FilterMode::tracking;
}

PoseEstimate ParticleFilter::estimate() const {
  PoseEstimate e;
  e.mode = mode_;
  e.state = state_;
  e.confident = confident();
  const std::size_t n = x_.size();
  if (n == 0) {
    e.covariance = Mat3::Zero();
    e.covariance.diagonal().setConstant(kInf);  // no particles: unknown (never NaN)
    return e;
  }
  const std::vector<double> w = normalized_weights();
  double mx = 0.0, my = 0.0, sc = 0.0, ss = 0.0, ms = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += w[i] * x_[i];
    my += w[i] * y_[i];
    sc += w[i] * std::cos(theta_[i]);
    ss += w[i] * std::sin(theta_[i]);
    ms += w[i] * omega_scale_[i];
  }
  const double heading = (sc == 0.0 && ss == 0.0) ? 0.0 : std::atan2(ss, sc);
  Mat3 cov = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d(x_[i] - mx, y_[i] - my, wrap_angle(theta_[i] - heading));
    cov += w[i] * d * d.transpose();
  }
  e.pose = Pose2{mx, my, wrap_angle(heading)};
  e.covariance = cov;
  e.omega_scale = ms;
  if (turn_rate_.enabled()) {
    e.omega_scale = ms / options_.omega_scale_mean * turn_rate_.scale();
    e.omega_bias_radps = turn_rate_.bias_radps();
  }
  return e;
}

void ParticleFilter::refresh_summary() {
  estimate_ = estimate();
  summary_.mode = mode_;
  summary_.particle_count = x_.size();
  summary_.ess = effective_sample_size_from_log(log_weight_);
  summary_.ess_fraction = x_.empty() ? 0.0 : summary_.ess / static_cast<double>(x_.size());
  summary_.spread_xy_m = std::sqrt(std::max(0.0, estimate_.covariance(0, 0) + estimate_.covariance(1, 1)));
  summary_.spread_heading_rad = std::sqrt(std::max(0.0, estimate_.covariance(2, 2)));
}

}  // namespace vtb::localization
