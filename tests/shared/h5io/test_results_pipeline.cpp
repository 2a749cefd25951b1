// The results file as the pipeline writes it: runs tiny columns (spheres, Voronoi grains, spheres on a rough
// floor; a few dozen grains, 0.04 s) through runColumnJob into $RUNOUT_RESULTS_DIR/<model>/ (kept for the
// Python checks check_results.py and check_xdmf.py, which ctest runs after this), then reads results.h5 back
// and checks it against summary.json and the request.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "pipeline/column_job.h"
#include "proto/column_config.h"
#include "shared/h5io/results.h"

namespace runout {
namespace {

namespace fs = std::filesystem;

std::string outputRoot() {
  const char* env = std::getenv("RUNOUT_RESULTS_DIR");
  return env && *env ? env : (fs::temp_directory_path() / "runout_results_pipeline").string();
}

/// A config that asks for every record: snapshots at 0 and 0.02 s plus the final state, the contact
/// snapshot (Voronoi cells touch at release; the sphere lattice does not until it collapses, so 0.01 s),
/// the correlation at 0.02 s.
proto::ColumnConfig tinyColumn(const std::string& model) {
  const std::string contact_t = model == "sphere" ? "0.01" : "0";
  const std::string text = R"({"grain_model": ")" + model + R"(", "d_m": 0.002, "R_i_over_d": 2, "alpha": 1.5,
    "t_max_s": 0.04, "series_interval_s": 0.005, "snapshot_times_s": [0, 0.02], "final_snapshot": true,
    "contact_snapshot_s": )" +
                           contact_t + R"(, "correlation_t_s": 0.02, "runout_bin_rel": 0.5,
    "runout_threshold": 0.1, "alpha_eff_beta": 1.5, "seed": 3})";
  Result<proto::ColumnConfig> c = proto::decodeColumnConfig(text);
  EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().describe());
  return c.ok() ? *c : proto::ColumnConfig{};
}

