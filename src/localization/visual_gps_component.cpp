#include "vtb/localization/visual_gps_component.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "vtb/board/registry.hpp"
#include "vtb/core/error.hpp"
#include "vtb/localization/map_section.hpp"
#include "vtb/localization/map_to_odom.hpp"

namespace vtb::localization {

using nlohmann::json;

namespace {

std::string_view mode_name(FilterMode m) {
  switch (m) {
    case FilterMode::uninitialized: return "uninitialized";
    case FilterMode::global_search: return "global_search";
    case FilterMode::tracking: return "tracking";
  }
  return "uninitialized";
}

bool finite_pose(const PoseEstimate& e) {
  return std::isfinite(e.pose.x) && std::isfinite(e.pose.y) && std::isfinite(e.pose.theta) && e.covariance.allFinite();
}

std::vector<std::pair<std::string, InitMode>> init_mode_names() {
  return {{"uniform", InitMode::kUniform}, {"compass", InitMode::kCompass}, {"gps", InitMode::kGps},
          {"pose", InitMode::kPose}};
}

std::vector<std::pair<std::string, ResamplingScheme>> resampling_scheme_names() {
  std::vector<std::pair<std::string, ResamplingScheme>> names;
  for (const char* name : {"systematic", "stratified", "residual", "multinomial"})
    names.emplace_back(name, parse_resampling_scheme(name));
  return names;
}

template <class T>
const T* latest_payload(const Input<T>& in) {
  const auto s = in.peek_latest();
  return s ? s->payload.get() : nullptr;
}

}  // namespace

void VisualGpsOptions::validate() const {
  filter.validate();
  observations.validate();
  init.validate();
  odometry.validate();
  jump.validate();
  if (min_observations == 0) throw InputError("min_observations = 0 (must be > 0)");
}

GpsFix fix_from_estimate(const PoseEstimate& e, double map_variance_m2) {
  GpsFix fix;
  fix.has_heading = true;
  if (!finite_pose(e)) {  // never published as a fix: a no-fix instead
    fix.status = GpsFix::Status::kNoFix;
    fix.covariance = {1e6, 0, 0, 0, 1e6, 0, 0, 0, 1e6};
    fix.heading_variance_rad2 = 1e6;
    return fix;
  }
  // A pose only when the filter is confident (require_evidence: converged; else tracking).
  fix.status = e.confident ? GpsFix::Status::kEstimate : GpsFix::Status::kNoFix;
  fix.position = {e.pose.x, e.pose.y, 0.0};
  fix.covariance = {e.covariance(0, 0) + map_variance_m2, e.covariance(0, 1), 0.0, e.covariance(1, 0),
                    e.covariance(1, 1) + map_variance_m2, 0.0, 0.0, 0.0, 1e6};  // z is not estimated
  fix.heading_rad = e.pose.theta;
  fix.heading_variance_rad2 = e.covariance(2, 2);
  return fix;
}

VisualGpsComponent::VisualGpsComponent(const ComponentContext& context) : Component(context) {
  bind("global_particles", options_.filter.global_particle_count)
      .range(1, 1e7)
      .doc("particles during global search");
  bind("tracking_particles", options_.filter.tracking_particle_count)
      .range(1, 1e7)
      .doc("particles during tracking");
  bind("clutter_probability", options_.filter.likelihood.clutter_probability)
      .range(1e-9, 1.0 - 1e-9)
      .doc("probability that an observation is clutter (false detection, map error, wrong identity)");
  bind("clutter_density_per_m2", options_.filter.likelihood.clutter_density_per_m2)
      .unit("1/m²")
      .range(1e-12, 1e6)
      .doc("clutter density over the detection area (about 1 / area)");
  bind("gate_sigma", options_.filter.likelihood.gate_sigma)
      .range(0.1, 100.0)
      .doc("candidates farther than this many sigmas are not considered");
  bind("wide_weight", options_.filter.likelihood.wide_weight)
      .range(0.0, 0.999)
      .doc("weight of the wide (heavy-tail) match component");
  bind("wide_inflation", options_.filter.likelihood.wide_inflation)
      .range(1.0, 100.0)
      .doc("sigma factor of the wide match component");
  bind("map_size_sigma_fraction", options_.filter.likelihood.map_size_sigma_fraction)
      .range(0.0, 10.0)
      .doc("relative sigma of the map's landmark sizes");
  bind("size_sigma_min_m", options_.filter.likelihood.size_sigma_min_m)
      .unit("m")
      .range(1e-6, 100.0)
      .doc("floor of the size sigma");
  bind("index_cell_size_m", options_.filter.index_cell_size_m)
      .unit("m")
      .range(0.0, 1e4)
      .doc("spatial index cell, 0 = automatic");
  bind("forward_var_per_m", options_.filter.motion.forward_var_per_m)
      .unit("m²/m")
      .range(0.0, 10.0)
      .doc("motion noise: forward variance per metre travelled");
  bind("forward_var_per_rad", options_.filter.motion.forward_var_per_rad)
      .unit("m²/rad")
      .range(0.0, 10.0)
      .doc("motion noise: forward variance per radian turned");
  bind("lateral_var_per_m", options_.filter.motion.lateral_var_per_m)
      .unit("m²/m")
      .range(0.0, 10.0)
      .doc("motion noise: lateral variance per metre travelled");
  bind("heading_var_per_rad", options_.filter.motion.heading_var_per_rad)
      .unit("rad²/rad")
      .range(0.0, 10.0)
      .doc("motion noise: heading variance per radian turned");
  bind("heading_var_per_m", options_.filter.motion.heading_var_per_m)
      .unit("rad²/m")
      .range(0.0, 10.0)
      .doc("motion noise: heading variance per metre travelled");
  bind("xy_var_per_s", options_.filter.motion.xy_var_per_s)
      .unit("m²/s")
      .range(0.0, 10.0)
      .doc("motion noise: position diffusion even when still");
  bind("heading_var_per_s", options_.filter.motion.heading_var_per_s)
      .unit("rad²/s")
      .range(0.0, 10.0)
      .doc("motion noise: heading diffusion even when still");
  bind("estimate_omega_scale", options_.filter.estimate_omega_scale)
      .doc("carry an angular-rate scale in each particle (odometry heading-rate scale error)");
  bind("omega_scale_mean", options_.filter.omega_scale_mean)
      .range(1e-3, 100.0)
      .doc("initial mean of the angular-rate scale");
  bind("omega_scale_sigma", options_.filter.omega_scale_sigma)
      .range(0.0, 10.0)
      .doc("initial spread of the angular-rate scale");
  bind("omega_scale_walk_per_sqrt_s", options_.filter.omega_scale_walk_per_sqrt_s)
      .unit("1/√s")
      .range(0.0, 10.0)
      .doc("random walk of the angular-rate scale");
  bind("threshold_start", options_.filter.threshold_start)
      .range(1e-6, 1e6)
      .doc("global search: first elimination margin below the best log-weight");
  bind("threshold_end", options_.filter.threshold_end)
      .range(1e-6, 1e6)
      .doc("global search: final elimination margin (<= threshold_start)");
  bind("threshold_decay", options_.filter.threshold_decay)
      .range(1e-6, 1.0)
      .doc("global search: margin factor per iteration (the threshold rises)");
  bind("regenerate_spread_fraction", options_.filter.regenerate_spread_fraction)
      .range(1e-6, 100.0)
      .doc("regenerated particles scatter with this fraction of the survivor spread");
  bind("regenerate_sigma_xy_min_m", options_.filter.regenerate_sigma_xy_min_m)
      .unit("m")
      .range(1e-9, 1e6)
      .doc("floor of the regeneration sigma");
  bind("regenerate_sigma_xy_max_m", options_.filter.regenerate_sigma_xy_max_m)
      .unit("m")
      .range(1e-9, 1e6)
      .doc("ceiling of the regeneration sigma");
  bind("regenerate_sigma_heading_min_rad", options_.filter.regenerate_sigma_heading_min_rad)
      .unit("rad")
      .range(1e-9, 10.0)
      .doc("floor of the regeneration heading sigma");
  bind("regenerate_sigma_heading_max_rad", options_.filter.regenerate_sigma_heading_max_rad)
      .unit("rad")
      .range(1e-9, 10.0)
      .doc("ceiling of the regeneration heading sigma");
  bind("convergence_spread_xy_m", options_.filter.convergence_spread_xy_m)
      .unit("m")
      .range(1e-9, 1e6)
      .doc("global search ends when the position spread is below this ...");
  bind("convergence_spread_heading_rad", options_.filter.convergence_spread_heading_rad)
      .unit("rad")
      .range(1e-9, 10.0)
      .doc("... and the heading spread below this");
  bind("min_global_iterations", options_.filter.min_global_iterations)
      .range(0, 1e6)
      .doc("global-search iterations before convergence is accepted");
  bind("resampling", options_.filter.resampling, resampling_scheme_names())
      .doc("resampling scheme while tracking");
  bind("resample_ess_fraction", options_.filter.resample_ess_fraction)
      .range(1e-6, 1.0)
      .doc("resample when ESS < fraction * N");
  bind("roughening_sigma_xy_m", options_.filter.roughening_sigma_xy_m)
      .unit("m")
      .range(0.0, 100.0)
      .doc("jitter after resampling");
  bind("roughening_sigma_heading_rad", options_.filter.roughening_sigma_heading_rad)
      .unit("rad")
      .range(0.0, 10.0)
      .doc("heading jitter after resampling");
  bind("kidnap_detection", options_.filter.kidnap.detection)
      .doc("detect a kidnapped robot and re-initialize");
  bind("quality_fast_rate", options_.filter.kidnap.quality_fast_rate)
      .range(1e-6, 1.0)
      .doc("EMA rate of the short-term match quality");
  bind("quality_slow_rate", options_.filter.kidnap.quality_slow_rate)
      .range(1e-6, 1.0)
      .doc("EMA rate of the long-term match quality (<= fast)");
  bind("kidnap_min_quality", options_.filter.kidnap.min_quality)
      .range(-1e6, 1e6)
      .doc("kidnapped when the short-term quality stays below this ...");
  bind("kidnap_drop", options_.filter.kidnap.drop)
      .range(0.0, 1e6)
      .doc("... or this far below the long-term quality ...");
  bind("kidnap_patience", options_.filter.kidnap.patience)
      .range(1, 1e6)
      .doc("... for this many updates in a row");
  bind("reinit_sigma_xy_m", options_.filter.kidnap.reinit_sigma_xy_m)
      .unit("m")
      .range(1e-6, 1e6)
      .doc("re-initialization spread around the last estimate when no area is known");
  bind("range_bias", options_.filter.range_bias.estimate)
      .doc("learn a per-landmark range bias online while tracking");
  bind("range_bias_gain", options_.filter.range_bias.gain)
      .range(1e-9, 1.0)
      .doc("EMA rate of the range-bias estimate");
  bind("range_bias_max_m", options_.filter.range_bias.max_abs_m)
      .unit("m")
      .range(0.0, 100.0)
      .doc("clamp of the range-bias estimate");
  bind("range_bias_max_spread_m", options_.filter.range_bias.max_spread_m)
      .unit("m")
      .range(1e-9, 100.0)
      .doc("learn only while the position spread is below this");
  bind("range_bias_max_residual_m", options_.filter.range_bias.max_residual_m)
      .unit("m")
      .range(1e-9, 100.0)
      .doc("sightings with a larger residual are not used");
  bind("range_bias_min_ratio", options_.filter.range_bias.min_ratio)
      .range(1e-9, 1e6)
      .doc("the match must explain the sighting this much better than clutter");
  bind("ambiguity_check", options_.filter.ambiguity.check)
      .doc("track the map's self-similar alternatives (hidden identities, symmetric layouts)");
  bind("ambiguity_switch_margin", options_.filter.ambiguity.switch_margin)
      .range(1e-6, 1e6)
      .doc("switch to an alternative that explains the recent maps this much better [nats]");
  bind("ambiguity_shadow_particles", options_.filter.ambiguity.shadow_particles)
      .range(0, 1e6)
      .doc("> 0: each self-similar alternative is a tracked cloud of this many particles (scored as fairly as "
           "the main cloud); 0 = a fixed 5x5x5 grid around the transformed estimate");
  bind("candidate_search", options_.filter.candidates.enabled)
      .doc("global search: pose candidates from pairs of detected landmarks looked up in an index of the map's "
           "pairs, verified on the whole local map and seeded into the cloud (scales with the map)");
  bind("candidate_pair_min_m", options_.filter.candidates.pair_min_m)
      .unit("m")
      .range(1e-3, 1e4)
      .doc("distance band of the indexed landmark pairs: shortest");
  bind("candidate_pair_max_m", options_.filter.candidates.pair_max_m)
      .unit("m")
      .range(1e-3, 1e4)
      .doc("distance band of the indexed landmark pairs: longest (index memory grows with its area)");
  bind("candidate_query_pairs", options_.filter.candidates.query_pairs)
      .range(1, 1e4)
      .doc("local landmark pairs looked up per search");
  bind("candidate_refine_count", options_.filter.candidates.refine_count)
      .range(1, 1e6)
      .doc("best hypotheses (after the prefilter) refined and verified on the whole local map");
  bind("candidate_max", options_.filter.candidates.max_candidates)
      .range(1, 1e4)
      .doc("distinct candidates kept and seeded");
  bind("candidate_search_iterations", options_.filter.candidates.search_iterations)
      .range(1, 1e6)
      .doc("global-search iterations (local maps) that search for candidates");
  bind("candidate_seed_fraction", options_.filter.candidates.seed_fraction)
      .range(1e-9, 1.0)
      .doc("share of the particles seeded around the candidates");
  bind("candidate_submap_m", options_.filter.candidates.submap.length_m)
      .unit("m")
      .range(0.0, 1e5)
      .doc("> 0: the candidate search looks at the landmarks seen over this many metres of driving, registered "
           "by odometry, each once (a sparse scene's constellation); 0 = the latest local map alone");
  bind("candidate_submap_merge_m", options_.filter.candidates.submap.merge_radius_m)
      .unit("m")
      .range(1e-6, 100.0)
      .doc("submap: a sighting this close to a landmark of its class already in the submap is that landmark");
  bind("candidate_submap_drift_per_m", options_.filter.candidates.submap.drift_per_m)
      .range(0.0, 1.0)
      .doc("submap: odometry drift, 1-sigma position error per metre driven since a landmark was last seen");
  bind("require_evidence", options_.filter.evidence.require_evidence)
      .doc("give the estimate as a fix only when the evidence says converged (matches consistent with their "
           "covariances over the window, clearly better than the rival); else whenever the filter tracks");
  bind("evidence_max_mean_nis", options_.filter.evidence.max_mean_nis)
      .range(1e-6, 1e6)
      .doc("consistent: mean normalized innovation squared of the matched sightings at most this (about 2 "
           "where the model holds)");
  bind("evidence_min_matched_fraction", options_.filter.evidence.min_matched_fraction)
      .range(0.0, 1.0)
      .doc("consistent: at least this share of the sightings matched at the estimate");
  bind("evidence_window", options_.filter.evidence.window)
      .range(1, 1e6)
      .doc("local maps averaged by the consistency test");
  bind("evidence_min_log_ratio", options_.filter.evidence.min_log_ratio)
      .range(1e-6, 1e6)
      .doc("converged: the estimate explains the maps since convergence this much better than its rival [nats]");
  bind("evidence_lost_after", options_.filter.evidence.lost_after)
      .range(0, 1e9)
      .doc("tracking but inconsistent for this many local maps in a row: search again over the area reachable "
           "since the last converged estimate; 0 = never");
  bind("global_search_covariance_scale", options_.filter.global_search_covariance_scale)
      .range(1.0, 1e6)
      .doc("global search only: observation covariances times this (a tempered "
           "likelihood for sharp sighting models); 1 = off");
  bind("pause_recovery_min_s", options_.filter.pause_recovery.min_pause_s)
      .unit("s")
      .range(0.0, 1e6)
      .doc("a local map after at least this long without one spreads part of the cloud (rotation "
           "about the last estimate + shift); 0 = off");
  bind("pause_recovery_heading_per_s", options_.filter.pause_recovery.sigma_heading_per_s)
      .unit("rad/s")
      .range(0.0, 10.0)
      .doc("pause recovery: heading-error sigma per second of pause");
  bind("pause_recovery_max_heading_rad", options_.filter.pause_recovery.max_sigma_heading_rad)
      .unit("rad")
      .range(0.0, 10.0)
      .doc("pause recovery: clamp of the heading sigma");
  bind("pause_recovery_xy_per_m", options_.filter.pause_recovery.sigma_xy_per_m)
      .range(0.0, 10.0)
      .doc("pause recovery: position sigma per metre driven in the pause [m/m]");
  bind("pause_recovery_max_xy_m", options_.filter.pause_recovery.max_sigma_xy_m)
      .unit("m")
      .range(0.0, 1e3)
      .doc("pause recovery: clamp of the position sigma");
  bind("pause_recovery_fraction", options_.filter.pause_recovery.fraction)
      .range(0.0, 1.0)
      .doc("pause recovery: fraction of the particles spread");
  bind("ambiguity_match_tolerance_m", options_.filter.ambiguity.match_tolerance_m)
      .unit("m")
      .range(1e-6, 1e4)
      .doc("self-similarity: a transformed landmark matches within this");
  bind("ambiguity_min_matched_fraction", options_.filter.ambiguity.min_matched_fraction)
      .range(1e-6, 1.0)
      .doc("self-similarity: fraction of the map's landmarks that must match");
  bind("ambiguity_forgetting", options_.filter.ambiguity.forgetting)
      .range(1e-6, 1.0)
      .doc("forgetting factor of the alternatives' evidence per local map");
  bind("init", options_.init.mode, init_mode_names())
      .doc("uniform over `area` (x, y, heading); compass: uniform over `area` in x, y with the heading "
           "within 3 sigma of the first compass reading; gps: around the first GPS fix (+ compass heading); "
           "pose: around `initial_pose` (e.g. the last known position of a traverse)");
  bind("initial_pose", options_.init.initial_pose)
      .doc("init: pose — [x_m, y_m, heading_rad] in the map frame, with prior_sigma_xy_m and "
           "prior_sigma_heading_rad");
  bind("area", options_.init.area)
      .unit("m")
      .doc("global-init area [x_min, x_max, y_min, y_max] in the map frame; empty = map bounding box + "
           "area_margin_m");
  bind("area_margin_m", options_.init.area_margin_m).unit("m").range(0.0, 1e6).doc("margin around the map's bounding box");
  bind("prior_sigma_xy_m", options_.init.prior_sigma_xy_m)
      .unit("m")
      .range(0.0, 1e6)
      .doc("init: gps position sigma; 0 = from the fix's covariance");
  bind("prior_sigma_heading_rad", options_.init.prior_sigma_heading_rad)
      .unit("rad")
      .range(0.0, 10.0)
      .doc("init: gps heading sigma; 0 = from the compass (or fix) variance, else unknown");
  bind("use_identity", options_.observations.use_identity)
      .doc("the observation's identity selects the map landmark of that id (else class-based, anonymous)");
  bind("class_map", options_.observations.class_map)
      .doc("observation class -> map class, e.g. \"landmark=tube,boulder=rock\"; unlisted classes as is");
  bind("ignore_classes", options_.observations.ignore_classes)
      .doc("observation classes dropped before the filter (comma separated), e.g. \"robot\"");
  bind("min_observations", options_.min_observations).range(1, 1e6).doc("usable observations a local map needs for an update");
  bind("sigma_range_m", options_.observations.sigma_range_m)
      .unit("m")
      .range(0.0, 1e3)
      .doc("> 0: replace each observation's covariance by one from range / bearing sigmas (range sigma "
           "at 0 m); 0 = use the observation's covariance");
  bind("sigma_range_per_m", options_.observations.sigma_range_per_m)
      .range(0.0, 10.0)
      .doc("range sigma growth per metre of range (with sigma_range_m)");
  bind("sigma_bearing_rad", options_.observations.sigma_bearing_rad)
      .unit("rad")
      .range(1e-9, 10.0)
      .doc("bearing sigma (with sigma_range_m)");
  bind("range_correction_bearing", options_.observations.range_correction_bearing)
      .doc("apparent-size ranging that depends on where the landmark is in the image: [c0, c2, c4] with "
           "range_true = range / (1 + c0 + c2 b^2 + c4 b^4), b = |bearing| clamped to 1 rad (a lens "
           "calibration); empty = none");
  bind("map_sigma_min_m", options_.observations.map_sigma_min_m)
      .unit("m")
      .range(0.0, 1e3)
      .doc("floor of the map landmarks' position sigma");
  bind("odometry_delay_s", options_.odometry.command_delay_s)
      .unit("s")
      .range(0.0, 10.0)
      .doc("odometry commands take effect this long after their stamp (MRCLAM: 0.25)");
  bind("max_predict_step_s", options_.odometry.max_step_s)
      .unit("s")
      .range(1e-4, 10.0)
      .doc("odometry is integrated into increments of at most this");
  bind("odometry_hold_s", options_.odometry.max_hold_s)
      .unit("s")
      .range(0.0, 1e6)
      .doc("a command holds this long without a new sample, then the robot counts as stopped");
  bind("publish_on_odometry", options_.publish_on_odometry)
      .doc("also publish `fix` at every odometry sample (estimate + pending increment)");
  bind("jump_sigma", options_.jump.jump_sigma)
      .range(0.1, 1e6)
      .doc("an estimate farther than this many sigmas from the latest GPS fix / compass is a jump");
  bind("map_error_in_covariance", options_.map_error_in_covariance)
      .doc("add the map's own position error to the published covariance: every particle sees the same "
           "(wrong) map, so its spread misses it; mean map sigma^2 / matched landmarks per axis");
  declare_moving_frame(kOdomFrame, kMapFrame, map_odom_out_);
  declare_moving_frame(kBaseLinkFrame, kOdomFrame, odometry_in_);
}

std::string VisualGpsComponent::who() const { return fmt::format("{} '{}'", type(), name()); }

void VisualGpsComponent::configure() {
  const LandmarkMap* global = resources() ? resources()->find<LandmarkMap>() : nullptr;
  if (global == nullptr) {
    throw InputError(fmt::format("{} needs a landmark map", who()), std::nullopt,
                     "add a `map:` section to the scenario (file: MAP.csv|.geojson, or attachment: NAME when replaying)");
  }
  options_.filter.seed = stream_seed();
  try {
    options_.observations.validate();
    observations_.emplace(options_.observations, *global);
    init_.emplace(options_.init, observations_->filter_map());
    options_.validate();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", who(), e.message()), std::nullopt,
                     e.suggestion().empty() ? "see `vtb components localization.visual_gps`" : e.suggestion());
  }
  odometry_ = OdometryInput(options_.odometry);
  jumps_.emplace(options_.jump);
  filter_ = std::make_unique<ParticleFilter>(observations_->filter_map(), options_.filter);
}

