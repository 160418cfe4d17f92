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

InputError bad_option(const char* field, double value, const char* rule) {
  return InputError(fmt::format("particle filter option {} = {} (must be {})", field, value, rule));
}

const ParticleFilterOptions& validated(const ParticleFilterOptions& options, const LandmarkMap& map) {
  options.validate();
  if (map.empty()) throw InputError("the particle filter needs a non-empty global landmark map");
  return options;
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

void ParticleFilterOptions::validate() const {
  if (global_particle_count == 0) throw InputError("particle filter option global_particle_count = 0 (must be > 0)");
  if (tracking_particle_count == 0) throw InputError("particle filter option tracking_particle_count = 0 (must be > 0)");
  likelihood.validate();
  auto nonneg = [](const char* f, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw bad_option(f, v, ">= 0 and finite");
  };
  auto positive = [](const char* f, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) throw bad_option(f, v, "> 0 and finite");
  };
  nonneg("index_cell_size_m", index_cell_size_m);
  nonneg("motion.forward_var_per_m", motion.forward_var_per_m);
  nonneg("motion.forward_var_per_rad", motion.forward_var_per_rad);
  nonneg("motion.lateral_var_per_m", motion.lateral_var_per_m);
  nonneg("motion.heading_var_per_rad", motion.heading_var_per_rad);
  nonneg("motion.heading_var_per_m", motion.heading_var_per_m);
  nonneg("motion.xy_var_per_s", motion.xy_var_per_s);
  nonneg("motion.heading_var_per_s", motion.heading_var_per_s);
  positive("omega_scale_mean", omega_scale_mean);
  nonneg("omega_scale_sigma", omega_scale_sigma);
  nonneg("omega_scale_walk_per_sqrt_s", omega_scale_walk_per_sqrt_s);
  positive("threshold_start", threshold_start);
  positive("threshold_end", threshold_end);
  if (threshold_end > threshold_start) throw bad_option("threshold_end", threshold_end, "<= threshold_start");
  if (!(threshold_decay > 0.0 && threshold_decay <= 1.0)) throw bad_option("threshold_decay", threshold_decay, "in (0, 1]");
  positive("regenerate_spread_fraction", regenerate_spread_fraction);
  positive("regenerate_sigma_xy_min_m", regenerate_sigma_xy_min_m);
  positive("regenerate_sigma_heading_min_rad", regenerate_sigma_heading_min_rad);
  if (!(regenerate_sigma_xy_max_m >= regenerate_sigma_xy_min_m) || !std::isfinite(regenerate_sigma_xy_max_m))
    throw bad_option("regenerate_sigma_xy_max_m", regenerate_sigma_xy_max_m, ">= regenerate_sigma_xy_min_m");
  if (!(regenerate_sigma_heading_max_rad >= regenerate_sigma_heading_min_rad) ||
      !std::isfinite(regenerate_sigma_heading_max_rad))
    throw bad_option("regenerate_sigma_heading_max_rad", regenerate_sigma_heading_max_rad,
                     ">= regenerate_sigma_heading_min_rad");
  if (!(global_search_covariance_scale >= 1.0) || !std::isfinite(global_search_covariance_scale))
    throw bad_option("global_search_covariance_scale", global_search_covariance_scale, ">= 1 and finite");
  positive("convergence_spread_xy_m", convergence_spread_xy_m);
  positive("convergence_spread_heading_rad", convergence_spread_heading_rad);
  if (!(resample_ess_fraction > 0.0 && resample_ess_fraction <= 1.0))
    throw bad_option("resample_ess_fraction", resample_ess_fraction, "in (0, 1]");
  nonneg("roughening_sigma_xy_m", roughening_sigma_xy_m);
  nonneg("roughening_sigma_heading_rad", roughening_sigma_heading_rad);
  if (!(quality_fast_rate > 0.0 && quality_fast_rate <= 1.0))
    throw bad_option("quality_fast_rate", quality_fast_rate, "in (0, 1]");
  if (!(quality_slow_rate > 0.0 && quality_slow_rate <= quality_fast_rate))
    throw bad_option("quality_slow_rate", quality_slow_rate, "in (0, quality_fast_rate]");
  if (!std::isfinite(kidnap_min_quality)) throw bad_option("kidnap_min_quality", kidnap_min_quality, "finite");
  nonneg("kidnap_drop", kidnap_drop);
  if (kidnap_patience == 0) throw InputError("particle filter option kidnap_patience = 0 (must be > 0)");
  positive("reinit_sigma_xy_m", reinit_sigma_xy_m);
  if (!(range_bias.gain > 0.0 && range_bias.gain <= 1.0)) throw bad_option("range_bias.gain", range_bias.gain, "in (0, 1]");
  nonneg("range_bias.max_abs_m", range_bias.max_abs_m);
  positive("range_bias.max_spread_m", range_bias.max_spread_m);
  positive("range_bias.max_residual_m", range_bias.max_residual_m);
  positive("range_bias.min_ratio", range_bias.min_ratio);
  const OmegaCalibrationOptions& oc = omega_calibration;
  positive("omega_calibration.min_turn_rad", oc.min_turn_rad);
  positive("omega_calibration.max_interval_s", oc.max_interval_s);
  positive("omega_calibration.max_heading_spread_rad", oc.max_heading_spread_rad);
  positive("omega_calibration.measurement_sigma_rad", oc.measurement_sigma_rad);
  positive("omega_calibration.prior_scale_sigma", oc.prior_scale_sigma);
  positive("omega_calibration.prior_bias_sigma_radps", oc.prior_bias_sigma_radps);
  if (!(oc.forgetting > 0.0 && oc.forgetting <= 1.0))
    throw bad_option("omega_calibration.forgetting", oc.forgetting, "in (0, 1]");
  positive("omega_calibration.max_innovation_rad", oc.max_innovation_rad);
  positive("omega_calibration.max_scale_change", oc.max_scale_change);
  positive("omega_calibration.max_abs_bias_radps", oc.max_abs_bias_radps);
  const PauseRecoveryOptions& pr = pause_recovery;
  nonneg("pause_recovery.min_pause_s", pr.min_pause_s);
  nonneg("pause_recovery.sigma_heading_per_s", pr.sigma_heading_per_s);
  nonneg("pause_recovery.max_sigma_heading_rad", pr.max_sigma_heading_rad);
  nonneg("pause_recovery.sigma_xy_per_m", pr.sigma_xy_per_m);
  nonneg("pause_recovery.max_sigma_xy_m", pr.max_sigma_xy_m);
  if (!(pr.fraction >= 0.0 && pr.fraction <= 1.0)) throw bad_option("pause_recovery.fraction", pr.fraction, "in [0, 1]");
}