void runAndCheck(const std::string& model) {
  const proto::ColumnConfig config = tinyColumn(model);
  const std::string dir = (fs::path(outputRoot()) / model).string();
  fs::remove_all(dir);
  Result<nlohmann::json> summary = pipeline::runColumnJob(config, dir);
  ASSERT_TRUE(summary.ok()) << summary.error().describe();
  const nlohmann::json& s = *summary;
  ASSERT_EQ(s["status"], "time_limit") << s["message"];

  // Files, and no temporary left behind.
  for (const char* f : {"config.json", "grains.csv", "results.h5", "results.xdmf", "summary.json"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(dir) / f)) << f;
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
  EXPECT_EQ(s["files"],
            nlohmann::json({"config.json", "grains.csv", "results.h5", "results.xdmf", "summary.json"}));

  // summary.json: the new keys beside the old ones.
  for (const char* k : {"runout", "alpha_eff", "R_i_over_d", "mu_p", "mu_w", "alpha", "R_inf_m", "H_inf_m"}) {
    EXPECT_TRUE(s.contains(k)) << k;
  }
  EXPECT_EQ(s["alpha_eff_beta"], 1.5);
  // alpha is the column released: the asked 1.5 for Voronoi, the settled height of a poured sphere column.
  EXPECT_DOUBLE_EQ(s["alpha_eff"].get<double>(), s["alpha"].get<double>() / std::sqrt(0.4 + 1.5 * 0.4));
  if (model == "voronoi") {
    EXPECT_DOUBLE_EQ(s["alpha"].get<double>(), 1.5);
    EXPECT_EQ(s["contact_model"], "feature_sum");  // analyze's replicate key without a config.json reads it
    // Heights are the grains' real tops, not their bounding balls: at the release (the force network's
    // snapshot) the top cells are cut by the plane z = H_i, so the column is H_i high to a fraction of a
    // grain (by the bounding ball it was 0.2-0.4 d higher than it was built).
    const double H_i = s["H_i_m"].get<double>(), d_m = 0.002;
    EXPECT_LE(s["diagnostics"]["force_network"]["H_t_m"].get<double>(), H_i * (1 + 1e-12));
    EXPECT_GT(s["diagnostics"]["force_network"]["H_t_m"].get<double>(), H_i - 0.1 * d_m);
    EXPECT_LE(s["H_inf_m"].get<double>(), H_i * (1 + 1e-12));  // 0.04 s: it has not grown
  } else {
    EXPECT_FALSE(s.contains("contact_model"));
  }
  EXPECT_DOUBLE_EQ(s["runout_rule"]["bin_width_m"].get<double>(), 0.001);
  EXPECT_DOUBLE_EQ(s["runout_rule"]["threshold"].get<double>(), 0.1);
  // The other rules (docs/results-format.md): the configured one (dr = d / 2, 10 %) is among them, and a
  // lower threshold never gives a shorter run-out on the same bins.
  const nlohmann::json& rules = s["runout_sensitivity"];
  EXPECT_DOUBLE_EQ(rules["bin_half_d"]["thr_10pct"].get<double>(), s["R_inf_m"].get<double>());
  for (const char* b : {"bin_half_d", "bin_1d", "bin_2d"}) {
    EXPECT_GE(rules[b]["thr_1pct"].get<double>(), rules[b]["thr_5pct"].get<double>()) << b;
    EXPECT_GE(rules[b]["thr_5pct"].get<double>(), rules[b]["thr_10pct"].get<double>()) << b;
  }
  ASSERT_TRUE(s["diagnostics"].is_object());
  const nlohmann::json& d = s["diagnostics"];
  ASSERT_TRUE(d.contains("energy")) << d.dump();
  ASSERT_TRUE(d.contains("correlation")) << d.dump();
  ASSERT_TRUE(d.contains("force_network")) << d.dump();
  for (const char* k : {"released_J", "dissipated_J", "closure_rel", "damping_fraction", "friction_fraction",
                        "rolling_fraction"}) {
    EXPECT_TRUE(d["energy"][k].is_number()) << k;
  }
  EXPECT_GT(d["energy"]["released_J"].get<double>(), 0.0);
  for (const char* k : {"t_s", "xi_m", "A", "H_t_m", "xi_over_H_t", "ok"})
    EXPECT_TRUE(d["correlation"].contains(k)) << k;
  EXPECT_NEAR(d["correlation"]["t_s"].get<double>(), 0.02, 1e-4);
  for (const char* k :
       {"t_s", "mean_force_N", "n_links", "n_strong", "h_s_m", "strong_top_m", "H_t_m", "h_s_over_H_t"}) {
    EXPECT_TRUE(d["force_network"].contains(k)) << k;
  }
  EXPECT_GT(d["force_network"]["n_links"].get<int>(), 0);
  EXPECT_GT(d["force_network"]["mean_force_N"].get<double>(), 0.0);
  ASSERT_EQ(s["runout_histogram"]["r_m"].size(), s["runout_histogram"]["P_dm"].size());
  ASSERT_EQ(s["profile"]["r_m"].size(), s["profile"]["h_m"].size());
  EXPECT_GT(s["runout_histogram"]["r_m"].size(), 0u);

  // results.h5 read back agrees with the summary and the request.
  Result<h5io::ResultsFile> rf = h5io::readResults((fs::path(dir) / "results.h5").string());
  ASSERT_TRUE(rf.ok()) << rf.error().describe();
  const h5io::ResultsFile& r = *rf;
  const std::size_t n = s["n_grains"].get<std::size_t>();
  EXPECT_GT(n, 5u);
  EXPECT_EQ(r.grains.size(), n);
  EXPECT_EQ(r.grains.shape,
            model == "sphere" ? h5io::GrainShape::kSphere : h5io::GrainShape::kSpheroPolyhedron);
  EXPECT_EQ(r.provenance.config_json, proto::encodeColumnConfig(config));
  EXPECT_EQ(r.provenance.seed, 3u);
  EXPECT_EQ(r.provenance.run_status, "time_limit");
  EXPECT_EQ(nlohmann::json::parse(r.provenance.summary_json)["runout"], s["runout"]);
  ASSERT_EQ(r.snapshots.size(), 3u);  // 0, 0.02 and the final state
  EXPECT_NEAR(r.snapshots[0].t_s, 0.0, 1e-4);
  EXPECT_NEAR(r.snapshots[1].t_s, 0.02, 1e-4);
  EXPECT_NEAR(r.snapshots[2].t_s, s["end_time_s"].get<double>(), 1e-9);
  ASSERT_TRUE(r.series.has_value());
  EXPECT_GE(r.series->size(), 8u);  // every 5 ms over 40 ms
  ASSERT_TRUE(r.series->budget.has_value());
  EXPECT_EQ(r.series->budget->released_J, d["energy"]["released_J"].get<double>());
  ASSERT_TRUE(r.runout && r.profile && r.contacts && r.correlation && r.force_network);
  EXPECT_EQ(r.runout->R_inf_m, s["R_inf_m"].get<double>());
  EXPECT_EQ(r.runout->bin_width_m, 0.001);
  EXPECT_EQ(r.runout->n_total, static_cast<std::int64_t>(n));
  EXPECT_GT(r.contacts->i.size(), 0u);
  EXPECT_EQ(r.force_network->n_links, d["force_network"]["n_links"].get<std::int64_t>());
  EXPECT_EQ(r.correlation->xi_m, d["correlation"]["xi_m"].is_null() ? r.correlation->xi_m
                                                                    : d["correlation"]["xi_m"].get<double>());
  EXPECT_EQ(s["floor"], "flat");
  EXPECT_FALSE(r.floor.has_value());  // a flat floor writes no /floor
}

