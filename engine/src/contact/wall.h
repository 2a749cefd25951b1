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
  /// True only where gap(p) >= r holds for certain, decided without std::hypot (a library call, the most
  /// expensive part of a sphere's tube test, and most grains are far from the tube): for the tube, rho^2 =
  /// x^2 + y^2 below (radius_m - r)^2 (1 - 1e-9). The margin 1e-9 is far above the few-ulp rounding of
  /// either side and of gap() itself, so where this says apart, gap(p) >= r evaluates true: the contact
  /// loop takes the same branch as without it (the same bits). False means "evaluate gap()".
  /// Rejected: sqrt(x^2 + y^2) in gap(), cheaper but not always the same bits as hypot.
  bool surelyApart(const Vec3& p, double r) const {
    if (shape == Shape::kPlaneZ0) return p.z() >= r;
    const double inner = radius_m - r;
    return inner > 0.0 && p.x() * p.x() + p.y() * p.y() < inner * inner * (1.0 - 1e-9);
  }

  Vec3 normal(const Vec3& p) const {
    if (shape == Shape::kPlaneZ0) return Vec3(0, 0, -1);
    const double rho = std::hypot(p.x(), p.y());
    return rho > 0.0 ? Vec3(p.x() / rho, p.y() / rho, 0.0) : Vec3(1, 0, 0);
  }
};

}  // namespace runout::engine
