#include "vtb/localization/visual_gps_component.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vtb/board/registry.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/localization/map_section.hpp"
#include "vtb/localization/map_to_odom.hpp"


namespace vtb::localization {

using nlohmann::json;

namespace {

const ParticleFilterOptions& defaults() {
  static const ParticleFilterOptions d{};
  return d;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(sep, begin), text.size());
    std::string part = text.substr(begin, end - begin);
    const auto a = part.find_first_not_of(" \t");
    const auto b = part.find_last_not_of(" \t");
    part = a == std::string::npos ? std::string() : part.substr(a, b - a + 1);
    if (!part.empty()) parts.push_back(part);
    begin = end + 1;
  }
  return parts;
}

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

}  // namespace

VisualGpsComponent::VisualGpsComponent(const ComponentContext& context)
    : Component(context),
      global_particles_(param("global_particles", static_cast<int>(defaults().global_particle_count))
                            .range(1, 1e7)
                            .doc("particles during global search")),
      tracking_particles_(param("tracking_particles", static_cast<int>(defaults().tracking_particle_count))
                              .range(1, 1e7)
                              .doc("particles during tracking")),
      clutter_probability_(param<double>("clutter_probability", defaults().likelihood.clutter_probability)
                               .range(1e-9, 1.0 - 1e-9)
                               .doc("probability that an observation is clutter (false detection, map error, wrong identity)")),
      clutter_density_(param<double>("clutter_density_per_m2", defaults().likelihood.clutter_density_per_m2)
                           .unit("1/m²")
                           .range(1e-12, 1e6)
                           .doc("clutter density over the detection area (about 1 / area)")),
      gate_sigma_(param<double>("gate_sigma", defaults().likelihood.gate_sigma)
                      .range(0.1, 100.0)
                      .doc("candidates farther than this many sigmas are not considered")),
      wide_weight_(param<double>("wide_weight", defaults().likelihood.wide_weight)
                       .range(0.0, 0.999)
                       .doc("weight of the wide (heavy-tail) match component")),
      wide_inflation_(param<double>("wide_inflation", defaults().likelihood.wide_inflation)
                          .range(1.0, 100.0)
                          .doc("sigma factor of the wide match component")),
      map_size_sigma_fraction_(param<double>("map_size_sigma_fraction", defaults().likelihood.map_size_sigma_fraction)
                                   .range(0.0, 10.0)
                                   .doc("relative sigma of the map's landmark sizes")),
      size_sigma_min_(param<double>("size_sigma_min_m", defaults().likelihood.size_sigma_min_m)
                          .unit("m")
                          .range(1e-6, 100.0)
                          .doc("floor of the size sigma")),
      index_cell_size_(param<double>("index_cell_size_m", defaults().index_cell_size_m)
                           .unit("m")
                           .range(0.0, 1e4)
                           .doc("spatial index cell, 0 = automatic")),
      forward_var_per_m_(param<double>("forward_var_per_m", defaults().motion.forward_var_per_m)
                             .unit("m²/m")
                             .range(0.0, 10.0)
                             .doc("motion noise: forward variance per metre travelled")),
      forward_var_per_rad_(param<double>("forward_var_per_rad", defaults().motion.forward_var_per_rad)
                               .unit("m²/rad")
                               .range(0.0, 10.0)
                               .doc("motion noise: forward variance per radian turned")),
      lateral_var_per_m_(param<double>("lateral_var_per_m", defaults().motion.lateral_var_per_m)
                             .unit("m²/m")
                             .range(0.0, 10.0)
                             .doc("motion noise: lateral variance per metre travelled")),
      heading_var_per_rad_(param<double>("heading_var_per_rad", defaults().motion.heading_var_per_rad)
                               .unit("rad²/rad")
                               .range(0.0, 10.0)
                               .doc("motion noise: heading variance per radian turned")),
      heading_var_per_m_(param<double>("heading_var_per_m", defaults().motion.heading_var_per_m)
                             .unit("rad²/m")
                             .range(0.0, 10.0)
                             .doc("motion noise: heading variance per metre travelled")),
      xy_var_per_s_(param<double>("xy_var_per_s", defaults().motion.xy_var_per_s)
                        .unit("m²/s")
                        .range(0.0, 10.0)
                        .doc("motion noise: position diffusion even when still")),
      heading_var_per_s_(param<double>("heading_var_per_s", defaults().motion.heading_var_per_s)
                             .unit("rad²/s")
                             .range(0.0, 10.0)
                             .doc("motion noise: heading diffusion even when still")),
      estimate_omega_scale_(param<bool>("estimate_omega_scale", defaults().estimate_omega_scale)
                                .doc("carry an angular-rate scale in each particle (odometry heading-rate scale error)")),
      omega_scale_mean_(param<double>("omega_scale_mean", defaults().omega_scale_mean)
                            .range(1e-3, 100.0)
                            .doc("initial mean of the angular-rate scale")),
      omega_scale_sigma_(param<double>("omega_scale_sigma", defaults().omega_scale_sigma)
                             .range(0.0, 10.0)
                             .doc("initial spread of the angular-rate scale")),
      omega_scale_walk_(param<double>("omega_scale_walk_per_sqrt_s", defaults().omega_scale_walk_per_sqrt_s)
                            .unit("1/√s")
                            .range(0.0, 10.0)
                            .doc("random walk of the angular-rate scale")),
      threshold_start_(param<double>("threshold_start", defaults().threshold_start)
                           .range(1e-6, 1e6)
                           .doc("global search: first elimination margin below the best log-weight")),
      threshold_end_(param<double>("threshold_end", defaults().threshold_end)
                         .range(1e-6, 1e6)
                         .doc("global search: final elimination margin (<= threshold_start)")),
      threshold_decay_(param<double>("threshold_decay", defaults().threshold_decay)
                           .range(1e-6, 1.0)
                           .doc("global search: margin factor per iteration (the threshold rises)")),
      regenerate_spread_fraction_(param<double>("regenerate_spread_fraction", defaults().regenerate_spread_fraction)
                                      .range(1e-6, 100.0)
                                      .doc("regenerated particles scatter with this fraction of the survivor spread")),
      regenerate_xy_min_(param<double>("regenerate_sigma_xy_min_m", defaults().regenerate_sigma_xy_min_m)
                             .unit("m")
                             .range(1e-9, 1e6)
                             .doc("floor of the regeneration sigma")),
      regenerate_xy_max_(param<double>("regenerate_sigma_xy_max_m", defaults().regenerate_sigma_xy_max_m)
                             .unit("m")
                             .range(1e-9, 1e6)
                             .doc("ceiling of the regeneration sigma")),
      regenerate_heading_min_(param<double>("regenerate_sigma_heading_min_rad", defaults().regenerate_sigma_heading_min_rad)
                                  .unit("rad")
                                  .range(1e-9, 10.0)
                                  .doc("floor of the regeneration heading sigma")),
      regenerate_heading_max_(param<double>("regenerate_sigma_heading_max_rad", defaults().regenerate_sigma_heading_max_rad)
                                  .unit("rad")
                                  .range(1e-9, 10.0)
                                  .doc("ceiling of the regeneration heading sigma")),
      convergence_xy_(param<double>("convergence_spread_xy_m", defaults().convergence_spread_xy_m)
                          .unit("m")
                          .range(1e-9, 1e6)
                          .doc("global search ends when the position spread is below this ...")),
      convergence_heading_(param<double>("convergence_spread_heading_rad", defaults().convergence_spread_heading_rad)
                               .unit("rad")
                               .range(1e-9, 10.0)
                               .doc("... and the heading spread below this")),
      min_global_iterations_(param("min_global_iterations", static_cast<int>(defaults().min_global_iterations))
                                 .range(0, 1e6)
                                 .doc("global-search iterations before convergence is accepted")),
      resampling_(param<std::string>("resampling", std::string(to_string(defaults().resampling)))
                      .one_of({"systematic", "stratified", "residual", "multinomial"})
                      .doc("resampling scheme while tracking")),
      resample_ess_fraction_(param<double>("resample_ess_fraction", defaults().resample_ess_fraction)
                                 .range(1e-6, 1.0)
                                 .doc("resample when ESS < fraction * N")),
      roughening_xy_(param<double>("roughening_sigma_xy_m", defaults().roughening_sigma_xy_m)
                         .unit("m")
                         .range(0.0, 100.0)
                         .doc("jitter after resampling")),
      roughening_heading_(param<double>("roughening_sigma_heading_rad", defaults().roughening_sigma_heading_rad)
                              .unit("rad")
                              .range(0.0, 10.0)
                              .doc("heading jitter after resampling")),
      kidnap_detection_(param<bool>("kidnap_detection", defaults().kidnap_detection)
                            .doc("detect a kidnapped robot and re-initialize")),
      quality_fast_rate_(param<double>("quality_fast_rate", defaults().quality_fast_rate)
                             .range(1e-6, 1.0)
                             .doc("EMA rate of the short-term match quality")),
      quality_slow_rate_(param<double>("quality_slow_rate", defaults().quality_slow_rate)
                             .range(1e-6, 1.0)
                             .doc("EMA rate of the long-term match quality (<= fast)")),
      kidnap_min_quality_(param<double>("kidnap_min_quality", defaults().kidnap_min_quality)
                              .range(-1e6, 1e6)
                              .doc("kidnapped when the short-term quality stays below this ...")),
      kidnap_drop_(param<double>("kidnap_drop", defaults().kidnap_drop)
                       .range(0.0, 1e6)
                       .doc("... or this far below the long-term quality ...")),
      kidnap_patience_(param("kidnap_patience", static_cast<int>(defaults().kidnap_patience))
                           .range(1, 1e6)
                           .doc("... for this many updates in a row")),
      reinit_sigma_xy_(param<double>("reinit_sigma_xy_m", defaults().reinit_sigma_xy_m)
                           .unit("m")
                           .range(1e-6, 1e6)
                           .doc("re-initialization spread around the last estimate when no area is known")),
      range_bias_(param<bool>("range_bias", defaults().range_bias.estimate)
                      .doc("learn a per-landmark range bias online while tracking")),
      range_bias_gain_(param<double>("range_bias_gain", defaults().range_bias.gain)
                           .range(1e-9, 1.0)
                           .doc("EMA rate of the range-bias estimate")),
      range_bias_max_(param<double>("range_bias_max_m", defaults().range_bias.max_abs_m)
                          .unit("m")
                          .range(0.0, 100.0)
                          .doc("clamp of the range-bias estimate")),
      range_bias_max_spread_(param<double>("range_bias_max_spread_m", defaults().range_bias.max_spread_m)
                                 .unit("m")
                                 .range(1e-9, 100.0)
                                 .doc("learn only while the position spread is below this")),
      range_bias_max_residual_(param<double>("range_bias_max_residual_m", defaults().range_bias.max_residual_m)
                                   .unit("m")
                                   .range(1e-9, 100.0)
                                   .doc("sightings with a larger residual are not used")),
      range_bias_min_ratio_(param<double>("range_bias_min_ratio", defaults().range_bias.min_ratio)
                                .range(1e-9, 1e6)
                                .doc("the match must explain the sighting this much better than clutter")),
      ambiguity_check_(param<bool>("ambiguity_check", defaults().ambiguity.check)
                           .doc("track the map's self-similar alternatives (hidden identities, symmetric layouts)")),
      ambiguity_switch_margin_(param<double>("ambiguity_switch_margin", defaults().ambiguity.switch_margin)
                                   .range(1e-6, 1e6)
                                   .doc("switch to an alternative that explains the recent maps this much better [nats]")),
      ambiguity_shadow_particles_(
          param("ambiguity_shadow_particles", static_cast<std::int64_t>(defaults().ambiguity.shadow_particles))
              .range(0, 1e6)
              .doc("> 0: each self-similar alternative is a tracked cloud of this many particles (scored as fairly as "
                   "the main cloud); 0 = a fixed 5x5x5 grid around the transformed estimate")),
      global_covariance_scale_(param<double>("global_search_covariance_scale", defaults().global_search_covariance_scale)
                                   .range(1.0, 1e6)
                                   .doc("global search only: observation covariances times this (a tempered "
                                        "likelihood for sharp sighting models); 1 = off")),
      pause_min_(param<double>("pause_recovery_min_s", defaults().pause_recovery.min_pause_s)
                     .unit("s")
                     .range(0.0, 1e6)
                     .doc("a local map after at least this long without one spreads part of the cloud (rotation "
                          "about the last estimate + shift); 0 = off")),
      pause_heading_per_s_(param<double>("pause_recovery_heading_per_s", defaults().pause_recovery.sigma_heading_per_s)
                               .unit("rad/s")
                               .range(0.0, 10.0)
                               .doc("pause recovery: heading-error sigma per second of pause")),
      pause_heading_max_(param<double>("pause_recovery_max_heading_rad", defaults().pause_recovery.max_sigma_heading_rad)
                             .unit("rad")
                             .range(0.0, 10.0)
                             .doc("pause recovery: clamp of the heading sigma")),
      pause_xy_per_m_(param<double>("pause_recovery_xy_per_m", defaults().pause_recovery.sigma_xy_per_m)
                          .range(0.0, 10.0)
                          .doc("pause recovery: position sigma per metre driven in the pause [m/m]")),
      pause_xy_max_(param<double>("pause_recovery_max_xy_m", defaults().pause_recovery.max_sigma_xy_m)
                        .unit("m")
                        .range(0.0, 1e3)
                        .doc("pause recovery: clamp of the position sigma")),
      pause_fraction_(param<double>("pause_recovery_fraction", defaults().pause_recovery.fraction)
                          .range(0.0, 1.0)
                          .doc("pause recovery: fraction of the particles spread")),
      ambiguity_tolerance_(param<double>("ambiguity_match_tolerance_m", defaults().ambiguity.match_tolerance_m)
                               .unit("m")
                               .range(1e-6, 1e4)
                               .doc("self-similarity: a transformed landmark matches within this")),
      ambiguity_min_fraction_(param<double>("ambiguity_min_matched_fraction", defaults().ambiguity.min_matched_fraction)
                                  .range(1e-6, 1.0)
                                  .doc("self-similarity: fraction of the map's landmarks that must match")),
      ambiguity_forgetting_(param<double>("ambiguity_forgetting", defaults().ambiguity.forgetting)
                                .range(1e-6, 1.0)
                                .doc("forgetting factor of the alternatives' evidence per local map")),
      init_(param<std::string>("init", "uniform")
                .one_of({"uniform", "compass", "gps", "pose"})
                .doc("uniform over `area` (x, y, heading); compass: uniform over `area` in x, y with the heading "
                     "within 3 sigma of the first compass reading; gps: around the first GPS fix (+ compass heading); "
                     "pose: around `initial_pose` (e.g. the last known position of a traverse)")),
      initial_pose_(param<std::vector<double>>("initial_pose", std::vector<double>{})
                        .doc("init: pose — [x_m, y_m, heading_rad] in the map frame, with prior_sigma_xy_m and "
                             "prior_sigma_heading_rad")),
      area_(param<std::vector<double>>("area", std::vector<double>{})
                .unit("m")
                .doc("global-init area [x_min, x_max, y_min, y_max] in the map frame; empty = map bounding box + "
                     "area_margin_m")),
      area_margin_(param<double>("area_margin_m", 1.5).unit("m").range(0.0, 1e6).doc("margin around the map's bounding box")),
      prior_sigma_xy_(param<double>("prior_sigma_xy_m", 0.0)
                          .unit("m")
                          .range(0.0, 1e6)
                          .doc("init: gps position sigma; 0 = from the fix's covariance")),
      prior_sigma_heading_(param<double>("prior_sigma_heading_rad", 0.0)
                               .unit("rad")
                               .range(0.0, 10.0)
                               .doc("init: gps heading sigma; 0 = from the compass (or fix) variance, else unknown")),
      use_identity_(param<bool>("use_identity", false)
                        .doc("the observation's identity selects the map landmark of that id (else class-based, anonymous)")),
      class_map_(param<std::string>("class_map", "")
                     .doc("observation class -> map class, e.g. \"landmark=tube,boulder=rock\"; unlisted classes as is")),
      ignore_classes_(param<std::string>("ignore_classes", "")
                          .doc("observation classes dropped before the filter (comma separated), e.g. \"robot\"")),
      min_observations_(param("min_observations", 1).range(1, 1e6).doc("usable observations a local map needs for an update")),
      sigma_range_(param<double>("sigma_range_m", 0.0)
                       .unit("m")
                       .range(0.0, 1e3)
                       .doc("> 0: replace each observation's covariance by one from range / bearing sigmas (range sigma "
                            "at 0 m); 0 = use the observation's covariance")),
      sigma_range_per_m_(param<double>("sigma_range_per_m", 0.0)
                             .range(0.0, 10.0)
                             .doc("range sigma growth per metre of range (with sigma_range_m)")),
      sigma_bearing_(param<double>("sigma_bearing_rad", 0.01)
                         .unit("rad")
                         .range(1e-9, 10.0)
                         .doc("bearing sigma (with sigma_range_m)")),
      range_correction_bearing_(
          param<std::vector<double>>("range_correction_bearing", std::vector<double>{})
              .doc("apparent-size ranging that depends on where the landmark is in the image: [c0, c2, c4] with "
                   "range_true = range / (1 + c0 + c2 b^2 + c4 b^4), b = |bearing| clamped to 1 rad (a lens "
                   "calibration); empty = none")),
      map_sigma_min_(param<double>("map_sigma_min_m", 0.0)
                         .unit("m")
                         .range(0.0, 1e3)
                         .doc("floor of the map landmarks' position sigma")),
      odometry_delay_(param<double>("odometry_delay_s", 0.0)
                          .unit("s")
                          .range(0.0, 10.0)
                          .doc("odometry commands take effect this long after their stamp (MRCLAM: 0.25)")),
      max_predict_step_(param<double>("max_predict_step_s", 0.1)
                            .unit("s")
                            .range(1e-4, 10.0)
                            .doc("odometry is integrated into increments of at most this")),
      odometry_hold_(param<double>("odometry_hold_s", 2.0)
                         .unit("s")
                         .range(0.0, 1e6)
                         .doc("a command holds this long without a new sample, then the robot counts as stopped")),
      publish_on_odometry_(param<bool>("publish_on_odometry", false)
                               .doc("also publish `fix` at every odometry sample (estimate + pending increment)")),
      jump_sigma_(param<double>("jump_sigma", 5.0)
                      .range(0.1, 1e6)
                      .doc("an estimate farther than this many sigmas from the latest GPS fix / compass is a jump")),
      map_error_in_covariance_(
          param<bool>("map_error_in_covariance", true)
              .doc("add the map's own position error to the published covariance: every particle sees the same "
                   "(wrong) map, so its spread misses it; mean map sigma^2 / matched landmarks per axis")) {
  declare_moving_frame(kOdomFrame, kMapFrame, map_odom_out_);
  declare_moving_frame(kBaseLinkFrame, kOdomFrame, odometry_in_);
}

