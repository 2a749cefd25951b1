#include "poured_column.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <unordered_map>
#include <vector>

#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

// Deterministic uniform double in [0, 1) (std::uniform_real_distribution is implementation-defined).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Solid fraction the grain count is sized for: above any poured packing of frictional spheres in a tube
/// (0.55-0.62 measured, docs/engine.md 10.1), so the settled cloud always reaches the asked height and
/// the trim removes the excess. Rejected: sizing at the expected fraction and iterating the count, which
/// costs a full settle per iteration and still lands a fraction of a layer off.
constexpr double kFillFraction = 0.64;
/// Solid fraction of the loose cloud before it falls: dilute enough that random sequential addition
/// places every grain in a few tries (its jamming limit is 0.38), dense enough that the fall is short.
constexpr double kCloudFraction = 0.30;
/// Gap between cloud grains and to the tube, relative to the largest diameter: no contact at the start.
constexpr double kCloudGap = 0.02;
/// At rest: kinetic energy below this fraction of the potential energy (m g z), held kRestHold_s.
constexpr double kRestKeFraction = 1e-6;
constexpr double kRestHold_s = 0.01;
/// The settles give up after this long (simulated; the deposit's after the cloud top's fall) and keep the
/// state they reached (reported as pour_time_s). A frictionless deposit has no tangential damping and
/// creeps long below any speed that matters for its height; the re-settle with friction stops it.
constexpr double kPourMax_s = 0.3;
constexpr double kResettleMin_s = 0.01;
constexpr double kResettleMax_s = 0.5;

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
};

/// Random sequential addition of n spheres of diameter d (1 + p (u - 1/2)) in the tube, from the floor up
/// to a top that grows by one largest diameter whenever a grain finds no place in 200 tries.
Cloud randomCloud(const ColumnDef& def, int n, std::mt19937_64& rng) {
  const double d_max = def.d_m * (1.0 + 0.5 * def.polydispersity);
  const double gap = kCloudGap * d_max;
  const double mean_d3 = def.d_m * def.d_m * def.d_m * (1.0 + 0.25 * def.polydispersity * def.polydispersity);
  const double r_room = std::max(def.R_i_m - 0.5 * d_max, 0.5 * d_max);
  double top = n * (kPi / 6.0 * mean_d3) / (kCloudFraction * kPi * r_room * r_room) + d_max;
  const double cell = d_max + gap;
  auto key = [cell](const Vec3& p) {
    const auto c = [cell](double v) { return static_cast<std::int64_t>(std::floor(v / cell)) + (1 << 20); };
    return (c(p.x()) << 42) | (c(p.y()) << 21) | c(p.z());
  };
  std::unordered_map<std::int64_t, std::vector<int>> grid;
  Cloud cloud;
  cloud.x.reserve(n);
  cloud.r.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double r = 0.5 * def.d_m * (1.0 + def.polydispersity * (uniform01(rng) - 0.5));
    const double rho_max = def.R_i_m - r - gap;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 0 && attempt % 200 == 0) top += d_max;
      // Uniform in the disc of radius rho_max (sqrt for the area), uniform in height.
      const double rho = rho_max * std::sqrt(uniform01(rng));
      const double phi = 2.0 * kPi * uniform01(rng);
      const Vec3 p(rho * std::cos(phi), rho * std::sin(phi), r + gap + (top - r - gap) * uniform01(rng));
      bool free = true;
      for (int dx = -1; dx <= 1 && free; ++dx)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dz = -1; dz <= 1 && free; ++dz) {
            const auto it = grid.find(key(p + Vec3(dx, dy, dz) * cell));
            if (it == grid.end()) continue;
            for (int j : it->second)
              if ((cloud.x[j] - p).norm() < r + cloud.r[j] + gap) {
                free = false;
                break;
              }
          }
      if (!free) continue;
      grid[key(p)].push_back(i);
      cloud.x.push_back(p);
      cloud.r.push_back(r);
      break;
    }
  }
  return cloud;
}

