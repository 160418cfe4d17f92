#include "geodetic_mapping.hpp"

#include "vtb/record/recorder.hpp"
#include "vtb/world/dem.hpp"

namespace vtb::app {

world::GeodeticMapping geojson_mapping(const Scenario& scenario, const world::World& world) {
  if (world.georeference()) {
    if (auto mapping = world::geodetic_mapping(*world.georeference())) return *mapping;
  }
  return world::geodetic_mapping(record::geodetic_origin_of(scenario));
}

}  // namespace vtb::app
