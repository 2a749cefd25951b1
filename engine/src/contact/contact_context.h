// What the contact loops read besides the World and the store: the step, the guards, the sleeping state,
// the thread count and the requests of the diagnostics (energy parts, contact capture). Plain pointers
// and values, so the contact layer depends on nothing above it.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/world/contact_record.h"
#include "engine/world/failure.h"

namespace runout::engine {

class PatchContacts;

struct ContactContext {
  double dt = 0.0;               ///< [s]
  double max_overlap_rel = 0.4;  ///< SolverParams::max_overlap_rel
  int threads = 1;
  bool energy = false;  ///< fill the energy parts (PairEnergy, GrainEnergy)
  /// Sleeping (null when off): asleep flags, wake flags (written by the gather only, one grain each),
  /// speeds after the last step and the wake threshold.
  const std::uint8_t* asleep = nullptr;
  std::uint8_t* wake = nullptr;
  const double* speed = nullptr;
  double sleep_speed = 0.0;
  /// Contact capture: every touching contact, in list order (pairs, then floor, then tube). While a
  /// capture is pending the loops run on one thread and evaluate the sleepers too.
  std::vector<ContactRecord>* capture = nullptr;
  /// The patch law's state (contact/patch_contacts.h) when SolverParams::contact_model is kPatch and the
  /// grains are sphero-polyhedra; null: the feature sum. Each loop writes only its own pair's or grain's
  /// entries of it.
  PatchContacts* patch = nullptr;
};

/// A failure found in a contact loop. Loops run in parallel; each keeps the note with the smallest
/// `order` (the position in the serial loop order), so the failure reported does not depend on threads.
struct FailureNote {
  std::int64_t order = std::numeric_limits<std::int64_t>::max();
  FailureKind kind = FailureKind::kNone;
  int grain = -1, other = -1;
  std::string message;
  bool any() const { return kind != FailureKind::kNone; }
  /// Keep `o` if it comes first.
  void merge(const FailureNote& o) {
    if (o.any() && o.order < order) *this = o;
  }
};

/// Per grain, the dissipative parts of its contact forces of the last evaluation (track_energy only), so
/// their work can be taken with the full-step velocities.
struct GrainEnergy {
  std::vector<Vec3> fd, td;  ///< (ngrain) dashpot force, torque [N], [N m]
  std::vector<Vec3> ft, tt;  ///< (ngrain) tangential (friction spring) force, torque
  std::vector<Vec3> tr;      ///< (ngrain) rolling torque (spheres) [N m]
};

}  // namespace runout::engine