TEST(JobAnalysis, PairForcesMergeSpringsOfOnePairAndDropWalls) {
  using engine::ContactRecord;
  using engine::Vec3;
  const std::vector<ContactRecord> contacts = {
      {0, 1, Vec3::Zero(), Vec3(1.0, 0.0, 0.0), 1e-6},  // two springs of pair (0, 1)
      {0, 1, Vec3::Zero(), Vec3(0.0, 2.0, 0.0), 1e-6},
      {3, 2, Vec3::Zero(), Vec3(0.0, 0.0, -4.0), 1e-6},  // given as (3, 2): the force on 2 is +4 z
      {2, 3, Vec3::Zero(), Vec3(0.0, 0.0, 1.0), 1e-6},
      {1, engine::kContactFloor, Vec3::Zero(), Vec3(0.0, 0.0, 9.0), 1e-6},
      {2, engine::kContactTube, Vec3::Zero(), Vec3(9.0, 0.0, 0.0), 1e-6},
  };
  const std::vector<pipeline::PairForce> pairs = pipeline::mergePairForces(contacts);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].i, 0);
  EXPECT_EQ(pairs[0].j, 1);
  EXPECT_DOUBLE_EQ(pairs[0].f_N, std::sqrt(5.0));  // vector sum, not the sum of magnitudes
  EXPECT_EQ(pairs[1].i, 2);
  EXPECT_EQ(pairs[1].j, 3);
  EXPECT_DOUBLE_EQ(pairs[1].f_N, 5.0);
}

