#include "vtb/localization/candidate_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "option_checks.hpp"
#include "vtb/localization/rigid_fit.hpp"

namespace vtb::localization {
namespace {

struct Scored {
  double score;
  std::size_t sequence;  // proposal order: the tie-break that keeps the selection deterministic
  Pose2 pose;
};

bool better(const Scored& a, const Scored& b) {
  return a.score != b.score ? a.score > b.score : a.sequence < b.sequence;
}

// The observations in order of precision (smallest covariance trace first, then index).
std::vector<std::size_t> by_precision(const PreparedObservations& z) {
  std::vector<std::size_t> order(z.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return z.items[a].a + z.items[a].c < z.items[b].a + z.items[b].c; });
  return order;
}

}  // namespace

void CandidateSearchOptions::validate() const {
  using detail::bad_option, detail::require_count, detail::require_positive, detail::require_rate;
  require_positive("candidates.pair_min_m", pair_min_m);
  require_positive("candidates.pair_max_m", pair_max_m);
  if (!(pair_max_m > pair_min_m)) throw bad_option("candidates.pair_max_m", pair_max_m, "> candidates.pair_min_m");
  require_positive("candidates.pair_tolerance_sigma", pair_tolerance_sigma);
  require_count("candidates.query_pairs", query_pairs);
  require_count("candidates.verify_observations", verify_observations);
  require_count("candidates.refine_count", refine_count);
  require_count("candidates.max_candidates", max_candidates);
  require_positive("candidates.min_separation_m", min_separation_m);
  require_count("candidates.search_iterations", search_iterations);
  require_rate("candidates.seed_fraction", seed_fraction);
  require_positive("candidates.seed_sigma_xy_m", seed_sigma_xy_m);
  require_positive("candidates.seed_sigma_heading_rad", seed_sigma_heading_rad);
  submap.validate();
}

CandidateSearch::CandidateSearch(const LandmarkMap& map, CandidateSearchOptions options) : options_(options) {
  options_.validate();
  if (!options_.enabled) return;
  const auto lms = map.landmarks();
  landmarks_.reserve(lms.size());
  for (const auto& l : lms) {
    landmarks_.push_back({l.x, l.y, l.diameter, l.class_id});
    max_map_sigma_ = std::max(max_map_sigma_, l.sigma_xy);
  }
  // Grid of cell size pair_max_m: the partners of a landmark lie in its 3 x 3 cells.
  const double cell = options_.pair_max_m;
  auto key = [&](double x, double y) {
    return std::pair{static_cast<long long>(std::floor(x / cell)), static_cast<long long>(std::floor(y / cell))};
  };
  std::vector<std::pair<std::pair<long long, long long>, std::uint32_t>> cells;
  cells.reserve(landmarks_.size());
  for (std::uint32_t i = 0; i < landmarks_.size(); ++i) cells.push_back({key(landmarks_[i].x, landmarks_[i].y), i});
  std::sort(cells.begin(), cells.end());
  const double lo2 = options_.pair_min_m * options_.pair_min_m;
  const double hi2 = options_.pair_max_m * options_.pair_max_m;
  for (std::uint32_t i = 0; i < landmarks_.size(); ++i) {
    const auto [cx, cy] = key(landmarks_[i].x, landmarks_[i].y);
    for (long long gx = cx - 1; gx <= cx + 1; ++gx) {
      for (long long gy = cy - 1; gy <= cy + 1; ++gy) {
        const auto range = std::equal_range(cells.begin(), cells.end(), std::pair{std::pair{gx, gy}, std::uint32_t{0}},
                                            [](const auto& a, const auto& b) { return a.first < b.first; });
        for (auto it = range.first; it != range.second; ++it) {
          const std::uint32_t j = it->second;
          if (j <= i) continue;
          const double dx = landmarks_[j].x - landmarks_[i].x, dy = landmarks_[j].y - landmarks_[i].y;
          const double d2 = dx * dx + dy * dy;
          if (d2 >= lo2 && d2 <= hi2) pairs_.push_back({static_cast<float>(std::sqrt(d2)), i, j});
        }
      }
    }
  }
  std::sort(pairs_.begin(), pairs_.end(), [](const Pair& a, const Pair& b) {
    return a.distance != b.distance ? a.distance < b.distance : (a.i != b.i ? a.i < b.i : a.j < b.j);
  });
}

