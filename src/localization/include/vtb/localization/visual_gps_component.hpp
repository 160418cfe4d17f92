#pragma once
// localization.visual_gps: the Visual GPS particle filter as an IO-board component.
//
//   landmarks (trigger)  vtb.LandmarkObservations, robot frame: one filter update per local map
//   odometry  (trigger)  vtb.Odometry: the commanded v / omega of each sample is held until the
//                        next sample (at most `odometry_hold_s`, then the robot is taken as stopped)
//                        and applied `odometry_delay_s` after its stamp; the held commands are
//                        integrated along arcs into increments of at most `max_predict_step_s`
//                        (the motion model of tools/mrclam.cpp, which gives the MRCLAM results).
//                        Before each update the prediction is brought up to the local map's time.
//   gps, compass (passive, optional): initialization around a prior (`init: gps`) and jump
//                        detection (estimates farther than `jump_sigma` from the latest fix).
//
//   fix        vtb.GpsFix, frame "map": kEstimate while tracking, kNoFix before; after every update
//              (and at odometry rate with `publish_on_odometry`).
//   statistics vtb.FilterStatistics after every update.
//   map_odom   vtb.Pose2DWithCovariance, frame "map": with every estimate while tracking, the
//              odom frame in the map it implies with the newest odometry pose, T_map_base ·
//              T_odom_base⁻¹ (map_to_odom.hpp; zero covariance). The component declares it as the
//              moving frame map -> odom, and its odometry input as odom -> base_link (REP 105).
//
// The global map is the run's shared LandmarkMap resource (the scenario's `map:` section).
// With `use_identity` the observation's identity selects the map landmark of that id (each map
// landmark becomes its own class, as mrclam_eval does for known identities); otherwise the
// observation's class (after `class_map`) is matched against the map's classes anonymously.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/payload.hpp"
#include "vtb/board/types.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/particle_filter.hpp"
#include "vtb/sensors/filter_statistics.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb {
class Registry;
}  // namespace vtb

namespace vtb::localization {

class VisualGpsComponent final : public Component {
 public:
  explicit VisualGpsComponent(const ComponentContext& context);

  void configure() override;
  void start(TimeNs start_time) override;
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

  /// The filter (after configure()); for tests.
  [[nodiscard]] const ParticleFilter* filter() const { return filter_.get(); }

 private:
  struct Command {
    double t_s;  // effective time (stamp + delay), seconds since the origin
    double v_mps, omega_radps;
  };

  [[nodiscard]] double seconds(TimeNs t) const { return static_cast<double>(t - origin_ns_) * 1e-9; }
  void on_odometry(const Sample<Odometry>& sample);
  void on_landmarks(const Sample<LandmarkObservations>& sample);
  void advance_to(double t_s);
  [[nodiscard]] double range_factor_of(double bearing_rad) const;
  void flush_prediction();
  bool try_initialize();
  void publish_fix(TimeNs stamp, const Pose2* pending_increment);
  void check_jump(const PoseEstimate& e);
  [[nodiscard]] ParticleFilterOptions filter_options() const;

  // --- ports
  Input<LandmarkObservations>& landmarks_in_ =
      input<LandmarkObservations>("landmarks", InputKind::kTrigger, "local landmark map (robot frame): one update each");
  Input<Odometry>& odometry_in_ =
      input<Odometry>("odometry", InputKind::kTrigger, "odometry: commanded v / omega held until the next sample", 256);
  Input<GpsFix>& gps_in_ = input<GpsFix>("gps", InputKind::kPassive, "optional GPS: prior (init: gps) and jump check");
  Input<CompassHeading>& compass_in_ =
      input<CompassHeading>("compass", InputKind::kPassive, "optional compass: prior heading and jump check");
  Output<GpsFix>& fix_out_ = output<GpsFix>("fix", "pose estimate as a virtual GPS fix (kEstimate while tracking)", "map");
  Output<::vtb::FilterStatistics>& stats_out_ = output<::vtb::FilterStatistics>("statistics", "filter statistics after each update");
  Output<Pose2DWithCovariance>& map_odom_out_ = output<Pose2DWithCovariance>(
      "map_odom", "T_map_odom: the odom frame in the map implied by the estimate and the newest odometry pose", "map");