/// Four spheres of radius 1 mm set by hand: the analysis of their "final state" and records.
TEST(JobAnalysis, HandMadeRunGivesTheDocumentedObservables) {
  proto::ColumnConfig c = tinyColumn("sphere");
  engine::ColumnRun run;
  run.dt_s = 2e-6;
  engine::World& w = run.scene.world;
  w.shape = engine::GrainShape::kSphere;
  const double r = 0.001;
  const std::vector<engine::Vec3> x = {{0.0005, 0, r}, {0, 0.0015, r}, {0.0035, 0, r}, {0.0005, 0, 3 * r}};
  for (const engine::Vec3& p : x) {
    w.mass.push_back(1e-5);
    w.radius.push_back(r);
    w.bound_radius.push_back(r);
    w.x.push_back(p);
    w.q.push_back(engine::Quat::Identity());
  }
  engine::GrainSnapshot s;
  s.t_s = 0.02;
  s.x = x;
  s.v = {{0, 0, -1.0}, {0, 0, -1.0}, {0, 0, -1.0}, {0, 0, -2.0}};
  s.q.assign(x.size(), engine::Quat::Identity());
  run.record.correlation = s;
  engine::ContactSnapshot cs;
  cs.t_s = 0.01;
  cs.x = x;
  cs.q.assign(x.size(), engine::Quat::Identity());
  cs.contacts = {{0, 3, engine::Vec3::Zero(), engine::Vec3(0, 0, -0.2), 1e-7},
                 {0, engine::kContactFloor, engine::Vec3::Zero(), engine::Vec3(0, 0, 0.3), 1e-7}};
  run.record.contacts = cs;

  const pipeline::JobAnalysis a = pipeline::analyzeRun(c, run);
  // Run-out: dr = runout_bin_rel d = 1 mm; centres at r = 0.5, 1.5, 3.5 mm (grain 3 above grain 0).
  EXPECT_EQ(a.runout_settings.bin_width_m, 0.001);
  EXPECT_EQ(a.runout_settings.threshold, 0.1);
  ASSERT_EQ(a.runout.count.size(), 4u);
  EXPECT_EQ(a.runout.count, (std::vector<int>{2, 1, 0, 1}));
  // P_dm = N / (r N_total) = 1000, 167, 0, 71 per m: the threshold 0.1 * 1000 cuts off the last bin.
  EXPECT_DOUBLE_EQ(a.runout.R_inf_m, 0.0015);
  // Profile: top of the highest grain per bin (centre + radius).
  ASSERT_EQ(a.profile.h_m.size(), 4u);
  EXPECT_DOUBLE_EQ(a.profile.h_m[0], 4 * r);
  EXPECT_DOUBLE_EQ(a.profile.h_m[1], 2 * r);
  EXPECT_DOUBLE_EQ(a.profile.h_m[2], 0.0);
  EXPECT_DOUBLE_EQ(a.H_inf_m, 4 * r);
  EXPECT_FALSE(a.energy.has_value());  // no series
  // Correlation: dz = v_z dt with the solver dt; H_t = max z + top (a sphere's top is its radius).
  ASSERT_TRUE(a.correlation.has_value());
  EXPECT_EQ(a.correlation->t_s, 0.02);
  EXPECT_EQ(a.correlation->dt_s, 2e-6);
  EXPECT_DOUBLE_EQ(a.correlation->H_t_m, 4 * r);
  EXPECT_DOUBLE_EQ(a.correlation->g.mean_abs_dz_m, (1 + 1 + 1 + 2) / 4.0 * 2e-6);
  EXPECT_EQ(a.correlation->g.z_m.size(), 2u);  // K = ceil(H_t / d) = 2
  // Only pair (0, 3) is vertically aligned (horizontal distance 0 <= d/2), at |z_ij| = 2 mm = 1 d.
  EXPECT_EQ(a.correlation->g.pairs[0], 1);
  // Force network: one grain pair, the floor contact counted as a wall only.
  ASSERT_TRUE(a.force_network.has_value());
  EXPECT_EQ(a.force_network->t_s, 0.01);
  ASSERT_EQ(a.force_network->pairs.size(), 1u);
  EXPECT_DOUBLE_EQ(a.force_network->pairs[0].f_N, 0.2);
  EXPECT_EQ(a.force_network->network.n_links, 1);
  EXPECT_EQ(a.force_network->network.n_walls, 1);
  EXPECT_DOUBLE_EQ(a.force_network->network.mean_force_N, 0.2);
}

TEST(ResultsPipeline, SphereColumn) { runAndCheck("sphere"); }
TEST(ResultsPipeline, VoronoiColumn) { runAndCheck("voronoi"); }