ParticleFilterOptions VisualGpsComponent::filter_options() const {
  ParticleFilterOptions o;
  o.global_particle_count = static_cast<std::size_t>(*global_particles_);
  o.tracking_particle_count = static_cast<std::size_t>(*tracking_particles_);
  o.seed = stream_seed();
  o.likelihood.clutter_probability = *clutter_probability_;
  o.likelihood.clutter_density_per_m2 = *clutter_density_;
  o.likelihood.gate_sigma = *gate_sigma_;
  o.likelihood.wide_weight = *wide_weight_;
  o.likelihood.wide_inflation = *wide_inflation_;
  o.likelihood.map_size_sigma_fraction = *map_size_sigma_fraction_;
  o.likelihood.size_sigma_min_m = *size_sigma_min_;
  o.index_cell_size_m = *index_cell_size_;
  o.range_bias.estimate = *range_bias_;
  o.range_bias.gain = *range_bias_gain_;
  o.range_bias.max_abs_m = *range_bias_max_;
  o.range_bias.max_spread_m = *range_bias_max_spread_;
  o.range_bias.max_residual_m = *range_bias_max_residual_;
  o.range_bias.min_ratio = *range_bias_min_ratio_;
  o.ambiguity.check = *ambiguity_check_;
  o.ambiguity.switch_margin = *ambiguity_switch_margin_;
  o.ambiguity.shadow_particles = static_cast<std::size_t>(*ambiguity_shadow_particles_);
  o.global_search_covariance_scale = *global_covariance_scale_;
  o.pause_recovery.min_pause_s = *pause_min_;
  o.pause_recovery.sigma_heading_per_s = *pause_heading_per_s_;
  o.pause_recovery.max_sigma_heading_rad = *pause_heading_max_;
  o.pause_recovery.sigma_xy_per_m = *pause_xy_per_m_;
  o.pause_recovery.max_sigma_xy_m = *pause_xy_max_;
  o.pause_recovery.fraction = *pause_fraction_;
  o.ambiguity.match_tolerance_m = *ambiguity_tolerance_;
  o.ambiguity.min_matched_fraction = *ambiguity_min_fraction_;
  o.ambiguity.forgetting = *ambiguity_forgetting_;
  o.motion.forward_var_per_m = *forward_var_per_m_;
  o.motion.forward_var_per_rad = *forward_var_per_rad_;
  o.motion.lateral_var_per_m = *lateral_var_per_m_;
  o.motion.heading_var_per_rad = *heading_var_per_rad_;
  o.motion.heading_var_per_m = *heading_var_per_m_;
  o.motion.xy_var_per_s = *xy_var_per_s_;
  o.motion.heading_var_per_s = *heading_var_per_s_;
  o.estimate_omega_scale = *estimate_omega_scale_;
  o.omega_scale_mean = *omega_scale_mean_;
  o.omega_scale_sigma = *omega_scale_sigma_;
  o.omega_scale_walk_per_sqrt_s = *omega_scale_walk_;
  o.threshold_start = *threshold_start_;
  o.threshold_end = *threshold_end_;
  o.threshold_decay = *threshold_decay_;
  o.regenerate_spread_fraction = *regenerate_spread_fraction_;
  o.regenerate_sigma_xy_min_m = *regenerate_xy_min_;
  o.regenerate_sigma_xy_max_m = *regenerate_xy_max_;
  o.regenerate_sigma_heading_min_rad = *regenerate_heading_min_;
  o.regenerate_sigma_heading_max_rad = *regenerate_heading_max_;
  o.convergence_spread_xy_m = *convergence_xy_;
  o.convergence_spread_heading_rad = *convergence_heading_;
  o.min_global_iterations = static_cast<std::size_t>(*min_global_iterations_);
  o.resampling = parse_resampling_scheme(*resampling_);
  o.resample_ess_fraction = *resample_ess_fraction_;
  o.roughening_sigma_xy_m = *roughening_xy_;
  o.roughening_sigma_heading_rad = *roughening_heading_;
  o.kidnap_detection = *kidnap_detection_;
  o.quality_fast_rate = *quality_fast_rate_;
  o.quality_slow_rate = *quality_slow_rate_;
  o.kidnap_min_quality = *kidnap_min_quality_;
  o.kidnap_drop = *kidnap_drop_;
  o.kidnap_patience = static_cast<std::size_t>(*kidnap_patience_);
  o.reinit_sigma_xy_m = *reinit_sigma_xy_;
  return o;
}

