// The client's side of the wire: one DEALER socket to runoutd, requests out, replies and watch events in,
// and the Lazy Pirate retry loop (zguide ch.4): on a timeout the socket is closed and a new one opened
// (a DEALER cannot tell a lost request from a slow server), and the same request, with the same
// request_id, is sent again. Replies whose request_id the client is not waiting for are dropped.
#pragma once

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <zmq.hpp>

#include "client/args.h"
#include "client/options.h"
#include "proto/messages.h"
#include "shared/base/status.h"

namespace runout::client {

/// One received message: the JSON body as sent (printed by --json) and its decoded form.
struct Received {
  nlohmann::json body;  ///< the reply body, exactly as the server sent it
  proto::Reply reply;   ///< decoded (leniently: unknown fields are ignored)
};

/// A connection to one server endpoint. Not thread-safe; one per command.
class Connection {
 public:
  explicit Connection(const GlobalOptions& options);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// A request with a fresh request_id and the user filled in.
  proto::Request makeRequest(proto::RequestBody body);

  /// Sends `request` and waits for its reply, retrying as Lazy Pirate: at most 1 + retries attempts of
  /// timeout_ms each, a new socket for each retry. An error reply of the server is a Received (its
  /// reply is not ok()); the Result's error is the transport's: unavailable ("no reply from ... after N
  /// attempts"), or bad_envelope / parse_error for a reply that cannot be read.
  Result<Received> call(const proto::Request& request);

  /// Sends a request on the current socket without waiting (opens one when there is none).
  void send(const proto::Request& request);

  /// The next message within `timeout`, or nullopt when none came. A message that does not decode is
  /// returned as an error.
  std::optional<Result<Received>> receive(std::chrono::milliseconds timeout);

  /// Closes the socket (pending messages are dropped: linger 0) and opens a new one.
  void reopen();

  const GlobalOptions& options() const { return options_; }

 private:
  GlobalOptions options_;
  RequestIds ids_;
  zmq::context_t context_;
  std::unique_ptr<zmq::socket_t> socket_;
};

/// The error of a transport failure for a client: unreachable -> "no reply from ENDPOINT after N attempts
/// of T ms".
Error unreachableError(const GlobalOptions& options, int attempts);

}  // namespace runout::client
