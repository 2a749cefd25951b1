#include "server/pipeline/column_job.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "shared/analysis/runout.h"

namespace runout::pipeline {

namespace fs = std::filesystem;

engine::ColumnDef toColumnDef(const proto::ColumnConfig& c) {
  engine::ColumnDef d;
  d.model = c.grain_model == proto::GrainModel::kSphere ? engine::GrainShape::kSphere
                                                         : engine::GrainShape::kSpheroPolyhedron;
  d.d_m = c.d_m;
  d.R_i_m = c.R_i_m;
  d.H_i_m = c.H_i_m;
  d.kept_fraction = c.kept_fraction;
  d.regularity = c.regularity;
  d.sphero_radius_m = c.sphero_radius_rel * c.d_m;
  d.polydispersity = c.polydispersity;
  d.density_kg_m3 = c.density_kg_m3;
  d.restitution = c.restitution;
  d.k_n_N_m = c.k_n_N_m;
  d.k_t_ratio = c.k_t_ratio;
  d.mu_p = c.mu_p;
  d.mu_w = c.mu_w;
  d.mu_tube = c.mu_tube;
  d.mu_roll = c.mu_roll;
  d.dt_safety = c.dt_safety;
  d.skin_m = c.skin_rel * c.d_m;
  d.stop_ke_fraction = c.stop_ke_fraction;
  d.stop_hold_s = c.stop_hold_s;
  d.t_max_s = c.t_max_s;
  d.settle_s = c.settle_s;
  d.seed = c.seed;
  return d;
}

nlohmann::json summarize(const proto::ColumnConfig& c, const engine::ColumnRun& run) {
  using nlohmann::json;
  const engine::World& w = run.scene.world;
  std::vector<double> radial(w.size());
  double h_inf = 0.0;
  for (int i = 0; i < w.size(); ++i) {
    radial[i] = std::hypot(w.x[i].x(), w.x[i].y());
    h_inf = std::max(h_inf, w.x[i].z() + w.bound_radius[i]);
  }
  analysis::RunoutSettings rs;
  rs.bin_width_m = c.d_m;
  const analysis::RunoutHistogram hist = analysis::runoutHistogram(radial, rs);
  const double alpha = c.H_i_m / c.R_i_m;
  json s;
  s["version"] = RUNOUT_VERSION;
  s["status"] = engine::runStatusName(run.status);
  s["message"] = run.message;
  s["grain_model"] = c.grain_model == proto::GrainModel::kSphere ? "sphere" : "voronoi";
  s["n_grains"] = w.size();
  s["seed"] = c.seed;
  s["d_m"] = c.d_m;
  s["R_i_m"] = c.R_i_m;
  s["H_i_m"] = c.H_i_m;
  s["R_i_over_d"] = c.R_i_m / c.d_m;
  s["alpha"] = alpha;
  s["alpha_eff"] = analysis::effectiveAspectRatio(alpha, c.mu_w, c.mu_p, 2.0);
  s["alpha_eff_beta"] = 2.0;
  s["mu_p"] = c.mu_p;
  s["mu_w"] = c.mu_w;
  s["restitution"] = c.restitution;
  s["R_inf_m"] = hist.R_inf_m;
  s["runout"] = analysis::normalisedRunout(hist.R_inf_m, c.R_i_m);
  s["runout_rule"] = {{"bin_width_m", rs.bin_width_m}, {"threshold", rs.threshold}};
  s["H_inf_m"] = h_inf;
  s["halt_time_s"] = run.halt_time_s;
  s["end_time_s"] = run.end_time_s;
  s["steps"] = run.steps;
  s["dt_s"] = run.dt_s;
  s["released_potential_J"] = run.released_potential_J;
  s["final_kinetic_J"] = run.final_kinetic_J;
  const engine::ColumnBuildInfo& info = run.scene.info;
  s["build"] = {{"n_seeds", info.n_seeds},
                {"n_seeds_inside", info.n_seeds_inside},
                {"n_deleted", info.n_deleted},
                {"n_rejected_degenerate", info.n_rejected_degenerate},
                {"solid_fraction", info.solid_fraction},
                {"m_min_kg", info.m_min_kg}};
  s["contacts"] = {{"rebuilds", run.stats.rebuilds},
                   {"grain_pairs", run.stats.grain_pairs},
                   {"feature_pairs", run.stats.feature_pairs},
                   {"active_contacts", run.stats.active_contacts},
                   {"max_springs_per_pair", run.stats.max_springs_per_pair},
                   {"feature_evals_per_step",
                    run.steps > 0 ? static_cast<double>(run.stats.feature_evals) / run.steps : 0.0}};
  const double pss = run.wall_s > 0.0 ? static_cast<double>(w.size()) * run.steps / run.wall_s : 0.0;
  static const char* kStage[] = {"external", "broad", "contacts", "walls", "integrate", "checks"};
  json stages;
  for (int k = 0; k < engine::SolverStats::kStageCount; ++k) stages[kStage[k]] = run.stats.stage_s[k];
  s["timing"] = {{"wall_s", run.wall_s}, {"particle_steps_per_s", pss}, {"stage_s", stages}};
  s["wall_s"] = run.wall_s;
  s["particle_steps_per_s"] = pss;
  return s;
}

Result<bool> writeFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Error{ErrorCode::kIo, "cannot write " + tmp, ""};
    f << text;
    f.flush();
    if (!f) return Error{ErrorCode::kIo, "write failed: " + tmp, ""};
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return Error{ErrorCode::kIo, "cannot rename " + tmp + " to " + path + ": " + ec.message(), ""};
  return true;
}

Result<nlohmann::json> runColumnJob(const proto::ColumnConfig& config, const std::string& out_dir,
                                    const ProgressFn& progress, double progress_interval_s) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return Error{ErrorCode::kIo, "cannot create " + out_dir + ": " + ec.message(), ""};
  const engine::ColumnRun run = engine::runColumn(toColumnDef(config), progress, progress_interval_s);
  nlohmann::json summary = summarize(config, run);
  auto r = writeFileAtomic((fs::path(out_dir) / "config.json").string(), proto::encodeColumnConfig(config));
  if (!r) return r.error();
  std::ostringstream csv;
  csv << "# id,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,mass_kg\n";
  const engine::World& w = run.scene.world;
  char line[512];
  for (int i = 0; i < w.size(); ++i) {
    std::snprintf(line, sizeof line, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", i,
                  w.x[i].x(), w.x[i].y(), w.x[i].z(), w.q[i].w(), w.q[i].x(), w.q[i].y(), w.q[i].z(), w.v[i].x(),
                  w.v[i].y(), w.v[i].z(), w.mass[i]);
    csv << line;
  }
  r = writeFileAtomic((fs::path(out_dir) / "grains.csv").string(), csv.str());
  if (!r) return r.error();
  r = writeFileAtomic((fs::path(out_dir) / "summary.json").string(), summary.dump(2) + "\n");
  if (!r) return r.error();
  return summary;
}

}  // namespace runout::pipeline