void VisualGpsComponent::start(TimeNs start_time) {
  origin_ns_ = start_time;
  if (init_->needs_gps() && !gps_in_.connected()) {
    throw InputError(fmt::format("{}: init: gps needs the `gps` input connected", who()), std::nullopt,
                     "connect a GPS fix to .gps, or use init: uniform");
  }
  if (init_->needs_compass() && !compass_in_.connected()) {
    throw InputError(fmt::format("{}: init: compass needs the `compass` input connected", who()), std::nullopt,
                     "connect a compass heading to .compass, or use init: uniform");
  }
  init_->start(*filter_);
}

void VisualGpsComponent::react(TimeNs now) {
  // Odometry first (producer-first order puts all sources of this instant before us; odometry
  // stamped at or before a local map must be integrated before that map's update).
  bool odometry_fresh = false;
  odometry_in_.consume([&](const Sample<Odometry>& s) {
    on_odometry(s);
    odometry_fresh = true;
  });
  landmarks_in_.consume([&](const Sample<LandmarkObservations>& s) { on_landmarks(s); });
  if (odometry_fresh && options_.publish_on_odometry && init_->initialized() && odometry_.time()) {
    odometry_.integrate_to(seconds(now), *filter_);
    publish_fix(now, &odometry_.pending());
  }
}

