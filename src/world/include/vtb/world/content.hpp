#pragma once
// What a terrain generator produces: ground, materials, objects and their ground-truth catalogue.

#include "vtb/world/heightfield.hpp"
#include "vtb/world/landmarks.hpp"
#include "vtb/world/objects.hpp"

namespace vtb::world {

struct WorldContent {
  Heightfield heightfield;
  MaterialTable materials;  // indexed by the heightfield's cell materials and the objects' materials
  ObjectSet objects;
  LandmarkCatalogue catalogue;
};

}  // namespace vtb::world