void VisualGpsComponent::configure() {
  const std::string who = fmt::format("{} '{}'", type(), name());
  const LandmarkMap* global = resources() ? resources()->find<LandmarkMap>() : nullptr;
  if (global == nullptr || global->empty()) {
    throw InputError(fmt::format("{} needs a landmark map", who), std::nullopt,
                     "add a `map:` section to the scenario (file: MAP.csv|.geojson, or attachment: NAME when replaying)");
  }
  // Class mapping and ignored classes.
  class_map_table_.clear();
  for (const auto& entry : split(*class_map_, ',')) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == entry.size()) {
      throw InputError(fmt::format("{}: class_map entry '{}' is not observation_class=map_class", who, entry),
                       std::nullopt, "e.g. class_map: \"landmark=tube,boulder=rock\"");
    }
    std::string from = entry.substr(0, eq), to = entry.substr(eq + 1);
    from.erase(from.find_last_not_of(" \t") + 1);
    to.erase(0, to.find_first_not_of(" \t"));
    if (!*use_identity_ && !global->find_class(to)) {
      std::vector<std::string> names(global->class_names().begin(), global->class_names().end());
      throw InputError(fmt::format("{}: class_map maps '{}' to '{}', which the map does not have", who, from, to),
                       std::nullopt, suggestion_for(to, names));
    }
    class_map_table_[from] = to;
  }
  ignored_classes_ = split(*ignore_classes_, ',');
  {
    const auto& c = range_correction_bearing_.value();
    bool ok = c.size() <= 3;
    for (double v : c) ok = ok && std::isfinite(v);
    // The factor must stay positive over the bearings it is applied to (|bearing| clamped to 1 rad).
    for (double b = 0.0; ok && !c.empty() && b <= 1.0; b += 0.01) {
      const double b2 = b * b;
      ok = 1.0 + c[0] + (c.size() > 1 ? c[1] * b2 : 0.0) + (c.size() > 2 ? c[2] * b2 * b2 : 0.0) > 0.05;
    }
    if (!ok)
      throw InputError(fmt::format("{}: range_correction_bearing must be up to 3 finite numbers [c0, c2, c4] with "
                                   "1 + c0 + c2 b^2 + c4 b^4 > 0.05 for |b| <= 1 rad",
                                   who));
  }

  // The map as the filter sees it.
  map_ = LandmarkMap{};
  for (const Landmark& l : global->landmarks()) {
    const std::string cls = *use_identity_ ? fmt::format("id:{}", l.id) : global->class_name(l.class_id);
    map_.add(l.id, cls, l.x, l.y, l.z, l.diameter, l.height, std::max(l.sigma_xy, *map_sigma_min_));
  }
  map_variance_m2_ = 0.0;
  for (const Landmark& l : map_.landmarks()) map_variance_m2_ += l.sigma_xy * l.sigma_xy;
  if (!map_.empty()) map_variance_m2_ /= static_cast<double>(map_.size());

  // Area of interest.
  if (!area_.value().empty()) {
    const auto& a = *area_;
    if (a.size() != 4 || !(a[0] < a[1]) || !(a[2] < a[3])) {
      throw InputError(fmt::format("{}: area must be [x_min, x_max, y_min, y_max] with min < max", who));
    }
    area_of_interest_ = AreaOfInterest{a[0], a[1], a[2], a[3]};
  } else {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (const Landmark& l : map_.landmarks()) {
      x0 = std::min(x0, l.x);
      x1 = std::max(x1, l.x);
      y0 = std::min(y0, l.y);
      y1 = std::max(y1, l.y);
    }
    const double m = *area_margin_;
    area_of_interest_ = AreaOfInterest{x0 - m, x1 + m, y0 - m, y1 + m};
    if (!(area_of_interest_.x_min < area_of_interest_.x_max) || !(area_of_interest_.y_min < area_of_interest_.y_max)) {
      throw InputError(fmt::format("{}: the map's bounding box is degenerate", who), std::nullopt,
                       "set area_margin_m > 0 or give `area`");
    }
  }
  // init: gps needs the gps input; checked in start() (inputs are wired after configure()).
  ParticleFilterOptions options = filter_options();
  try {
    options.validate();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", who, e.what()), std::nullopt, "see `vtb components localization.visual_gps`");
  }
  filter_ = std::make_unique<ParticleFilter>(map_, options);
}

