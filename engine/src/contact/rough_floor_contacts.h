// Grain contacts with the rough floor (docs/engine.md 7.1): every grain against the few fixed lattice
// spheres under it (RoughFloorLattice::forEachNear), through the one kernel with the floor's material
// (mu_w). Spheres: the sphere-pair law (normal, damping, Coulomb spring, rolling). Sphero-polyhedra (Voronoi
// grains): one contact per touching site at the point of the core closest to the site's centre
// (narrow/point_core.h), normal from that point to the centre, overlap r_s + r_f - distance, in both
// contact models (feature_sum and patch). The fixed spheres are at rest and infinitely heavy, like a wall:
// m_eff = m, the grain's own velocity only. Kept apart from the wall loop (contact/wall_contacts.cpp)
// because a grain has several floor contacts whose partners change as it rolls, so its histories are keyed
// by site, not by grain or core vertex.
//
// Why one point and not MechSys's feature sum for a polyhedron against a site: a sphere is a point core
// (one vertex, no edge, no face), so the sum would hold only vertex-face pairs, the site's centre against
// every face of the core within reach. Over a face's interior that is one spring; over an edge the two
// faces' polygons give the same closest point (on the shared edge) and the sum holds two springs, over a
// vertex three or more: the stiffness and the damping of the one physical contact would jump by 2x-3x as
// the grain rolls over a site, and a grain resting on an edge would rebound with another e. The closest
// point of a convex core to a point is unique, so one spring of k_n there is the exact sphero-polyhedral
// contact (the distance of the two dilated sets) with the law's requested restitution everywhere.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "contact/contact_context.h"
#include "contact/kernel.h"
#include "engine/world/rough_floor.h"
#include "engine/world/world.h"
#include "world/heap_bytes.h"

namespace runout::engine {

class RoughFloorContacts {
 public:
  /// Floor contacts a sphere may hold at once. Three for a sphere in a hollow; a fourth needs the grain
  /// pushed into the layer past the overlap guard (docs/engine.md 7.1), so six is never reached in a run
  /// that has not failed; reaching it is a failure, not a silent drop.
  static constexpr int kSlots = 6;

  /// Floor contacts a sphero-polyhedral grain of bounding radius `bound_m` may hold at once on a lattice
  /// of `def`: a bound, not a measurement. A touching site's centre lies within r_s + r_f of the core, so
  /// within bound + r_f of the grain's centre, and in the plane of the centres: in a disc of radius
  /// rho = bound + r_f. Each lattice point owns a hexagonal cell of area (sqrt(3)/2) a^2 and circumradius
  /// a / sqrt(3), disjoint from the others and inside the disc of radius rho + a / sqrt(3), so the disc holds
  /// at most pi (rho + a / sqrt(3))^2 / ((sqrt(3)/2) a^2) sites (14 for a grain of bound 0.9 d).
  static int polySlots(double bound_m, const RoughFloorDef& def);

  /// Build the lattice of `def` for the grains of `w` (spheres or sphero-polyhedra) with the floor's
  /// material.
  void init(const World& w, const RoughFloorDef& def, const ContactMaterial& m);
  bool present() const { return !lattice_.empty(); }
  const RoughFloorLattice& lattice() const { return lattice_; }
  /// History slots per grain: kSlots for spheres, polySlots of the largest grain for polyhedra.
  int slots() const { return slots_; }

  /// Add every floor force to w.force / w.torque (and to `energy`); returns the grain-site distance
  /// evaluations made (the only cost of the layer: no site is ever paired with another).
  std::int64_t evaluate(World& w, const ContactContext& ctx, GrainEnergy* energy, FailureNote& failure);

  /// Elastic energy of the floor contacts now: normal, tangential, rolling [J] (diagnostics).
  std::array<double, 3> elasticParts(const World& w) const;

  /// The first grain (index order) that reached the layer's edge (RoughFloorLattice::covers with the
  /// grain's bounding radius: a polyhedron's corners reach past its sphero-radius); empty when none.
  FailureNote checkExtent(const World& w) const;

  /// Its lattice and histories (rough_floor), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const {
    HeapBytes h;
    h.add(site_, used_, xi_, roll_, notes_, evals_, captured_);
    lattice_.heap(h.bytes, h.blocks);
    addItem(out, "rough_floor", h);
  }

 private:
  bool siteGap(const World& w, int i, const Vec3& c, double r_sum, ContactGap& gap, bool& inside) const;

  RoughFloorLattice lattice_;
  ContactMaterial m_;
  bool poly_ = false;               ///< the grains are sphero-polyhedra (one closest-point contact per site)
  int slots_ = kSlots;              ///< history slots per grain
  std::vector<int> site_;           ///< (n x slots_) the site each history slot belongs to, -1 = free
  std::vector<std::uint8_t> used_;  ///< (n x slots_) scratch: the slot was touched in this evaluation
  std::vector<Vec3> xi_;            ///< (n x slots_) tangential springs [m]
  std::vector<Vec3> roll_;          ///< (n x slots_) rolling springs [rad] (spheres; empty for polyhedra)
  std::vector<FailureNote> notes_;
  std::vector<std::int64_t> evals_;
  std::vector<ContactRecord> captured_;
};

}  // namespace runout::engine
