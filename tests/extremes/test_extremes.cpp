// The extremes matrix (issue "Speed against accuracy", "Stability at the extremes"): every case either runs
// to a physically sane end or is refused up front with an error naming the field. A sane end:
//   - no NaN or infinity in any position or velocity;
//   - no grain centre below the floor (nothing tunnelled through it);
//   - the grains and their mass unchanged from the build (mass = density x volume for every grain);
//   - the energy never grows without a source: the budget total (kinetic + potential + elastic +
//     dissipated) stays within 1 % of the released energy of its start, and every dissipation counter
//     only grows;
//   - at rest: final kinetic energy below the stop rule's fraction of the released potential energy;
//     a time limit is a sane end only where nothing can stop the grains (no friction, or e = 1).
// Numerical failure is a sane end only where the case says it may happen (a time step or stiffness past
// the stable limit): then the run must say failed, with a message naming the likely cause, never success.
//
// CI runs the small matrix below (about two minutes). RUNOUT_EXTREMES_FULL=1 runs the full one
// (bench/extremes.sh): R_i/d 2..30, alpha 0.2..20, mu 0..1.2, e 0.01..1, spheres and Voronoi grains.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/scene/column.h"
#include "engine/world/solver.h"
#include "engine/world/world_builder.h"
#include "pipeline/column_job.h"
#include "proto/column_config.h"

