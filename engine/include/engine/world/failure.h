// Why a run could not continue: a typed kind (what went wrong) and a message (which grain, which step, the
// likely cause and the knob to turn).
#pragma once

#include <cstdint>
#include <string>

namespace runout::engine {

/// What stopped a run. The value is part of no file format; add kinds at the end.
enum class FailureKind : std::uint8_t {
  kNone = 0,
  kGrainOverlap,      ///< a grain-grain overlap beyond SolverParams::max_overlap_rel
  kCoresTouch,        ///< two sphero-polyhedral cores touched (the overlap reached r_A + r_B)
  kFloorOverlap,      ///< a grain pressed into the floor beyond the limit
  kTubeOverlap,       ///< a grain pressed into the tube beyond the limit
  kNotFinite,         ///< a position, velocity or angular momentum is not finite
  kFellThroughFloor,  ///< a centre below -SolverParams::floor_escape_m (tunnelling)
  kShapeTooLarge,     ///< contact_model patch: a core exceeds the fixed bounds of the patch routines
  kLeftFloor,         ///< a grain reached the edge of the rough floor's fixed layer
};

/// Lower-case name of a kind: "none", "grain_overlap", "cores_touch", "floor_overlap", "tube_overlap",
/// "not_finite", "fell_through_floor", "shape_too_large", "left_floor".
const char* failureKindName(FailureKind k);

/// Why a run could not continue.
struct SolverFailure {
  bool failed = false;
  FailureKind kind = FailureKind::kNone;
  std::int64_t step = 0;
  int grain = -1;       ///< the grain at fault (-1: none in particular)
  int other = -1;       ///< the other grain of a contact (-1: none or a wall)
  std::string message;  ///< names the grain, the step and the likely cause
};

}  // namespace runout::engine
