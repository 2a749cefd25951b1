// Receiving one client message with its size counted over all frames (PROTOCOL.md 1: the size limit is
// on the message, not the frame). ZMQ_MAXMSGSIZE bounds each frame only; frames past the message limit
// are received and dropped at once (ZMQ_RCVMORE tells where the message ends), never kept, so the
// server then holds only the routing id and the first frames.
//
// What this cannot bound: libzmq delivers a multipart message atomically, so it holds every frame of it
// in its own pipe until the last one arrives, before the server sees the first. A hostile multipart
// message therefore costs up to (frames x ZMQ_MAXMSGSIZE) inside libzmq while it is being received;
// keeping --max-message-bytes small (a request is two frames) is what keeps a frame small.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

namespace runout::runoutd {

/// One received client message.
struct InboundMessage {
  std::vector<zmq::message_t> parts;  ///< routing id first; only the frames within the limit
  std::size_t total_bytes = 0;        ///< all frames after the routing id, counted [bytes]
  std::size_t frames = 0;             ///< all frames after the routing id, counted
  bool over_limit = false;            ///< frames after the limit were dropped: answer limit_exceeded
};

/// Receives the next message without waiting (nullopt when none is queued). Frames after the routing id
/// are summed; once the sum passes `max_message_bytes` the rest of the message is read and dropped.
std::optional<InboundMessage> recvBounded(zmq::socket_t& socket, std::size_t max_message_bytes);

}  // namespace runout::runoutd