namespace runout {
namespace {

struct Case {
  std::string name;
  std::string json;           ///< the config (schema and d_m added)
  std::string refused_path;   ///< non-empty: decode must fail at this JSON path
  bool may_time_out = false;  ///< nothing can stop these grains (frictionless or elastic)
  std::string may_fail_with;  ///< non-empty: a failure is acceptable if its message contains this
  /// Allowed growth of the budget total, as a fraction of the larger of the released energy and 0.1 % of
  /// the potential energy at release. 1 % everywhere except where a known defect is pinned (below).
  double energy_tol = 0.01;
};

std::string config(const std::string& fields) {
  return R"({"schema": "runout.column/1", "d_m": 0.002, )" + fields + "}";
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

void checkSaneEnd(const Case& c) {
  Result<proto::ColumnConfig> cfg = proto::decodeColumnConfig(config(c.json));
  if (!c.refused_path.empty()) {
    ASSERT_FALSE(cfg.ok()) << c.name << ": expected a refusal at " << c.refused_path;
    EXPECT_EQ(cfg.error().path, c.refused_path) << cfg.error().message;
    EXPECT_FALSE(cfg.error().message.empty());
    return;
  }
  ASSERT_TRUE(cfg.ok()) << c.name << ": " << cfg.error().path << ": " << cfg.error().message;
  engine::ColumnDef def = pipeline::toColumnDef(*cfg);
  engine::RecordDef rec;
  rec.series_interval_s = 0.002;
  const engine::ColumnRun run = engine::runColumn(def, {}, 1.0, rec);
  const engine::World& w = run.scene.world;
  ASSERT_GT(w.size(), 0) << c.name;
  if (run.status == engine::RunStatus::kFailed) {
    ASSERT_FALSE(c.may_fail_with.empty()) << c.name << " failed: " << run.message;
    EXPECT_NE(run.message.find(c.may_fail_with), std::string::npos) << c.name << ": " << run.message;
    return;
  }
  if (run.status == engine::RunStatus::kTimeLimit) {
    EXPECT_TRUE(c.may_time_out) << c.name << " did not come to rest by t_max: " << run.message;
  } else {
    EXPECT_EQ(run.status, engine::RunStatus::kAtRest) << c.name;
    EXPECT_LE(run.final_kinetic_J, def.stop_ke_fraction * run.released_potential_J * (1 + 1e-9)) << c.name;
  }
  for (int i = 0; i < w.size(); ++i) {
    ASSERT_TRUE(w.x[i].allFinite() && w.v[i].allFinite()) << c.name << ": grain " << i;
    EXPECT_GT(w.x[i].z(), 0.0) << c.name << ": grain " << i << " below the floor";
    EXPECT_NEAR(w.mass[i], def.density_kg_m3 * w.volume[i], 1e-9 * w.mass[i]) << c.name;
  }
  EXPECT_EQ(w.size(), run.scene.info.n_grains) << c.name;
  const auto& s = run.record.series;
  ASSERT_GE(s.size(), 2u) << c.name;
  auto total = [](const engine::SeriesSample& e) {
    return e.ke_trans_J + e.ke_rot_J + e.potential_J + e.elastic_J + e.dissipated_damping_J +
           e.dissipated_friction_J + e.dissipated_rolling_J;
  };
  const double e0 = total(s.front());
  const double scale = std::max(s.front().potential_J - s.back().potential_J, s.front().ke_trans_J) +
                       1e-3 * std::abs(s.front().potential_J);
  for (std::size_t k = 1; k < s.size(); ++k) {
    EXPECT_LE(total(s[k]) - e0, c.energy_tol * scale) << c.name << ": energy grew at t = " << s[k].t_s;
    // The counters are integrated with full-step velocities (trapezoidal rule, docs/engine.md 13): a
    // sample may fall back by rounding of that order, never by more.
    EXPECT_GE(s[k].dissipated_damping_J, s[k - 1].dissipated_damping_J - 1e-3 * scale) << c.name;
    EXPECT_GE(s[k].dissipated_friction_J, s[k - 1].dissipated_friction_J - 1e-3 * scale) << c.name;
  }
}

Case refused(std::string name, std::string json, std::string path) {
  Case c;
  c.name = std::move(name);
  c.json = std::move(json);
  c.refused_path = std::move(path);
  return c;
}

Case runs(std::string name, std::string json, bool may_time_out = false, std::string may_fail_with = "") {
  Case c;
  c.name = std::move(name);
  c.json = std::move(json);
  c.may_time_out = may_time_out;
  c.may_fail_with = std::move(may_fail_with);
  return c;
}

std::vector<Case> smallMatrix() {
  const std::string sph = R"("grain_model": "sphere", )";
  const std::string vor = R"("grain_model": "voronoi", )";
  return {
      // Refused up front, with the field named.
      refused("size_below_one_grain", sph + R"("R_i_over_d": 0.5, "alpha": 2)", "/R_i_over_d"),
      refused("column_lower_than_a_grain", vor + R"("R_i_over_d": 2, "alpha": 0.2)", "/alpha"),
      // H_i = d exactly: enough for a Voronoi layer, not for the sphere lattice (first layer at 0.51 d);
      // the full matrix found it building 0 spheres.
      refused("sphere_column_exactly_one_grain_high", sph + R"("R_i_over_d": 5, "alpha": 0.2)", "/alpha"),
      refused("alpha_above_100", sph + R"("R_i_over_d": 2, "alpha": 150)", "/alpha"),
      refused("negative_friction", sph + R"("R_i_over_d": 2, "alpha": 2, "mu_p": -0.1)", "/mu_p"),
      refused("friction_above_2", sph + R"("R_i_over_d": 2, "alpha": 2, "mu_w": 2.5)", "/mu_w"),
      refused("restitution_zero", sph + R"("R_i_over_d": 2, "alpha": 2, "restitution": 0)", "/restitution"),
      refused("restitution_above_one", sph + R"("R_i_over_d": 2, "alpha": 2, "restitution": 1.2)",
              "/restitution"),
      refused("time_step_past_the_limit", sph + R"("R_i_over_d": 2, "alpha": 2, "dt_safety": 0.5)",
              "/dt_safety"),
      refused("zero_stiffness", sph + R"("R_i_over_d": 2, "alpha": 2, "k_n_N_m": 0)", "/k_n_N_m"),
      refused("too_many_grains", vor + R"("R_i_over_d": 200, "alpha": 50)", "/max_grains"),
      // Run to a sane end.
      runs("tall_thin_spheres", sph + R"("R_i_over_d": 2, "alpha": 20)"),
      runs("flat_wide_spheres", sph + R"("R_i_over_d": 12, "alpha": 0.25)"),
      runs("frictionless_spheres",
           sph + R"("R_i_over_d": 3, "alpha": 2, "mu_p": 0, "mu_w": 0, "mu_roll": 0, "t_max_s": 0.3)", true),
      runs("elastic_spheres", sph + R"("R_i_over_d": 3, "alpha": 2, "restitution": 1, "t_max_s": 0.2)", true),
      runs("fully_damped_high_friction_spheres",
           sph + R"("R_i_over_d": 3, "alpha": 2, "restitution": 0.01, "mu_p": 1.2, "mu_w": 1.2)"),
      runs("soft_spheres_caught", sph + R"("R_i_over_d": 3, "alpha": 4, "k_n_N_m": 0.5)", false, "overlap"),
      runs("voronoi_slivers_fully_jittered", vor + R"("R_i_over_d": 2, "alpha": 2, "regularity": 0)"),
      // A cubic lattice (q = 1): every neighbour pair starts face to face with parallel edges, the case
      // that breaks sphero-polyhedra: the feature-pair forces are not derived from one potential, and when
      // springs of coincident faces switch on and off together they do net work (docs/engine.md 12).
      // Pinned at 10 %. At the default dt_safety 0.05 the grains above a vacancy land face-flat at
      // 0.2 m/s on pairs of up to 100 springs, each switching on up to v dt deep, and the budget gains
      // 1.28e-6 J, 19 % of the released energy (the 3.1e-7 J once measured here came from a trajectory
      // that skipped touching edge pairs, docs/engine.md 3); at 0.025 and 0.0125 it never rises.
      [&] {
        Case c = runs("voronoi_aligned_faces_cubic_lattice",
                      vor + R"("R_i_over_d": 2, "alpha": 2, "regularity": 1, "kept_fraction": 0.9, )"
                            R"("dt_safety": 0.025)");
        c.energy_tol = 0.10;
        return c;
      }(),
      runs("voronoi_high_friction_fully_damped",
           vor + R"("R_i_over_d": 2, "alpha": 1.5, "restitution": 0.01, "mu_p": 1.2, "mu_w": 1.2)"),
      runs("voronoi_at_the_time_step_limit", vor + R"("R_i_over_d": 2, "alpha": 2, "dt_safety": 0.3)", false,
           "overlap"),
  };
}

/// The full matrix: sizes x aspect ratios x frictions x restitutions for spheres, a thinner one for Voronoi.
std::vector<Case> fullMatrix() {
  std::vector<Case> cases = smallMatrix();
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return std::string(b);
  };
  for (const char* model : {"sphere", "voronoi"}) {
    const bool sphere = std::string(model) == "sphere";
    for (double L : sphere ? std::vector<double>{2, 5, 10, 30} : std::vector<double>{2, 5, 10}) {
      for (double alpha : {0.2, 1.0, 5.0, 20.0}) {
        if (alpha * L < (sphere ? 1.03 : 1.0)) continue;  // lower than one grain: refused (small matrix)
        // Bench size: spheres up to L^3 alpha = 6000 (about 15,000 spheres: R_i/d 30 flat, 10 at alpha 5),
        // Voronoi grains up to 300 (about 500 grains: R_i/d 10 flat, 2 at alpha 20). Measured on a 2-core
        // VM: a 2,500-sphere alpha 20 column to rest takes about 2 minutes, a 50,000-sphere one (the
        // earlier cap) most of an hour, a 2,700-grain Voronoi column about 20 minutes.
        if (L * L * L * alpha > (sphere ? 6000.0 : 300.0)) continue;
        for (double mu : {0.0, 0.4, 1.2}) {
          for (double e : {0.01, 0.1, 1.0}) {
            const bool endless = mu == 0.0 || e == 1.0;
            Case c;
            c.name = std::string(model) + "_L" + num(L) + "_a" + num(alpha) + "_mu" + num(mu) + "_e" + num(e);
            for (char& ch : c.name) ch = ch == '.' ? 'p' : ch;  // gtest names: letters, digits, '_'
            c.json = "";
            c.json = "\"grain_model\": \"" + std::string(model) + "\", \"R_i_over_d\": " + num(L) +
                     ", \"alpha\": " + num(alpha) + ", \"mu_p\": " + num(mu) + ", \"mu_w\": " + num(mu) +
                     ", \"restitution\": " + num(e) + (endless ? ", \"t_max_s\": 0.3" : "") +
                     (mu == 0.0 ? ", \"mu_roll\": 0" : "");
            c.may_time_out = endless;
            // Nothing dissipates in a frictionless elastic column: its grains keep bouncing and some
            // meet faster than the paper's k_n can hold within the sphero-radii (voronoi_L2_a20: an
            // overlap failure at t = 0.11 s). The run must then fail naming the stiffness that would.
            if (!sphere && mu == 0.0 && e == 1.0) c.may_fail_with = "k_n_N_m >=";
            cases.push_back(c);
          }
        }
      }
    }
  }
  return cases;
}

class Extremes : public ::testing::TestWithParam<Case> {};

TEST_P(Extremes, SaneEndOrRefused) { checkSaneEnd(GetParam()); }

INSTANTIATE_TEST_SUITE_P(Matrix, Extremes,
                         ::testing::ValuesIn(std::getenv("RUNOUT_EXTREMES_FULL") ? fullMatrix()
                                                                                 : smallMatrix()),
                         [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

}  // namespace
}  // namespace runout

namespace runout {
namespace {

// A scene that holds no grain (the config layer refuses the columns known to build none; this is the
// engine's own guard) fails at once with a message instead of stepping an empty world to t_max.
TEST(ExtremesEngine, AnEmptySceneFailsAtOnceWithAMessage) {
  engine::ColumnDef def;
  const engine::ColumnRun run = engine::runScene(engine::ColumnScene{}, def);
  EXPECT_EQ(run.status, engine::RunStatus::kFailed);
  EXPECT_NE(run.message.find("no grain"), std::string::npos) << run.message;
  EXPECT_EQ(run.steps, 0);
}

}  // namespace
}  // namespace runout

namespace runout::engine {
namespace {

// Fast grains against the floor (the tunnelling case of sphero-polyhedra): a sphere and a tilted
// sphero-cube of size d = 2 mm dropped at 0.3 to 30 m/s onto the floor at the standard step
// (dt_safety 0.05, k_n 4000 N/m). Each either bounces back up with its centre never below the floor, or
// the run fails with a message naming the overlap (the contact could not hold it within the allowed
// fraction of the sphero-radius: lower dt_safety or raise k_n_N_m). Never a grain through the floor, never
// a NaN, never a silent success.
TEST(ExtremesEngine, FastGrainsBounceOrFailLoudlyNeverTunnel) {
  constexpr double kD = 0.002, kRho = 2650.0, kKn = 4000.0;
  for (GrainShape shape : {GrainShape::kSphere, GrainShape::kSpheroPolyhedron}) {
    for (double v_in : {0.3, 1.0, 3.0, 10.0, 30.0}) {
      World w;
      w.shape = shape;
      double gap0 = 0.0;  // lowest surface point above the floor at the start [m]
      if (shape == GrainShape::kSphere) {
        addSphereGrain(w, 0.5 * kD, kRho, Vec3(0, 0, 0.5 * kD + 1e-4));
        gap0 = 1e-4;
      } else {
        const double half = 0.5 * kD / 1.1;
        const double r_s = 0.05 * kD;
        double m = 0, vol = 0;
        Vec3 inertia;
        boxMass(Vec3::Constant(half), r_s, kRho, m, inertia, vol);
        // Tilted so that one vertex leads: the hardest landing for a polyhedron.
        const Quat q(Eigen::AngleAxisd(0.6, Vec3(1, 1, 0).normalized()));
        addPolyGrain(w, boxCore(Vec3::Constant(half)), r_s, m, inertia, Vec3(0, 0, 0), q, vol);
        updateWorldGeometry(w);
        double z_min = 1e300;
        for (const Vec3& p : w.vert_world) z_min = std::min(z_min, p.z() - r_s);
        w.x[0].z() = -z_min + 1e-4;
        gap0 = 1e-4;
      }
      w.v[0] = Vec3(0, 0, -v_in);
      ContactMaterial mat;
      mat.k_n = kKn;
      mat.k_t = 0.5 * kKn;
      mat.zeta = dampingRatioForRestitution(0.5);
      mat.mu = 0.4;
      SolverParams p;
      p.dt_s = 0.05 * std::sqrt(w.mass[0] / kKn);
      p.grain_grain = p.grain_floor = p.grain_tube = mat;
      Solver solver(w, p);
      const double t_end = gap0 / v_in + 20.0 * std::sqrt(w.mass[0] / kKn);  // impact + ~3 contact times
      double z_low = w.x[0].z();
      bool ok = true;
      while (solver.time() < t_end && (ok = solver.step())) z_low = std::min(z_low, w.x[0].z());
      const char* what = shape == GrainShape::kSphere ? "sphere" : "sphero-cube";
      std::printf("[measured] %s at %.1f m/s: %s, lowest centre %.3e m, v_z after %.3f m/s%s%s\n", what, v_in,
                  ok ? "bounced" : "failed", z_low, w.v[0].z(), ok ? "" : ": ",
                  solver.failure().message.c_str());
      if (ok) {
        EXPECT_GT(z_low, 0.0) << what << " at " << v_in << " m/s: centre below the floor";
        EXPECT_GT(w.v[0].z(), 0.0) << what << " at " << v_in << " m/s: did not bounce back";
        EXPECT_TRUE(w.x[0].allFinite() && w.v[0].allFinite());
      } else {
        EXPECT_NE(solver.failure().message.find("overlap"), std::string::npos) << solver.failure().message;
      }
      // The paper's drop heights (a column of H_i = 100 d falls at most sqrt(2 g H) = 2 m/s) must bounce.
      if (v_in <= 1.0) {
        EXPECT_TRUE(ok) << what << " at " << v_in << " m/s: " << solver.failure().message;
      }
    }
  }
}

}  // namespace
}  // namespace runout::engine
