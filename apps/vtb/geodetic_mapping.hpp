#pragma once
// Where GeoJSON coordinates come from for a scenario's world: the world's georeference (a DEM with
// a CRS), else the scenario's record.geodetic_origin (or its default).

#include "vtb/board/scenario.hpp"
#include "vtb/world/geojson.hpp"
#include "vtb/world/world.hpp"

namespace vtb::app {

[[nodiscard]] world::GeodeticMapping geojson_mapping(const Scenario& scenario, const world::World& world);

}  // namespace vtb::app
