// Who a client request is served as, once the transport knows who sent it. Pure (no sockets): the
// transport reads the CURVE user from the message's "User-Id" property (set by the ZAP handler) and
// calls handleAs; tests call it directly. docs/server.md "Authentication" states the rules.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "server/runoutd/handlers.h"
#include "server/runoutd/users_file.h"

namespace runout::runoutd {

/// The authenticated sender of a message.
struct Caller {
  std::string user;          ///< the key's user (ZAP user id)
  std::optional<Role> role;  ///< the user's role now; nullopt when the users file no longer lists them
};

/// Decodes `frames` and handles the request as `caller` would be served:
/// - no caller (the server runs without a users file): the request's `user` is trusted, as before;
/// - a caller whose key is no longer listed: `forbidden` at /user for every request;
/// - a `user` field naming someone else: `forbidden` at /user, unless the caller is an admin, who is
///   then served as that user (acts on that user's jobs);
/// - an admin's `list` with another `owner`: served as that owner.
/// A message that does not decode gets the decoder's error, exactly as RequestHandler::handleFrames.
HandlerOutcome handleAs(RequestHandler& handler, const proto::Frames& frames,
                        const std::optional<Caller>& caller, std::size_t reply_room_bytes = SIZE_MAX);

}  // namespace runout::runoutd
