// The Slurm backend (backend.h, docs/server.md "Backends"): each attempt is one `sbatch` job running
// runout-worker on a compute node with the job's cores (--cpus-per-task) and a time limit from its
// estimate; a sweep's first attempts claimed together are one `sbatch --array`, task i running the i-th
// of them (the mapping is a `case` in the array's script). The worker connects back over the worker channel
// (progress, final report, cancel) and writes its files into the attempt's folder under the data directory,
// which compute nodes must share (a cluster's /home or /scratch): result files of megabytes to gigabytes are
// written once where runoutd serves them, instead of being copied through the server. Internal to runoutd.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "backend.h"

namespace runout::runoutd {

/// Attempts as Slurm batch jobs: sbatch, squeue + scontrol (+ sacct) for their ends, scancel.
class SlurmBackend final : public Backend {
 public:
  explicit SlurmBackend(SlurmOptions options) : options_(std::move(options)) {}
  std::string_view name() const override { return "slurm"; }
  int slots() const override { return options_.max_jobs; }
  std::string capacity() const override {
    return "up to " + std::to_string(options_.max_jobs) + " jobs submitted to Slurm at once";
  }
  /// Writes the job script and the secret file (0600) into the attempt's folder and submits it;
  /// "slurm ID".
  Result<std::string> launch(const LaunchSpec& spec) override;
  /// Groups of two or more specs with the same group and threads become one array job ("slurm A_i"
  /// for task i); the rest are launched alone.
  std::vector<Result<std::string>> launchMany(const std::vector<LaunchSpec>& specs) override;
  int submissionsPerTurn() const override { return 4; }
  /// scancel when the worker has not connected (it may still wait in Slurm's queue). Queued for the next
  /// poll(): a sweep's cancels of one turn become one scancel (of the whole array when every task of it
  /// still held is cancelled).
  void cancel(const std::string& identity, bool connected) override;
  /// scancel (at the next poll(), with the others of this turn).
  void kill(const std::string& identity) override;
  /// At most every poll_interval_s: squeue for our jobs, scontrol (then sacct) for those that left it.
  std::vector<AttemptEnd> poll() override;
  /// scancel of every job still held (the store requeues them; their workers must not run on).
  void shutdown() override;

 private:
  struct Job {
    std::string identity;
    bool cancelled_by_us = false;
    bool to_scancel = false;  ///< scancel at the next flush
    std::string array;        ///< the array job's id when this is one of its tasks; empty: a plain job
  };
  /// Writes the attempt's secret file (0600) and returns its path.
  Result<std::string> writeSecret(const LaunchSpec& spec);
  /// The shell command that runs the attempt's worker.
  std::string workerCommand(const LaunchSpec& spec, const std::string& secret_path) const;
  /// The sbatch options every submission has.
  std::vector<std::string> commonArgs(int threads, long minutes) const;
  /// Runs sbatch; the job id it printed.
  Result<std::string> submit(const std::vector<std::string>& argv);
  /// One array job for `specs` (two or more of one sweep, same threads).
  std::vector<Result<std::string>> launchArray(const std::vector<const LaunchSpec*>& specs);
  /// One scancel for every job marked to_scancel (an array as a whole when all of its held tasks are
  /// cancelled).
  void flushScancels();
  void scancel(const std::vector<std::string>& slurm_ids);
  /// The end of a job that left squeue (or shows an end state there); nullopt while it still runs.
  std::optional<AttemptEnd> endOf(const std::string& slurm_id, const Job& job,
                                  const std::string& squeue_state);

  SlurmOptions options_;
  std::map<std::string, Job> jobs_;                    ///< by Slurm job id ("124", or "123_4" for a task)
  std::map<std::string, std::string> id_by_identity_;  ///< attempt -> Slurm job id
  std::chrono::steady_clock::time_point next_poll_{};
  std::set<std::string> unknown_states_logged_;
  bool squeue_failing_ = false;
};

}  // namespace runout::runoutd
