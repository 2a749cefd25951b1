// runoutd's transport and scheduler: the thread that owns both ZeroMQ sockets (the client ROUTER and the
// worker ROUTER) and runs one zmq::poll loop over them and a signal pipe. Requests go to the pure
// RequestHandler; jobs are claimed from the JobStore and run in runout-worker processes (fork+exec), which
// connect back to the worker ROUTER, report progress about once a second and their final summary.
// docs/server.md describes the behaviour (policies for cancel, worker death, shutdown and restart).
#pragma once

#include <memory>
#include <string>

#include "server/runoutd/options.h"
#include "shared/base/status.h"

namespace runout::runoutd {

class ServerImpl;

/// One runoutd instance.
class Server {
 public:
  /// Opens the store in options.data_dir (recovering jobs a previous server left RUNNING), binds the
  /// sockets and installs the SIGTERM/SIGINT/SIGCHLD handlers. Fails on a bad endpoint or a data
  /// directory that another runoutd holds.
  static Result<std::unique_ptr<Server>> create(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound client endpoint (ZMQ_LAST_ENDPOINT: the real port when --bind asked for port 0).
  std::string endpoint() const;

  /// Serves until SIGTERM or SIGINT, then shuts down: stops taking requests, kills the running workers
  /// and leaves their jobs to be requeued by the next start. Returns the process exit code.
  int run();

 private:
  explicit Server(std::unique_ptr<ServerImpl> impl);
  std::unique_ptr<ServerImpl> impl_;
};

}  // namespace runout::runoutd
