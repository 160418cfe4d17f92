#pragma once
// CandidateSearch: pose hypotheses for the global search from the local landmark map itself, so
// that the search does not depend on uniform particles landing within the likelihood's narrow
// peak (a few decimetres and a degree in a dense stand: 200 000 particles over 400 m x 400 m put
// about ten within 2 m of the truth, none close enough to score above a wrong place).
//
//   index     every pair of global landmarks whose distance lies in [pair_min_m, pair_max_m],
//             sorted by distance (built once; memory ~ landmarks x neighbours in the band);
//   propose   a few local pairs (the most precisely seen landmarks, or a submap's most often
//             seen) are looked up by distance:
//             each global pair within the tolerance gives two poses (either assignment) that put
//             the local pair onto it; classes, diameters, the heading window and the position
//             window prune them;
//   prefilter each pose must match 3 of the 4 first-ranked sightings and is scored on the
//             `verify_observations` first-ranked;
//   verify    the best `refine_count` are refined on the whole local map (matches by the
//             likelihood's own gate, rigid least-squares fit, a few rounds) and scored with the
//             full log-likelihood; distinct ones (min_separation) are the candidates, best first.
//
// The cost per pose hypothesis does not depend on the map's area; their number grows with it (the
// global pairs that fit a local pair's distance). Deterministic: hypotheses are scored in parallel
// into fixed slots and selected sequentially with index tie-breaks.

#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/likelihood.hpp"
#include "vtb/localization/local_submap.hpp"

namespace vtb::localization {

struct CandidateSearchOptions {
  bool enabled = false;                  ///< search for candidates during the global search
  double pair_min_m = 3.0;               ///< distance band of the indexed pairs [m], > 0
  double pair_max_m = 8.0;               ///< [m], > pair_min_m
  double pair_tolerance_sigma = 2.5;     ///< distance tolerance in sigmas of the pair's distance, > 0
  std::size_t query_pairs = 6;           ///< local pairs looked up per search, > 0
  std::size_t verify_observations = 24;  ///< local landmarks of the prefilter score, > 0
  std::size_t refine_count = 48;         ///< hypotheses refined and verified on the whole map, > 0
  std::size_t refine_iterations = 4;     ///< rounds of match + rigid fit, >= 0
  std::size_t max_candidates = 8;        ///< kept, > 0
  double min_separation_m = 2.0;         ///< distinct candidates are farther apart than this [m], > 0
  std::size_t search_iterations = 3;     ///< global-search iterations (local maps) that search, > 0
  double seed_fraction = 0.5;            ///< share of the particles seeded around the candidates, (0, 1]
  double seed_sigma_xy_m = 0.15;         ///< scatter of the seeded particles [m], > 0
  double seed_sigma_heading_rad = 0.01;  ///< [rad], > 0
  /// The local map the search looks at: with submap.length_m > 0 the landmarks of the last
  /// metres of driving, registered by odometry (LocalSubmap), else the latest local map alone.
  SubmapOptions submap;

  /// Throws InputError naming the first bad field ("candidates.<field>").
  void validate() const;
};

/// Where candidates may lie: a rectangle in the map frame and a heading interval (centre and
/// half width; a half width >= pi is any heading).
struct SearchWindow {
  double x_min = -1e300, x_max = 1e300;
  double y_min = -1e300, y_max = 1e300;
  double heading_rad = 0.0;
  double heading_half_width_rad = std::numbers::pi;
};

/// Two poses within this heading difference (and within a position radius) are one place [rad]:
/// distinct candidates, and a rival that is a place of its own.
inline constexpr double kSamePlaceHeadingRad = 0.3;

/// A verified pose hypothesis.
struct PoseCandidate {
  Pose2 pose;
  double log_likelihood = 0.0;  ///< of the whole local map at the pose
  std::size_t matched = 0;      ///< observations explained better than clutter
  double mean_nis = 0.0;        ///< of the matched ones (LandmarkLikelihood::consistency)
};

/// What the latest search did.
struct CandidateSearchStats {
  std::size_t local_pairs = 0;  ///< local pairs looked up
  std::size_t hypotheses = 0;   ///< poses proposed (after the class / diameter / window checks)
  std::size_t verified = 0;     ///< refined and scored on the whole local map
  std::size_t candidates = 0;   ///< distinct candidates returned
};

class CandidateSearch {
 public:
  /// Builds the pair index when options.enabled (keeps no reference to the map). Throws
  /// InputError for invalid options.
  CandidateSearch(const LandmarkMap& map, CandidateSearchOptions options);

  /// How the search ranks the local landmarks it builds pairs and tests from.
  enum class Ranking {
    precision,  ///< smallest covariance first (one local map)
    given,      ///< the order of `z` (a submap: the most often seen first)
  };

  /// Candidates for local map `z` (the likelihood's prepared observations), best first; empty
  /// when disabled or when the local map has fewer than 2 landmarks with a pair in the band.
  [[nodiscard]] std::vector<PoseCandidate> search(const PreparedObservations& z, const LandmarkLikelihood& likelihood,
                                                  const SearchWindow& window, Ranking ranking = Ranking::precision);

  [[nodiscard]] const CandidateSearchStats& last_stats() const { return stats_; }
  [[nodiscard]] std::size_t pair_count() const { return pairs_.size(); }
  /// Memory held by the index (pairs and the landmarks' copy) [bytes].
  [[nodiscard]] std::size_t index_bytes() const {
    return pairs_.capacity() * sizeof(Pair) + landmarks_.capacity() * sizeof(Point);
  }
  [[nodiscard]] const CandidateSearchOptions& options() const { return options_; }

  /// A pose refined on the whole local map: `rounds` of matching each observation to the map
  /// landmark that explains it best and a rigid least-squares fit of the matches (one match:
  /// the position alone; none: the pose as given).
  [[nodiscard]] static Pose2 refine(const PreparedObservations& z, const LandmarkLikelihood& likelihood, Pose2 pose,
                                    std::size_t rounds);

 private:
  struct Pair {
    float distance;
    std::uint32_t i, j;  // map indices
  };
  struct Point {
    double x, y, diameter;
    ClassId class_id;
  };

  CandidateSearchOptions options_;
  std::vector<Point> landmarks_;
  std::vector<Pair> pairs_;  // sorted by distance
  double max_map_sigma_ = 0.0;
  CandidateSearchStats stats_;
};

}  // namespace vtb::localization
