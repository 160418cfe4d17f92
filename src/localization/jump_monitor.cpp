#include "vtb/localization/jump_monitor.hpp"

#include <fmt/format.h>

#include <cmath>

#include "vtb/core/error.hpp"

namespace vtb::localization {

void JumpOptions::validate() const {
  if (!(jump_sigma > 0.0) || !std::isfinite(jump_sigma))
    throw InputError(fmt::format("jump_sigma = {} (must be > 0 and finite)", jump_sigma));
}

JumpMonitor::JumpMonitor(const JumpOptions& options) : options_(options) { options_.validate(); }

void JumpMonitor::check(const PoseEstimate& e, const GpsFix* gps, const CompassHeading* compass) {
  if (e.mode != FilterMode::tracking) return;
  const double k = options_.jump_sigma;
  bool checked = false, jump = false;
  if (gps != nullptr && gps->status != GpsFix::Status::kNoFix) {
    const double dx = e.pose.x - gps->position[0], dy = e.pose.y - gps->position[1];
    const double a = e.covariance(0, 0) + gps->covariance[0];
    const double b = e.covariance(0, 1) + gps->covariance[1];
    const double d = e.covariance(1, 1) + gps->covariance[4];
    const double det = a * d - b * b;
    if (std::isfinite(dx) && std::isfinite(dy) && det > 0.0) {
      const double m2 = (d * dx * dx - 2.0 * b * dx * dy + a * dy * dy) / det;
      checked = true;
      jump = jump || m2 > k * k;
    }
  }
  if (compass != nullptr && std::isfinite(compass->heading_rad)) {
    const double var = e.covariance(2, 2) + compass->variance_rad2;
    if (var > 0.0) {
      const double dh = wrap_angle(e.pose.theta - compass->heading_rad);
      checked = true;
      jump = jump || dh * dh > k * k * var;
    }
  }
  if (checked) ++checks_;
  if (jump) ++jumps_;
}

}  // namespace vtb::localization
