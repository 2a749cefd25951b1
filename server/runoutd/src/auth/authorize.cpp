// Serving a request as its authenticated sender: see server/runoutd/authorize.h.
#include "server/runoutd/authorize.h"

namespace runout::runoutd {

HandlerOutcome handleAs(RequestHandler& handler, const proto::Frames& frames,
                        const std::optional<Caller>& caller, std::size_t reply_room_bytes) {
  if (!caller) return handler.handleFrames(frames, reply_room_bytes);
  auto request = proto::decodeRequestFrames(frames, handler.config().limits.max_message_bytes);
  // The handler produces the decode error reply (with the request id when it can be read).
  if (!request) return handler.handleFrames(frames, reply_room_bytes);
  proto::Request r = std::move(*request);
  auto forbidden = [&](std::string message) {
    return HandlerOutcome{
        proto::errorReply(r.request_id, Error{ErrorCode::kForbidden, std::move(message), "/user"}), {}};
  };
  if (!caller->role) {
    return forbidden("the key of " + caller->user + " is no longer in the server's users file");
  }
  const bool admin = *caller->role == Role::kAdmin;
  if (r.user != caller->user && !admin) {
    return forbidden("this connection is authenticated as " + caller->user + ", not " + r.user);
  }
  if (auto* list = std::get_if<proto::ListRequest>(&r.body); list != nullptr && admin && list->owner) {
    // An admin lists another user's jobs by being served as that user (the handler itself knows no roles).
    r.user = *list->owner;
    list->owner.reset();
  }
  return handler.handle(r, reply_room_bytes);
}

}  // namespace runout::runoutd
