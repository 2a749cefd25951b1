// What the CLI prints: errors (human on stderr, {"ok":false,"error":{...}} on stdout with --json), job
// records as table rows and detail blocks, and a run's summary. The format* functions are pure (strings
// in, strings out) and unit-tested (tests/client/test_printing.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "client/exit_codes.h"
#include "client/options.h"
#include "proto/messages.h"
#include "shared/base/status.h"

namespace runout::client {

/// Why a command failed: the exit code, the error code printed (a protocol code such as "not_found", or
/// the client's own "unreachable", "usage", "io"), and the error.
struct Failure {
  ExitCode exit = ExitCode::kInternal;
  std::string code;  ///< the "code" of the JSON error object
  Error error;
};

/// A failure of the transport (Connection::call's error): unavailable -> 3 "unreachable", else 1.
Failure transportFailure(const Error& error);
/// An error reply of the server: the exit code of exitCodeFor, the protocol code's name.
Failure serverFailure(const Error& error);
/// A local failure with the given exit code and code name.
Failure localFailure(ExitCode exit, std::string code, Error error);

/// {"ok": false, "error": {"code", "message", "path"}}.
nlohmann::json failureJson(const Failure& failure);

/// Prints a failure ("runout CMD: [code] path: message" on stderr; with --json also failureJson on
/// stdout) and returns its exit code.
int report(const GlobalOptions& options, const Failure& failure);

/// Prints one JSON object as one line on stdout.
void printJsonLine(const nlohmann::json& value);

/// The header of formatJobRow's table.
std::string jobTableHeader();
/// One row: job id, state, progress %, simulated time, created time, sweep id (or "-").
std::string formatJobRow(const proto::JobStatus& job);
/// Every field of a job record, one "key  value" line each, ending in a newline.
std::string formatJobDetail(const proto::JobStatus& job);
/// A result summary (summary.json): status, grains, run-out R and R_inf, alpha and alpha_eff, halt time;
/// fields that are absent are left out.
std::string formatSummary(const nlohmann::json& summary);
/// "12.3 s", "4 min 05 s", "1 h 02 min" for a duration [s]; "-" for a negative one.
std::string formatDuration(double seconds);

}  // namespace runout::client
