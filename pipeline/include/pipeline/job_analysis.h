// The per-job analysis of a finished run: the paper's observables computed from the final state and from
// what the run recorded (engine RunRecord), with the shared/analysis functions. One place, so that
// summary.json and results.h5 report the same numbers.
#pragma once

#include <optional>
#include <vector>

#include "engine/scene/column.h"
#include "proto/column_config.h"
#include "shared/analysis/correlation.h"
#include "shared/analysis/energy.h"
#include "shared/analysis/force_network.h"
#include "shared/analysis/profile.h"
#include "shared/analysis/runout.h"

namespace runout::pipeline {

/// G(z) at correlation_t_s and its exponential fit.
struct CorrelationResult {
  double t_s = 0.0;    ///< time of the recorded grain state after release [s]
  double dt_s = 0.0;   ///< dz_i = v_z,i dt with dt = the solver time step [s] (G does not depend on it)
  double H_t_m = 0.0;  ///< column height at t_s: max over grains of z + bound radius [m]
  analysis::DisplacementCorrelation g;
  analysis::ExponentialFit fit;  ///< fitted on the bins that hold at least one pair
  double xi_over_H_t() const { return H_t_m > 0.0 ? fit.xi / H_t_m : 0.0; }
};

/// One grain pair of the contact snapshot with its springs merged (vector sum of the force on i from j).
struct PairForce {
  int i = 0;         ///< smaller grain index
  int j = 0;         ///< larger grain index
  double f_N = 0.0;  ///< |sum of the pair's contact forces| [N]
};

/// Strong force network of the contact snapshot.
struct ForceNetworkResult {
  double t_s = 0.0;              ///< time of the contact snapshot after release [s]
  double H_t_m = 0.0;            ///< column height at t_s [m]
  std::vector<PairForce> pairs;  ///< grain-grain pairs, sorted by (i, j)
  analysis::StrongNetwork network;
  double h_s_over_H_t() const { return H_t_m > 0.0 ? network.h_s_m / H_t_m : 0.0; }
};

/// The run-out rules every run also reports (docs/results-format.md, `runout_sensitivity`): a histogram
/// bin of half, one and two grain diameters, and P_dm thresholds of 1, 5 and 10 % of the peak.
inline constexpr double kSensitivityBinRel[3] = {0.5, 1.0, 2.0};
inline constexpr double kSensitivityThreshold[3] = {0.01, 0.05, 0.10};
inline constexpr const char* kSensitivityBinName[3] = {"bin_half_d", "bin_1d", "bin_2d"};
inline constexpr const char* kSensitivityThresholdName[3] = {"thr_1pct", "thr_5pct", "thr_10pct"};

/// Everything computed for one job.
struct JobAnalysis {
  analysis::RunoutSettings runout_settings;  ///< dr = runout_bin_rel d, the configured threshold
  analysis::RunoutHistogram runout;          ///< final state
  analysis::DepositProfile profile;          ///< final state, same bin width
  double H_inf_m = 0.0;                      ///< final height: max z + the grain's top [m]
  /// R_inf [m] of the final state under other run-out rules: bin widths kSensitivityBinRel[i] d (rows) and
  /// thresholds kSensitivityThreshold[j] (columns), for the rule's sensitivity in docs/validation.md.
  double runout_sensitivity_m[3][3] = {};
  std::optional<analysis::EnergyBudget> energy;     ///< when the series has >= 2 samples
  std::optional<CorrelationResult> correlation;     ///< when correlation_t_s was recorded
  std::optional<ForceNetworkResult> force_network;  ///< when a contact snapshot was recorded
};

/// Analyse a finished run (a failed or cancelled one too: its last state).
JobAnalysis analyzeRun(const proto::ColumnConfig& config, const engine::ColumnRun& run);

/// Merge the springs of each grain pair (vector sum, oriented as the force on the smaller index) and
/// drop wall contacts; pairs sorted by (i, j).
std::vector<PairForce> mergePairForces(const std::vector<engine::ContactRecord>& contacts);

}  // namespace runout::pipeline
