#pragma once
// localization.visual_gps: the Visual GPS particle filter as an IO-board component — a thin
// adapter around value stages, each with its own options:
//
//   odometry      OdometryInput: the commanded v / omega of each sample held until the next one (at
//                 most `odometry_hold_s`), applied `odometry_delay_s` after its stamp, integrated
//                 along arcs into increments of at most `max_predict_step_s`; the remainder of a
//                 step stays pending between updates (integrate_to), so updates do not cut steps.
//   observations  ObservationAdapter: class map, ignored classes, range correction, the range /
//                 bearing noise model, conversion to the filter's local landmarks; the filter's view
//                 of the global map.
//   init          InitPolicy: uniform over an area, uniform with a compass heading, around a GPS
//                 fix, or around a given pose.
//   filter        ParticleFilter (particle_filter.hpp).
//   jumps         JumpMonitor: tracking estimates against the latest GPS fix / compass.
//
// One reaction reads: take odometry -> advance -> convert -> update -> publish.
//
//   landmarks (trigger)  vtb.LandmarkObservations, robot frame: one filter update per local map
//   odometry  (trigger)  vtb.Odometry; before each update the prediction is brought up to the
//                        local map's time
//   gps, compass (passive, optional): initialization around a prior (`init: gps`, `init: compass`)
//                        and jump detection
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
// Parameters bind to the fields of VisualGpsOptions (one declaration each; the defaults are the
// Options structs' own).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "vtb/board/component.hpp"
#include "vtb/board/types.hpp"
#include "vtb/localization/init_policy.hpp"
#include "vtb/localization/jump_monitor.hpp"
#include "vtb/localization/observation_adapter.hpp"
#include "vtb/localization/odometry_input.hpp"
#include "vtb/localization/particle_filter.hpp"
#include "vtb/sensors/filter_statistics.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb {
class Registry;
}  // namespace vtb

namespace vtb::localization {

/// Everything localization.visual_gps is configured with; its parameters bind to these fields.
struct VisualGpsOptions {
  ParticleFilterOptions filter;             ///< the particle filter (its seed is the component's stream)
  ObservationAdapterOptions observations;   ///< local landmark maps -> the filter's observations
  InitOptions init;                         ///< how the filter starts
  /// Odometry commands: no delay, steps of 0.1 s, a command held 2 s at the most.
  OdometryInputOptions odometry{.command_delay_s = 0.0, .max_step_s = 0.1, .max_hold_s = 2.0};
  JumpOptions jump;                         ///< estimate vs GPS / compass
  std::size_t min_observations = 1;         ///< usable observations a local map needs for an update, > 0
  bool publish_on_odometry = false;         ///< also publish the fix at every odometry sample
  /// Add the map's own position error to the published covariance (mean map sigma^2 / matched
  /// landmarks per axis): every particle sees the same (wrong) map, so their spread misses it.
  bool map_error_in_covariance = true;

  /// Throws InputError naming the first bad field (each part's own validate()).
  void validate() const;
};

/// The fix published for an estimate (and the odometry increment since it, with publish_on_odometry):
/// kEstimate while tracking, kNoFix before; a non-finite estimate becomes a kNoFix with huge
/// covariances. `map_variance_m2` is added to the x and y variances (0: none).
[[nodiscard]] GpsFix fix_from_estimate(const PoseEstimate& estimate, double map_variance_m2);

class VisualGpsComponent final : public Component {
 public:
  explicit VisualGpsComponent(const ComponentContext& context);

  void configure() override;
  void start(TimeNs start_time) override;
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

  /// The filter (after configure()); for tests.
  [[nodiscard]] const ParticleFilter* filter() const { return filter_.get(); }
  [[nodiscard]] const VisualGpsOptions& options() const { return options_; }

 private:
  [[nodiscard]] double seconds(TimeNs t) const { return static_cast<double>(t - origin_ns_) * 1e-9; }
  void on_odometry(const Sample<Odometry>& sample);
  void on_landmarks(const Sample<LandmarkObservations>& sample);
  /// Brings the prediction up to a local map's time; false if the map comes before any odometry.
  bool advance_to(double t_s);
  void publish_fix(TimeNs stamp, const Pose2* pending_increment);
  void publish_statistics(TimeNs stamp, const UpdateReport& report, std::uint64_t skipped);
  [[nodiscard]] std::string who() const;

  // --- ports
  Input<LandmarkObservations>& landmarks_in_ =
      input<LandmarkObservations>("landmarks", InputKind::kTrigger, "local landmark map (robot frame): one update each");
  Input<Odometry>& odometry_in_ =
      input<Odometry>("odometry", InputKind::kTrigger, "odometry: commanded v / omega held until the next sample", 256);
  Input<GpsFix>& gps_in_ = input<GpsFix>("gps", InputKind::kPassive, "optional GPS: prior (init: gps) and jump check");
  Input<CompassHeading>& compass_in_ =
      input<CompassHeading>("compass", InputKind::kPassive, "optional compass: prior heading and jump check");
  Output<GpsFix>& fix_out_ = output<GpsFix>("fix", "pose estimate as a virtual GPS fix (kEstimate while tracking)", "map");
  Output<FilterStatistics>& stats_out_ = output<FilterStatistics>("statistics", "filter statistics after each update");
  Output<Pose2DWithCovariance>& map_odom_out_ = output<Pose2DWithCovariance>(
      "map_odom", "T_map_odom: the odom frame in the map implied by the estimate and the newest odometry pose", "map");

  // --- configuration (the parameters write into it; see the constructor)
  VisualGpsOptions options_;

  // --- stages (after configure())
  OdometryInput odometry_;
  std::optional<ObservationAdapter> observations_;
  std::optional<InitPolicy> init_;
  std::unique_ptr<ParticleFilter> filter_;
  std::optional<JumpMonitor> jumps_;

  // --- run state and counters
  TimeNs origin_ns_ = 0;
  std::uint64_t updates_ = 0;
  std::uint64_t odometry_samples_ = 0;
  std::uint64_t local_maps_ = 0;
  std::uint64_t local_maps_too_small_ = 0;
  std::uint64_t local_maps_before_odometry_ = 0;
  std::uint64_t local_maps_waiting_for_prior_ = 0;
  std::uint64_t observations_nonfinite_ = 0;
  std::uint64_t observations_unknown_ = 0;
  std::uint64_t observations_ignored_ = 0;
  std::uint64_t observations_used_ = 0;
  std::uint64_t fixes_ = 0;
  std::uint64_t nonfinite_estimates_ = 0;
  std::optional<double> first_input_s_;       // first odometry (or local map) time
  std::optional<double> convergence_time_s_;  // since first_input_s_ (first converged update)
  std::optional<double> last_update_s_;
  LocalizationState last_state_ = LocalizationState::searching;
  std::array<double, 3> state_time_s_{};      // searching, ambiguous, converged (until the latest update)
};

/// Adds localization.visual_gps and the `map:` scenario section.
void register_localization_types(Registry& registry);

}  // namespace vtb::localization