  // --- parameters (defaults: ParticleFilterOptions{} unless stated)
  Param<std::int64_t>& global_particles_;
  Param<std::int64_t>& tracking_particles_;
  Param<double>& clutter_probability_;
  Param<double>& clutter_density_;
  Param<double>& gate_sigma_;
  Param<double>& wide_weight_;
  Param<double>& wide_inflation_;
  Param<double>& map_size_sigma_fraction_;
  Param<double>& size_sigma_min_;
  Param<double>& index_cell_size_;
  Param<double>& forward_var_per_m_;
  Param<double>& forward_var_per_rad_;
  Param<double>& lateral_var_per_m_;
  Param<double>& heading_var_per_rad_;
  Param<double>& heading_var_per_m_;
  Param<double>& xy_var_per_s_;
  Param<double>& heading_var_per_s_;
  Param<bool>& estimate_omega_scale_;
  Param<double>& omega_scale_mean_;
  Param<double>& omega_scale_sigma_;
  Param<double>& omega_scale_walk_;
  Param<double>& threshold_start_;
  Param<double>& threshold_end_;
  Param<double>& threshold_decay_;
  Param<double>& regenerate_spread_fraction_;
  Param<double>& regenerate_xy_min_;
  Param<double>& regenerate_xy_max_;
  Param<double>& regenerate_heading_min_;
  Param<double>& regenerate_heading_max_;
  Param<double>& convergence_xy_;
  Param<double>& convergence_heading_;
  Param<std::int64_t>& min_global_iterations_;
  Param<std::string>& resampling_;
  Param<double>& resample_ess_fraction_;
  Param<double>& roughening_xy_;
  Param<double>& roughening_heading_;
  Param<bool>& kidnap_detection_;
  Param<double>& quality_fast_rate_;
  Param<double>& quality_slow_rate_;
  Param<double>& kidnap_min_quality_;
  Param<double>& kidnap_drop_;
  Param<std::int64_t>& kidnap_patience_;
  Param<double>& reinit_sigma_xy_;
  Param<bool>& range_bias_;
  Param<double>& range_bias_gain_;
  Param<double>& range_bias_max_;
  Param<double>& range_bias_max_spread_;
  Param<double>& range_bias_max_residual_;
  Param<double>& range_bias_min_ratio_;
  Param<bool>& ambiguity_check_;
  Param<double>& ambiguity_switch_margin_;
  Param<std::int64_t>& ambiguity_shadow_particles_;
  Param<double>& global_covariance_scale_;
  Param<double>& pause_min_;
  Param<double>& pause_heading_per_s_;
  Param<double>& pause_heading_max_;
  Param<double>& pause_xy_per_m_;
  Param<double>& pause_xy_max_;
  Param<double>& pause_fraction_;
  Param<double>& ambiguity_tolerance_;
  Param<double>& ambiguity_min_fraction_;
  Param<double>& ambiguity_forgetting_;
  // initialization
  Param<std::string>& init_;
  Param<std::vector<double>>& initial_pose_;
  Param<std::vector<double>>& area_;
  Param<double>& area_margin_;
  Param<double>& prior_sigma_xy_;
  Param<double>& prior_sigma_heading_;
  // observations
  Param<bool>& use_identity_;
  Param<std::string>& class_map_;
  Param<std::string>& ignore_classes_;
  Param<std::int64_t>& min_observations_;
  Param<double>& sigma_range_;
  Param<double>& sigma_range_per_m_;
  Param<double>& sigma_bearing_;
  Param<std::vector<double>>& range_correction_bearing_;
  Param<double>& map_sigma_min_;
  // motion
  Param<double>& odometry_delay_;
  Param<double>& max_predict_step_;
  Param<double>& odometry_hold_;
  // output
  Param<bool>& publish_on_odometry_;
  Param<double>& jump_sigma_;
  Param<bool>& map_error_in_covariance_;

  // --- state
  LandmarkMap map_;  // the global map as the filter sees it (per-identity classes with use_identity)
  double map_variance_m2_ = 0.0;  // mean sigma_xy^2 of its landmarks
  std::unordered_map<std::string, std::string> class_map_table_;
  std::vector<std::string> ignored_classes_;
  std::unique_ptr<ParticleFilter> filter_;
  AreaOfInterest area_of_interest_;
  bool initialized_ = false;

  TimeNs origin_ns_ = 0;
  bool odometry_started_ = false;
  std::deque<Command> commands_;
  double t_cur_s_ = 0.0;     // prediction is complete up to here
  double v_mps_ = 0.0, omega_radps_ = 0.0;
  double command_t_s_ = 0.0;  // effective time of the command in force
  bool command_held_ = false;
  Pose2 pending_;             // increment since the last predict, robot frame at that time
  double pending_dt_s_ = 0.0;

  // counters
  std::uint64_t updates_ = 0;
  std::uint64_t odometry_samples_ = 0;
  std::uint64_t odometry_nonfinite_ = 0;
  std::uint64_t hold_expired_ = 0;
  std::uint64_t local_maps_ = 0;
  std::uint64_t local_maps_too_small_ = 0;
  std::uint64_t local_maps_before_odometry_ = 0;
  std::uint64_t local_maps_waiting_for_prior_ = 0;
  std::uint64_t observations_nonfinite_ = 0;
  std::uint64_t observations_unknown_ = 0;
  std::uint64_t observations_ignored_ = 0;
  std::uint64_t observations_used_ = 0;
  std::uint64_t jumps_ = 0;
  std::uint64_t jump_checks_ = 0;
  std::uint64_t fixes_ = 0;
  std::uint64_t nonfinite_estimates_ = 0;
  std::optional<double> first_input_s_;       // first odometry (or local map) time
  std::optional<double> convergence_time_s_;  // since first_input_s_
  std::string init_used_;
};

/// Adds localization.visual_gps and the vtb.FilterStatistics payload.
void register_localization_types(Registry& registry);

}  // namespace vtb::localization