void VisualGpsComponent::on_odometry(const Sample<Odometry>& sample) {
  ++odometry_samples_;
  const Odometry& o = *sample.payload;
  const double t = seconds(sample.stamp);
  if (!first_input_s_ && std::isfinite(o.linear_velocity_mps) && std::isfinite(o.angular_velocity_radps))
    first_input_s_ = t;
  odometry_.add(t, o.linear_velocity_mps, o.angular_velocity_radps);
}

bool VisualGpsComponent::advance_to(double t_s) {
  if (!odometry_in_.connected()) {
    if (!first_input_s_) first_input_s_ = t_s;
    return true;
  }
  if (!odometry_.time()) return false;  // the motion starts with the first odometry sample
  odometry_.integrate_to(t_s, *filter_);
  return true;
}

void VisualGpsComponent::on_landmarks(const Sample<LandmarkObservations>& sample) {
  ++local_maps_;
  const double t = seconds(sample.stamp);
  if (!advance_to(t)) {
    ++local_maps_before_odometry_;
    return;
  }
  if (!init_->try_initialize(*filter_, latest_payload(gps_in_), latest_payload(compass_in_))) {
    ++local_maps_waiting_for_prior_;
    return;
  }
  const ObservationAdapter::Result converted = observations_->convert(*sample.payload);
  observations_ignored_ += converted.ignored;
  observations_nonfinite_ += converted.nonfinite;
  observations_unknown_ += converted.unknown;
  if (converted.local.size() < options_.min_observations || converted.local.empty()) {
    ++local_maps_too_small_;
    return;
  }
  odometry_.flush(*filter_);
  const UpdateReport r = filter_->update(converted.local);
  ++updates_;
  observations_used_ += r.used;
  if (filter_->confident() && !convergence_time_s_) convergence_time_s_ = t - first_input_s_.value_or(t);
  // Time in each state: each update's state holds until the next update.
  if (last_update_s_) state_time_s_[static_cast<std::size_t>(last_state_)] += t - *last_update_s_;
  last_update_s_ = t;
  last_state_ = r.state;
  publish_fix(sample.stamp, nullptr);
  publish_statistics(sample.stamp, r, converted.skipped());
}