std::string FilterStatistics::brief() const {
  return fmt::format(
      "mode {}, N {}, ESS {:.0f} ({:.0f}%), spread {:.3f} m / {:.3f} rad, updates {}, global iterations {}, "
      "resamplings {}, kidnaps {}, matched {}, quality {:.2f}/{:.2f}, {:.2f} ms/update",
      to_string(mode), particle_count, ess, 100.0 * ess_fraction, spread_xy_m, spread_heading_rad, updates,
      global_search_iterations, resamplings, kidnaps, last_matched, quality_fast, quality_slow,
      1e3 * mean_update_time_s());
}

ParticleFilter::ParticleFilter(const LandmarkMap& map, ParticleFilterOptions options)
    : options_(validated(options, map)),
      likelihood_(map, options_.likelihood, options_.index_cell_size_m),
      rng_(derive_seed(options_.seed, "particle_filter")),
      motion_seed_(derive_seed(options_.seed, "motion")),
      shadow_rng_(derive_seed(options_.seed, "ambiguity_shadows")) {
  if (options_.ambiguity.check) find_self_similarities(map);
  alternative_evidence_.assign(self_similar_.size(), 0.0);
  omega_cal_scale_ = options_.omega_scale_mean;
  omega_cal_bias_ = 0.0;
  const OmegaCalibrationOptions& oc = options_.omega_calibration;
  omega_cal_p_[0] = oc.prior_scale_sigma * oc.prior_scale_sigma;
  omega_cal_p_[1] = 0.0;
  omega_cal_p_[2] = oc.prior_bias_sigma_radps * oc.prior_bias_sigma_radps;
}

void ParticleFilter::calibrate_omega(bool restart) {
  const OmegaCalibrationOptions& o = options_.omega_calibration;
  if (restart || mode_ != FilterMode::tracking) {
    omega_anchor_valid_ = false;
    return;
  }
  if (!(stats_.spread_heading_rad < o.max_heading_spread_rad)) return;
  const double heading = estimate_.pose.theta;
  if (omega_anchor_valid_ && std::abs(omega_acc_turn_) < o.min_turn_rad && omega_acc_time_ < o.max_interval_s) return;
  if (omega_anchor_valid_) {
    // Heading change = scale * turn + bias * time (+ noise): one Kalman / RLS step.
    const double h0 = omega_acc_turn_, h1 = omega_acc_time_;
    const double predicted = omega_cal_scale_ * h0 + omega_cal_bias_ * h1;
    const double innovation = wrap_angle(wrap_angle(heading - omega_anchor_heading_) - predicted);
    if (std::abs(innovation) < o.max_innovation_rad) {
      double& pss = omega_cal_p_[0];
      double& psb = omega_cal_p_[1];
      double& pbb = omega_cal_p_[2];
      pss /= o.forgetting;
      psb /= o.forgetting;
      pbb /= o.forgetting;
      const double ph0 = pss * h0 + psb * h1, ph1 = psb * h0 + pbb * h1;
      const double var = h0 * ph0 + h1 * ph1 + o.measurement_sigma_rad * o.measurement_sigma_rad;
      const double k0 = ph0 / var, k1 = ph1 / var;
      omega_cal_scale_ = std::clamp(omega_cal_scale_ + k0 * innovation, options_.omega_scale_mean - o.max_scale_change,
                                    options_.omega_scale_mean + o.max_scale_change);
      omega_cal_bias_ = std::clamp(omega_cal_bias_ + k1 * innovation, -o.max_abs_bias_radps, o.max_abs_bias_radps);
      pss -= k0 * ph0;
      psb -= k0 * ph1;
      pbb -= k1 * ph1;
      ++stats_.omega_calibration_samples;
    }
  }
  omega_anchor_valid_ = true;
  omega_anchor_heading_ = heading;
  omega_acc_turn_ = 0.0;
  omega_acc_time_ = 0.0;
}

