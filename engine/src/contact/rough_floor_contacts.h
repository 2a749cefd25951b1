// Grain contacts with the rough floor (docs/engine.md 7.1): every sphere against the few fixed lattice
// spheres under it (RoughFloorLattice::forEachNear), through the one kernel with the sphere-pair law
// (normal, damping, Coulomb spring, rolling) and the floor's material (mu_w). The fixed spheres are at rest
// and infinitely heavy, like a wall: m_eff = m, the grain's own velocity only. Kept apart from the wall
// loop (contact/wall_contacts.cpp) because a grain has several floor contacts whose partners change as it
// rolls, so its histories are keyed by site, not by grain or core vertex.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "contact/contact_context.h"
#include "engine/world/rough_floor.h"
#include "engine/world/world.h"

namespace runout::engine {

class RoughFloorContacts {
 public:
  /// Floor contacts a grain may hold at once. Three for a sphere in a hollow; a fourth needs the grain
  /// pushed into the layer past the overlap guard (docs/engine.md 7.1), so six is never reached in a run
  /// that has not failed; reaching it is a failure, not a silent drop.
  static constexpr int kSlots = 6;

  /// Build the lattice of `def` for the grains of `w` (spheres) with the floor's material.
  void init(const World& w, const RoughFloorDef& def, const ContactMaterial& m);
  bool present() const { return !lattice_.empty(); }
  const RoughFloorLattice& lattice() const { return lattice_; }

  /// Add every floor force to w.force / w.torque (and to `energy`); returns the grain-site distance
  /// evaluations made (the only cost of the layer: no site is ever paired with another).
  std::int64_t evaluate(World& w, const ContactContext& ctx, GrainEnergy* energy, FailureNote& failure);

  /// Elastic energy of the floor contacts now: normal, tangential, rolling [J] (diagnostics).
  std::array<double, 3> elasticParts(const World& w) const;

  /// The first grain (index order) that reached the layer's edge (RoughFloorLattice::covers); empty when
  /// none.
  FailureNote checkExtent(const World& w) const;

 private:
  RoughFloorLattice lattice_;
  ContactMaterial m_;
  std::vector<int> site_;   ///< (n x kSlots) the site each history slot belongs to, -1 = free
  std::vector<Vec3> xi_;    ///< (n x kSlots) tangential springs [m]
  std::vector<Vec3> roll_;  ///< (n x kSlots) rolling springs [rad]
  std::vector<FailureNote> notes_;
  std::vector<std::int64_t> evals_;
  std::vector<ContactRecord> captured_;
};

}  // namespace runout::engine
