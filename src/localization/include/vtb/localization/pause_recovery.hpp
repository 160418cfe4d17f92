#pragma once
// PauseRecovery: after a sighting pause, spreads part of the particle cloud by what the odometry
// may have got wrong in the pause, before the first local map after it is weighed.
//
// While tracking, the first update after at least `min_pause_s` of odometry only spreads each
// particle with probability `fraction`: it is rotated about the pivot (the estimate of the last
// update, the pause's start) by a heading error d and shifted by (e_x, e_y),
//
//   d ~ N(0, sigma_h^2),    sigma_h  = min(sigma_heading_per_s * pause_s, max_sigma_heading_rad)
//   e ~ N(0, sigma_xy^2 I), sigma_xy = min(sigma_xy_per_m * driven_m, max_sigma_xy_m)
//
// (the heading error of odometry grows about linearly with time, and a heading error at the
// start swings the whole driven path about that point). The rest keep their place (the odometry
// may have been right). Uses only the filter's own estimate and the odometry, never ground truth.
// The draws come from the caller's stream, sequentially: deterministic whatever the thread count.

#include <span>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"

namespace vtb::localization {

struct PauseRecoveryOptions {
  double min_pause_s = 0.0;               ///< pauses at least this long trigger it [s]; 0 = off, >= 0
  double sigma_heading_per_s = 0.003;     ///< heading-error sigma per second of pause [rad/s], >= 0
  double max_sigma_heading_rad = 0.3;     ///< clamp of that sigma [rad], >= 0
  double sigma_xy_per_m = 0.03;           ///< position sigma per metre driven in the pause [m/m], >= 0
  double max_sigma_xy_m = 0.5;            ///< clamp of that sigma [m], >= 0
  double fraction = 0.5;                  ///< of the particles spread, in [0, 1]

  /// Throws InputError naming the first bad field ("pause_recovery.<field>").
  void validate() const;
};

class PauseRecovery {
 public:
  /// Throws InputError for invalid options.
  explicit PauseRecovery(PauseRecoveryOptions options = {});

  /// Odometry between updates: one increment (robot frame) over dt [s].
  void on_motion(const Pose2& delta_robot, double dt_s);
  /// An update with observations: the next pause starts here, pivoting about `estimate` if the
  /// filter is tracking after it.
  void on_update(const Pose2& estimate, bool tracking);

  /// Before weighing an update: spreads the particles if the filter is tracking and the pause
  /// since the last update was long enough. True = spread (draws from `rng` only then).
  bool recover(std::span<double> x, std::span<double> y, std::span<double> theta, bool tracking,
               RandomStream& rng) const;

  [[nodiscard]] double pause_s() const { return since_update_s_; }
  [[nodiscard]] double driven_m() const { return since_update_m_; }
  [[nodiscard]] const PauseRecoveryOptions& options() const { return options_; }

 private:
  PauseRecoveryOptions options_;
  double since_update_s_ = 0.0, since_update_m_ = 0.0;  // odometry since the last update
  bool pivot_valid_ = false;                            // the last update was while tracking
  Pose2 pivot_;                                         // the estimate at the last update
};

}  // namespace vtb::localization