void ParticleFilter::find_self_similarities(const LandmarkMap& map) {
  const AmbiguityOptions& o = options_.ambiguity;
  const auto lms = map.landmarks();
  const std::size_t n = lms.size();
  if (n < 3 || n > o.max_map_size) return;
  const double tol = o.match_tolerance_m;
  // Anchor pair: landmark 0 and the landmark farthest from it.
  std::size_t a = 0, b = 1;
  double dab = 0.0;
  for (std::size_t j = 1; j < n; ++j) {
    const double d = std::hypot(lms[j].x - lms[a].x, lms[j].y - lms[a].y);
    if (d > dab) {
      dab = d;
      b = j;
    }
  }
  if (dab < 2.0 * tol) return;
  struct Candidate {
    Pose2 t;
    std::size_t matched;
    double residual;
  };
  std::vector<Candidate> found;
  const double phi_ab = std::atan2(lms[b].y - lms[a].y, lms[b].x - lms[a].x);
  for (std::size_t k = 0; k < n; ++k) {
    if (lms[k].class_id != lms[a].class_id) continue;
    for (std::size_t l = 0; l < n; ++l) {
      if (l == k || lms[l].class_id != lms[b].class_id) continue;
      const double dkl = std::hypot(lms[l].x - lms[k].x, lms[l].y - lms[k].y);
      if (std::abs(dkl - dab) > tol) continue;
      // T maps a -> k and the direction a->b onto k->l; then least-squares refined on the matches.
      Pose2 t;
      t.theta = wrap_angle(std::atan2(lms[l].y - lms[k].y, lms[l].x - lms[k].x) - phi_ab);
      for (int pass = 0; pass < 2; ++pass) {
        if (pass == 0) {
          const double c = std::cos(t.theta), s = std::sin(t.theta);
          t.x = lms[k].x - (c * lms[a].x - s * lms[a].y);
          t.y = lms[k].y - (s * lms[a].x + c * lms[a].y);
        }
        const double c = std::cos(t.theta), s = std::sin(t.theta);
        std::vector<std::pair<std::size_t, std::size_t>> pairs;
        double res = 0.0;
        bool identity = true;
        for (std::size_t m = 0; m < n; ++m) {
          const double px = t.x + c * lms[m].x - s * lms[m].y;
          const double py = t.y + s * lms[m].x + c * lms[m].y;
          double best = kInf;
          std::size_t bi = 0;
          for (std::size_t q = 0; q < n; ++q) {
            if (lms[q].class_id != lms[m].class_id) continue;
            const double d = std::hypot(lms[q].x - px, lms[q].y - py);
            if (d < best) {
              best = d;
              bi = q;
            }
          }
          if (best < tol) {
            pairs.emplace_back(m, bi);
            res += best * best;
            if (bi != m) identity = false;
          }
        }
        if (identity || static_cast<double>(pairs.size()) < o.min_matched_fraction * static_cast<double>(n)) break;
        if (pass == 1) {
          found.push_back({t, pairs.size(), res});
          break;
        }
        // Procrustes (2-D) on the matched pairs.
        double sx = 0, sy = 0, dx = 0, dy = 0;
        for (auto [m, q] : pairs) {
          sx += lms[m].x;
          sy += lms[m].y;
          dx += lms[q].x;
          dy += lms[q].y;
        }
        const double np = static_cast<double>(pairs.size());
        sx /= np, sy /= np, dx /= np, dy /= np;
        double sxx = 0, sxy = 0;
        for (auto [m, q] : pairs) {
          const double ux = lms[m].x - sx, uy = lms[m].y - sy, vx = lms[q].x - dx, vy = lms[q].y - dy;
          sxx += ux * vx + uy * vy;
          sxy += ux * vy - uy * vx;
        }
        t.theta = std::atan2(sxy, sxx);
        const double c2 = std::cos(t.theta), s2 = std::sin(t.theta);
        t.x = dx - (c2 * sx - s2 * sy);
        t.y = dy - (s2 * sx + c2 * sy);
      }
    }
  }
  std::sort(found.begin(), found.end(), [](const Candidate& p, const Candidate& q) {
    return p.matched != q.matched ? p.matched > q.matched : p.residual < q.residual;
  });
  for (const auto& c : found) {
    bool duplicate = false;
    for (const auto& t : self_similar_)
      duplicate = duplicate || (std::hypot(t.x - c.t.x, t.y - c.t.y) < tol && std::abs(wrap_angle(t.theta - c.t.theta)) < 0.2);
    if (!duplicate) self_similar_.push_back(c.t);
    if (self_similar_.size() >= o.max_hypotheses) break;
  }
}

