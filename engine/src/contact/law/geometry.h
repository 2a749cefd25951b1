// What every slot of a contact law sees of one contact point: the normal, the overlap, the point, and the
// share of its grain pair's contact that the point carries.
#pragma once

#include "engine/base/math.h"

namespace runout::engine::law {

/// Geometry of one touching contact point.
struct ContactGeom {
  Vec3 n;          ///< unit normal, A -> B
  double overlap;  ///< r_A + r_B - distance [m], > 0
  Vec3 point;      ///< contact point [m]
  /// Share of the grain pair's contact carried by this point, in (0, 1]. A feature spring or a sphere
  /// contact is a contact of its own (1); a manifold law (up to four weighted points per grain pair, the
  /// next law of issue 11) gives each point its weight, the weights of one pair summing to 1. The Hookean
  /// slots here ignore it: their springs are per feature pair by definition (docs/engine.md, section 5).
  double weight = 1.0;
};

}  // namespace runout::engine::law
