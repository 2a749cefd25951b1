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
  /// The last step's second half found that the next first half moves no grain past half the skin
  /// (sphereSecondHalfPredict), for the step numbered safe_step: that step may run its first half in the
  /// contacts' region (fuseFirstHalf).
  bool drift_safe = false;
  std::int64_t safe_step = -1;
  /// The state checks of the step in progress, made by each block's owner after its second half in the
  /// contacts' region (a step whose checks are due, on the split without sleep: nothing changes a grain
  /// after it): per thread, merged into region_check; region_checked says they were made.
  std::vector<FailureNote> check_notes;
  FailureNote region_check;
  bool region_checked = false;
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
  /// `fused` (Solver::step, when fuseFirstHalf): the first half step of each block too, at the start of
  /// the contacts' region, before any pair reads its grains (GrainContacts::evaluate's `before`).
  bool computeForces(double half_dt = 0.0, bool fused = false);
  /// Whether the step about to run may put its first half in the contacts' region: spheres on the split
  /// with the walls and the second half there, no sleep, no capture, the lists current and the last
  /// step's prediction that no grain passes half the skin (no re-listing), so nothing between the first
  /// half and the pairs needs the new positions.
  bool fuseFirstHalf();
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
