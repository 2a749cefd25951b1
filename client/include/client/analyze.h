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
  bool has_results = false;  ///< the run has a results.h5 (local file, or in the server's file list)
};

/// Reads a run point from a summary.json object. beta: the alpha_eff weight of mu_p (PHYSICS.md 5).
/// Errors name the missing or mistyped key.
Result<RunPoint> runPointFromSummary(const std::string& id, const nlohmann::json& summary, double beta);

struct AnalyzeSettings {
  /// alpha_c_inf of the scaling collapse and the xi power law. NaN: the alpha_c size law's c_inf when that
  /// fit succeeded (>= 4 sizes), else the paper's 0.2.
  double alpha_c_inf = std::numeric_limits<double>::quiet_NaN();
  double beta = 2.0;                ///< alpha_eff = alpha (mu_w + beta mu_p)^(-1/2)
  int n_boot = 200;                 ///< bootstrap resamples for the break point and the collapse
  std::uint64_t seed = 1;           ///< bootstrap seed
  bool include_unfinished = false;  ///< also fit runs that hit t_max before coming to rest
};

/// The transition point of one column size.
struct SizeResult {
  double R_i_over_d = 0.0;
  std::vector<int> runs;  ///< indices into AnalysisReport::runs (the ones fitted)
  analysis::BreakPointFit fit;
  analysis::BreakPointBootstrap boot;
};

struct AnalysisReport {
  std::vector<RunPoint> runs;
  std::vector<std::string> skipped;         ///< "id: why", runs left out of the fits
  std::vector<SizeResult> sizes;            ///< ascending R_i/d
  analysis::PowerLawOffsetFit alpha_c_law;  ///< alpha_c = c_inf + a (R_i/d)^b, >= 4 sizes
  analysis::PowerLawOffsetFit R_c_law;      ///< R_c likewise
  double alpha_c_inf = 0.0;                 ///< used for the collapse and the xi law
  std::string alpha_c_inf_source;           ///< "setting", "size law", "paper"
  analysis::ScalingCollapseFit collapse;
  analysis::PowerLawFit xi_law;  ///< xi / H_t = A (alpha_eff - alpha_c_inf)^p, zeta = -p
  int xi_points = 0;
};

/// The across-jobs analysis (pure): groups the runs by R_i/d, fits each size's break point with a
/// bootstrap, the size laws, the finite-size-scaling collapse and the xi / H_t power law.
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
