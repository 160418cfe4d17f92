#include "cylinder_geometry.hpp"

#include <algorithm>
#include <cmath>

#include "vtb/core/geometry.hpp"

namespace vtb::world::detail {

namespace {

// Nearest intersection of a ray (origin o, unit direction d) with a vertical truncated cone, in
// double precision: lateral surface plus both caps. Returns false when nothing lies in (t_near, t_far).
bool intersect_cylinder(const CylinderObject& c, const Vec3& o, const Vec3& d, double t_near, double t_far,
                        double& t_out, Vec3& normal_out) {
  const double ox = o.x() - c.axis_xy.x();
  const double oy = o.y() - c.axis_xy.y();
  const double h = c.z_top - c.z_base;
  const double k = (c.radius_top - c.radius_base) / h;
  const double a0 = c.radius_base + k * (o.z() - c.z_base);  // radius at the ray's height, along the ray: a0 + b t
  const double b = k * d.z();
  const double qa = d.x() * d.x() + d.y() * d.y() - b * b;
  const double qb = 2.0 * (ox * d.x() + oy * d.y() - a0 * b);
  const double qc = ox * ox + oy * oy - a0 * a0;
  double best = t_far;
  bool found = false;
  auto try_lateral = [&](double t) {
    if (!(t > t_near && t < best)) return;
    const double z = o.z() + t * d.z();
    if (z < c.z_base || z > c.z_top) return;
    const double r = a0 + b * t;
    if (r < 0.0) return;
    best = t;
    found = true;
    normal_out = Vec3(ox + t * d.x(), oy + t * d.y(), -k * r);
  };
  if (std::abs(qa) > 1e-14) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      const double q = -0.5 * (qb + std::copysign(sq, qb));
      if (q != 0.0) {
        try_lateral(q / qa);
        try_lateral(qc / q);
      } else {
        try_lateral(0.0);
      }
    }
  } else if (std::abs(qb) > 1e-14) {
    try_lateral(-qc / qb);
  }
  if (d.z() != 0.0) {
    auto try_cap = [&](double z, double r, double nz) {
      const double t = (z - o.z()) / d.z();
      if (!(t > t_near && t < best)) return;
      const double px = ox + t * d.x();
      const double py = oy + t * d.y();
      if (px * px + py * py > r * r) return;
      best = t;
      found = true;
      normal_out = Vec3(0.0, 0.0, nz);
    };
    try_cap(c.z_top, c.radius_top, 1.0);
    try_cap(c.z_base, c.radius_base, -1.0);
  }
  if (found) t_out = best;
  return found;
}

void cylinder_bounds(const RTCBoundsFunctionArguments* args) {
  const CylinderObject& c = static_cast<const CylinderObject*>(args->geometryUserPtr)[args->primID];
  const double r = std::max(c.radius_base, c.radius_top) * (1.0 + 1e-6) + 1e-6;
  RTCBounds* b = args->bounds_o;
  b->lower_x = std::nextafter(static_cast<float>(c.axis_xy.x() - r), -INFINITY);
  b->lower_y = std::nextafter(static_cast<float>(c.axis_xy.y() - r), -INFINITY);
  b->lower_z = std::nextafter(static_cast<float>(c.z_base), -INFINITY);
  b->upper_x = std::nextafter(static_cast<float>(c.axis_xy.x() + r), INFINITY);
  b->upper_y = std::nextafter(static_cast<float>(c.axis_xy.y() + r), INFINITY);
  b->upper_z = std::nextafter(static_cast<float>(c.z_top), INFINITY);
}

void cylinder_intersect(const RTCIntersectFunctionNArguments* args) {
  const CylinderObject& c = static_cast<const CylinderObject*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const Vec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
    const Vec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
    double t = 0.0;
    Vec3 normal;
    if (!intersect_cylinder(c, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t, normal)) continue;
    RTCRayN_tfar(ray, n, i) = static_cast<float>(t);
    RTCHitN_Ng_x(hit, n, i) = static_cast<float>(normal.x());
    RTCHitN_Ng_y(hit, n, i) = static_cast<float>(normal.y());
    RTCHitN_Ng_z(hit, n, i) = static_cast<float>(normal.z());
    RTCHitN_u(hit, n, i) = 0.0F;
    RTCHitN_v(hit, n, i) = 0.0F;
    RTCHitN_primID(hit, n, i) = args->primID;
    RTCHitN_geomID(hit, n, i) = args->geomID;
    RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
  }
}

void cylinder_occluded(const RTCOccludedFunctionNArguments* args) {
  const CylinderObject& c = static_cast<const CylinderObject*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = args->ray;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const Vec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
    const Vec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
    double t = 0.0;
    Vec3 normal;
    if (intersect_cylinder(c, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t, normal)) {
      RTCRayN_tfar(ray, n, i) = -INFINITY;
    }
  }
}

}  // namespace

void set_cylinder_functions(RTCGeometry geometry) {
  rtcSetGeometryBoundsFunction(geometry, cylinder_bounds, nullptr);
  rtcSetGeometryIntersectFunction(geometry, cylinder_intersect);
  rtcSetGeometryOccludedFunction(geometry, cylinder_occluded);
}

}  // namespace vtb::world::detail
