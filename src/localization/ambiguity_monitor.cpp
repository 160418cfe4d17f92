#include "vtb/localization/ambiguity_monitor.hpp"
#include "vtb/localization/rigid_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "option_checks.hpp"
#include "vtb/localization/resampling.hpp"

namespace vtb::localization {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// --- Self-similarities -----------------------------------------------------------------------------

// Landmarks of `map` matched by a transform: pairs (m, q) with T * landmark m within the tolerance
// of landmark q (the nearest of its class).
struct Matching {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  double residual_m2 = 0.0;  // sum of the squared match distances
  std::size_t landmarks = 0;
  std::size_t stay = 0;  // landmarks the transform moves by less than the tolerance
  // (Nearly) the identity: at least half of the landmarks stay where they are (a small shift or
  // turn that also lands a few landmarks on close neighbours moves no place far).
  [[nodiscard]] bool identity() const { return 2 * stay >= landmarks; }
};

Matching match_transformed(std::span<const Landmark> lms, const Pose2& t, double tol) {
  const std::size_t n = lms.size();
  const double c = std::cos(t.theta), s = std::sin(t.theta);
  Matching r;
  r.landmarks = n;
  for (std::size_t m = 0; m < n; ++m) {
    const double px = t.x + c * lms[m].x - s * lms[m].y;
    const double py = t.y + s * lms[m].x + c * lms[m].y;
    if (std::hypot(lms[m].x - px, lms[m].y - py) < tol) ++r.stay;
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
      r.pairs.emplace_back(m, bi);
      r.residual_m2 += best * best;
    }
  }
  return r;
}

// The rigid transform that best maps the matched landmarks m onto their partners q.
Pose2 procrustes(std::span<const Landmark> lms, const std::vector<std::pair<std::size_t, std::size_t>>& pairs) {
  std::vector<PointPair> points;
  points.reserve(pairs.size());
  for (auto [m, q] : pairs) points.push_back({lms[m].x, lms[m].y, lms[q].x, lms[q].y});
  return fit_rigid(points);
}

struct Candidate {
  Pose2 t;
  std::size_t matched;
  double residual;
};

// Every transform that maps the anchor pair (a, b) onto a pair (k, l) of the same classes and
// distance and, refined, still maps enough of the map onto itself (not the identity).
std::vector<Candidate> candidates(std::span<const Landmark> lms, std::size_t a, std::size_t b, double dab,
                                  const AmbiguityOptions& o) {
  const std::size_t n = lms.size();
  const double tol = o.match_tolerance_m;
  const auto enough = [&](const Matching& m) {
    return !m.identity() && !(static_cast<double>(m.pairs.size()) < o.min_matched_fraction * static_cast<double>(n));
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
      const double c = std::cos(t.theta), s = std::sin(t.theta);
      t.x = lms[k].x - (c * lms[a].x - s * lms[a].y);
      t.y = lms[k].y - (s * lms[a].x + c * lms[a].y);
      const Matching coarse = match_transformed(lms, t, tol);
      if (!enough(coarse)) continue;
      t = procrustes(lms, coarse.pairs);
      const Matching fine = match_transformed(lms, t, tol);
      if (enough(fine)) found.push_back({t, fine.pairs.size(), fine.residual_m2});
    }
  }
  return found;
}

}  // namespace

std::vector<Pose2> find_self_similarities(const LandmarkMap& map, const AmbiguityOptions& o) {
  const auto lms = map.landmarks();
  const std::size_t n = lms.size();
  std::vector<Pose2> result;
  if (n < 3 || n > o.max_map_size) return result;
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
  if (dab < 2.0 * tol) return result;
  std::vector<Candidate> found = candidates(lms, a, b, dab, o);
  std::sort(found.begin(), found.end(), [](const Candidate& p, const Candidate& q) {
    return p.matched != q.matched ? p.matched > q.matched : p.residual < q.residual;
  });
  for (const auto& c : found) {
    bool duplicate = false;
    for (const auto& t : result)
      duplicate = duplicate ||
                  (std::hypot(t.x - c.t.x, t.y - c.t.y) < tol && std::abs(wrap_angle(t.theta - c.t.theta)) < 0.2);
    if (!duplicate) result.push_back(c.t);
    if (result.size() >= o.max_hypotheses) break;
  }
  return result;
}

// --- Options -----------------------------------------------------------------------------------------

void AmbiguityOptions::validate() const {
  detail::require_positive("ambiguity.match_tolerance_m", match_tolerance_m);
  detail::require_rate("ambiguity.min_matched_fraction", min_matched_fraction);
  detail::require_count("ambiguity.max_hypotheses", max_hypotheses);
  detail::require_positive("ambiguity.switch_margin", switch_margin);
  detail::require_rate("ambiguity.forgetting", forgetting);
  detail::require_nonnegative("ambiguity.grid_step_m", grid_step_m);
  detail::require_nonnegative("ambiguity.grid_step_rad", grid_step_rad);
  detail::require_positive("ambiguity.reinit_sigma_xy_m", reinit_sigma_xy_m);
  detail::require_positive("ambiguity.reinit_sigma_heading_rad", reinit_sigma_heading_rad);
}

// --- Monitor -------------------------------------------------------------------------------------------