std::optional<std::size_t> ParticleFilter::check_alternatives(const PreparedObservations& z, const Pose2& prior) {
  const AmbiguityOptions& o = options_.ambiguity;
  std::optional<std::size_t> winner;
  double winner_evidence = o.switch_margin;
  if (o.shadow_particles > 0) {
    shadows_.resize(self_similar_.size());
    for (std::size_t h = 0; h < self_similar_.size(); ++h) {
      Shadow& sh = shadows_[h];
      if (sh.x.empty()) {  // spawn around the transformed estimate
        const Pose2 alt = self_similar_[h] * prior;
        const std::size_t n = o.shadow_particles;
        sh.x.resize(n);
        sh.y.resize(n);
        sh.theta.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          sh.x[i] = alt.x + o.reinit_sigma_xy_m * shadow_rng_.normal();
          sh.y[i] = alt.y + o.reinit_sigma_xy_m * shadow_rng_.normal();
          sh.theta[i] = wrap_angle(alt.theta + o.reinit_sigma_heading_rad * shadow_rng_.normal());
        }
        sh.log_weight.assign(n, 0.0);
        alternative_evidence_[h] = 0.0;
      }
      const std::size_t n = sh.x.size();
      sh.log_likelihood.resize(n);
      likelihood_.log_likelihoods(z, sh.x, sh.y, sh.theta, sh.log_likelihood);
      const double prior_norm = log_sum_exp(sh.log_weight);
      double best = -kInf;
      for (std::size_t i = 0; i < n; ++i) {
        sh.log_weight[i] += sh.log_likelihood[i];
        best = std::max(best, sh.log_weight[i]);
      }
      const double alt_predictive = log_sum_exp(sh.log_weight) - prior_norm;
      for (auto& w : sh.log_weight) w -= best;
      alternative_evidence_[h] = o.forgetting * alternative_evidence_[h] + (alt_predictive - last_predictive_);
      if (effective_sample_size_from_log(sh.log_weight) < 0.5 * static_cast<double>(n)) {
        std::vector<double> w(n);
        const double lse = log_sum_exp(sh.log_weight);
        for (std::size_t i = 0; i < n; ++i) w[i] = std::exp(sh.log_weight[i] - lse);
        const auto parents = resample(w, n, ResamplingScheme::systematic, shadow_rng_);
        Shadow next;
        next.x.resize(n);
        next.y.resize(n);
        next.theta.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          next.x[i] = sh.x[parents[i]] + options_.roughening_sigma_xy_m * shadow_rng_.normal();
          next.y[i] = sh.y[parents[i]] + options_.roughening_sigma_xy_m * shadow_rng_.normal();
          next.theta[i] = wrap_angle(sh.theta[parents[i]] + options_.roughening_sigma_heading_rad * shadow_rng_.normal());
        }
        next.log_weight.assign(n, 0.0);
        sh = std::move(next);
      }
      if (alternative_evidence_[h] > winner_evidence) {
        winner_evidence = alternative_evidence_[h];
        winner = h;
      }
    }
    return winner;
  }
  for (std::size_t h = 0; h < self_similar_.size(); ++h) {
    const Pose2 alt = self_similar_[h] * prior;
    std::vector<double> ll;
    ll.reserve(125);
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j)
        for (int k = -2; k <= 2; ++k)
          ll.push_back(likelihood_.log_likelihood(z, alt.x + i * o.grid_step_m, alt.y + j * o.grid_step_m,
                                                  alt.theta + k * o.grid_step_rad));
    const double alt_predictive = log_sum_exp(ll) - std::log(static_cast<double>(ll.size()));
    alternative_evidence_[h] = o.forgetting * alternative_evidence_[h] + (alt_predictive - last_predictive_);
    if (alternative_evidence_[h] > winner_evidence) {
      winner_evidence = alternative_evidence_[h];
      winner = h;
    }
  }
  return winner;
}