// A rough floor (docs/engine.md 7.1): the summary says so and counts the fixed layer, results.h5 holds the
// layer once (/floor, tops at z = 0) and results.xdmf shows it as its own grid. Kept in <root>/rough for
// the Python checks.
TEST(ResultsPipeline, RoughFloorWritesTheFixedLayerOnce) {
  proto::ColumnConfig config = tinyColumn("sphere");
  config.floor = proto::Floor::kRough;
  config.sphere_build = proto::SphereBuild::kLattice;  // the output is under test, not the pour: faster
  const std::string dir = (fs::path(outputRoot()) / "rough").string();
  fs::remove_all(dir);
  Result<nlohmann::json> summary = pipeline::runColumnJob(config, dir);
  ASSERT_TRUE(summary.ok()) << summary.error().describe();
  const nlohmann::json& s = *summary;
  ASSERT_EQ(s["status"], "time_limit") << s["message"];
  EXPECT_EQ(s["floor"], "rough");
  const std::int64_t n_fixed = s["build"]["n_fixed"].get<std::int64_t>();
  EXPECT_GT(n_fixed, 100);
  EXPECT_GT(s["build"]["floor_extent_m"].get<double>(), config.R_i_m);
  EXPECT_GT(s["contacts"]["floor_site_evals_per_step"].get<double>(), 0.0);
  Result<h5io::ResultsFile> rf = h5io::readResults((fs::path(dir) / "results.h5").string());
  ASSERT_TRUE(rf.ok()) << rf.error().describe();
  ASSERT_TRUE(rf->floor.has_value());
  const h5io::FixedLayer& f = *rf->floor;
  ASSERT_EQ(static_cast<std::int64_t>(f.size()), n_fixed);
  EXPECT_EQ(f.extent_m, s["build"]["floor_extent_m"].get<double>());
  for (std::size_t k = 0; k < f.size(); ++k) {
    EXPECT_EQ(f.radius_m[k], 0.5 * config.d_m);
    EXPECT_EQ(f.x_m[3 * k + 2], -f.radius_m[k]);  // tops at z = 0
    EXPECT_LE(std::hypot(f.x_m[3 * k], f.x_m[3 * k + 1]), f.extent_m);
  }
  std::ifstream xdmf(fs::path(dir) / "results.xdmf");
  const std::string text((std::istreambuf_iterator<char>(xdmf)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("<Grid Name=\"floor\" GridType=\"Uniform\">"), std::string::npos);
  EXPECT_NE(text.find("results.h5:/floor/x"), std::string::npos);
}

// The rough floor under Voronoi grains (one closest-core-point contact per site): the summary names the floor
// and counts the layer and its evaluations, results.h5 holds it once.
TEST(ResultsPipeline, RoughFloorUnderVoronoiGrains) {
  proto::ColumnConfig config = tinyColumn("voronoi");
  config.floor = proto::Floor::kRough;
  config.t_max_s = 0.01;
  config.snapshot_times_s = {};
  const std::string dir = (fs::path(outputRoot()) / "rough-voronoi").string();
  fs::remove_all(dir);
  Result<nlohmann::json> summary = pipeline::runColumnJob(config, dir);
  ASSERT_TRUE(summary.ok()) << summary.error().describe();
  const nlohmann::json& s = *summary;
  ASSERT_EQ(s["status"], "time_limit") << s["message"];
  EXPECT_EQ(s["floor"], "rough");
  EXPECT_EQ(s["grain_model"], "voronoi");
  const std::int64_t n_fixed = s["build"]["n_fixed"].get<std::int64_t>();
  EXPECT_GT(n_fixed, 100);
  EXPECT_GT(s["contacts"]["floor_site_evals_per_step"].get<double>(), 0.0);
  Result<h5io::ResultsFile> rf = h5io::readResults((fs::path(dir) / "results.h5").string());
  ASSERT_TRUE(rf.ok()) << rf.error().describe();
  ASSERT_TRUE(rf->floor.has_value());
  EXPECT_EQ(static_cast<std::int64_t>(rf->floor->size()), n_fixed);
}

TEST(ResultsPipeline, ResultsH5FalseWritesNoHdf5) {
  proto::ColumnConfig config = tinyColumn("sphere");
  config.results_h5 = false;
  config.t_max_s = 0.005;
  config.snapshot_times_s = {};
  config.contact_snapshot_s = -1;
  config.correlation_t_s = -1;
  const std::string dir = (fs::path(outputRoot()) / "no_h5").string();
  fs::remove_all(dir);
  Result<nlohmann::json> summary = pipeline::runColumnJob(config, dir);
  ASSERT_TRUE(summary.ok()) << summary.error().describe();
  EXPECT_FALSE(fs::exists(fs::path(dir) / "results.h5"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "results.xdmf"));
  EXPECT_EQ((*summary)["files"], nlohmann::json({"config.json", "grains.csv", "summary.json"}));
  EXPECT_FALSE((*summary)["diagnostics"].contains("correlation"));
  EXPECT_FALSE((*summary)["diagnostics"].contains("force_network"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace runout
