// The users file of runoutd (`--users FILE`, docs/server.md "Authentication"): which CURVE client keys
// may connect, as which user, with which role. One JSON object:
//
//   {"schema": "runout.users/1",
//    "users": [{"name": "alice", "public_key": "<Z85, 40 chars>", "role": "user"},
//              {"name": "carol", "public_key": "...", "role": "admin"}]}
//
// A user may have several keys (one entry each: laptop, workstation); a key belongs to one entry only.
// Parsed strictly (unknown fields are errors, so a typo like "rol" never silently makes a user), errors
// name the JSON path. The ZAP handler (auth/zap_handler.h) owns the loaded table and reloads it.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// What an authenticated user may do: `kUser` acts on its own jobs; `kAdmin` may act as any user
/// (name that user in a request's "user" field, or list another `owner`).
enum class Role { kUser, kAdmin };

/// "user" or "admin".
std::string_view roleName(Role role);

/// One entry of the users file.
struct UserEntry {
  std::string name;        ///< a protocol name (PROTOCOL.md section 3)
  std::string public_key;  ///< Z85, 40 characters
  Role role = Role::kUser;
};

/// The "schema" value of a users file.
inline constexpr std::string_view kUsersSchema = "runout.users/1";

/// A parsed users file.
class UsersTable {
 public:
  /// Parses the file's text. Errors: not JSON, wrong schema, a missing or unknown field, a name that is
  /// not a protocol name, a key that is not Z85, a role other than user/admin, one key listed twice
  /// (path "/users/<i>/public_key").
  static Result<UsersTable> parse(std::string_view text);

  /// Reads and parses a file (kNotFound / kIo with the file name when it cannot be read).
  static Result<UsersTable> load(const std::string& path);

  /// The entry of a client key (Z85), or nullopt for a key that is not listed.
  const UserEntry* byKey(std::string_view z85_public_key) const;

  /// The strongest role any of the user's keys has; nullopt when the user has no key any more.
  std::optional<Role> roleOf(std::string_view user) const;

  /// Number of entries (keys).
  std::size_t size() const { return by_key_.size(); }

 private:
  std::map<std::string, UserEntry, std::less<>> by_key_;
  std::map<std::string, Role, std::less<>> role_by_user_;
};

}  // namespace runout::runoutd