void VisualGpsComponent::start(TimeNs start_time) {
  origin_ns_ = start_time;
  if (*init_ == "gps" && !gps_in_.connected()) {
    throw InputError(fmt::format("{} '{}': init: gps needs the `gps` input connected", type(), name()), std::nullopt,
                     "connect a GPS fix to .gps, or use init: uniform");
  }
  if (*init_ == "compass" && !compass_in_.connected()) {
    throw InputError(fmt::format("{} '{}': init: compass needs the `compass` input connected", type(), name()),
                     std::nullopt, "connect a compass heading to .compass, or use init: uniform");
  }
  if (*init_ == "uniform") {
    filter_->initialize_uniform(area_of_interest_);
    initialized_ = true;
    init_used_ = "uniform";
  }
  if (*init_ == "pose") {
    const auto& p = initial_pose_.value();
    if (p.size() != 3 || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      throw InputError(fmt::format("{} '{}': init: pose needs initial_pose: [x_m, y_m, heading_rad]", type(), name()));
    }
    PosePrior prior;
    prior.pose = Pose2{p[0], p[1], p[2]};
    prior.sigma_xy_m = *prior_sigma_xy_ > 0.0 ? *prior_sigma_xy_ : 1.0;
    prior.sigma_heading_rad = *prior_sigma_heading_ > 0.0 ? *prior_sigma_heading_ : 0.1;
    filter_->initialize_around(prior);
    initialized_ = true;
    init_used_ = "pose";
  }
}

