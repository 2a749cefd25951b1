// One captured contact (Solver::requestContactCapture, RecordDef::contacts_at_s): plain data, low in the
// layering so the contact loops can fill it without knowing about runs and records.
#pragma once

#include "engine/base/math.h"

namespace runout::engine {

/// Index of the other body for a grain-wall contact.
inline constexpr int kContactFloor = -1;
inline constexpr int kContactTube = -2;

/// One touching contact: for polyhedra one feature-pair spring (a grain pair may have several) or one
/// core vertex on a wall, for spheres one contact. Grain pairs come with i < j.
struct ContactRecord {
  int i = 0;   ///< first grain
  int j = 0;   ///< second grain, or kContactFloor / kContactTube
  Vec3 point;  ///< contact point (middle of the two closest points) [m]
  Vec3 force;  ///< total force on grain i from j (normal + tangential), as applied in that step [N]
  double overlap_m = 0.0;  ///< normal overlap [m]
};

}  // namespace runout::engine
