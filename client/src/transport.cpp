// Lazy Pirate request loop over a DEALER socket; see client/transport.h.
#include "client/transport.h"

#include <vector>
#include <zmq_addon.hpp>

namespace runout::client {

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

Connection::Connection(const GlobalOptions& options) : options_(options), context_(1) {}

Connection::~Connection() {
  socket_.reset();
  context_.close();
}

proto::Request Connection::makeRequest(proto::RequestBody body) {
  proto::Request r;
  r.request_id = ids_.next();
  r.user = options_.user;
  r.body = std::move(body);
  return r;
}

void Connection::reopen() {
  socket_.reset();
  socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::dealer);
  // Linger 0: a closed socket drops what it could not send, so an unreachable server never blocks exit.
  socket_->set(zmq::sockopt::linger, 0);
  if (options_.curve) {
    // CURVE (client side): the server proves it holds the secret of server_public; ours is checked by
    // its ZAP handler against the users file.
    socket_->set(zmq::sockopt::curve_serverkey, options_.curve->server_public);
    socket_->set(zmq::sockopt::curve_publickey, options_.curve->public_key);
    socket_->set(zmq::sockopt::curve_secretkey, options_.curve->secret_key);
  }
  socket_->connect(options_.server);
}

void Connection::send(const proto::Request& request) {
  if (!socket_) reopen();
  const proto::Frames frames = proto::encodeRequestFrames(request);
  std::vector<zmq::const_buffer> parts;
  parts.reserve(frames.size());
  for (const std::string& f : frames) parts.emplace_back(f.data(), f.size());
  // A DEALER with no connected peer queues up to its HWM; dontwait keeps a full queue from blocking.
  (void)zmq::send_multipart(*socket_, parts, zmq::send_flags::dontwait);
}

std::optional<Result<Received>> Connection::receive(std::chrono::milliseconds timeout) {
  if (!socket_) reopen();
  zmq::pollitem_t item{socket_->handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, timeout) <= 0 || (item.revents & ZMQ_POLLIN) == 0) return std::nullopt;
  std::vector<zmq::message_t> msgs;
  if (!zmq::recv_multipart(*socket_, std::back_inserter(msgs), zmq::recv_flags::dontwait))
    return std::nullopt;
  proto::Frames frames;
  frames.reserve(msgs.size());
  for (const zmq::message_t& m : msgs) frames.emplace_back(m.to_string());
  // A server may talk to REQ clients with an empty delimiter; tolerate one in front.
  if (frames.size() > 1 && frames.front().empty()) frames.erase(frames.begin());
  Result<proto::Envelope> env = proto::decodeEnvelope(frames);
  if (!env) return Result<Received>(env.error());
  Result<proto::Reply> reply = proto::decodeReply(env->body, env->binary);
  if (!reply) {
    Error e = reply.error();
    e.message = "unreadable reply: " + e.describe();
    e.path = "";
    return Result<Received>(e);
  }
  return Result<Received>(Received{std::move(env->body), std::move(*reply)});
}

Result<Received> Connection::call(const proto::Request& request) {
  const int attempts = 1 + std::max(0, options_.retries);
  const auto timeout = std::chrono::milliseconds(std::max<std::int64_t>(1, options_.timeout_ms));
  for (int attempt = 0; attempt < attempts; ++attempt) {
    if (attempt > 0 || !socket_) reopen();
    send(request);
    const Clock::time_point deadline = Clock::now() + timeout;
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) break;
      std::optional<Result<Received>> got = receive(left);
      if (!got) break;
      if (!*got) return got->error();
      // A late reply to an earlier request, or an event of a watch given up on: not ours, drop it.
      if ((*got)->reply.request_id != request.request_id) continue;
      return std::move(**got);
    }
  }
  // The socket may hold the unsent request: drop it with the socket.
  socket_.reset();
  return unreachableError(options_, attempts);
}

Error unreachableError(const GlobalOptions& options, int attempts) {
  Error e;
  e.code = ErrorCode::kUnavailable;
  e.message = "no reply from " + options.server + " after " + std::to_string(attempts) + " attempt" +
              (attempts == 1 ? "" : "s") + " of " + std::to_string(options.timeout_ms) +
              " ms (is runoutd running? see --server, RUNOUT_SERVER)";
  if (options.curve) {
    e.message +=
        "; with CURVE keys a server that refuses the key (not in its users file) or a wrong "
        "--server-key also looks like this";
  }
  return e;
}

}  // namespace runout::client
