// runoutd's ZAP handler (ZeroMQ RFC 27): the thread that answers libzmq's authentication requests for
// the CURVE client socket, mapping each client public key to a user of the users file. Internal to
// runoutd (server/runoutd/src only).
//
// Why a thread of our own and why it must run before any CURVE socket binds: libzmq asks whatever REP
// socket is bound at inproc://zeromq.zap.01 in the socket's context, and when nothing is bound there a
// CURVE server accepts every client key (measured: service.md Appendix A.2). So start() binds the
// handler first and the transport binds the CURVE socket after it; the handler stays bound until the
// client socket is closed (ServerImpl declares it before the sockets, so it is destroyed after them).
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "server/runoutd/users_file.h"

namespace runout::runoutd {

/// The ZAP domain runoutd sets on its client socket.
inline constexpr const char* kZapDomain = "runout";
/// The ZAP domain of the worker channel when remote workers authenticate (remote.worker_keys): one
/// handler answers both sockets (libzmq asks the one REP socket bound at inproc://zeromq.zap.01).
inline constexpr const char* kWorkerZapDomain = "runout-workers";

class ZapHandler {
 public:
  /// Loads `users_path` (an error when it does not parse: the server must not start half-configured);
  /// empty: no client keys (only the worker channel authenticates). `worker_keys`: the Z85 public keys
  /// accepted in kWorkerZapDomain (ZAP user id "worker:" + the key's first 8 characters).
  static Result<std::unique_ptr<ZapHandler>> create(zmq::context_t& ctx, std::string users_path,
                                                    std::vector<std::string> worker_keys = {});
  ~ZapHandler();
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

  /// Reload the users file at the next chance (SIGHUP). The handler also reloads by itself when the
  /// file's mtime or size changes (checked about once a second). A file that no longer parses keeps the
  /// previous table (and says so on stderr).
  void requestReload() { reload_requested_ = true; }

  /// The user's role in the current table; nullopt when the user has no key any more (a connection
  /// made before the key was removed is then refused request by request).
  std::optional<Role> roleOf(const std::string& user) const;

  /// Handshakes refused since the start (unknown keys, other mechanisms).
  std::uint64_t refused() const { return refused_; }

 private:
  ZapHandler(zmq::context_t& ctx, std::string users_path, UsersTable table);
  void loop();
  void answer(std::vector<zmq::message_t>& request);
  void maybeReload(bool forced);

  std::string users_path_;
  std::set<std::string> worker_keys_;  // fixed at start (the --config file is read once)
  mutable std::mutex mutex_;           // guards table_ (read by the poll-loop thread, replaced by this one)
  UsersTable table_;
  std::int64_t file_stamp_ = 0;  // mtime [ns] xor size of the loaded file
  zmq::socket_t socket_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> reload_requested_{false};
  std::atomic<std::uint64_t> refused_{0};
  std::uint64_t logged_ = 0;  // refusals written to stderr (bounded: a key-guessing client cannot fill logs)
  std::thread thread_;
};

}  // namespace runout::runoutd