Pose2 CandidateSearch::refine(const PreparedObservations& z, const LandmarkLikelihood& likelihood, Pose2 pose,
                              std::size_t rounds) {
  std::vector<PointPair> matches;
  for (std::size_t round = 0; round < rounds; ++round) {
    matches.clear();
    for (const auto& o : z.items) {
      if (const auto m = likelihood.best_match(o, pose.x, pose.y, pose.theta)) {
        const auto [mx, my] = likelihood.landmark_position(m->landmark);
        matches.push_back({o.x, o.y, mx, my});
      }
    }
    if (matches.empty()) break;
    Pose2 next = pose;
    if (matches.size() == 1) {  // one match fixes the position, not the heading
      const auto& m = matches.front();
      const double c = std::cos(pose.theta), s = std::sin(pose.theta);
      next.x = m.to_x - (c * m.from_x - s * m.from_y);
      next.y = m.to_y - (s * m.from_x + c * m.from_y);
    } else {
      next = fit_rigid(matches);
    }
    const bool settled = std::hypot(next.x - pose.x, next.y - pose.y) < 1e-4 && std::abs(wrap_angle(next.theta - pose.theta)) < 1e-6;
    pose = Pose2{next.x, next.y, wrap_angle(next.theta)};
    if (settled) break;
  }
  return pose;
}

