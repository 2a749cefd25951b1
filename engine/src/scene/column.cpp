#include "engine/scene/column.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <numeric>
#include <random>
#include <utility>

#include "contact/law/mechsys.h"
#include "engine/shape/polyhedron_ops.h"
#include "engine/shape/voronoi_column.h"
#include "engine/world/world_builder.h"
#include "poured_column.h"
#include "run_recorder.h"

namespace runout::engine {
namespace {

// Deterministic uniform double in [0, 1) from a 64-bit engine (not std::uniform_real_distribution,
// whose algorithm is implementation-defined).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

void buildVoronoi(const ColumnDef& def, ColumnScene& scene) {
  VoronoiColumnDef vd;
  vd.d = def.d_m;
  vd.radius = def.R_i_m;
  vd.height = def.H_i_m;
  vd.kept_fraction = def.kept_fraction;
  vd.regularity = def.regularity;
  vd.sphero_radius = def.sphero_radius_m;
  vd.seed = def.seed;
  const VoronoiColumn col = generateVoronoiColumn(vd);
  World& w = scene.world;
  w.shape = GrainShape::kSpheroPolyhedron;
  for (const VoronoiGrainGeom& g : col.grains) {
    const BodyFrameGrain b = toBodyFrame(g.cell, g.core);
    addPolyGrain(w, b.core_body, def.sphero_radius_m, b.volume * def.density_kg_m3,
                 b.principal_inertia * def.density_kg_m3, b.position, b.orientation, b.volume);
  }
  scene.info.n_seeds = col.n_seeds;
  scene.info.n_seeds_inside = col.n_seeds_inside;
  scene.info.n_deleted = col.n_deleted;
  scene.info.n_rejected_degenerate = col.n_rejected_degenerate;
}

void buildSpheres(const ColumnDef& def, ColumnScene& scene) {
  // FCC lattice (solid fraction 0.74) with nearest-neighbour distance 1.02 d_max, a small jitter to
  // break the symmetry, sites kept inside the column, then a seeded random deletion of
  // (1 - kept_fraction): 0.74 * 0.8 = 0.59, close to random loose packing.
  World& w = scene.world;
  w.shape = GrainShape::kSphere;
  std::mt19937_64 rng(def.seed);
  const double d_max = def.d_m * (1.0 + 0.5 * def.polydispersity);
  const double nn = 1.02 * d_max;
  const double a = std::sqrt(2.0) * nn;
  const double jitter = 0.005 * d_max;
  const Vec3 basis[4] = {Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
  const int nxy = static_cast<int>(std::ceil(def.R_i_m / a)) + 1;
  const int nz = static_cast<int>(std::ceil(def.H_i_m / a)) + 1;
  struct Site {
    Vec3 x;
    double r;
  };
  std::vector<Site> sites;
  for (int k = 0; k < nz; ++k)
    for (int j = -nxy; j <= nxy; ++j)
      for (int i = -nxy; i <= nxy; ++i)
        for (const Vec3& b : basis) {
          Vec3 p = (Vec3(i, j, k) + b) * a + Vec3(0, 0, 0.5 * nn);
          for (int c = 0; c < 3; ++c) p[c] += jitter * (2.0 * uniform01(rng) - 1.0);
          const double dia = def.d_m * (1.0 + def.polydispersity * (uniform01(rng) - 0.5));
          const double r = 0.5 * dia;
          if (std::hypot(p.x(), p.y()) > def.R_i_m - r || p.z() < r || p.z() > def.H_i_m - r) continue;
          sites.push_back({p, r});
        }
  const int n_delete = static_cast<int>(std::lround((1.0 - def.kept_fraction) * sites.size()));
  std::vector<int> order(sites.size());
  std::iota(order.begin(), order.end(), 0);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
  std::vector<char> deleted(sites.size(), 0);
  for (int i = 0; i < n_delete; ++i) deleted[order[i]] = 1;
  for (size_t i = 0; i < sites.size(); ++i)
    if (!deleted[i]) addSphereGrain(w, sites[i].r, def.density_kg_m3, sites[i].x);
  scene.info.n_seeds = static_cast<int>(sites.size());
  scene.info.n_seeds_inside = static_cast<int>(sites.size());
  scene.info.n_deleted = n_delete;
}

}  // namespace

namespace {

/// The collapse's remaining simulated time, estimated from the stop rule (PROTOCOL.md 5.12): the run ends
/// once KE has stayed below `threshold` for `stop_hold_s` (after t_arm), or at t_max. After the kinetic
/// energy has peaked (fallen to half its largest value), its decay since the peak is taken as exponential,
/// ln KE falling at the mean rate lambda = ln(KE_max / KE) / (t - t_max_KE), so the threshold is reached
/// after ln(KE / threshold) / lambda more, plus the hold. Before the peak there is no decay to extrapolate
/// and the measured collapse time of such columns stands in. Rejected: the old t / (3 sqrt(H/g) + ...) alone,
/// which sat at 99 % on any run slower than the formula; a fit of KE(t) over a window, which is noisier for
/// no better end point (granular arrest is faster than exponential at the end, so both err long).
struct CollapseEstimate {
  double threshold_J = 0.0;
  double stop_hold_s = 0.0;
  double t_arm_s = 0.0;
  double t_max_s = 0.0;
  double t_free_s = 0.0;  ///< the collapse time expected from the column height alone [s]
  double ke_max_J = 0.0;
  double t_ke_max_s = 0.0;