bool VisualGpsComponent::try_initialize() {
  if (initialized_) return true;
  if (*init_ == "compass") {
    // Position unknown over the whole area, heading from the compass: the search space shrinks by
    // 2 pi / (6 sigma) without any position prior.
    const auto c = compass_in_.peek_latest();
    if (!c || !std::isfinite(c->payload->heading_rad)) return false;
    const double var = c->payload->variance_rad2;
    const double sigma = *prior_sigma_heading_ > 0.0 ? *prior_sigma_heading_
                         : (std::isfinite(var) && var > 0.0)  ? std::sqrt(var)
                                                              : 0.1;
    AreaOfInterest area = area_of_interest_;
    const double half = std::min(3.0 * sigma, std::numbers::pi);
    area.heading_min_rad = c->payload->heading_rad - half;
    area.heading_max_rad = c->payload->heading_rad + half;
    filter_->initialize_uniform(area);
    initialized_ = true;
    init_used_ = "uniform+compass";
    return true;
  }
  const auto gps = gps_in_.peek_latest();
  if (!gps || gps->payload->status == GpsFix::Status::kNoFix) return false;
  const GpsFix& f = *gps->payload;
  if (!std::isfinite(f.position[0]) || !std::isfinite(f.position[1])) return false;
  PosePrior prior;
  prior.pose = Pose2{f.position[0], f.position[1], 0.0};
  const double var_xy = 0.5 * (f.covariance[0] + f.covariance[4]);
  prior.sigma_xy_m = *prior_sigma_xy_ > 0.0 ? *prior_sigma_xy_
                                            : (std::isfinite(var_xy) && var_xy > 0.0 ? std::sqrt(var_xy) : 1.0);
  prior.sigma_heading_rad = std::numeric_limits<double>::infinity();
  std::optional<std::pair<double, double>> heading;  // value, variance
  if (const auto c = compass_in_.peek_latest(); c && std::isfinite(c->payload->heading_rad)) {
    heading = {c->payload->heading_rad, c->payload->variance_rad2};
  } else if (f.has_heading && std::isfinite(f.heading_rad)) {
    heading = {f.heading_rad, f.heading_variance_rad2};
  }
  if (heading) {
    prior.pose.theta = heading->first;
    prior.sigma_heading_rad = *prior_sigma_heading_ > 0.0 ? *prior_sigma_heading_
                              : (std::isfinite(heading->second) && heading->second > 0.0) ? std::sqrt(heading->second)
                                                                                           : 0.1;
  }
  filter_->initialize_around(prior);
  initialized_ = true;
  init_used_ = heading ? "gps+compass" : "gps";
  return true;
}

