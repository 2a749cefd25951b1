// The job-to-scene pipeline: a validated ColumnConfig becomes an engine ColumnDef, runs, and is turned
// into the job's outputs (summary.json, final grain state). Used by `runout run` locally and by the
// server's workers, so a local run and a served one give the same files.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/scene/column.h"
#include "proto/column_config.h"
#include "shared/base/status.h"

namespace runout::pipeline {

/// Engine definition for a config (units converted: sphero-radius and skin relative to d).
engine::ColumnDef toColumnDef(const proto::ColumnConfig& config);

/// The summary of a finished run: every field listed in README.md (Outputs). Timing fields (wall_s,
/// particle_steps_per_s, stage_s) sit under "timing" apart from the deterministic ones, so two runs
/// of one config compare equal once "timing" is dropped.
nlohmann::json summarize(const proto::ColumnConfig& config, const engine::ColumnRun& run);

/// Progress line for callers (fraction, simulated time, kinetic energy); return false to cancel.
using ProgressFn = engine::ColumnProgressFn;

/// Run one column and write DIR/summary.json, DIR/config.json (canonical) and DIR/grains.csv (final
/// state, full precision), each written to a temporary name and renamed. Creates DIR. Returns the
/// summary; a failed or cancelled run still writes its summary (with its status) and is not an Error.
Result<nlohmann::json> runColumnJob(const proto::ColumnConfig& config, const std::string& out_dir,
                                    const ProgressFn& progress = {}, double progress_interval_s = 1.0);

/// Write text to path atomically (temporary file in the same folder, then rename).
Result<bool> writeFileAtomic(const std::string& path, const std::string& text);

}  // namespace runout::pipeline