void ParticleFilter::resize(std::size_t n) {
  x_.assign(n, 0.0);
  y_.assign(n, 0.0);
  theta_.assign(n, 0.0);
  omega_scale_.assign(n, options_.omega_scale_mean);
  log_weight_.assign(n, 0.0);
  log_likelihood_.assign(n, 0.0);
}

// --- Initialization -------------------------------------------------------------------------------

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
  alternative_evidence_.assign(self_similar_.size(), 0.0);
  shadows_.assign(self_similar_.size(), Shadow{});
  mode_ = FilterMode::global_search;
  global_iteration_ = 0;
  quality_initialized_ = false;
  low_quality_run_ = 0;
  omega_anchor_valid_ = false;
  refresh_statistics();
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
  alternative_evidence_.assign(self_similar_.size(), 0.0);
  shadows_.assign(self_similar_.size(), Shadow{});
  mode_ = FilterMode::global_search;
  global_iteration_ = 0;
  quality_initialized_ = false;
  low_quality_run_ = 0;
  omega_anchor_valid_ = false;
  refresh_statistics();
}

// --- Predict ----------------------------------------------------------------------------------------

void ParticleFilter::predict(double v_mps, double omega_radps, double dt_s) {
  if (!std::isfinite(v_mps) || !std::isfinite(omega_radps) || !std::isfinite(dt_s)) {
    ++stats_.skipped_predictions;
    return;
  }
  if (dt_s < 0.0) throw InputError(fmt::format("predict: dt = {} s is negative", dt_s));
  // The chord of the arc driven at constant (v, omega).
  const double dtheta = omega_radps * dt_s;
  const double half = 0.5 * dtheta;
  const double chord = std::abs(half) > 1e-9 ? v_mps * dt_s * std::sin(half) / half : v_mps * dt_s;
  predict(Pose2{chord * std::cos(half), chord * std::sin(half), dtheta}, dt_s);
}

void ParticleFilter::predict(const Pose2& delta_in, double dt_s) {
  if (!std::isfinite(delta_in.x) || !std::isfinite(delta_in.y) || !std::isfinite(delta_in.theta) || !std::isfinite(dt_s)) {
    ++stats_.skipped_predictions;
    return;
  }
  if (dt_s < 0.0) throw InputError(fmt::format("predict: dt = {} s is negative", dt_s));
  ++stats_.predictions;
  if (mode_ == FilterMode::uninitialized || x_.empty()) return;
  since_update_s_ += dt_s;
  since_update_m_ += std::hypot(delta_in.x, delta_in.y);
  const std::uint64_t step = step_++;
  const std::size_t n = x_.size();
  const std::size_t blocks = (n + kMotionBlock - 1) / kMotionBlock;
  const MotionNoise& q = options_.motion;
  const bool scale = options_.estimate_omega_scale;
  // Turn-rate calibration: the calibrated turn replaces the raw one (the chord turns by half the
  // difference); per-particle scales then act relative to omega_scale_mean.
  Pose2 delta = delta_in;
  double scale_norm = 1.0;
  if (options_.omega_calibration.estimate) {
    if (omega_anchor_valid_) {
      omega_acc_turn_ += delta_in.theta;
      omega_acc_time_ += dt_s;
    }
    const double turn = omega_cal_scale_ * delta_in.theta + omega_cal_bias_ * dt_s;
    const double extra = 0.5 * (turn - delta_in.theta);
    const double ce = std::cos(extra), se = std::sin(extra);
    delta = Pose2{ce * delta_in.x - se * delta_in.y, se * delta_in.x + ce * delta_in.y, turn};
    scale_norm = 1.0 / options_.omega_scale_mean;
  }
  if (!shadows_.empty()) move_shadows(delta, dt_s);
  const double walk = options_.omega_scale_walk_per_sqrt_s * std::sqrt(dt_s);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, blocks, 1),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t b = r.begin(); b < r.end(); ++b) {
          RandomStream rng(block_seed(motion_seed_, step, b));
          const std::size_t end = std::min(n, (b + 1) * kMotionBlock);
          for (std::size_t i = b * kMotionBlock; i < end; ++i) {
            const double s = omega_scale_[i] * scale_norm;
            const double dtheta = delta.theta * s;
            // A scaled turn also turns the chord by half the extra rotation.
            const double extra = 0.5 * (s - 1.0) * delta.theta;
            const double ce = std::cos(extra), se = std::sin(extra);
            const double tx = ce * delta.x - se * delta.y;
            const double ty = se * delta.x + ce * delta.y;
            const double dist = std::hypot(tx, ty);
            const double turn = std::abs(dtheta);
            const double var_f = q.forward_var_per_m * dist + q.forward_var_per_rad * turn + q.xy_var_per_s * dt_s;
            const double var_l = q.lateral_var_per_m * dist + q.xy_var_per_s * dt_s;
            const double var_h = q.heading_var_per_rad * turn + q.heading_var_per_m * dist + q.heading_var_per_s * dt_s;
            const double ux = dist > 1e-12 ? tx / dist : 1.0;
            const double uy = dist > 1e-12 ? ty / dist : 0.0;
            const double nf = std::sqrt(var_f) * rng.normal();
            const double nl = std::sqrt(var_l) * rng.normal();
            const double nh = std::sqrt(var_h) * rng.normal();
            const double mx = tx + nf * ux - nl * uy;
            const double my = ty + nf * uy + nl * ux;
            const double c = std::cos(theta_[i]), sn = std::sin(theta_[i]);
            x_[i] += c * mx - sn * my;
            y_[i] += sn * mx + c * my;
            theta_[i] = wrap_angle(theta_[i] + dtheta + nh);
            if (scale && walk > 0.0) omega_scale_[i] = std::clamp(omega_scale_[i] + walk * rng.normal(), 0.5, 1.5);
          }
        }
      },
      tbb::simple_partitioner());
}