void VisualGpsComponent::publish_fix(TimeNs stamp, const Pose2* pending_increment) {
  PoseEstimate e = filter_->estimate();
  if (pending_increment != nullptr) e.pose = e.pose * *pending_increment;
  // The particles' spread is the filter's uncertainty given the map; the map's own error (shared
  // by every particle, averaged over the matched landmarks) comes on top.
  const double matched = static_cast<double>(std::max<std::size_t>(filter_->summary().last_matched, 1));
  const double map_var = options_.map_error_in_covariance ? observations_->map_variance_m2() / matched : 0.0;
  if (finite_pose(e)) {
    jumps_->check(e, latest_payload(gps_in_), latest_payload(compass_in_));
  } else {
    ++nonfinite_estimates_;
  }
  ++fixes_;
  const GpsFix fix = fix_from_estimate(e, map_var);
  fix_out_.publish(stamp, fix);
  const auto odometry = odometry_in_.peek_latest();
  if (fix.status == GpsFix::Status::kEstimate && odometry) {
    map_odom_out_.publish(stamp, Pose2DWithCovariance{map_to_odom(e.pose, odometry->value().pose), {}});
  }
}

void VisualGpsComponent::publish_statistics(TimeNs stamp, const UpdateReport& r, std::uint64_t skipped) {
  const auto& s = filter_->summary();
  FilterStatistics fs;
  fs.mode = std::string(mode_name(s.mode));
  fs.particle_count = s.particle_count;
  fs.ess = std::isfinite(r.ess) ? r.ess : 0.0;
  fs.spread_xy_m = std::isfinite(s.spread_xy_m) ? s.spread_xy_m : 0.0;
  fs.spread_heading_rad = std::isfinite(s.spread_heading_rad) ? s.spread_heading_rad : 0.0;
  fs.global_iterations = s.global_search_iterations;
  fs.matched_landmarks = r.matched;
  fs.observations_used = r.used;
  fs.observations_skipped = skipped + r.skipped_nonfinite + r.skipped_unknown_class;
  fs.updates = updates_;
  fs.kidnaps = s.kidnaps + s.mode_switches;
  fs.jumps = jumps_->jumps();
  fs.state = std::string(to_string(r.state));
  fs.mean_nis = r.mean_nis;
  fs.rival_evidence = s.rival_evidence;
  for (const auto& m : filter_->modes()) {
    if (fs.modes.size() >= 8) break;
    fs.modes.push_back({m.pose.x, m.pose.y, m.pose.theta, m.mass});
  }
  stats_out_.publish(stamp, std::move(fs));
}

