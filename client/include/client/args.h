// Pure helpers of the command line: defaults from the environment, parsing of --axis and --state values,
// generated ids. No sockets and no output, so they are unit-tested alone (tests/client/test_args.cpp).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "proto/messages.h"
#include "shared/base/status.h"

namespace runout::client {

/// The server endpoint: `flag` when given (non-empty), else $RUNOUT_SERVER when set and non-empty, else
/// kDefaultServer. `env` is the environment value (nullptr when unset), passed in for testing.
std::string resolveServer(const std::string& flag, const char* env);

/// The user: `flag` when non-empty, else $USER, else the login name (getlogin, then the passwd entry),
/// else "unknown".
std::string resolveUser(const std::string& flag);

/// One --axis NAME=v1,v2,... into (NAME, values). Each value is read as JSON when it parses (numbers,
/// true, null, "quoted"), else taken as a string (`grain_model=sphere,voronoi`). Errors: no '=', an empty
/// name or an empty value list (invalid_argument, path "/grid").
Result<std::pair<std::string, std::vector<nlohmann::json>>> parseAxis(std::string_view text);

/// A grid JSON object {key: [values]} (from --grid FILE) into a SweepGrid; a value that is not an array
/// is wrong_type at /grid/<key>.
Result<proto::SweepGrid> gridFromJson(const nlohmann::json& grid);

/// "pending", "RUNNING", ... into states, case-insensitively; an unknown name is out_of_range at
/// "/states/<i>" with the allowed names in the message.
Result<std::vector<proto::JobState>> parseStates(const std::vector<std::string>& names);

/// A fresh idempotency key: "<user>-<unix ms>-<16 random hex digits>", a token of at most 128 characters
/// (the user part is cut to 64 characters).
std::string makeIdempotencyKey(const std::string& user);

/// Request ids: "<prefix>-<n>" with a random per-process prefix and n counting from 1.
class RequestIds {
 public:
  RequestIds();
  /// The next id.
  std::string next();

 private:
  std::string prefix_;
  std::uint64_t n_ = 0;
};

/// Random hex digits from the system's random device.
std::string randomHex(std::size_t digits);

}  // namespace runout::client