void ParticleFilter::move_shadows(const Pose2& delta, double dt_s) {
  const MotionNoise& q = options_.motion;
  const double dist = std::hypot(delta.x, delta.y);
  const double turn = std::abs(delta.theta);
  const double sf = std::sqrt(q.forward_var_per_m * dist + q.forward_var_per_rad * turn + q.xy_var_per_s * dt_s);
  const double sl = std::sqrt(q.lateral_var_per_m * dist + q.xy_var_per_s * dt_s);
  const double sh = std::sqrt(q.heading_var_per_rad * turn + q.heading_var_per_m * dist + q.heading_var_per_s * dt_s);
  const double ux = dist > 1e-12 ? delta.x / dist : 1.0;
  const double uy = dist > 1e-12 ? delta.y / dist : 0.0;
  for (Shadow& s : shadows_) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double nf = sf * shadow_rng_.normal();
      const double nl = sl * shadow_rng_.normal();
      const double mx = delta.x + nf * ux - nl * uy;
      const double my = delta.y + nf * uy + nl * ux;
      const double c = std::cos(s.theta[i]), sn = std::sin(s.theta[i]);
      s.x[i] += c * mx - sn * my;
      s.y[i] += sn * mx + c * my;
      s.theta[i] = wrap_angle(s.theta[i] + delta.theta + sh * shadow_rng_.normal());
    }
  }
}

Pose2 ParticleFilter::shadow_mean(const Shadow& s) const {
  const double lse = log_sum_exp(s.log_weight);
  double mx = 0, my = 0, sc = 0, ss = 0;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const double w = std::exp(s.log_weight[i] - lse);
    mx += w * s.x[i];
    my += w * s.y[i];
    sc += w * std::cos(s.theta[i]);
    ss += w * std::sin(s.theta[i]);
  }
  return Pose2{mx, my, std::atan2(ss, sc)};
}

// --- Update -----------------------------------------------------------------------------------------