AmbiguityMonitor::AmbiguityMonitor(const LandmarkMap& map, AmbiguityOptions options, std::uint64_t shadow_seed,
                                   ShadowMotion motion)
    : options_(options), motion_(motion), shadow_rng_(shadow_seed) {
  options_.validate();
  if (options_.check) self_similar_ = find_self_similarities(map, options_);
  evidence_.assign(self_similar_.size(), 0.0);
}

void AmbiguityMonitor::reset() {
  evidence_.assign(self_similar_.size(), 0.0);
  shadows_.assign(self_similar_.size(), Shadow{});
}

void AmbiguityMonitor::move(const Pose2& delta, double dt_s) {
  if (shadows_.empty()) return;
  const double dist = std::hypot(delta.x, delta.y);
  const auto var = motion_.noise.variances(dist, std::abs(delta.theta), dt_s);
  const double sf = std::sqrt(var.forward_m2), sl = std::sqrt(var.lateral_m2), sh = std::sqrt(var.heading_rad2);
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

std::optional<Pose2> AmbiguityMonitor::check(const PreparedObservations& z, const Pose2& prior_pose,
                                             double main_predictive, const LandmarkLikelihood& likelihood) {
  const bool shadows = options_.shadow_particles > 0;
  if (shadows) shadows_.resize(self_similar_.size());
  std::optional<std::size_t> winner;
  double winner_evidence = options_.switch_margin;
  for (std::size_t h = 0; h < self_similar_.size(); ++h) {
    const double alt_predictive = shadows ? shadow_predictive(h, z, prior_pose, likelihood)
                                          : grid_predictive(z, self_similar_[h] * prior_pose, likelihood);
    evidence_[h] = options_.forgetting * evidence_[h] + (alt_predictive - main_predictive);
    if (evidence_[h] > winner_evidence) {
      winner_evidence = evidence_[h];
      winner = h;
    }
  }
  if (!winner) return std::nullopt;
  const std::size_t h = *winner;
  return shadows && h < shadows_.size() && !shadows_[h].x.empty() ? mean(shadows_[h]) : self_similar_[h] * prior_pose;
}

Pose2 AmbiguityMonitor::alternative(std::size_t h, const Pose2& estimate) const {
  return h < shadows_.size() && !shadows_[h].x.empty() ? mean(shadows_[h]) : self_similar_.at(h) * estimate;
}

double AmbiguityMonitor::grid_predictive(const PreparedObservations& z, const Pose2& alt,
                                         const LandmarkLikelihood& likelihood) const {
  const AmbiguityOptions& o = options_;
  std::vector<double> ll;
  ll.reserve(125);
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      for (int k = -2; k <= 2; ++k)
        ll.push_back(likelihood.log_likelihood(z, alt.x + i * o.grid_step_m, alt.y + j * o.grid_step_m,
                                               alt.theta + k * o.grid_step_rad));
  return log_sum_exp(ll) - std::log(static_cast<double>(ll.size()));
}

double AmbiguityMonitor::shadow_predictive(std::size_t h, const PreparedObservations& z, const Pose2& prior_pose,
                                           const LandmarkLikelihood& likelihood) {
  Shadow& sh = shadows_[h];
  if (sh.x.empty()) {  // spawn around the transformed estimate, with no evidence yet
    spawn(sh, self_similar_[h] * prior_pose);
    evidence_[h] = 0.0;
  }
  const std::size_t n = sh.x.size();
  sh.log_likelihood.resize(n);
  likelihood.log_likelihoods(z, sh.x, sh.y, sh.theta, sh.log_likelihood);
  const double prior_norm = log_sum_exp(sh.log_weight);
  double best = -kInf;
  for (std::size_t i = 0; i < n; ++i) {
    sh.log_weight[i] += sh.log_likelihood[i];
    best = std::max(best, sh.log_weight[i]);
  }
  const double predictive = log_sum_exp(sh.log_weight) - prior_norm;
  for (auto& w : sh.log_weight) w -= best;
  if (effective_sample_size_from_log(sh.log_weight) < 0.5 * static_cast<double>(n)) resample(sh);
  return predictive;
}

void AmbiguityMonitor::spawn(Shadow& sh, const Pose2& alt) {
  const AmbiguityOptions& o = options_;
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
}

void AmbiguityMonitor::resample(Shadow& sh) {
  const std::size_t n = sh.x.size();
  std::vector<double> w(n);
  const double lse = log_sum_exp(sh.log_weight);
  for (std::size_t i = 0; i < n; ++i) w[i] = std::exp(sh.log_weight[i] - lse);
  const auto parents = localization::resample(w, n, ResamplingScheme::systematic, shadow_rng_);
  Shadow next;
  next.x.resize(n);
  next.y.resize(n);
  next.theta.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    next.x[i] = sh.x[parents[i]] + motion_.roughening_sigma_xy_m * shadow_rng_.normal();
    next.y[i] = sh.y[parents[i]] + motion_.roughening_sigma_xy_m * shadow_rng_.normal();
    next.theta[i] = wrap_angle(sh.theta[parents[i]] + motion_.roughening_sigma_heading_rad * shadow_rng_.normal());
  }
  next.log_weight.assign(n, 0.0);
  sh = std::move(next);
}

Pose2 AmbiguityMonitor::mean(const Shadow& s) {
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

}  // namespace vtb::localization
