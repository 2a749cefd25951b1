// The job's results.h5 (docs/results-format.md) from the run, its record and its analysis: the only
// place where engine types meet the plain structs of shared/h5io.
#pragma once

#include <string>

#include "engine/scene/column.h"
#include "pipeline/job_analysis.h"
#include "proto/column_config.h"
#include "shared/h5io/results.h"

namespace runout::pipeline {

/// Everything results.h5 holds. `summary_json` is the job's summary.json text (a root attribute).
h5io::ResultsFile toResultsFile(const proto::ColumnConfig& config, const engine::ColumnRun& run,
                                const JobAnalysis& analysis, const std::string& summary_json);

/// Current UTC time, ISO 8601 with seconds ("2026-12-13T18:40:10Z").
std::string utcNow();

/// This machine's host name ("" when unknown).
std::string hostName();

}  // namespace runout::pipeline
