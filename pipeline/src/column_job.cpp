#include "pipeline/column_job.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pipeline/results_file.h"
#include "shared/analysis/runout.h"
#include "shared/h5io/results.h"
#include "shared/h5io/xdmf.h"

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
  d.sphere_build = c.sphere_build == proto::SphereBuild::kLattice ? engine::SphereBuild::kLattice
                                                                  : engine::SphereBuild::kPoured;
  d.floor = c.floor == proto::Floor::kRough ? engine::FloorKind::kRough : engine::FloorKind::kFlat;
  d.density_kg_m3 = c.density_kg_m3;
  d.restitution = c.restitution;
  d.k_n_N_m = c.k_n_N_m;
  d.k_t_ratio = c.k_t_ratio;
  d.mu_p = c.mu_p;
  d.mu_w = c.mu_w;
  d.mu_tube = c.mu_tube;
  d.mu_roll = c.mu_roll;
  d.contact_model = c.contact_model == proto::ContactModel::kPatch ? engine::ContactModel::kPatch
                                                                   : engine::ContactModel::kFeatureSum;
  d.conventions = c.conventions == proto::Conventions::kMechsys ? engine::LawConventions::kMechsys
                                                                : engine::LawConventions::kRunout;
  d.dt_safety = c.dt_safety;
  d.skin_m = c.skin_rel * c.d_m;
  d.stop_ke_fraction = c.stop_ke_fraction;
  d.stop_hold_s = c.stop_hold_s;
  d.t_max_s = c.t_max_s;
  d.settle_s = c.settle_s;
  d.sleep_speed_m_s = c.sleep_speed_rel * std::sqrt(engine::kGravity * c.d_m);
  d.sleep_hold_s = c.sleep_hold_s;
  d.seed = c.seed;
  d.threads = c.threads;
  return d;
}

engine::RecordDef toRecordDef(const proto::ColumnConfig& c) {
  engine::RecordDef r;
  r.series_interval_s = c.series_interval_s;
  r.snapshot_times_s = c.snapshot_times_s;
  r.final_snapshot = c.final_snapshot;
  r.contact_snapshot_s = c.contact_snapshot_s;
  r.correlation_time_s = c.correlation_t_s;
  return r;
}

