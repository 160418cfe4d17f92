#pragma once
// Internal: trunk and stump cylinders (vertical truncated cones) as an Embree user geometry,
// intersected exactly in double precision (the lateral surface and both caps).

#include <embree3/rtcore.h>

#include "vtb/world/objects.hpp"

namespace vtb::world::detail {

/// Sets the bounds, intersect and occluded functions of a user geometry whose user data is an
/// array of CylinderObject (one primitive each).
void set_cylinder_functions(RTCGeometry geometry);

}  // namespace vtb::world::detail
