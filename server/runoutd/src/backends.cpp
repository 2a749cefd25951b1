// makeBackend (backend.h): the one place that knows every backend.
#include <unistd.h>

#include "backend.h"
#include "local_backend.h"
#include "remote_backend.h"
#include "slurm_backend.h"

namespace runout::runoutd {

Result<std::unique_ptr<Backend>> makeBackend(const ServerOptions& options) {
  if (options.backend == "local") return std::unique_ptr<Backend>(new LocalBackend(options.jobs));
  if (options.backend == "slurm") {
    return std::unique_ptr<Backend>(new SlurmBackend(options.slurm));
  }
  if (options.backend == "remote") {
    return std::unique_ptr<Backend>(new RemoteBackend(options.remote, options.progress_interval_s));
  }
  return Error{ErrorCode::kInvalidArgument, "unknown backend " + options.backend + " (local, slurm, remote)",
               ""};
}

}  // namespace runout::runoutd
