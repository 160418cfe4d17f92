#include "vtb/localization/pause_recovery.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "option_checks.hpp"

namespace vtb::localization {

void PauseRecoveryOptions::validate() const {
  detail::require_nonnegative("pause_recovery.min_pause_s", min_pause_s);
  detail::require_nonnegative("pause_recovery.sigma_heading_per_s", sigma_heading_per_s);
  detail::require_nonnegative("pause_recovery.max_sigma_heading_rad", max_sigma_heading_rad);
  detail::require_nonnegative("pause_recovery.sigma_xy_per_m", sigma_xy_per_m);
  detail::require_nonnegative("pause_recovery.max_sigma_xy_m", max_sigma_xy_m);
  if (!(fraction >= 0.0 && fraction <= 1.0)) throw detail::bad_option("pause_recovery.fraction", fraction, "in [0, 1]");
}

PauseRecovery::PauseRecovery(PauseRecoveryOptions options) : options_(options) { options_.validate(); }

void PauseRecovery::on_motion(const Pose2& delta_robot, double dt_s) {
  since_update_s_ += dt_s;
  since_update_m_ += std::hypot(delta_robot.x, delta_robot.y);
}

void PauseRecovery::on_update(const Pose2& estimate, bool tracking) {
  since_update_s_ = 0.0;
  since_update_m_ = 0.0;
  pivot_valid_ = tracking;
  pivot_ = estimate;
}

bool PauseRecovery::recover(std::span<double> x, std::span<double> y, std::span<double> theta, bool tracking,
                            RandomStream& rng) const {
  assert(x.size() == y.size() && x.size() == theta.size());
  const PauseRecoveryOptions& o = options_;
  if (!(o.min_pause_s > 0.0) || !tracking || !pivot_valid_ || since_update_s_ < o.min_pause_s) return false;
  const double sh = std::min(o.sigma_heading_per_s * since_update_s_, o.max_sigma_heading_rad);
  const double sxy = std::min(o.sigma_xy_per_m * since_update_m_, o.max_sigma_xy_m);
  if (!(sh > 0.0) && !(sxy > 0.0)) return false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(rng.uniform() < o.fraction)) continue;
    const double d = sh * rng.normal();
    const double c = std::cos(d), s = std::sin(d);
    const double dx = x[i] - pivot_.x, dy = y[i] - pivot_.y;
    x[i] = pivot_.x + c * dx - s * dy + sxy * rng.normal();
    y[i] = pivot_.y + s * dx + c * dy + sxy * rng.normal();
    theta[i] = wrap_angle(theta[i] + d);
  }
  return true;
}

}  // namespace vtb::localization
