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
/// `blocks` (spheres only; null: equal grain counts): the grain blocks to run on, one owner thread each.
struct DriftTest;
struct GrainBlocks;
void integrateFirstHalf(World& w, double dt_s, const std::uint8_t* asleep, int threads,
                        const Vec3* gravity = nullptr, DriftTest* drift = nullptr,
                        const GrainBlocks* blocks = nullptr);

/// The sphere Verlet list's rebuild test (VerletList::needsRebuild) made in the drift's pass: `moved` is set
/// when some grain, asleep ones included, lies more than sqrt(half2) from its reference x_ref[i] after the
/// drift. The same comparison of the same doubles as needsRebuild: the same answer, and a parallel region
/// and a pass over x and x_ref fewer per step (the step had five regions on more than one thread).
struct DriftTest {
  const Vec3* x_ref;  ///< (grains) the list's reference positions (VerletList::xRef)
  double half2;       ///< (skin / 2)^2 [m^2]
  bool moved = false;
};

/// The grains of the sphere split (ContactStore::split_grain) for the integration: block u is grains
/// [grain[u], grain[u + 1]), and its thread is the one that owns it in the contacts' region, so a grain's
/// state stays on one core through the step (with equal grain counts the grains between the two
/// boundaries changed core between stages: on two threads the integration took 0.180 s for 4,000 steps of
/// the 4,042-sphere bench against 0.095 s on one, 0.128 s on the contact blocks). Each block's time in the
/// pass is added to busy_s[u] (null: not timed), which balances the blocks at the next re-listing
/// (ContactStore::noteSplitStep). Which thread integrates a grain changes no bits: a grain's update reads
/// and writes only its own state.
struct GrainBlocks {
  const int* grain = nullptr;
  int count = 0;  ///< blocks
  double* busy_s = nullptr;
};

/// Second half kick; then omega. `blocks` as for integrateFirstHalf.
void integrateSecondHalf(World& w, double dt_s, const std::uint8_t* asleep, int threads,
                         const GrainBlocks* blocks = nullptr);

/// The sphere second half (kick, then omega) of grains [lo, hi) alone, for the thread that owns them once
/// their forces are complete (the contacts' region, GrainBlockFn): the loop integrateSecondHalf runs.
void sphereSecondHalf(World& w, double dt_s, const std::uint8_t* asleep, long lo, long hi);

/// The sphere first half (kick, drift, omega, forces reset to m g and zero) of grains [lo, hi) alone, for
/// the thread that owns them at the start of the contacts' region (the fused step, docs/engine.md 15): the
/// loop integrateFirstHalf runs with `gravity` and without a drift test.
void sphereFirstHalfBlock(World& w, double dt_s, const std::uint8_t* asleep, const Vec3& gravity, long lo,
                          long hi);

/// sphereSecondHalf, and the next step's drift test made now: returns true when some grain of [lo, hi) may
/// lie more than sqrt(half2) from x_ref after the next first half, which will read the forces and velocities
/// this pass leaves (the same kick and drift on the same values; the test keeps a relative margin of 1e-6
/// besides). False: the next step needs no re-listing (Solver::step then runs its first half in the contacts'
/// region). Sleeping grains are not modelled: for a solver without sleep.
bool sphereSecondHalfPredict(World& w, double dt_s, long lo, long hi, const Vec3* x_ref, double half2);

/// World geometry (polyhedra) and omega of every grain from x, q, L, in parallel.
void refreshDerived(World& w, int threads);

}  // namespace runout::engine
