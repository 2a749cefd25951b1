// The energy account (SolverParams::track_energy): the work of the dissipative contact forces, taken
// with the full-step velocities, and the elastic energy stored in the springs. docs/engine.md 13.
#pragma once

#include <array>

#include "contact/contact_context.h"
#include "contact/contact_store.h"
#include "contact/patch_contacts.h"
#include "contact/wall_contacts.h"
#include "engine/world/world.h"

namespace runout::engine {

/// Power of the dissipative contact forces at the current (full-step) velocities [W]: damping,
/// tangential, rolling.
std::array<double, 3> dissipativePower(const World& w, const GrainEnergy& parts);

/// Elastic energy of the current configuration split into normal, tangential, rolling [J]. Walks all
/// lists: diagnostics and tests, not the hot path. `patch` (the patch law): its normal energies of the
/// last evaluation and one tangential spring per touching grain pair and grain-wall contact.
std::array<double, 3> elasticParts(const World& w, const ContactStore& store, const WallContacts& walls,
                                   const ContactMaterial& grain_grain, const PatchContacts* patch = nullptr);

/// The dissipation account: dt times the trapezoidal sum of the dissipative powers since start().
class EnergyAccount {
 public:
  GrainEnergy parts;  ///< filled by the contact loops each evaluation
  bool started = false;
  std::array<double, 3> work{};               ///< dt sum of the powers since the account started [J]
  std::array<double, 3> power_first{};        ///< powers when the account started [W]
  std::array<double, 3> power_last{};         ///< powers at the last step [W]
  double elastic_t0 = 0.0, elastic_r0 = 0.0;  ///< tangential, rolling energy at the start [J]

  void resize(int n);
  void clearParts();
  /// Dissipated work [J] (damping, friction, rolling) given the elastic parts now, for a step dt.
  std::array<double, 3> dissipated(const std::array<double, 3>& elastic_now, double dt) const;
};

}  // namespace runout::engine
