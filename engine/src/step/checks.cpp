#include "step/checks.h"

namespace runout::engine {

FailureNote checkState(const World& w, bool floor, double floor_escape_m) {
  return checkStateRange(w, floor, floor_escape_m, 0, w.size());
}

FailureNote checkStateRange(const World& w, bool floor, double floor_escape_m, int lo, int hi) {
  FailureNote note;
  for (int i = lo; i < hi; ++i) {
    if (!w.x[i].allFinite() || !w.v[i].allFinite() || !w.L[i].allFinite()) {
      note.kind = FailureKind::kNotFinite;
      note.message =
          "position or velocity is not finite (time step too large or stiffness too high for the lightest "
          "grain; lower dt_safety or k_n_N_m)";
    } else if (floor && w.x[i].z() < -floor_escape_m) {
      note.kind = FailureKind::kFellThroughFloor;
      note.message = "fell through the floor (tunnelling: the time step is too large for the impact speed)";
    } else {
      continue;
    }
    note.order = i;
    note.grain = i;
    return note;
  }
  return note;
}

}  // namespace runout::engine
