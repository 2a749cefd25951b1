// The Slurm backend (backend.h, docs/server.md "Backends"): each attempt is one `sbatch` job running
// runout-worker on a compute node with the job's cores (--cpus-per-task) and a time limit from its
// estimate. The worker connects back over the worker channel (progress, final report, cancel) and writes
// its files into the attempt's folder under the data directory, which compute nodes must share
// (a cluster's /home or /scratch): result files of megabytes to gigabytes are written once where runoutd
// serves them, instead of being copied through the server. Internal to runoutd.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "backend.h"

namespace runout::runoutd {

/// Attempts as Slurm batch jobs: sbatch, squeue + scontrol (+ sacct) for their ends, scancel.
class SlurmBackend final : public Backend {
 public:
  explicit SlurmBackend(SlurmOptions options) : options_(std::move(options)) {}
  std::string_view name() const override { return "slurm"; }
  int slots() const override { return options_.max_jobs; }
  /// Writes the job script and the secret file (0600) into the attempt's folder and submits it;
  /// "slurm ID".
  Result<std::string> launch(const LaunchSpec& spec) override;
  /// scancel when the worker has not connected (it may still wait in Slurm's queue).
  void cancel(const std::string& identity, bool connected) override;
  /// scancel.
  void kill(const std::string& identity) override;
  /// At most every poll_interval_s: squeue for our jobs, scontrol (then sacct) for those that left it.
  std::vector<AttemptEnd> poll() override;
  /// scancel of every job still held (the store requeues them; their workers must not run on).
  void shutdown() override;

 private:
  struct Job {
    std::string identity;
    bool cancelled_by_us = false;
  };
  void scancel(const std::string& slurm_id);
  /// The end of a job that left squeue (or shows an end state there); nullopt while it still runs.
  std::optional<AttemptEnd> endOf(const std::string& slurm_id, const Job& job,
                                  const std::string& squeue_state);

  SlurmOptions options_;
  std::map<std::string, Job> jobs_;                    ///< by Slurm job id
  std::map<std::string, std::string> id_by_identity_;  ///< attempt -> Slurm job id
  std::chrono::steady_clock::time_point next_poll_{};
  std::set<std::string> unknown_states_logged_;
  bool squeue_failing_ = false;
};

}  // namespace runout::runoutd
