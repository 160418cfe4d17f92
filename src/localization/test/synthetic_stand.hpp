#pragma once
// Synthetic scenes for global-localization tests and benchmarks (test support, not part of the
// library): a dense stand (trees about every 2.5 m, uniform over a square, a map of them with
// 0.3 m position error and 5 % missing, and what a 360-degree sensor of 15 m range sees from a
// pose) and sparse rocks as on Mars (SparseRocks).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/observation.hpp"

namespace vtb::localization::synthetic {

struct Stand {
  struct Tree {
    double x, y, diameter;
  };
  std::vector<Tree> trees;
  LandmarkMap map;
  double extent;
  static constexpr double kRange = 15.0;

  explicit Stand(double extent_m, std::uint64_t seed = 3) : extent(extent_m) {
    RandomStream rng(seed);
    map.intern_class("tree");
    const auto count = static_cast<int>(extent * extent / 6.25);
    std::uint32_t id = 1;
    for (int i = 0; i < count; ++i) {
      const Tree t{rng.uniform(0, extent), rng.uniform(0, extent), rng.uniform(0.15, 0.5)};
      trees.push_back(t);
      if (rng.bernoulli(0.05)) continue;
      map.add(Landmark{id++, 0, t.x + 0.3 * rng.normal(), t.y + 0.3 * rng.normal(), 0.0,
                       std::max(0.05, t.diameter * (1.0 + 0.1 * rng.normal())), 0.0, 0.3});
    }
  }

  LocalLandmarkMap observe(const Pose2& pose, RandomStream& rng) const {
    LocalLandmarkMap local;
    const Pose2 inv = pose.inverse();
    for (const auto& t : trees) {
      const Vec2 p = inv * Vec2(t.x, t.y);
      const double r = p.norm();
      if (r > kRange || r < 0.5 || !rng.bernoulli(0.9)) continue;
      auto o = LocalLandmark::from_range_bearing(0, r + 0.03 * rng.normal(), std::atan2(p.y(), p.x()) + 0.003 * rng.normal(),
                                                 0.03, 0.003);
      o.diameter = std::max(0.05, t.diameter + 0.03 * rng.normal());
      o.sigma_diameter = 0.03;
      local.push_back(o);
    }
    return local;
  }
};

// A sparse, noisy scene as on Mars: map rocks one per 50 m^2 over a square with 0.5 m map error;
// a 20 m, 360-degree detector that can see a fixed share of the map rocks (the rest are hidden or
// too low for it) and rocks too small for the map (one per 114 m^2), each of them in 90 % of its
// scans: one local map holds ~7 (30 %) or ~9 (40 %) map rocks among ~17-19 detections.
struct SparseRocks {
  std::vector<Vec2> seen;  // what the detector can see: map rocks and small ones
  LandmarkMap map;
  double extent;
  static constexpr double kRange = 20.0;
  SparseRocks(double extent_m, double seen_share, std::uint64_t seed = 17) : extent(extent_m) {
    RandomStream rng(seed);
    map.intern_class("rock");
    std::uint32_t id = 1;
    const auto rocks = static_cast<int>(extent * extent / 50.0);
    for (int i = 0; i < rocks; ++i) {
      const Vec2 r(rng.uniform(0, extent), rng.uniform(0, extent));
      if (rng.bernoulli(seen_share)) seen.push_back(r);
      map.add(Landmark{id++, 0, r.x() + 0.5 * rng.normal(), r.y() + 0.5 * rng.normal(), 0.0, 0.0, 0.0, 0.5});
    }
    const auto small = static_cast<int>(extent * extent / 114.0);
    for (int i = 0; i < small; ++i) seen.emplace_back(rng.uniform(0, extent), rng.uniform(0, extent));
  }
  LocalLandmarkMap observe(const Pose2& pose, RandomStream& rng) const {
    LocalLandmarkMap local;
    const Pose2 inv = pose.inverse();
    for (const Vec2& w : seen) {
      const Vec2 p = inv * w;
      if (p.norm() > kRange || p.norm() < 1.0 || !rng.bernoulli(0.9)) continue;
      local.push_back(LocalLandmark::at(0, p.x() + 0.05 * rng.normal(), p.y() + 0.05 * rng.normal(), 0.1));
    }
    return local;
  }
};

}  // namespace vtb::localization::synthetic