void VisualGpsComponent::flush_prediction() {
  if (pending_dt_s_ > 0.0) filter_->predict(pending_, pending_dt_s_);
  pending_ = Pose2{};
  pending_dt_s_ = 0.0;
}

// Held-command integration as in tools/mrclam.cpp (advance_to): piecewise-constant commands,
// exact arcs, increments of at most max_predict_step_s handed to the filter.
void VisualGpsComponent::advance_to(double t_s) {
  const double max_step = *max_predict_step_;
  const double hold = *odometry_hold_;
  while (t_cur_s_ < t_s) {
    while (!commands_.empty() && commands_.front().t_s <= t_cur_s_) {
      v_mps_ = commands_.front().v_mps;
      omega_radps_ = commands_.front().omega_radps;
      command_t_s_ = commands_.front().t_s;
      command_held_ = true;
      commands_.pop_front();
    }
    if (command_held_ && t_cur_s_ >= command_t_s_ + hold) {
      command_held_ = false;
      if (v_mps_ != 0.0 || omega_radps_ != 0.0) ++hold_expired_;
      v_mps_ = omega_radps_ = 0.0;
    }
    double change = commands_.empty() ? std::numeric_limits<double>::infinity() : commands_.front().t_s;
    if (command_held_) change = std::min(change, command_t_s_ + hold);
    const double t_next = std::min({t_s, change, t_cur_s_ + max_step - pending_dt_s_});
    const double dt = t_next - t_cur_s_;
    const double half = 0.5 * omega_radps_ * dt;
    const double chord = std::abs(half) > 1e-12 ? v_mps_ * dt * std::sin(half) / half : v_mps_ * dt;
    pending_ = pending_ * Pose2{chord * std::cos(half), chord * std::sin(half), omega_radps_ * dt};
    pending_dt_s_ += dt;
    t_cur_s_ = t_next;
    if (pending_dt_s_ >= max_step - 1e-6) flush_prediction();
  }
}

