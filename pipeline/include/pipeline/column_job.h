// The job-to-scene pipeline: a validated ColumnConfig becomes an engine ColumnDef and RecordDef, runs, is
// analysed (job_analysis.h) and turned into the job's outputs (summary.json, config.json, grains.csv and,
// unless results_h5 is false, results.h5 + results.xdmf: docs/results-format.md). Used by `runout run`
// locally and by the server's workers, so a local run and a served one give the same files.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/scene/column.h"
#include "pipeline/job_analysis.h"
#include "proto/column_config.h"
#include "shared/base/status.h"

namespace runout::pipeline {

/// Engine definition for a config (units converted: sphero-radius and skin relative to d).
engine::ColumnDef toColumnDef(const proto::ColumnConfig& config);

/// What the run records, from the config's recording fields (docs/config.md, "Recording and analysis").
engine::RecordDef toRecordDef(const proto::ColumnConfig& config);

/// The summary of a finished run: every field listed in README.md (Outputs), plus "diagnostics"
/// (energy, correlation, force_network: each only when computed), "runout_histogram" and "profile"
/// (docs/results-format.md, "summary.json"). Timing fields (wall_s, particle_steps_per_s, stage_s) sit
/// under "timing" apart from the deterministic ones, so two runs of one config compare equal once
/// "timing" is dropped.
nlohmann::json summarize(const proto::ColumnConfig& config, const engine::ColumnRun& run,
                         const JobAnalysis& analysis);
/// The same, analysing the run first.
nlohmann::json summarize(const proto::ColumnConfig& config, const engine::ColumnRun& run);

/// Progress for callers (phase, fractions, simulated time, kinetic energy); return false to cancel. After
/// the engine's building, settling and collapsing, runColumnJob reports the analysing phase itself.
using ProgressFn = engine::ColumnProgressFn;

/// Run one column and write DIR/config.json (canonical), DIR/grains.csv (final state, full precision),
/// DIR/results.h5 and DIR/results.xdmf (when config.results_h5) and DIR/summary.json last, each written to
/// a temporary name ("NAME.tmp.PID") and renamed. Creates DIR. Returns the summary; a failed or cancelled
/// run still writes its files (with its status) and is not an Error; a file that cannot be written is.
Result<nlohmann::json> runColumnJob(const proto::ColumnConfig& config, const std::string& out_dir,
                                    const ProgressFn& progress = {}, double progress_interval_s = 1.0);

/// Write text to path atomically (temporary file in the same folder, then rename).
Result<bool> writeFileAtomic(const std::string& path, const std::string& text);

}  // namespace runout::pipeline