json VisualGpsComponent::report() const {
  json r;
  if (filter_) {
    const auto& s = filter_->summary();
    r["filter"] = s.brief();
    r["mode"] = std::string(mode_name(s.mode));
    r["kidnaps"] = s.kidnaps;
    r["mode_switches"] = s.mode_switches;
    r["pause_recoveries"] = s.pause_recoveries;
    r["resamplings"] = s.resamplings;
    r["global_search_iterations"] = s.global_search_iterations;
    r["mean_update_time_s"] = s.mean_update_time_s();
  }
  if (init_ && init_->initialized()) {
    r["init"] = init_->used();
  } else if (init_ && !init_->area() && !init_->needs_gps() && init_->mode() != InitMode::kPose) {
    r["init"] = "no area to search: the map has no landmarks (give the component an `area`)";
  } else {
    r["init"] = "waiting for a prior";
  }
  r["map_landmarks"] = observations_ ? observations_->filter_map().size() : 0;
  r["updates"] = updates_;
  r["fixes"] = fixes_;
  r["local_maps"] = local_maps_;
  r["local_maps_too_small"] = local_maps_too_small_;
  r["local_maps_before_odometry"] = local_maps_before_odometry_;
  r["local_maps_waiting_for_prior"] = local_maps_waiting_for_prior_;
  r["observations_used"] = observations_used_;
  r["observations_nonfinite"] = observations_nonfinite_;
  r["observations_unknown"] = observations_unknown_;
  r["observations_ignored"] = observations_ignored_;
  r["odometry_samples"] = odometry_samples_;
  r["odometry_nonfinite"] = odometry_.rejected_nonfinite();
  r["odometry_hold_expired"] = odometry_.hold_expirations();
  r["jump_checks"] = jumps_ ? jumps_->checks() : 0;
  r["jumps"] = jumps_ ? jumps_->jumps() : 0;
  r["nonfinite_estimates"] = nonfinite_estimates_;
  // since the first odometry sample (the first local map without odometry)
  r["convergence_time_s"] = convergence_time_s_ ? json(*convergence_time_s_) : json(nullptr);
  r["state"] = filter_ ? std::string(to_string(filter_->state())) : std::string("searching");
  r["time_searching_s"] = state_time_s_[0];
  r["time_ambiguous_s"] = state_time_s_[1];
  r["time_converged_s"] = state_time_s_[2];
  // The same as run metrics (summary.json "metrics", sweeps' results.csv).
  const std::string p = name() + "_";
  r["metrics"] = json{{p + "time_searching_s", state_time_s_[0]},
                      {p + "time_ambiguous_s", state_time_s_[1]},
                      {p + "time_converged_s", state_time_s_[2]}};
  return r;
}

void register_localization_types(Registry& registry) {
  registry.add_section("map", handle_map_section);
  registry.add_component<VisualGpsComponent>(
      "localization.visual_gps", ComponentKind::kLocalization,
      "The Visual GPS: a particle filter that matches each local landmark map (robot frame) against the global "
      "landmark map (the scenario's `map:` section) by class or identity; global initialization over an area (or "
      "around a GPS fix / compass heading), odometry prediction with held commands, tracking with resampling, "
      "kidnap detection. Publishes the pose as a virtual GPS fix (frame map) and filter statistics.");
}

}  // namespace vtb::localization
