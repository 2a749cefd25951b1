// `runout analyze` and `runout plot`: the paper's across-jobs analysis (PHYSICS.md 5) on the summaries of
// finished jobs, fetched from runoutd (a sweep id or job ids) or read from local run folders (`--from`).
// The analysis itself is pure (analyzeRuns: run points in, a report out) and unit-tested; the fits are
// shared/analysis's.
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "client/options.h"
#include "shared/analysis/fits.h"
#include "shared/analysis/scaling.h"
#include "shared/analysis/study.h"
#include "shared/base/status.h"

namespace runout::client {

/// One finished run, as the across-jobs analysis sees it (from its summary.json).
struct RunPoint {
  std::string id;           ///< job id, or the folder it was read from
  std::string status;       ///< the engine's end: "at_rest", "time_limit", ...
  double R_i_over_d = 0.0;  ///< L, the relative column size [-]
  double alpha = 0.0;       ///< H_i / R_i [-]
  double alpha_eff = 0.0;   ///< alpha (mu_w + beta mu_p)^(-1/2), with the analysis' beta [-]
  double mu_p = 0.0;
  double mu_w = 0.0;
  double runout = 0.0;  ///< R = (R_inf - R_i) / R_i [-]
  double halt_time_s = 0.0;
  double H_inf_m = 0.0;
  int n_grains = 0;
  std::optional<double> xi_over_H_t;     ///< from diagnostics.correlation, when the job asked for it
  std::optional<double> h_s_over_H_t;    ///< from diagnostics.force_network
  std::optional<double> energy_closure;  ///< diagnostics.energy.closure_rel
  nlohmann::json summary;                ///< the whole summary, for per-job plots
  std::string results_path;              ///< local results.h5 of the run ("" if none, or not fetched yet)
  bool on_server = false;                ///< read from runoutd (results.h5 is fetched for per-run plots)
  bool has_results = false;           ///< the run has a results.h5 (local file, or in the server's file list)
  std::optional<std::uint64_t> seed;  ///< the summary's seed, when it has one
  /// Which configuration the run replicates: runs with equal keys are replicates of one point (see
  /// replicateKeyFromConfig); set from config.json when the run has one, else from the summary.
  std::string point_key;
  std::string point_key_source;  ///< "config" (config.json) or "summary" (replicateKeyFromSummary)
};

/// The replicate key of a run from its column config (config.json, as the server and `runout run` write
/// it): the whole config object without "seed", as compact JSON with sorted keys. Two runs are replicates
/// exactly when their configs agree in every key but the seed.
std::string replicateKeyFromConfig(const nlohmann::json& config);

/// The fallback key for a run without config.json: the summary's copies of the config's parameters
/// (kSummaryKeyFields, those present), without "seed". Coarser than the config: numerics that the summary
/// does not repeat (k_n, dt_safety, preset, ...) are not in it, so runs that differ only there would be
/// grouped; analyze says which source each point's key came from.
std::string replicateKeyFromSummary(const nlohmann::json& summary);

/// The summary fields replicateKeyFromSummary uses.
inline constexpr const char* kSummaryKeyFields[] = {
    "grain_model", "d_m",         "R_i_m",          "H_i_m",       "R_i_over_d",  "alpha", "mu_p",
    "mu_w",        "restitution", "alpha_eff_beta", "runout_rule", "conventions", "floor", "contact_model"};

/// Reads a run point from a summary.json object. beta: the alpha_eff weight of mu_p (PHYSICS.md 5).
/// Errors name the missing or mistyped key.
Result<RunPoint> runPointFromSummary(const std::string& id, const nlohmann::json& summary, double beta);

struct AnalyzeSettings {
  /// alpha_c_inf of the scaling collapse and the xi power law. NaN: the alpha_c size law's c_inf when that
  /// fit succeeded (>= 4 sizes), else the paper's 0.2.
  double alpha_c_inf = std::numeric_limits<double>::quiet_NaN();
  double beta = 2.0;             ///< alpha_eff = alpha (mu_w + beta mu_p)^(-1/2)
  int n_boot = 200;              ///< point-resampling bootstrap of the break point and the collapse
  int n_boot_replicates = 1000;  ///< resamples of the bootstrap over replicates (`--bootstrap B`)
  std::uint64_t seed = 1;        ///< seed of both bootstraps
  /// weights of the break-point and xi fits (`--weights none|se|pooled`; analysis::Weighting)
  analysis::Weighting weighting = analysis::Weighting::kPooled;
  bool include_unfinished = false;  ///< also fit runs that hit t_max before coming to rest
};

/// One point of the study: the replicates of one configuration.
struct PointResult {
  std::string key;           ///< the replicate key (RunPoint::point_key)
  std::string key_source;    ///< "config" or "summary" (of its first run)
  std::vector<int> runs;     ///< indices into AnalysisReport::runs
  analysis::PointMean mean;  ///< mean, standard error, spread of R, alpha_eff, xi over the runs
};

/// The transition point of one column size.
struct SizeResult {
  double R_i_over_d = 0.0;
  std::vector<int> runs;               ///< indices into AnalysisReport::runs (the ones fitted)
  std::vector<int> points;             ///< indices into AnalysisReport::points, ascending mean alpha_eff
  analysis::BreakPointFit fit;         ///< on the point means
  analysis::BreakPointBootstrap boot;  ///< resampling the points
  analysis::SizeSpread replicate;      ///< bootstrap over replicates
  std::string weights;                 ///< "1/se^2" or "none (why)"
};

struct AnalysisReport {
  std::vector<RunPoint> runs;
  std::vector<std::string> skipped;         ///< "id: why", runs left out of the fits
  std::vector<PointResult> points;          ///< the fitted runs grouped by configuration
  std::vector<SizeResult> sizes;            ///< ascending R_i/d
  analysis::PowerLawOffsetFit alpha_c_law;  ///< alpha_c = c_inf + a (R_i/d)^b, >= 4 sizes
  analysis::PowerLawOffsetFit R_c_law;      ///< R_c likewise
  double alpha_c_inf = 0.0;                 ///< used for the collapse and the xi law
  std::string alpha_c_inf_source;           ///< "setting", "size law", "paper"
  analysis::ScalingCollapseFit collapse;
  analysis::PowerLawFit xi_law;             ///< xi / H_t = A (alpha_eff - alpha_c_inf)^p, zeta = -p
  int xi_points = 0;                        ///< points (means of replicates) in the xi law
  std::string xi_weights;                   ///< "1/se^2" or "none (why)"
  analysis::StudyBootstrap replicate_boot;  ///< the bootstrap over replicates of every fit
  int n_boot_replicates = 0;                ///< as asked
  std::uint64_t seed = 0;                   ///< as asked
  std::string weighting;                    ///< as asked: "none", "se", "pooled"
};

/// The across-jobs analysis (pure): groups the fitted runs into points by their replicate key, averages each
/// point's replicates, fits the point means (analysis::fitStudy: each size's break point, the size laws, the
/// finite-size-scaling collapse, the xi / H_t power law) and bootstraps over the replicates
/// (analysis::bootstrapStudy).
AnalysisReport analyzeRuns(std::vector<RunPoint> runs, const AnalyzeSettings& settings);

/// The report as JSON (the `--json` output of analyze).
nlohmann::json reportJson(const AnalysisReport& report);
/// The report as tables for people.
std::string formatReport(const AnalysisReport& report);

/// What analyze and plot read: job or sweep ids (ids starting "s-" are sweeps) on the server, and local
/// folders holding summary.json (or whose subfolders do).
struct AnalyzeArgs {
  std::vector<std::string> ids;
  std::vector<std::string> from_dirs;
  AnalyzeSettings settings;
  std::string out_dir;         ///< plot only
  std::string format = "svg";  ///< plot only: svg | png
  bool per_run = false;        ///< plot only: per-run figures even for more than 8 runs
};

int cmdAnalyze(const GlobalOptions& options, const AnalyzeArgs& args);
int cmdPlot(const GlobalOptions& options, const AnalyzeArgs& args);

}  // namespace runout::client