void VisualGpsComponent::on_odometry(const Sample<Odometry>& sample) {
  ++odometry_samples_;
  const Odometry& o = *sample.payload;
  if (!std::isfinite(o.linear_velocity_mps) || !std::isfinite(o.angular_velocity_radps)) {
    ++odometry_nonfinite_;
    return;
  }
  const double t = seconds(sample.stamp);
  if (!first_input_s_) first_input_s_ = t;
  if (!odometry_started_) {
    odometry_started_ = true;
    t_cur_s_ = t;  // the motion starts with the first sample (before it: unknown, taken as still)
  }
  const double t_eff = t + *odometry_delay_;
  if (!commands_.empty() && t_eff < commands_.back().t_s) return;  // out of order: ignored
  commands_.push_back(Command{t_eff, o.linear_velocity_mps, o.angular_velocity_radps});
}

double VisualGpsComponent::range_factor_of(double bearing_rad) const {
  const auto& c = range_correction_bearing_.value();
  if (c.empty()) return 1.0;
  const double b = std::min(std::abs(bearing_rad), 1.0);  // the fit's domain: a forward camera's field of view
  const double b2 = b * b;
  const double scale = 1.0 + c[0] + (c.size() > 1 ? c[1] * b2 : 0.0) + (c.size() > 2 ? c[2] * b2 * b2 : 0.0);
  return scale > 0.0 ? 1.0 / scale : 1.0;  // validated: > 0 over the field of view
}

void VisualGpsComponent::on_landmarks(const Sample<LandmarkObservations>& sample) {
  ++local_maps_;
  const double t = seconds(sample.stamp);
  if (!first_input_s_ && !odometry_in_.connected()) first_input_s_ = t;
  if (odometry_in_.connected()) {
    if (!odometry_started_) {
      ++local_maps_before_odometry_;
      return;
    }
    advance_to(t);
  }
  if (!try_initialize()) {
    ++local_maps_waiting_for_prior_;
    return;
  }

  LocalLandmarkMap local;
  std::uint64_t skipped = 0;
  for (const auto& o : sample.payload->landmarks) {
    if (std::find(ignored_classes_.begin(), ignored_classes_.end(), o.landmark_class) != ignored_classes_.end()) {
      ++observations_ignored_;
      ++skipped;
      continue;
    }
    ClassId cls = kUnknownClass;
    if (*use_identity_) {
      if (o.identity >= 0 && o.identity <= std::numeric_limits<std::uint32_t>::max()) {
        if (const auto i = map_.find(static_cast<std::uint32_t>(o.identity))) cls = map_[*i].class_id;
      }
    } else {
      const auto it = class_map_table_.find(o.landmark_class);
      if (const auto c = map_.find_class(it == class_map_table_.end() ? o.landmark_class : it->second)) cls = *c;
    }
    // Range correction for the landmark's place in the image (range_correction_bearing): a factor
    // on the whole observation (range and position scale together, the bearing is unchanged).
    const double range_factor = range_factor_of(o.bearing_rad);
    LandmarkObservation z;
    if (*sigma_range_ > 0.0) {
      const double range_m = o.range_m * range_factor;
      z = LandmarkObservation::from_range_bearing(cls, range_m, o.bearing_rad,
                                                  *sigma_range_ + *sigma_range_per_m_ * range_m, *sigma_bearing_);
    } else {
      z.class_id = cls;
      z.x = o.x_m * range_factor;
      z.y = o.y_m * range_factor;
      const double f2 = range_factor * range_factor;
      z.cov_xx = o.covariance[0] * f2;
      z.cov_xy = 0.5 * (o.covariance[1] + o.covariance[2]) * f2;
      z.cov_yy = o.covariance[3] * f2;
    }
    z.diameter = o.diameter_m;
    const double det = z.cov_xx * z.cov_yy - z.cov_xy * z.cov_xy;
    if (!std::isfinite(z.x) || !std::isfinite(z.y) || !std::isfinite(det) || !(z.cov_xx > 0.0) || !(det > 0.0) ||
        !std::isfinite(z.diameter) || z.diameter < 0.0) {
      ++observations_nonfinite_;
      ++skipped;
      continue;
    }
    if (cls == kUnknownClass) {
      ++observations_unknown_;
      ++skipped;
      continue;
    }
    local.push_back(z);
  }
  if (local.size() < static_cast<std::size_t>(*min_observations_) || local.empty()) {
    ++local_maps_too_small_;
    return;
  }
  flush_prediction();
  const UpdateReport r = filter_->update(local);
  ++updates_;
  observations_used_ += r.used;
  if (r.mode == FilterMode::tracking && !convergence_time_s_) convergence_time_s_ = t - first_input_s_.value_or(t);

  publish_fix(sample.stamp, nullptr);

  const auto& s = filter_->statistics();
  ::vtb::FilterStatistics fs;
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
  fs.jumps = jumps_;
  stats_out_.publish(sample.stamp, std::move(fs));
}

