#include "vtb/localization/range_bias_learner.hpp"

#include <algorithm>
#include <cmath>

#include "option_checks.hpp"

namespace vtb::localization {

void RangeBiasOptions::validate() const {
  detail::require_rate("range_bias.gain", gain);
  detail::require_nonnegative("range_bias.max_abs_m", max_abs_m);
  detail::require_positive("range_bias.max_spread_m", max_spread_m);
  detail::require_positive("range_bias.max_residual_m", max_residual_m);
  detail::require_positive("range_bias.min_ratio", min_ratio);
}

RangeBiasLearner::RangeBiasLearner(RangeBiasOptions options) : options_(options) { options_.validate(); }

bool RangeBiasLearner::learn(const PreparedObservations& z, const Pose2& p, double spread_xy_m,
                             LandmarkLikelihood& likelihood) {
  const RangeBiasOptions& o = options_;
  if (!o.estimate || !(spread_xy_m < o.max_spread_m)) return false;
  const std::size_t n = likelihood.landmark_count();
  if (bias_m_.size() != n) {
    bias_m_.assign(n, 0.0);
    count_.assign(n, 0);
  }
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  bool changed = false;
  for (const auto& item : z.items) {
    const auto m = likelihood.best_match(item, p.x, p.y, p.theta);
    if (!m || m->ratio < o.min_ratio) continue;
    const auto lm = likelihood.landmark_position(m->landmark);
    // Predicted range from the estimate to the landmark vs the bias-corrected sighting.
    const double dx = lm.first - p.x, dy = lm.second - p.y;
    const double predicted = std::hypot(c * dx + s * dy, -s * dx + c * dy);
    const double residual = std::hypot(item.x, item.y) - bias_m_[m->landmark] - predicted;
    if (!(std::abs(residual) < o.max_residual_m)) continue;
    const std::size_t k = ++count_[m->landmark];
    const double gain = std::max(o.gain, 1.0 / static_cast<double>(k));
    bias_m_[m->landmark] = std::clamp(bias_m_[m->landmark] + gain * residual, -o.max_abs_m, o.max_abs_m);
    changed = true;
  }
  if (changed) likelihood.set_range_bias(bias_m_);
  return changed;
}

}  // namespace vtb::localization