/// Step until the grains are at rest (KE < kRestKeFraction m g z held kRestHold_s, after t_min) or t_max.
/// Returns the simulated time spent; `steps` counts the steps; false in `ok` on a numerical failure.
double settle(World& w, const SolverParams& params, double t_min, double t_max, std::int64_t& steps, bool& ok,
              std::string& message) {
  Solver solver(w, params);
  const std::int64_t check_every = std::max<std::int64_t>(1, std::llround(1e-3 / params.dt_s));
  double below_since = -1.0;
  ok = true;
  while (solver.time() < t_max) {
    if (!solver.step()) {
      ok = false;
      message = "settling the poured column failed: " + solver.failure().message;
      break;
    }
    ++steps;
    if (steps % check_every != 0) continue;
    const double t = solver.time();
    if (kineticEnergy(w).total() < kRestKeFraction * potentialEnergy(w)) {
      if (below_since < 0.0) below_since = t;
      if (t >= t_min && t - below_since >= kRestHold_s) break;
    } else {
      below_since = -1.0;
    }
  }
  return solver.time();
}

double topOf(const World& w) {
  double top = 0.0;
  for (int i = 0; i < w.size(); ++i) top = std::max(top, w.x[i].z() + w.radius[i]);
  return top;
}

}  // namespace

void pourSpheres(const ColumnDef& def, const SceneParamsFn& make_params, ColumnScene& scene) {
  ColumnBuildInfo& info = scene.info;
  std::mt19937_64 rng(def.seed);
  const double mean_d3 = def.d_m * def.d_m * def.d_m * (1.0 + 0.25 * def.polydispersity * def.polydispersity);
  const double d_max = def.d_m * (1.0 + 0.5 * def.polydispersity);
  // One diameter more than asked: the top layer is loose and the trim cuts into it.
  const double fill_volume = kFillFraction * kPi * def.R_i_m * def.R_i_m * (def.H_i_m + d_max);
  const int n = std::max(1, static_cast<int>(std::ceil(fill_volume / (kPi / 6.0 * mean_d3))));
  const Cloud cloud = randomCloud(def, n, rng);

  World poured;
  poured.shape = GrainShape::kSphere;
  for (int i = 0; i < n; ++i) addSphereGrain(poured, cloud.r[i], def.density_kg_m3, cloud.x[i]);
  // The cloud is deposited frictionless (mu = mu_roll = 0 on every surface), then the run's friction
  // holds it for the re-settle and the run. Measured at R_i/d = 5, alpha 2, +-10 %: deposited with the
  // run's friction (mu 0.4, mu_roll 0.1) the column settles at a solid fraction of 0.51, looser than the
  // 0.58-0.62 of poured glass beads in the experiments the paper cites; frictionless deposition is the
  // usual DEM way to reach a dense random packing (rejected: tapping, which costs many settles).
  SolverParams params = make_params(*std::min_element(poured.mass.begin(), poured.mass.end()));
  for (ContactMaterial* m : {&params.grain_grain, &params.grain_floor, &params.grain_tube}) {
    m->mu = 0.0;
    m->mu_roll = 0.0;
  }
  // The cloud's top falls for sqrt(2 z / g); before that the column cannot be at rest.
  const double t_fall = std::sqrt(2.0 * topOf(poured) / kGravity);
  bool ok = true;
  std::string message;
  info.pour_time_s = settle(poured, params, t_fall, t_fall + kPourMax_s, info.pour_steps, ok, message);
  info.n_poured = n;
  info.poured_top_m = topOf(poured);

  // Trim: every grain reaching above the asked height goes; the rest settle again under their new load.
  World& w = scene.world;
  w.shape = GrainShape::kSphere;
  for (int i = 0; i < poured.size(); ++i)
    if (!ok || poured.x[i].z() + poured.radius[i] <= def.H_i_m)
      addSphereGrain(w, poured.radius[i], def.density_kg_m3, poured.x[i]);
  info.n_trimmed = poured.size() - w.size();
  if (ok && w.size() > 0) {
    const SolverParams p2 = make_params(*std::min_element(w.mass.begin(), w.mass.end()));
    info.pour_time_s += settle(w, p2, kResettleMin_s, kResettleMax_s, info.pour_steps, ok, message);
  }
  for (int i = 0; i < w.size(); ++i) {  // handed over at rest: the residual creep is dropped
    w.v[i].setZero();
    w.L[i].setZero();
    w.omega[i].setZero();
  }
  if (!ok) info.build_error = message;
  info.H_i_m = topOf(w);
  info.n_seeds = n;
  info.n_seeds_inside = n;
  info.n_deleted = info.n_trimmed;
}

}  // namespace runout::engine
