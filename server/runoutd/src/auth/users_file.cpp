// The users file: see server/runoutd/users_file.h and docs/server.md "Authentication".
#include "server/runoutd/users_file.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "proto/key_file.h"

namespace runout::runoutd {
namespace {

Error bad(std::string message, std::string path) {
  return Error{ErrorCode::kInvalidArgument, std::move(message), std::move(path)};
}

// A protocol name (PROTOCOL.md section 3): the same rule the request decoder applies to "user", so every
// user the file names can also be named in a request.
bool isProtocolName(std::string_view s) {
  if (s.empty() || s.size() > 64 || s[0] == '.' || s[0] == '-') return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

}  // namespace

std::string_view roleName(Role role) { return role == Role::kAdmin ? "admin" : "user"; }

Result<UsersTable> UsersTable::parse(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return Error{ErrorCode::kParseError, "the users file is not a JSON object", ""};
  for (const auto& [key, value] : j.items()) {
    if (key != "schema" && key != "users") return bad("unknown field (allowed: schema, users)", "/" + key);
  }
  if (!j.contains("schema") || !j["schema"].is_string() || j["schema"] != kUsersSchema) {
    return bad("\"schema\" must be \"" + std::string(kUsersSchema) + "\"", "/schema");
  }
  if (!j.contains("users") || !j["users"].is_array()) {
    return Error{ErrorCode::kWrongType, "\"users\" must be an array of {name, public_key, role}", "/users"};
  }
  UsersTable table;
  const auto& users = j["users"];
  for (std::size_t i = 0; i < users.size(); ++i) {
    const std::string at = "/users/" + std::to_string(i);
    const auto& u = users[i];
    if (!u.is_object()) return Error{ErrorCode::kWrongType, "an entry must be an object", at};
    for (const auto& [key, value] : u.items()) {
      if (key != "name" && key != "public_key" && key != "role") {
        return bad("unknown field (allowed: name, public_key, role)", at + "/" + key);
      }
    }
    UserEntry e;
    if (!u.contains("name") || !u["name"].is_string() || !isProtocolName(u["name"].get<std::string>())) {
      return bad("\"name\" must be 1-64 characters of [A-Za-z0-9._-], not starting with '.' or '-'",
                 at + "/name");
    }
    e.name = u["name"].get<std::string>();
    if (!u.contains("public_key") || !u["public_key"].is_string() ||
        !proto::isZ85Key(u["public_key"].get<std::string>())) {
      return bad("\"public_key\" must be a 40-character Z85 CURVE public key (runout keygen writes one)",
                 at + "/public_key");
    }
    e.public_key = u["public_key"].get<std::string>();
    const std::string role = u.contains("role") && u["role"].is_string() ? u["role"].get<std::string>() : "";
    if (u.contains("role") && role != "user" && role != "admin") {
      return Error{ErrorCode::kOutOfRange, "\"role\" must be \"user\" or \"admin\"", at + "/role"};
    }
    e.role = role == "admin" ? Role::kAdmin : Role::kUser;  // absent: user (least privilege)
    if (table.by_key_.count(e.public_key) != 0) {
      return bad("this key is listed already, for " + table.by_key_.at(e.public_key).name +
                     " (a key belongs to one user)",
                 at + "/public_key");
    }
    auto [it, fresh] = table.role_by_user_.emplace(e.name, e.role);
    if (!fresh && e.role == Role::kAdmin) it->second = Role::kAdmin;
    table.by_key_.emplace(e.public_key, e);
  }
  return table;
}

Result<UsersTable> UsersTable::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::kNotFound, "cannot read the users file " + path, ""};
  std::stringstream ss;
  ss << in.rdbuf();
  auto table = parse(ss.str());
  if (!table) {
    Error e = table.error();
    e.message = path + ": " + e.message;
    return e;
  }
  return table;
}

const UserEntry* UsersTable::byKey(std::string_view z85_public_key) const {
  auto it = by_key_.find(z85_public_key);
  return it == by_key_.end() ? nullptr : &it->second;
}

std::optional<Role> UsersTable::roleOf(std::string_view user) const {
  auto it = role_by_user_.find(user);
  if (it == role_by_user_.end()) return std::nullopt;
  return it->second;
}

}  // namespace runout::runoutd
