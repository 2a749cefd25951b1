// The integrator. Velocity Verlet for translation; for rotation the symplectic splitting of Dullweber,
// Leimkuhler and McLachlan (docs/engine.md, "Rotation"): angular momentum kept in the world frame, the
// free rotation over dt split into exact rotations about the principal axes (x h/2, y h/2, z h, y h/2,
// x h/2). It conserves |L| exactly and keeps the energy error bounded for flat and elongated grains.
// Every loop is per grain and parallel: a grain's update reads and writes only its own state.
#pragma once

#include <cstdint>

#include "engine/world/world.h"

namespace runout::engine {

/// Half kick, drift, rotation; then the world geometry and omega of every grain. `asleep` (null: none)
/// marks grains that are frozen. `gravity` (spheres only; null: leave them): once a grain's kick has read
/// its force and torque, set them to m g and zero, the start of the next force evaluation, for every grain
/// (asleep ones included, as Solver::Impl::computeForces would). `drift` (spheres only; null: none): the
/// Verlet list's rebuild test in the same pass (DriftTest).
struct DriftTest;
void integrateFirstHalf(World& w, double dt_s, const std::uint8_t* asleep, int threads,
                        const Vec3* gravity = nullptr, DriftTest* drift = nullptr);

/// The sphere Verlet list's rebuild test (VerletList::needsRebuild) made in the drift's pass: `moved` is set
/// when some grain, asleep ones included, lies more than sqrt(half2) from its reference x_ref[i] after the
/// drift. The same comparison of the same doubles as needsRebuild: the same answer, and a parallel region
/// and a pass over x and x_ref fewer per step (the step had five regions on more than one thread).
struct DriftTest {
  const Vec3* x_ref;  ///< (grains) the list's reference positions (VerletList::xRef)
  double half2;       ///< (skin / 2)^2 [m^2]
  bool moved = false;
};

/// Second half kick; then omega.
void integrateSecondHalf(World& w, double dt_s, const std::uint8_t* asleep, int threads);

/// World geometry (polyhedra) and omega of every grain from x, q, L, in parallel.
void refreshDerived(World& w, int threads);

}  // namespace runout::engine
