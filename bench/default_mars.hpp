#pragma once
// The world the sensor benchmarks run on: the default Mars world (256 m x 256 m at 0.25 m,
// craters, rocks) of scenario seed 42, built once per program.

#include <memory>

#include "vtb/core/random.hpp"
#include "vtb/world/world.hpp"

namespace vtb::bench {

inline const std::shared_ptr<const world::World>& default_mars() {
  static const std::shared_ptr<const world::World> w = [] {
    world::WorldOptions config;
    config.generator = world::TerrainGenerator::mars;
    return std::make_shared<const world::World>(world::World::build(config, RandomStream(derive_seed(42, "world"))));
  }();
  return w;
}

}  // namespace vtb::bench
