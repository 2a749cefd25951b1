// The commands of the runout CLI, one function each: parsed arguments in, an exit code out (ExitCode).
// client/src/main.cpp wires them to CLI11. Output goes to stdout (data: human lines, or one JSON object per
// line with --json, or bare ids with -q); messages and progress go to stderr.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "client/options.h"
#include "client/printing.h"
#include "client/transport.h"
#include "proto/column_config.h"

namespace runout::client {

/// `submit CONFIG... [--idempotency-key K]`.
struct SubmitArgs {
  std::vector<std::string> configs;  ///< column config files; "-" reads stdin
  std::string idempotency_key;       ///< "" -> generated; with several configs, K-1, K-2, ... are used
  std::string preset;                ///< --preset: overrides each config's preset
};

/// `sweep BASE.json (--grid GRID.json | --axis NAME=v1,v2,...)`.
struct SweepArgs {
  std::string base;               ///< base config file, possibly incomplete
  std::string grid_file;          ///< JSON object {key: [values]}
  std::vector<std::string> axes;  ///< NAME=v1,v2,... (added to the grid file's axes)
  std::string idempotency_key;
  std::string preset;  ///< --preset: set in the base config
  /// --seeds N: N replicates of every grid point, a "seed" axis of base_seed + k, k = 0 .. N - 1
  /// (proto::replicateSeeds); 0: none (the grid alone)
  std::int64_t seeds = 0;
};

/// `list [--state S]... [--sweep ID] [--owner U] [--limit N] [--cursor C]`.
struct ListArgs {
  std::vector<std::string> states;
  std::string sweep_id;
  std::string owner;
  std::int64_t limit = proto::kDefaultListLimit;  ///< jobs per page (per request)
  std::string cursor;
  bool all = false;  ///< follow next_cursor until the last page (each page one request)
};

/// `watch JOB [--exit-status] [--wait-timeout-s T]`.
struct WatchArgs {
  std::string job_id;
  bool exit_status = false;   ///< exit code from the outcome: 0 COMPLETED, 4 FAILED, 6 CANCELLED
  double wait_timeout_s = 0;  ///< give up (exit 9) when the job is not terminal after this long [s]; 0: never
  bool no_progress = false;   ///< no progress on stderr
};

/// `cancel (JOB | --sweep ID)`.
struct CancelArgs {
  std::string job_id;
  std::string sweep_id;
};

/// `fetch JOB -o DIR [FILE...]`.
struct FetchArgs {
  std::string job_id;
  std::string out_dir = ".";
  std::vector<std::string> files;                         ///< empty: every file of the result
  std::uint64_t chunk_bytes = proto::kDefaultChunkBytes;  ///< [bytes] per fetch request
};

/// `server [--bind EP] [--data-dir DIR] [--endpoint-file F] [-- ARGS...]`.
struct ServerArgs {
  std::string bind;           ///< "" -> the --server endpoint
  std::string data_dir;       ///< "" -> $RUNOUT_DATA_DIR, $XDG_DATA_HOME/runout or ~/.local/share/runout
  std::string endpoint_file;  ///< passed on when given
  std::vector<std::string> extra;
};

/// `run CONFIG -o DIR`: one column locally (no server).
struct RunArgs {
  std::string config;
  std::string out_dir = "runout-out";
  std::string preset;  ///< --preset: overrides the config's preset
  int threads = -1;    ///< --threads: overrides the config's threads (-1: not given; 0 = every core)
};

/// Fetches one file of job args.job_id into args.out_dir/name (through a ".name.part" file renamed at the
/// end); the byte count in `bytes`.
std::optional<Failure> fetchFile(Connection& c, const GlobalOptions& options, const FetchArgs& args,
                                 const std::string& name, std::uint64_t& bytes);

int cmdSubmit(const GlobalOptions& options, const SubmitArgs& args);
int cmdSweep(const GlobalOptions& options, const SweepArgs& args);
int cmdStatus(const GlobalOptions& options, const std::string& job_id);
int cmdList(const GlobalOptions& options, const ListArgs& args);
int cmdWatch(const GlobalOptions& options, const WatchArgs& args);
int cmdCancel(const GlobalOptions& options, const CancelArgs& args);
int cmdResult(const GlobalOptions& options, const std::string& job_id);
int cmdFetch(const GlobalOptions& options, const FetchArgs& args);
int cmdPing(const GlobalOptions& options);
/// Replaces the process with runoutd (found next to this binary, in ../server/, or on PATH); returns only
/// on failure.
int cmdServer(const GlobalOptions& options, const ServerArgs& args);
int cmdRun(const GlobalOptions& options, const RunArgs& args);

// Helpers shared by the command files.

/// The text of a file ("-": stdin), or a usage failure ("cannot read FILE").
Result<std::string> readInput(const std::string& path);

/// Reads and validates a column config with decodeColumnConfig: an invalid one is exit 5, its message
/// prefixed with the file name and its path the config's ("/mu_p"); an unreadable file is exit 2.
/// A non-empty `preset` ("draft", "standard", "reference") is set as the config's "preset" before it is
/// decoded (`--preset`): it replaces the file's preset; fields the file gives explicitly still win.
std::optional<Failure> loadConfig(const std::string& path, proto::ColumnConfig& out,
                                  const std::string& preset = "");

/// The config text with "preset" set (a JSON object's key); the text unchanged when preset is empty or
/// the text is not a JSON object (the decoder reports that).
std::string withPreset(const std::string& json_text, const std::string& preset);

/// Sends one request and waits for its reply: an ok reply in `out`, otherwise the failure (unreachable,
/// or the server's error).
std::optional<Failure> callServer(Connection& connection, proto::RequestBody body, Received& out);

}  // namespace runout::client