UpdateReport ParticleFilter::update(std::span<const LandmarkObservation> local_map) {
  if (mode_ == FilterMode::uninitialized)
    throw InputError("particle filter update before initialization",
                     std::nullopt, "call initialize_uniform() or initialize_around() first");
  const auto t0 = std::chrono::steady_clock::now();
  UpdateReport report;
  report.observations = local_map.size();

  // Global search: a tempered likelihood (global_search_covariance_scale).
  std::vector<LandmarkObservation> tempered;
  if (mode_ == FilterMode::global_search && options_.global_search_covariance_scale != 1.0) {
    tempered.assign(local_map.begin(), local_map.end());
    for (auto& o : tempered) {
      o.cov_xx *= options_.global_search_covariance_scale;
      o.cov_xy *= options_.global_search_covariance_scale;
      o.cov_yy *= options_.global_search_covariance_scale;
    }
    local_map = tempered;
  }
  const PreparedObservations z = likelihood_.prepare(local_map);
  report.used = z.size();
  report.skipped_nonfinite = z.skipped_nonfinite;
  report.skipped_unknown_class = z.skipped_unknown_class;
  stats_.observations_nonfinite += z.skipped_nonfinite;
  stats_.observations_unknown_class += z.skipped_unknown_class;

  if (!z.empty()) {
    stats_.observations_used += z.size();
    const bool check_alternatives_now = mode_ == FilterMode::tracking && !self_similar_.empty();
    const Pose2 prior_pose = check_alternatives_now ? estimate().pose : Pose2{};
    // After a sighting pause: spread part of the cloud by what the odometry may have got wrong.
    recover_after_pause();
    // Weight every particle on the local map.
    weigh(z, report);
    // A self-similar alternative that explains the recent local maps clearly better: start a
    // new global search around it.
    if (check_alternatives_now) {
      if (const auto h = check_alternatives(z, prior_pose)) {
        const Pose2 alt = options_.ambiguity.shadow_particles > 0 && *h < shadows_.size() && !shadows_[*h].x.empty()
                              ? shadow_mean(shadows_[*h])
                              : self_similar_[*h] * prior_pose;
        const auto area = area_;  // a later kidnap still searches the whole area
        initialize_around(PosePrior{alt, options_.ambiguity.reinit_sigma_xy_m, options_.ambiguity.reinit_sigma_heading_rad});
        area_ = area;
        ++stats_.mode_switches;
        report.kidnapped = true;
        weigh(z, report);
      }
    }
    // A kidnapped robot: start a new global search and weigh its particles on this local map.
    if (monitor_kidnapping(report.quality)) {
      reinitialize();
      report.kidnapped = true;
      weigh(z, report);
    }
    if (mode_ == FilterMode::global_search) {
      // Global search: eliminate below the rising threshold, regenerate around the survivors,
      // until the particles gather in one place.
      eliminate_and_regenerate(report);
      ++global_iteration_;
      ++stats_.global_search_iterations;
      if (global_iteration_ >= options_.min_global_iterations && particles_gathered()) {
        enter_tracking();
        report.converged = true;
      }
    } else if (effective_sample_size_from_log(log_weight_) <
               options_.resample_ess_fraction * static_cast<double>(x_.size())) {
      // Tracking: resample on a low effective sample size.
      resample_to(x_.size(), options_.resampling, true);
      report.resampled = true;
    }
  }

  refresh_statistics();
  if (!z.empty()) {  // the next pause starts here
    since_update_s_ = 0.0;
    since_update_m_ = 0.0;
    pivot_valid_ = mode_ == FilterMode::tracking;
    pivot_ = estimate_.pose;
  }
  if (options_.omega_calibration.estimate && !z.empty()) calibrate_omega(report.converged || report.kidnapped);
  if (!z.empty() && options_.range_bias.estimate && mode_ == FilterMode::tracking && !report.converged &&
      !report.kidnapped)
    learn_range_bias(z);
  if (!z.empty()) report.matched = likelihood_.matched(z, estimate_.pose.x, estimate_.pose.y, estimate_.pose.theta);
  report.ess = stats_.ess;
  report.mode = mode_;
  stats_.last_matched = report.matched;
  ++stats_.updates;
  stats_.last_update_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.total_update_time_s += stats_.last_update_time_s;
  return report;
}

void ParticleFilter::recover_after_pause() {
  const PauseRecoveryOptions& o = options_.pause_recovery;
  if (!(o.min_pause_s > 0.0) || mode_ != FilterMode::tracking || !pivot_valid_ || since_update_s_ < o.min_pause_s)
    return;
  const double sh = std::min(o.sigma_heading_per_s * since_update_s_, o.max_sigma_heading_rad);
  const double sxy = std::min(o.sigma_xy_per_m * since_update_m_, o.max_sigma_xy_m);
  if (!(sh > 0.0) && !(sxy > 0.0)) return;
  // Sequential draws from the filter's stream: deterministic whatever the thread count.
  for (std::size_t i = 0; i < x_.size(); ++i) {
    if (!(rng_.uniform() < o.fraction)) continue;
    const double d = sh * rng_.normal();
    const double c = std::cos(d), s = std::sin(d);
    const double dx = x_[i] - pivot_.x, dy = y_[i] - pivot_.y;
    x_[i] = pivot_.x + c * dx - s * dy + sxy * rng_.normal();
    y_[i] = pivot_.y + s * dx + c * dy + sxy * rng_.normal();
    theta_[i] = wrap_angle(theta_[i] + d);
  }
  ++stats_.pause_recoveries;
}

void ParticleFilter::learn_range_bias(const PreparedObservations& z) {
  const RangeBiasOptions& o = options_.range_bias;
  if (!(stats_.spread_xy_m < o.max_spread_m)) return;
  const std::size_t n = likelihood_.landmark_count();
  if (range_bias_.size() != n) {
    range_bias_.assign(n, 0.0);
    range_bias_count_.assign(n, 0);
  }
  const Pose2& p = estimate_.pose;
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  bool changed = false;
  for (const auto& item : z.items) {
    const auto m = likelihood_.best_match(item, p.x, p.y, p.theta);
    if (!m || m->ratio < o.min_ratio) continue;
    const auto lm = likelihood_.landmark_position(m->landmark);
    // Predicted range from the estimate to the landmark vs the bias-corrected sighting.
    const double dx = lm.first - p.x, dy = lm.second - p.y;
    const double predicted = std::hypot(c * dx + s * dy, -s * dx + c * dy);
    const double residual = std::hypot(item.x, item.y) - range_bias_[m->landmark] - predicted;
    if (!(std::abs(residual) < o.max_residual_m)) continue;
    const std::size_t k = ++range_bias_count_[m->landmark];
    const double gain = std::max(o.gain, 1.0 / static_cast<double>(k));
    range_bias_[m->landmark] = std::clamp(range_bias_[m->landmark] + gain * residual, -o.max_abs_m, o.max_abs_m);
    changed = true;
  }
  if (changed) likelihood_.set_range_bias(range_bias_);
}