void VisualGpsComponent::check_jump(const PoseEstimate& e) {
  if (e.mode != FilterMode::tracking) return;
  bool checked = false, jump = false;
  if (const auto g = gps_in_.peek_latest(); g && g->payload->status != GpsFix::Status::kNoFix) {
    const GpsFix& f = *g->payload;
    const double dx = e.pose.x - f.position[0], dy = e.pose.y - f.position[1];
    const double a = e.covariance(0, 0) + f.covariance[0];
    const double b = e.covariance(0, 1) + f.covariance[1];
    const double d = e.covariance(1, 1) + f.covariance[4];
    const double det = a * d - b * b;
    if (std::isfinite(dx) && std::isfinite(dy) && det > 0.0) {
      const double m2 = (d * dx * dx - 2.0 * b * dx * dy + a * dy * dy) / det;
      checked = true;
      jump = jump || m2 > *jump_sigma_ * *jump_sigma_;
    }
  }
  if (const auto c = compass_in_.peek_latest(); c && std::isfinite(c->payload->heading_rad)) {
    const double var = e.covariance(2, 2) + c->payload->variance_rad2;
    if (var > 0.0) {
      const double dh = wrap_angle(e.pose.theta - c->payload->heading_rad);
      checked = true;
      jump = jump || dh * dh > *jump_sigma_ * *jump_sigma_ * var;
    }
  }
  if (checked) ++jump_checks_;
  if (jump) ++jumps_;
}

void VisualGpsComponent::publish_fix(TimeNs stamp, const Pose2* pending_increment) {
  PoseEstimate e = filter_->estimate();
  if (pending_increment != nullptr) e.pose = e.pose * *pending_increment;
  GpsFix fix;
  if (!finite_pose(e)) {
    ++nonfinite_estimates_;  // never published: a no-fix instead
    fix.status = GpsFix::Status::kNoFix;
    fix.covariance = {1e6, 0, 0, 0, 1e6, 0, 0, 0, 1e6};
    fix.heading_variance_rad2 = 1e6;
  } else {
    fix.status = e.mode == FilterMode::tracking ? GpsFix::Status::kEstimate : GpsFix::Status::kNoFix;
    fix.position = {e.pose.x, e.pose.y, 0.0};
    // The particles' spread is the filter's uncertainty given the map; the map's own error (shared
    // by every particle, averaged over the matched landmarks) comes on top.
    const double matched = static_cast<double>(std::max<std::size_t>(filter_->statistics().last_matched, 1));
    const double map_var = *map_error_in_covariance_ ? map_variance_m2_ / matched : 0.0;
    fix.covariance = {e.covariance(0, 0) + map_var, e.covariance(0, 1), 0.0, e.covariance(1, 0),
                      e.covariance(1, 1) + map_var, 0.0, 0.0, 0.0, 1e6};  // z is not estimated
    fix.heading_rad = e.pose.theta;
    fix.heading_variance_rad2 = e.covariance(2, 2);
    check_jump(e);
  }
  fix.has_heading = true;
  ++fixes_;
  fix_out_.publish(stamp, fix);
  const auto odometry = odometry_in_.peek_latest();
  if (fix.status == GpsFix::Status::kEstimate && odometry) {
    map_odom_out_.publish(stamp, Pose2DWithCovariance{map_to_odom(e.pose, odometry->value().pose), {}});
  }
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
  if (odometry_fresh && *publish_on_odometry_ && initialized_ && odometry_started_) {
    advance_to(seconds(now));
    publish_fix(now, &pending_);
  }
}

json VisualGpsComponent::report() const {
  json r;
  if (filter_) {
    const auto& s = filter_->statistics();
    r["filter"] = s.brief();
    r["mode"] = std::string(mode_name(s.mode));
    r["kidnaps"] = s.kidnaps;
    r["mode_switches"] = s.mode_switches;
    r["pause_recoveries"] = s.pause_recoveries;
    r["resamplings"] = s.resamplings;
    r["global_search_iterations"] = s.global_search_iterations;
    r["mean_update_time_s"] = s.mean_update_time_s();
  }
  r["init"] = init_used_.empty() ? "waiting for a prior" : init_used_;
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
  r["odometry_nonfinite"] = odometry_nonfinite_;
  r["odometry_hold_expired"] = hold_expired_;
  r["jump_checks"] = jump_checks_;
  r["jumps"] = jumps_;
  r["nonfinite_estimates"] = nonfinite_estimates_;
  // since the first odometry sample (the first local map without odometry)
  r["convergence_time_s"] = convergence_time_s_ ? json(*convergence_time_s_) : json(nullptr);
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
