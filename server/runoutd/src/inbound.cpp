#include "inbound.h"

namespace runout::runoutd {

std::optional<InboundMessage> recvBounded(zmq::socket_t& socket, std::size_t max_message_bytes) {
  InboundMessage in;
  zmq::message_t part;
  if (!socket.recv(part, zmq::recv_flags::dontwait)) return std::nullopt;
  bool more = part.more();
  in.parts.push_back(std::move(part));  // the routing id
  while (more) {
    zmq::message_t next;
    // The rest of a multipart message is already queued (atomic delivery): this never waits.
    if (!socket.recv(next, zmq::recv_flags::none)) break;
    more = next.more();
    in.total_bytes += next.size();
    ++in.frames;
    if (in.over_limit || in.total_bytes > max_message_bytes) {
      in.over_limit = true;
      continue;  // `next` is freed here: nothing past the limit is kept
    }
    in.parts.push_back(std::move(next));
  }
  return in;
}

}  // namespace runout::runoutd