namespace {

/// A JSON number, or null where the value is not finite (JSON has no NaN).
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json numbers(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

nlohmann::json diagnostics(const JobAnalysis& a) {
  using nlohmann::json;
  json d = json::object();
  if (a.energy) {
    const analysis::EnergyBudget& e = *a.energy;
    d["energy"] = {{"released_J", num(e.released_J)},
                   {"dissipated_J", num(e.dissipated_J)},
                   {"closure_rel", num(e.closure_rel)},
                   {"damping_fraction", num(e.damping_fraction)},
                   {"friction_fraction", num(e.friction_fraction)},
                   {"rolling_fraction", num(e.rolling_fraction)}};
  }
  if (a.correlation) {
    const CorrelationResult& c = *a.correlation;
    d["correlation"] = {{"t_s", num(c.t_s)},
                        {"xi_m", num(c.fit.xi)},
                        {"A", num(c.fit.A)},
                        {"H_t_m", num(c.H_t_m)},
                        {"xi_over_H_t", num(c.xi_over_H_t())},
                        {"ok", c.fit.ok}};
  }
  if (a.force_network) {
    const ForceNetworkResult& f = *a.force_network;
    d["force_network"] = {{"t_s", num(f.t_s)},
                          {"mean_force_N", num(f.network.mean_force_N)},
                          {"n_links", f.network.n_links},
                          {"n_strong", f.network.n_strong},
                          {"h_s_m", num(f.network.h_s_m)},
                          {"strong_top_m", num(f.network.strong_top_m)},
                          {"H_t_m", num(f.H_t_m)},
                          {"h_s_over_H_t", num(f.h_s_over_H_t())},
                          {"ok", f.network.ok}};
  }
  return d;
}

/// The files runColumnJob writes into the job folder, in the order it writes them (summary.json last).
std::vector<std::string> jobFiles(const proto::ColumnConfig& c) {
  std::vector<std::string> files = {"config.json", "grains.csv"};
  if (c.results_h5) {
    files.push_back("results.h5");
    files.push_back("results.xdmf");
  }
  files.push_back("summary.json");
  return files;
}

}  // namespace

nlohmann::json summarize(const proto::ColumnConfig& c, const engine::ColumnRun& run) {
  return summarize(c, run, analyzeRun(c, run));
}

nlohmann::json summarize(const proto::ColumnConfig& c, const engine::ColumnRun& run, const JobAnalysis& a) {
  using nlohmann::json;
  const engine::World& w = run.scene.world;
  const analysis::RunoutSettings& rs = a.runout_settings;
  const analysis::RunoutHistogram& hist = a.runout;
  const double h_inf = a.H_inf_m;
  // The column released is the one built: a poured column settles to within a grain of the asked H_i,
  // and the alpha that the run-out is reported against (and alpha_eff) is the settled one.
  const double H_i = run.scene.info.H_i_m > 0.0 ? run.scene.info.H_i_m : c.H_i_m;
  const double alpha = H_i / c.R_i_m;
  json s;
  s["version"] = RUNOUT_VERSION;
  s["status"] = engine::runStatusName(run.status);
  s["message"] = run.message;
  s["grain_model"] = c.grain_model == proto::GrainModel::kSphere ? "sphere" : "voronoi";
  s["n_grains"] = w.size();
  s["seed"] = c.seed;
  s["d_m"] = c.d_m;
  s["R_i_m"] = c.R_i_m;
  s["H_i_m"] = H_i;
  s["H_i_asked_m"] = c.H_i_m;
  s["alpha_asked"] = c.H_i_m / c.R_i_m;
  s["R_i_over_d"] = c.R_i_m / c.d_m;
  s["alpha"] = alpha;
  s["alpha_eff"] = analysis::effectiveAspectRatio(alpha, c.mu_w, c.mu_p, c.alpha_eff_beta);
  s["alpha_eff_beta"] = c.alpha_eff_beta;
  s["mu_p"] = c.mu_p;
  s["mu_w"] = c.mu_w;
  s["restitution"] = c.restitution;
  s["conventions"] = proto::conventionsName(c.conventions);
  s["floor"] = proto::floorName(c.floor);
  // The polyhedral contact law (docs/patch-contacts.md); spheres have one contact per pair and no such
  // choice.
  if (c.grain_model != proto::GrainModel::kSphere)
    s["contact_model"] = c.contact_model == proto::ContactModel::kPatch ? "patch" : "feature_sum";
  s["R_inf_m"] = hist.R_inf_m;
  s["runout"] = analysis::normalisedRunout(hist.R_inf_m, c.R_i_m);
  s["runout_rule"] = {{"bin_width_m", rs.bin_width_m}, {"threshold", rs.threshold}};
  nlohmann::json sens = nlohmann::json::object();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      sens[kSensitivityBinName[i]][kSensitivityThresholdName[j]] = a.runout_sensitivity_m[i][j];
  }
  s["runout_sensitivity"] = sens;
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
                {"m_min_kg", info.m_min_kg},
                {"H_i_m", info.H_i_m}};
  if (c.grain_model == proto::GrainModel::kSphere) {
    s["build"]["sphere_build"] = proto::sphereBuildName(c.sphere_build);
    if (c.sphere_build == proto::SphereBuild::kPoured) {
      s["build"]["n_poured"] = info.n_poured;
      s["build"]["n_trimmed"] = info.n_trimmed;
      s["build"]["poured_top_m"] = info.poured_top_m;
      s["build"]["pour_time_s"] = info.pour_time_s;
      s["build"]["pour_steps"] = info.pour_steps;
    }
  }
  if (c.floor == proto::Floor::kRough) {
    // The fixed layer (docs/engine.md 7.1): how many spheres, how far out, and what they cost per step.
    s["build"]["n_fixed"] = info.n_fixed;
    s["build"]["floor_extent_m"] = info.floor_extent_m;
    s["build"]["floor_sphere_d_m"] = c.d_m;
  }
  s["contacts"] = {{"rebuilds", run.stats.rebuilds},
                   {"grain_pairs", run.stats.grain_pairs},
                   {"feature_pairs", run.stats.feature_pairs},
                   {"active_contacts", run.stats.active_contacts},
                   {"max_springs_per_pair", run.stats.max_springs_per_pair},
                   {"feature_evals_per_step",
                    run.steps > 0 ? static_cast<double>(run.stats.feature_evals) / run.steps : 0.0}};
  if (c.floor == proto::Floor::kRough)
    s["contacts"]["floor_site_evals_per_step"] =
        run.steps > 0 ? static_cast<double>(run.stats.floor_site_evals) / run.steps : 0.0;
  if (c.sleep_speed_rel > 0.0) {
    const double grain_steps = static_cast<double>(w.size()) * run.steps;
    s["sleep"] = {{"asleep_at_end", run.stats.asleep},
                  {"asleep_fraction", grain_steps > 0 ? run.stats.sleeping_grain_steps / grain_steps : 0.0},
                  {"wakes", run.stats.wakes}};
  }
  const double pss = run.wall_s > 0.0 ? static_cast<double>(w.size()) * run.steps / run.wall_s : 0.0;
  static const char* kStage[] = {"external", "broad", "contacts", "walls", "integrate", "checks"};
  json stages;
  for (int k = 0; k < engine::SolverStats::kStageCount; ++k) stages[kStage[k]] = run.stats.stage_s[k];
  s["timing"] = {{"wall_s", run.wall_s}, {"particle_steps_per_s", pss}, {"stage_s", stages}};
  s["wall_s"] = run.wall_s;
  s["particle_steps_per_s"] = pss;
  s["diagnostics"] = diagnostics(a);
  s["runout_histogram"] = {{"r_m", numbers(hist.r_m)}, {"P_dm", numbers(hist.p_dm)}};
  s["profile"] = {{"r_m", numbers(a.profile.r_m)}, {"h_m", numbers(a.profile.h_m)}};
  s["files"] = jobFiles(c);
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
  const engine::ColumnRun run =
      engine::runColumn(toColumnDef(config), progress, progress_interval_s, toRecordDef(config));
  // The analysing phase (PROTOCOL.md 5.12): its fraction counts the output steps done (analysis, the text
  // files, results.h5, results.xdmf, summary.json), not their time, which the pipeline cannot predict;
  // results.h5 usually dominates. No ETA. A cancel is not honoured here: the outputs are nearly written.
  const int output_steps = config.results_h5 ? 5 : 3;
  auto analysing = [&](int done) {
    if (!progress) return;
    engine::ColumnProgress p;
    p.phase = engine::RunPhase::kAnalysing;
    p.fraction = 1.0;
    p.time_s = run.end_time_s;
    p.kinetic_energy_J = run.final_kinetic_J;
    p.steps = run.steps;
    p.phase_fraction = static_cast<double>(done) / output_steps;
    p.estimate = "outputs";
    (void)progress(p);
  };
  analysing(0);
  const JobAnalysis analysis = analyzeRun(config, run);
  nlohmann::json summary = summarize(config, run, analysis);
  analysing(1);
  auto r = writeFileAtomic((fs::path(out_dir) / "config.json").string(), proto::encodeColumnConfig(config));
  if (!r) return r.error();
  std::ostringstream csv;
  csv << "# id,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,mass_kg\n";
  const engine::World& w = run.scene.world;
  char line[512];
  for (int i = 0; i < w.size(); ++i) {
    std::snprintf(line, sizeof line, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                  i, w.x[i].x(), w.x[i].y(), w.x[i].z(), w.q[i].w(), w.q[i].x(), w.q[i].y(), w.q[i].z(),
                  w.v[i].x(), w.v[i].y(), w.v[i].z(), w.mass[i]);
    csv << line;
  }
  r = writeFileAtomic((fs::path(out_dir) / "grains.csv").string(), csv.str());
  if (!r) return r.error();
  analysing(2);
  if (config.results_h5) {
    const h5io::ResultsFile results = toResultsFile(config, run, analysis, summary.dump());
    r = h5io::writeResults((fs::path(out_dir) / "results.h5").string(), results);
    if (!r) return r.error();
    analysing(3);
    r = h5io::writeXdmf((fs::path(out_dir) / "results.xdmf").string(), results, "results.h5");
    if (!r) return r.error();
    analysing(4);
  }
  r = writeFileAtomic((fs::path(out_dir) / "summary.json").string(), summary.dump(2) + "\n");
  if (!r) return r.error();
  analysing(output_steps);
  return summary;
}

}  // namespace runout::pipeline
