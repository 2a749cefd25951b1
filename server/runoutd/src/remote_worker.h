// The remote worker's entry point (remote_worker.cpp): `runout-worker --connect ENDPOINT ...` runs it.
// Internal to runout-worker.
#pragma once

namespace runout::runoutd {

/// Joins runoutd as a remote worker and serves it until SIGTERM/SIGINT; the exit status (2: bad
/// arguments or keys).
int remoteWorkerMain(int argc, char** argv);

}  // namespace runout::runoutd
