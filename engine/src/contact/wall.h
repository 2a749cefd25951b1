// A wall: a rigid, infinitely heavy surface at rest, described by the gap of a point to it and the normal
// there. The floor (the plane z = 0) and the tube (the inside of a cylinder about the z axis) are two
// Walls; every wall contact goes through one loop (contact/wall_contacts.cpp) and the one kernel.
#pragma once

#include <cmath>

#include "engine/contact/contact_law.h"
#include "engine/world/contact_record.h"
#include "engine/world/failure.h"

namespace runout::engine {

struct Wall {
  enum class Shape { kPlaneZ0, kTubeInside };
  Shape shape = Shape::kPlaneZ0;
  double radius_m = 0.0;          ///< tube radius [m]
  ContactMaterial material;       ///< grain-wall contact parameters
  int record_id = kContactFloor;  ///< ContactRecord::j of its contacts
  FailureKind overlap_kind = FailureKind::kFloorOverlap;
  const char* overlap_hint = "";

  /// Distance of p from the wall, positive on the grains' side [m].
  double gap(const Vec3& p) const {
    return shape == Shape::kPlaneZ0 ? p.z() : radius_m - std::hypot(p.x(), p.y());
  }

  /// Unit normal from a grain at p into the wall (A -> B of the contact).
  Vec3 normal(const Vec3& p) const {
    if (shape == Shape::kPlaneZ0) return Vec3(0, 0, -1);
    const double rho = std::hypot(p.x(), p.y());
    return rho > 0.0 ? Vec3(p.x() / rho, p.y() / rho, 0.0) : Vec3(1, 0, 0);
  }
};

}  // namespace runout::engine