  void observe(double t_s, double ke_J) {
    if (ke_J > ke_max_J) {
      ke_max_J = ke_J;
      t_ke_max_s = t_s;
    }
  }

  /// Estimated total collapse time [s] (>= t_s, <= t_max) and the name of the estimate used.
  std::pair<double, const char*> total(double t_s, double ke_J, double below_since_s) const {
    double remaining = 0.0;
    const char* how = "free_fall";
    if (below_since_s >= 0.0) {
      remaining = std::max({stop_hold_s - (t_s - below_since_s), t_arm_s - t_s, 0.0});
      how = "stop_hold";
    } else if (ke_max_J > 0.0 && ke_J > 0.0 && ke_J < 0.5 * ke_max_J && t_s > t_ke_max_s) {
      const double lambda = std::log(ke_max_J / ke_J) / (t_s - t_ke_max_s);
      remaining = std::log(std::max(1.0, ke_J / threshold_J)) / lambda + stop_hold_s;
      remaining = std::max(remaining, t_arm_s - t_s);
      how = "ke_decay";
    } else {
      remaining = std::max({t_free_s - t_s, t_arm_s - t_s + stop_hold_s, stop_hold_s});
    }
    if (!std::isfinite(remaining) || t_s + remaining >= t_max_s) return {t_max_s, "time_limit"};
    return {t_s + remaining, how};
  }
};

}  // namespace

const char* runPhaseName(RunPhase p) {
  switch (p) {
    case RunPhase::kBuilding:
      return "building";
    case RunPhase::kSettling:
      return "settling";
    case RunPhase::kCollapsing:
      return "collapsing";
    case RunPhase::kAnalysing:
      return "analysing";
  }
  return "collapsing";
}

const char* runStatusName(RunStatus s) {
  switch (s) {
    case RunStatus::kAtRest:
      return "at_rest";
    case RunStatus::kTimeLimit:
      return "time_limit";
    case RunStatus::kCancelled:
      return "cancelled";
    case RunStatus::kFailed:
      return "failed";
  }
  return "failed";
}

namespace {

SolverParams sceneParams(const ColumnDef& def, double m_min_kg) {
  SolverParams p;
  p.dt_s = m_min_kg > 0.0 ? def.dt_safety * std::sqrt(m_min_kg / def.k_n_N_m) : 1e-6;
  p.skin_m = def.skin_m;
  p.sleep_speed_m_s = def.sleep_speed_m_s;
  p.sleep_time_s = def.sleep_hold_s;
  p.tube_radius_m = def.R_i_m;
  p.threads = def.threads;
  p.contact_model = def.contact_model;
  const bool mechsys = def.conventions == LawConventions::kMechsys;
  // MechSys reads e as the linear damping ratio (no cut-off) and pairs the particle values; every grain
  // and wall here has the same k_n and k_t, so the pair values equal them (docs/engine.md 11.1).
  const double zeta =
      mechsys ? linearDampingRatio(def.restitution) : dampingRatioForRestitution(def.restitution);
  auto material = [&](double mu, double mu_roll) {
    ContactMaterial m;
    m.k_n = def.k_n_N_m;
    m.k_t = def.k_t_ratio * def.k_n_N_m;
    if (mechsys) {
      m.k_n = law::mechsysPairStiffness(def.k_n_N_m, def.k_n_N_m);
      m.k_t = law::mechsysPairValue(m.k_t, m.k_t);
      m.conventions = LawConventions::kMechsys;
    }
    m.zeta = zeta;
    m.mu = mu;
    m.mu_roll = def.model == GrainShape::kSphere ? mu_roll : 0.0;
    return m;
  };
  p.grain_grain = material(def.mu_p, def.mu_roll);
  p.grain_floor = material(def.mu_w, def.mu_roll);
  p.grain_tube = material(def.mu_tube, 0.0);
  if (def.floor == FloorKind::kRough)
    p.rough_floor = {0.5 * def.d_m, roughFloorExtent(def.R_i_m, def.H_i_m, def.d_m)};
  return p;
}

}  // namespace

double roughFloorExtent(double R_i_m, double H_i_m, double d_m) {
  // The paper's transition laws (Man et al., the laws restated in docs/engine.md 7.1): below alpha_c the
  // run-out grows linearly with alpha, above it as alpha^(1/2), R_c at alpha_c.
  const double size = R_i_m / d_m;
  const double alpha = H_i_m / R_i_m;
  const double alpha_c = 0.2 + 16.0 * std::pow(size, -0.75);
  const double R_c = 0.732 + 5.4 * std::pow(size, -0.3);
  const double R = alpha <= alpha_c ? R_c * alpha / alpha_c : R_c * std::sqrt(alpha / alpha_c);
  return R_i_m * (1.0 + 2.0 * R) + 10.0 * d_m;
}

ColumnScene buildColumn(const ColumnDef& def) {
  ColumnScene scene;
  scene.info.H_i_m = def.H_i_m;
  if (def.floor == FloorKind::kRough) {
    // Spheres of diameter d_m under either grain model (docs/engine.md 7.1): the sphere pair under
    // spheres, one closest-core-point contact per site under Voronoi grains.
    const RoughFloorDef rf{0.5 * def.d_m, roughFloorExtent(def.R_i_m, def.H_i_m, def.d_m)};
    const std::int64_t n_fixed = RoughFloorLattice::siteCount(rf);
    if (n_fixed > kMaxRoughFloorSites) {
      scene.info.build_error = "floor \"rough\": the fixed layer out to " + std::to_string(rf.extent_m) +
                               " m would hold " + std::to_string(n_fixed) + " spheres, more than " +
                               std::to_string(kMaxRoughFloorSites) + " (a smaller R_i / d or alpha)";
      return scene;
    }
    scene.info.n_fixed = static_cast<int>(n_fixed);
    scene.info.floor_extent_m = rf.extent_m;
  }
  if (def.model == GrainShape::kSpheroPolyhedron)
    buildVoronoi(def, scene);
  else if (def.sphere_build == SphereBuild::kPoured)
    pourSpheres(
        def, [&def](double m_min) { return sceneParams(def, m_min); }, scene);
  else
    buildSpheres(def, scene);
  World& w = scene.world;
  fitWorld(w);
#if defined(__GLIBC__)
  // The Voronoi build (CGAL's triangulation, the clipped cells, the generator's grains) frees several KB a
  // grain that glibc keeps resident in the arena; give the free pages back, so the process holds what the
  // world and the solver use (docs/engine.md 17). Values are untouched.
  malloc_trim(0);
#endif
  ColumnBuildInfo& info = scene.info;
  info.n_grains = w.size();
  info.m_min_kg = w.size() > 0 ? *std::min_element(w.mass.begin(), w.mass.end()) : 0.0;
  info.grains_volume_m3 = std::accumulate(w.volume.begin(), w.volume.end(), 0.0);
  info.solid_fraction =
      info.H_i_m > 0.0 ? info.grains_volume_m3 / (kPi * def.R_i_m * def.R_i_m * info.H_i_m) : 0.0;
  scene.params = sceneParams(def, info.m_min_kg);
  return scene;
}

ColumnRun runColumn(const ColumnDef& def, const ColumnProgressFn& progress, double progress_interval_s,
                    const RecordDef& record) {
  if (progress) {
    // The build has no step to count; one report says it started (a cancel takes effect at the next).
    ColumnProgress pr;
    pr.phase = RunPhase::kBuilding;
    (void)progress(pr);
  }
  return runScene(buildColumn(def), def, progress, progress_interval_s, record);
}

ColumnRun runScene(ColumnScene scene, const ColumnDef& def, const ColumnProgressFn& progress,
                   double progress_interval_s, const RecordDef& record) {
  using Clock = std::chrono::steady_clock;
  const auto wall0 = Clock::now();
  ColumnRun run;
  World& w = scene.world;
  if (!scene.info.build_error.empty()) {
    run.status = RunStatus::kFailed;
    run.message = scene.info.build_error;
    run.scene = std::move(scene);
    return run;
  }
  if (w.size() == 0) {
    // Nothing to simulate: say so instead of stepping an empty world to t_max.
    run.status = RunStatus::kFailed;
    run.message = "the column holds no grain (H_i = " + std::to_string(def.H_i_m) +
                  " m, R_i = " + std::to_string(def.R_i_m) + " m, d = " + std::to_string(def.d_m) +
                  " m): make the column taller or wider than one grain";
    run.scene = std::move(scene);
    return run;
  }
  RunRecorder recorder(record, scene.params.dt_s);
  if (recorder.wantsEnergy()) scene.params.track_energy = true;
  Solver solver(w, scene.params);
  run.dt_s = scene.params.dt_s;
  const double dt = scene.params.dt_s;
  auto lastReport = wall0;
  std::int64_t steps = 0;
  bool cancelled = false;

  // Settling and collapse estimates (PROTOCOL.md 5.12). The whole run's fraction and ETA count simulated
  // time (settle + estimated collapse) at the wall time per simulated second seen so far.
  const std::int64_t settle_steps = static_cast<std::int64_t>(std::ceil(def.settle_s / dt));
  const double settle_total_s = static_cast<double>(settle_steps) * dt;
  CollapseEstimate est;
  est.stop_hold_s = def.stop_hold_s;
  const double H_i = scene.info.H_i_m > 0.0 ? scene.info.H_i_m : def.H_i_m;  // the built height
  est.t_arm_s = std::sqrt(2.0 * H_i / kGravity);
  // Halt times measured on this engine's sphere and Voronoi columns (R_i/d 4-5, alpha 1-3, PROTOCOL.md
  // 5.12) are 9-10 sqrt(H_i / g); the old 3 sqrt(H_i / g) + t_arm was half of that.
  est.t_free_s = 9.5 * std::sqrt(H_i / kGravity) + def.stop_hold_s;
  est.t_max_s = def.t_max_s;
  auto phase0 = wall0;  // wall clock when the current phase started

  auto due = [&](bool force) {
    if (!progress) return false;
    if ((steps & 63) != 0 && !force) return false;
    const auto now = Clock::now();
    if (!force && std::chrono::duration<double>(now - lastReport).count() < progress_interval_s) return false;
    lastReport = now;
    return true;
  };
  auto send = [&](ColumnProgress pr, double sim_done_s, double sim_total_s) {
    const auto now = Clock::now();
    const double wall_phase = std::chrono::duration<double>(now - phase0).count();
    const double wall_all = std::chrono::duration<double>(now - wall0).count();
    pr.kinetic_energy_J = kineticEnergy(w).total();
    pr.steps = steps;
    pr.fraction = sim_total_s > 0.0 ? std::clamp(sim_done_s / sim_total_s, 0.0, 1.0) : 0.0;
    if (sim_done_s > 0.0) pr.eta_s = wall_all / sim_done_s * std::max(0.0, sim_total_s - sim_done_s);
    if (pr.phase_fraction && *pr.phase_fraction > 0.0 && pr.phase_time_s > 0.0 && !pr.phase_eta_s)
      pr.phase_eta_s = wall_phase * (1.0 - *pr.phase_fraction) / *pr.phase_fraction;
    if (!progress(pr)) cancelled = true;
  };
  auto settleReport = [&](std::int64_t k, bool force) {
    if (!due(force)) return;
    ColumnProgress pr;
    pr.phase = RunPhase::kSettling;
    pr.phase_time_s = static_cast<double>(k) * dt;
    pr.phase_fraction = settle_steps > 0 ? static_cast<double>(k) / static_cast<double>(settle_steps) : 1.0;
    pr.estimate = "steps";
    send(pr, pr.phase_time_s, settle_total_s + std::min(def.t_max_s, est.t_free_s));
  };
  double below_since = -1.0;
  auto collapseReport = [&](double t_rel, bool force, bool ended) {
    if (!due(force)) return;
    ColumnProgress pr;
    pr.phase = RunPhase::kCollapsing;
    pr.time_s = t_rel;
    pr.phase_time_s = t_rel;
    double total = t_rel;
    if (ended) {
      pr.estimate = "none";
      pr.phase_eta_s = 0.0;
    } else {
      const auto [t_total, how] = est.total(t_rel, kineticEnergy(w).total(), below_since);
      total = t_total;
      pr.estimate = how;
      const double wall_phase = std::chrono::duration<double>(Clock::now() - phase0).count();
      if (t_rel > 0.0) pr.phase_eta_s = wall_phase / t_rel * (t_total - t_rel);
    }
    pr.phase_fraction = total > 0.0 ? std::clamp(t_rel / total, 0.0, 1.0) : 0.0;
    send(pr, settle_total_s + t_rel, settle_total_s + total);
  };

  // Settling inside the tube (optional), then instantaneous release.
  if (settle_steps > 0) settleReport(0, true);
  for (std::int64_t k = 0; k < settle_steps && !cancelled; ++k) {
    if (!solver.step()) break;
    ++steps;
    settleReport(k + 1, k + 1 == settle_steps);  // the settle's last step is always reported
  }
  if (!solver.failure().failed && !cancelled) {
    solver.removeTube();
    for (int i = 0; i < w.size(); ++i) {  // released from rest: the settle's residual motion is dropped
      w.v[i].setZero();
      w.L[i].setZero();
    }
    updateAngularVelocity(w);
  }
  const double t_release = solver.time();
  run.released_potential_J = potentialEnergy(w);
  const bool released = !solver.failure().failed && !cancelled;
  if (released) recorder.atRelease(solver, w);
  const double threshold = def.stop_ke_fraction * run.released_potential_J;
  est.threshold_J = threshold;
  // The rule is armed after the free-fall time of the column top, so a column that barely moves at
  // first is not declared at rest before it had the chance to collapse.
  const double t_arm = est.t_arm_s;
  const std::int64_t check_every = std::max<std::int64_t>(1, std::llround(1e-3 / dt));
  if (released) {
    phase0 = Clock::now();
    collapseReport(0.0, true, false);
  }
  RunStatus status = RunStatus::kTimeLimit;
  double t_rel = 0.0;
  while (!solver.failure().failed && !cancelled) {
    if (!solver.step()) break;
    ++steps;
    t_rel = solver.time() - t_release;
    recorder.afterStep(solver, w, t_rel);
    if (steps % check_every == 0) {
      const double ke = kineticEnergy(w).total();
      est.observe(t_rel, ke);
      if (ke < threshold) {
        if (below_since < 0.0) below_since = t_rel;
      } else {
        below_since = -1.0;
      }
      if (t_rel >= t_arm && below_since >= 0.0 && t_rel - below_since >= def.stop_hold_s) {
        status = RunStatus::kAtRest;
        run.halt_time_s = below_since;
        break;
      }
      // Every grain asleep: nothing is left that could move one, so the hold is moot.
      if (t_rel >= t_arm && solver.stats().asleep == w.size()) {
        status = RunStatus::kAtRest;
        run.halt_time_s = below_since >= 0.0 ? below_since : t_rel;
        break;
      }
    }
    if (t_rel >= def.t_max_s) {
      status = RunStatus::kTimeLimit;
      run.halt_time_s = t_rel;
      break;
    }
    collapseReport(t_rel, false, false);
  }
  if (solver.failure().failed) {
    status = RunStatus::kFailed;
    run.message = solver.failure().message;
  } else if (cancelled) {
    status = RunStatus::kCancelled;
    run.message = "cancelled at t = " + std::to_string(t_rel) + " s";
  } else if (status == RunStatus::kTimeLimit) {
    run.message = "t_max reached before the pile came to rest";
  }
  run.status = status;
  run.end_time_s = t_rel;
  run.steps = steps;
  run.final_kinetic_J = kineticEnergy(w).total();
  run.stats = solver.stats();
  if (released) recorder.atEnd(solver, w, t_rel, status != RunStatus::kFailed);
  run.record = recorder.take();
  if (progress && status != RunStatus::kFailed && released) collapseReport(t_rel, true, true);
  run.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  run.scene = std::move(scene);
  return run;
}

}  // namespace runout::engine