std::vector<PoseCandidate> CandidateSearch::search(const PreparedObservations& z, const LandmarkLikelihood& likelihood,
                                                   const SearchWindow& w, Ranking ranking) {
  stats_ = {};
  std::vector<PoseCandidate> result;
  if (!options_.enabled || z.size() < 2 || pairs_.empty()) return result;
  const double k = options_.pair_tolerance_sigma;
  const LikelihoodOptions& lo = likelihood.options();
  std::vector<std::size_t> order(z.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (ranking == Ranking::precision) order = by_precision(z);

  // The prefilter's observations: the first-ranked ones (the most precise, or as given).
  PreparedObservations subset;
  for (std::size_t q = 0; q < std::min(order.size(), options_.verify_observations); ++q) subset.items.push_back(z.items[order[q]]);
  constexpr std::size_t kQuick = 4;
  PreparedObservations quick;
  quick.items.assign(subset.items.begin(), subset.items.begin() + static_cast<std::ptrdiff_t>(std::min(kQuick, subset.size())));

  // Local pairs in the band among the first-ranked landmarks, each landmark used once while that
  // is possible (so that one false detection spoils few pairs).
  const std::size_t pool = std::min<std::size_t>(order.size(), 16);
  std::vector<std::pair<std::size_t, std::size_t>> local_pairs;
  std::vector<char> used(z.size(), 0);
  for (int pass = 0; pass < 2 && local_pairs.size() < options_.query_pairs; ++pass) {
    for (std::size_t p = 0; p < pool && local_pairs.size() < options_.query_pairs; ++p) {
      for (std::size_t q = p + 1; q < pool && local_pairs.size() < options_.query_pairs; ++q) {
        const std::size_t a = order[p], b = order[q];
        if (pass == 0 && (used[a] || used[b])) continue;
        if (pass == 1 && std::find(local_pairs.begin(), local_pairs.end(), std::pair{a, b}) != local_pairs.end()) continue;
        const double d = std::hypot(z.items[b].x - z.items[a].x, z.items[b].y - z.items[a].y);
        if (d < options_.pair_min_m || d > options_.pair_max_m) continue;
        local_pairs.emplace_back(a, b);
        used[a] = used[b] = 1;
        if (pass == 0) break;  // the next pair starts from the next landmark
      }
    }
  }
  stats_.local_pairs = local_pairs.size();

  const auto diameter_fits = [&](const PreparedObservations::Item& o, const Point& m) {
    if (!(o.diameter > 0.0) || !(m.diameter > 0.0)) return true;
    const double s2 = o.sigma_diameter2 + lo.map_size_sigma_fraction * lo.map_size_sigma_fraction * m.diameter * m.diameter +
                      lo.size_sigma_min_m * lo.size_sigma_min_m;
    return std::abs(o.diameter - m.diameter) <= k * std::sqrt(s2);
  };
  const bool any_heading = w.heading_half_width_rad >= std::numbers::pi;

  std::vector<Scored> best;  // the refine_count best so far
  std::vector<Pose2> poses;
  std::vector<double> scores;
  std::size_t sequence = 0;
  for (const auto& [a, b] : local_pairs) {
    const auto& oa = z.items[a];
    const auto& ob = z.items[b];
    const double d = std::hypot(ob.x - oa.x, ob.y - oa.y);
    const double sigma = std::sqrt(0.5 * (oa.a + oa.c) + 0.5 * (ob.a + ob.c) + 2.0 * max_map_sigma_ * max_map_sigma_);
    const double tol = k * sigma;
    const double phi_local = std::atan2(ob.y - oa.y, ob.x - oa.x);
    const double mid_x = 0.5 * (oa.x + ob.x), mid_y = 0.5 * (oa.y + ob.y);
    poses.clear();
    auto lo_it = std::lower_bound(pairs_.begin(), pairs_.end(), d - tol,
                                  [](const Pair& p, double v) { return static_cast<double>(p.distance) < v; });
    for (auto it = lo_it; it != pairs_.end() && static_cast<double>(it->distance) <= d + tol; ++it) {
      for (int flip = 0; flip < 2; ++flip) {
        const Point& mi = landmarks_[flip ? it->j : it->i];
        const Point& mj = landmarks_[flip ? it->i : it->j];
        if (mi.class_id != oa.class_id || mj.class_id != ob.class_id) continue;
        if (!diameter_fits(oa, mi) || !diameter_fits(ob, mj)) continue;
        const double theta = wrap_angle(std::atan2(mj.y - mi.y, mj.x - mi.x) - phi_local);
        if (!any_heading && std::abs(wrap_angle(theta - w.heading_rad)) > w.heading_half_width_rad) continue;
        const double c = std::cos(theta), s = std::sin(theta);
        const double x = 0.5 * (mi.x + mj.x) - (c * mid_x - s * mid_y);
        const double y = 0.5 * (mi.y + mj.y) - (s * mid_x + c * mid_y);
        if (x < w.x_min || x > w.x_max || y < w.y_min || y > w.y_max) continue;
        poses.push_back(Pose2{x, y, theta});
      }
    }
    stats_.hypotheses += poses.size();
    scores.assign(poses.size(), 0.0);
    // A quick test first: of the kQuick most precise sightings, at least all but one must be
    // matched (a wrong pose in a dense stand passes it about one time in ten); then the prefilter score.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, poses.size(), 512), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t h = r.begin(); h < r.end(); ++h) {
        const Pose2& p = poses[h];
        scores[h] = likelihood.consistency(quick, p.x, p.y, p.theta).matched + 1 < quick.size()
                        ? -std::numeric_limits<double>::infinity()
                        : likelihood.log_likelihood(subset, p.x, p.y, p.theta);
      }
    });
    for (std::size_t h = 0; h < poses.size(); ++h) {
      if (scores[h] > -std::numeric_limits<double>::infinity()) best.push_back({scores[h], sequence, poses[h]});
      ++sequence;
    }
    if (best.size() > 4 * options_.refine_count) {
      std::nth_element(best.begin(), best.begin() + static_cast<std::ptrdiff_t>(options_.refine_count), best.end(), better);
      best.resize(options_.refine_count);
    }
  }
  std::sort(best.begin(), best.end(), better);
  if (best.size() > options_.refine_count) best.resize(options_.refine_count);

  // Verify: refine on the whole local map, score it whole.
  std::vector<PoseCandidate> verified(best.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, best.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t h = r.begin(); h < r.end(); ++h) {
      const Pose2 pose = refine(z, likelihood, best[h].pose, options_.refine_iterations);
      const auto fit = likelihood.consistency(z, pose.x, pose.y, pose.theta);
      verified[h] = {pose, likelihood.log_likelihood(z, pose.x, pose.y, pose.theta), fit.matched, fit.mean_nis};
    }
  });
  stats_.verified = verified.size();
  std::vector<std::size_t> rank(verified.size());
  std::iota(rank.begin(), rank.end(), std::size_t{0});
  std::stable_sort(rank.begin(), rank.end(),
                   [&](std::size_t p, std::size_t q) { return verified[p].log_likelihood > verified[q].log_likelihood; });
  for (std::size_t r : rank) {
    const PoseCandidate& c = verified[r];
    if (c.pose.x < w.x_min || c.pose.x > w.x_max || c.pose.y < w.y_min || c.pose.y > w.y_max) continue;
    const bool duplicate = std::any_of(result.begin(), result.end(), [&](const PoseCandidate& k2) {
      return std::hypot(k2.pose.x - c.pose.x, k2.pose.y - c.pose.y) < options_.min_separation_m &&
             std::abs(wrap_angle(k2.pose.theta - c.pose.theta)) < kSamePlaceHeadingRad;
    });
    if (duplicate) continue;
    result.push_back(c);
    if (result.size() >= options_.max_candidates) break;
  }
  stats_.candidates = result.size();
  return result;
}

}  // namespace vtb::localization