void ParticleFilter::weigh(const PreparedObservations& z, UpdateReport& report) {
  const std::size_t n = x_.size();
  log_likelihood_.resize(n);
  likelihood_.log_likelihoods(z, x_, y_, theta_, log_likelihood_);
  // Predictive likelihood of the local map under the current belief, per observation, relative
  // to "everything is clutter".
  const double prior_norm = log_sum_exp(log_weight_);
  std::vector<double> joint(n);
  for (std::size_t i = 0; i < n; ++i) joint[i] = log_weight_[i] + log_likelihood_[i];
  const double predictive = log_sum_exp(joint) - prior_norm;
  last_predictive_ = predictive;
  const double count = static_cast<double>(z.size());
  report.quality = (predictive - count * likelihood_.log_floor()) / count;
  // Posterior log-weights, shifted so the best is 0 (bounded; never NaN as every term >= floor).
  double best = -kInf;
  for (std::size_t i = 0; i < n; ++i) best = std::max(best, joint[i]);
  for (std::size_t i = 0; i < n; ++i) log_weight_[i] = joint[i] - best;
  report.ess = effective_sample_size_from_log(log_weight_);
}

bool ParticleFilter::monitor_kidnapping(double quality) {
  if (!std::isfinite(quality)) return false;
  if (!quality_initialized_) {
    stats_.quality_fast = stats_.quality_slow = quality;
    quality_initialized_ = true;
  } else {
    stats_.quality_fast += options_.quality_fast_rate * (quality - stats_.quality_fast);
    stats_.quality_slow += options_.quality_slow_rate * (quality - stats_.quality_slow);
  }
  if (!options_.kidnap_detection || mode_ != FilterMode::tracking) return false;
  const bool low = stats_.quality_fast < options_.kidnap_min_quality ||
                   stats_.quality_fast < stats_.quality_slow - options_.kidnap_drop;
  low_quality_run_ = low ? low_quality_run_ + 1 : 0;
  return low_quality_run_ >= options_.kidnap_patience;
}

void ParticleFilter::reinitialize() {
  ++stats_.kidnaps;
  if (area_) {
    initialize_uniform(*area_);
  } else {
    initialize_around(PosePrior{estimate_.pose, options_.reinit_sigma_xy_m, kInf});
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
  resample_to(options_.tracking_particle_count, ResamplingScheme::systematic, false);
  mode_ = FilterMode::tracking;
  quality_initialized_ = false;
  low_quality_run_ = 0;
  ++stats_.convergences;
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
  ++stats_.resamplings;
}

std::vector<double> ParticleFilter::normalized_weights() const {
  const std::size_t n = log_weight_.size();
  std::vector<double> w(n, n ? 1.0 / static_cast<double>(n) : 0.0);
  const double lse = log_sum_exp(log_weight_);
  if (!std::isfinite(lse)) return w;  // all -inf: uniform (cannot happen with a clutter floor)
  for (std::size_t i = 0; i < n; ++i) w[i] = std::exp(log_weight_[i] - lse);
  return w;
}

// --- Estimate ---------------------------------------------------------------------------------------

PoseEstimate ParticleFilter::estimate() const {
  PoseEstimate e;
  e.mode = mode_;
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
  if (options_.omega_calibration.estimate) {
    e.omega_scale = ms / options_.omega_scale_mean * omega_cal_scale_;
    e.omega_bias_radps = omega_cal_bias_;
  }
  return e;
}

void ParticleFilter::refresh_statistics() {
  estimate_ = estimate();
  stats_.mode = mode_;
  stats_.particle_count = x_.size();
  stats_.ess = effective_sample_size_from_log(log_weight_);
  stats_.ess_fraction = x_.empty() ? 0.0 : stats_.ess / static_cast<double>(x_.size());
  stats_.spread_xy_m = std::sqrt(std::max(0.0, estimate_.covariance(0, 0) + estimate_.covariance(1, 1)));
  stats_.spread_heading_rad = std::sqrt(std::max(0.0, estimate_.covariance(2, 2)));
}

}  // namespace vtb::localization
