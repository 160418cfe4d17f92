#pragma once
// JumpMonitor: checks each tracking estimate of the Visual GPS against the latest GPS fix and
// compass heading where the rover has them (never on Mars, often in a forest): an estimate
// farther than `jump_sigma` sigmas from them (the two covariances added; Mahalanobis distance in
// x, y; the heading error against the summed heading variances) is a jump. It only counts: the
// filter's own kidnap detection decides what to do.

#include <cstdint>

#include "vtb/localization/particle_filter.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::localization {

struct JumpOptions {
  double jump_sigma = 5.0;  ///< sigmas from the latest GPS fix / compass that make a jump, > 0

  /// Throws InputError naming the first bad field.
  void validate() const;
};

class JumpMonitor {
 public:
  explicit JumpMonitor(const JumpOptions& options);

  /// Checks a tracking estimate (other modes are not checked) against whichever of `gps` (with a
  /// fix) and `compass` is given.
  void check(const PoseEstimate& estimate, const GpsFix* gps, const CompassHeading* compass);

  [[nodiscard]] std::uint64_t checks() const { return checks_; }  ///< estimates checked
  [[nodiscard]] std::uint64_t jumps() const { return jumps_; }    ///< of those, jumps

 private:
  JumpOptions options_;
  std::uint64_t checks_ = 0;
  std::uint64_t jumps_ = 0;
};

}  // namespace vtb::localization
