#include "vtb/localization/kidnap_monitor.hpp"

#include <cmath>

#include "option_checks.hpp"

namespace vtb::localization {

void KidnapOptions::validate() const {
  detail::require_rate("kidnap.quality_fast_rate", quality_fast_rate);
  if (!(quality_slow_rate > 0.0 && quality_slow_rate <= quality_fast_rate))
    throw detail::bad_option("kidnap.quality_slow_rate", quality_slow_rate, "in (0, kidnap.quality_fast_rate]");
  if (!std::isfinite(min_quality)) throw detail::bad_option("kidnap.min_quality", min_quality, "finite");
  detail::require_nonnegative("kidnap.drop", drop);
  detail::require_count("kidnap.patience", patience);
  detail::require_positive("kidnap.reinit_sigma_xy_m", reinit_sigma_xy_m);
}

KidnapMonitor::KidnapMonitor(KidnapOptions options) : options_(options) { options_.validate(); }

void KidnapMonitor::reset() {
  started_ = false;
  low_run_ = 0;
}

bool KidnapMonitor::observe(double quality, bool tracking) {
  if (!std::isfinite(quality)) return false;
  if (!started_) {
    fast_ = slow_ = quality;
    started_ = true;
  } else {
    fast_ += options_.quality_fast_rate * (quality - fast_);
    slow_ += options_.quality_slow_rate * (quality - slow_);
  }
  if (!options_.detection || !tracking) return false;
  const bool low = fast_ < options_.min_quality || fast_ < slow_ - options_.drop;
  low_run_ = low ? low_run_ + 1 : 0;
  return low_run_ >= options_.patience;
}

}  // namespace vtb::localization
