#pragma once
// AmbiguityMonitor: keeps a self-similar map (e.g. a nearly point-symmetric layout with hidden
// identities) from holding the filter on a mirrored pose.
//
//   find      the rigid transforms T_h (map frame) that map the global map onto itself, up to a
//             tolerance (find_self_similarities, a pure function of the map);
//   score     while tracking, on every local map z, the pose T_h * estimate is an alternative;
//             its predictive likelihood log p(z | alternative) is either the mean over a 5 x 5 x 5
//             grid around it (a diffuse second mode) or, with shadow_particles > 0, that of a
//             tracked "shadow" particle cloud spawned there, moved by the same odometry, weighted
//             and resampled like the main cloud (scored as fairly as the main cloud);
//   evidence  e_h = forgetting * e_h + log p(z | alternative h) - log p(z | main belief), an
//             exponentially forgetting log-likelihood ratio;
//   switch    when the strongest e_h exceeds switch_margin, the filter starts a new global search
//             around the alternative (the shadow cloud's mean, or T_h * estimate).
//
// The shadow clouds draw from their own random stream (seeded by the caller, the filter uses
// derive_seed(seed, "ambiguity_shadows")), sequentially: deterministic whatever the thread count.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/likelihood.hpp"
#include "vtb/localization/motion_noise.hpp"

namespace vtb::localization {

struct AmbiguityOptions {
  bool check = false;                  ///< find and score the self-similar alternatives at all
  double match_tolerance_m = 0.7;      ///< a transformed landmark matches within this [m], > 0
  double min_matched_fraction = 0.6;   ///< of the map's landmarks, in (0, 1]
  std::size_t max_hypotheses = 4;      ///< strongest self-similarities kept, > 0
  std::size_t max_map_size = 100;      ///< larger maps are not analysed (O(n^3))
  double switch_margin = 15.0;         ///< [nats], > 0
  double forgetting = 0.98;            ///< per local map, in (0, 1]
  double grid_step_m = 0.15;           ///< alternative: 5 x 5 positions ... [m], >= 0
  double grid_step_rad = 0.05;         ///< ... x 5 headings around the transformed estimate [rad], >= 0
  double reinit_sigma_xy_m = 0.4;      ///< global search around the alternative [m], > 0
  double reinit_sigma_heading_rad = 0.2;  ///< [rad], > 0
  /// > 0: instead of the fixed grid, each alternative is a tracked particle cloud of this many
  /// particles (spawned around the transformed estimate with the reinit sigmas). 0 = the grid.
  std::size_t shadow_particles = 0;

  /// Throws InputError naming the first bad field ("ambiguity.<field>").
  void validate() const;
};

/// The rigid transforms T (map frame) with T * map ~ map: at least min_matched_fraction of the
/// landmarks land within match_tolerance_m of a landmark of their class, not all on themselves nor nearly the identity.
/// Candidates align landmark 0 and the landmark farthest from it onto every pair of the same
/// classes and distance, refined by a least-squares (Procrustes) fit on the matches; the strongest
/// (most matches, then least squared residual) distinct ones are returned, at most
/// max_hypotheses. Never the identity or nearly so (a transform that moves at least half of the
/// landmarks by less than match_tolerance_m); none for maps of fewer than 3 or more than max_map_size
/// landmarks. Ignores `check`.
[[nodiscard]] std::vector<Pose2> find_self_similarities(const LandmarkMap& map, const AmbiguityOptions& options);

/// How the shadow clouds move and are roughened: the filter's own motion noise and roughening.
struct ShadowMotion {
  MotionNoise noise;                           ///< see MotionNoise
  double roughening_sigma_xy_m = 0.005;        ///< jitter after resampling [m], >= 0
  double roughening_sigma_heading_rad = 0.002;  ///< jitter after resampling [rad], >= 0
};

class AmbiguityMonitor {
 public:
  /// Finds the map's self-similarities when options.check (keeps no reference to the map).
  /// Throws InputError for invalid options.
  AmbiguityMonitor(const LandmarkMap& map, AmbiguityOptions options, std::uint64_t shadow_seed,
                   ShadowMotion motion = {});

  /// There are alternatives to score.
  [[nodiscard]] bool active() const { return !self_similar_.empty(); }

  /// A new belief: evidence back to 0, shadow clouds dropped (spawned again at the next check).
  void reset();
  /// Odometry: the shadow clouds follow the increment (robot frame) the main cloud is given.
  void move(const Pose2& delta_robot, double dt_s);
  /// Scores every alternative on one local map: `prior_pose` is the main estimate before the map
  /// was weighed, `main_predictive` = log p(z | main belief). Returns the pose to search around
  /// when an alternative has won (evidence above switch_margin, the strongest one).
  [[nodiscard]] std::optional<Pose2> check(const PreparedObservations& z, const Pose2& prior_pose,
                                           double main_predictive, const LandmarkLikelihood& likelihood);

  [[nodiscard]] std::span<const Pose2> self_similarities() const { return self_similar_; }
  /// Evidence per alternative [nats].
  [[nodiscard]] std::span<const double> evidence() const { return evidence_; }
  /// Where alternative h is now: its shadow cloud's mean once spawned, else the transformed `estimate`.
  [[nodiscard]] Pose2 alternative(std::size_t h, const Pose2& estimate) const;
  [[nodiscard]] const AmbiguityOptions& options() const { return options_; }

 private:
  struct Shadow {
    std::vector<double> x, y, theta, log_weight, log_likelihood;
  };
  // log p(z | alternative h), the grid's or the shadow cloud's (spawned / resampled as needed).
  [[nodiscard]] double grid_predictive(const PreparedObservations& z, const Pose2& alternative,
                                       const LandmarkLikelihood& likelihood) const;
  double shadow_predictive(std::size_t h, const PreparedObservations& z, const Pose2& prior_pose,
                           const LandmarkLikelihood& likelihood);
  void spawn(Shadow& s, const Pose2& alternative);
  void resample(Shadow& s);
  [[nodiscard]] static Pose2 mean(const Shadow& s);

  AmbiguityOptions options_;
  ShadowMotion motion_;
  std::vector<Pose2> self_similar_;  // transforms of the map onto itself (not the identity)
  std::vector<double> evidence_;     // log-likelihood ratio per transform
  std::vector<Shadow> shadows_;      // per transform; an empty cloud = not spawned
  RandomStream shadow_rng_;
};

}  // namespace vtb::localization
