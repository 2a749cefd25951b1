// The Solver's parts: one member per concept, each in its own folder. Solver::step (step/solver.cpp)
// only orchestrates them.
#pragma once

#include <array>
#include <vector>

#include "broad/verlet_list.h"
#include "contact/contact_context.h"
#include "contact/contact_store.h"
#include "contact/grain_contacts.h"
#include "contact/patch_contacts.h"
#include "contact/rough_floor_contacts.h"
#include "contact/wall_contacts.h"
#include "diagnostics/energy_account.h"
#include "engine/world/solver.h"
#include "step/integrate.h"
#include "step/sleep.h"

namespace runout::engine {

struct Solver::Impl {
  Impl(World& world, const SolverParams& params);

  World& w;
  SolverParams params;
  int threads = 1;
  double time = 0.0;
  bool need_rebuild = true;
  bool primed = false;                  ///< forces of the current configuration are in world.force
  std::vector<FailureNote> wall_notes;  ///< per thread, the walls evaluated in the contacts' region
  bool drift_known = false;  ///< drift_moved holds the list's rebuild test, made by integrateFirstHalf
  bool drift_moved = false;
  bool forces_reset = false;  ///< world.force / torque already hold m g and zero (integrateFirstHalf)
  SolverStats stats;
  SolverFailure failure;

  VerletList list;                                ///< broad/
  ContactStore store;                             ///< contact/
  GrainContacts pairs;                            ///< contact/
  WallContacts walls;                             ///< contact/
  RoughFloorContacts rough;                       ///< contact/: the rough floor (present() when asked)
  PatchContacts patch;                            ///< contact/: the patch law's state (kPatch only)
  Sleep sleep;                                    ///< step/
  EnergyAccount energy;                           ///< diagnostics/
  std::vector<ContactRecord>* capture = nullptr;  ///< pending contact capture

  /// Forces of the current configuration. `half_dt` > 0 (Solver::step): the sphere split runs the second
  /// half step's kick (half_dt = the step dt) of each block in the contacts' region too, where nothing
  /// adds to a grain's force after its walls (the split without a rough floor or capture); returns whether
  /// it did (else the caller runs integrateSecondHalf).
  bool computeForces(double half_dt = 0.0);
  /// The split's grain blocks for the integration (spheres on more than one thread); false: none.
  bool integrationBlocks(GrainBlocks& b);
  bool split_timed = false;  ///< the last computeForces ran every block timed on the split, no re-listing
  const PatchContacts* patchState() const { return patch.ready() ? &patch : nullptr; }
  ContactContext context();
  /// Elastic energy of every spring now (pairs, walls, rough floor): normal, tangential, rolling [J].
  std::array<double, 3> elastic() const;
  /// Record a failure. `during_step`: found while computing the step in progress (else after it).
  void fail(const FailureNote& note, bool during_step);
};

}  // namespace runout::engine
