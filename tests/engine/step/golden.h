// The golden scenes shared by the golden-trajectory test and the thread-count test: a small column of
// each grain model, a deterministic perturbation of the start (so grains hit the floor, the tube and each
// other within a few thousand steps), and an FNV-1a hash of the final state.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "engine/scene/column.h"
#include "engine/world/solver.h"

namespace runout::engine {

/// FNV-1a, 64 bit, over raw bytes: defined bit for bit, no library involved.
inline void fnv1a(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
}

/// Hash of every grain's x, q, v, L and omega, in grain order.
inline std::uint64_t stateHash(const World& w) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (int i = 0; i < w.size(); ++i) {
    fnv1a(h, w.x[i].data(), 3 * sizeof(double));
    fnv1a(h, w.q[i].coeffs().data(), 4 * sizeof(double));
    fnv1a(h, w.v[i].data(), 3 * sizeof(double));
    fnv1a(h, w.L[i].data(), 3 * sizeof(double));
    fnv1a(h, w.omega[i].data(), 3 * sizeof(double));
  }
  return h;
}

struct GoldenCase {
  ColumnScene scene;
  int settle_steps = 0;   ///< steps inside the tube
  int release_steps = 0;  ///< steps after the tube is removed
  bool account = false;   ///< start the energy account (needs track_energy)
};

struct GoldenRun {
  bool ok = false;
  std::string message;
  int grains = 0;
  int steps = 0;
  std::int64_t contacts = 0;  ///< most active contacts seen at a step
  std::int64_t sleeping_grain_steps = 0;
  std::uint64_t hash = 0;
  double energy_total_J = 0.0;  ///< EnergyBudget::total at the end (account only)
};

/// A deterministic kick for grain i: components in [-0.1, 0.1] m/s from integer arithmetic only.
inline Vec3 goldenKick(int i) {
  auto c = [i](int a, int m) { return 0.2 * (static_cast<double>((i * a + 7) % m) / (m - 1) - 0.5); };
  return Vec3(c(37, 11), c(53, 13), c(29, 7));
}

inline void perturb(World& w) {
  for (int i = 0; i < w.size(); ++i) {
    w.v[i] = goldenKick(i);
    const Vec3 k = goldenKick(i + 5);
    w.L[i] = Vec3(k.x() * w.inertia[i].x(), k.y() * w.inertia[i].y(), k.z() * w.inertia[i].z()) * 200.0;
  }
}

inline GoldenCase goldenVoronoi() {
  ColumnDef def;
  def.model = GrainShape::kSpheroPolyhedron;
  def.d_m = 0.002;
  def.R_i_m = 3.0 * def.d_m;
  def.H_i_m = 2.0 * def.R_i_m;
  def.sphero_radius_m = 0.05 * def.d_m;
  def.seed = 7;
  GoldenCase c{buildColumn(def), 600, 900, false};
  perturb(c.scene.world);
  return c;
}

/// The Voronoi golden column under the patch law (docs/patch-contacts.md): the same scene and steps, so the
/// tube settles it into a packing (the packed phase that the patch manifold's caches and clips serve) before
/// the release. Pins the patch manifold's bits: a speed change in its geometry must keep this hash.
inline GoldenCase goldenVoronoiPatch() {
  GoldenCase c = goldenVoronoi();
  c.scene.params.contact_model = ContactModel::kPatch;
  return c;
}

inline GoldenCase goldenSpheres() {
  ColumnDef def;
  def.model = GrainShape::kSphere;
  def.d_m = 0.002;
  def.R_i_m = 4.0 * def.d_m;
  def.H_i_m = 2.0 * def.R_i_m;
  def.polydispersity = 0.2;
  def.seed = 11;
  GoldenCase c{buildColumn(def), 1500, 2500, false};
  perturb(c.scene.world);
  return c;
}

/// Step a golden case and hash the final state.
inline GoldenRun runGolden(GoldenCase c) {
  GoldenRun r;
  World& w = c.scene.world;
  Solver solver(w, c.scene.params);
  if (c.account) solver.startEnergyAccount();
  r.grains = w.size();
  for (int k = 0; k < c.settle_steps + c.release_steps; ++k) {
    if (k == c.settle_steps) solver.removeTube();
    if (!solver.step()) {
      r.message = solver.failure().message;
      return r;
    }
    ++r.steps;
    r.contacts = std::max(r.contacts, solver.stats().active_contacts);
  }
  r.ok = true;
  r.sleeping_grain_steps = solver.stats().sleeping_grain_steps;
  if (c.account) r.energy_total_J = solver.energyBudget().total();
  r.hash = stateHash(w);
  return r;
}

}  // namespace runout::engine
