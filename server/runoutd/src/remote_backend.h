// The remote backend (backend.h, docs/server.md "Remote workers"): long-lived `runout-worker --connect`
// processes on other hosts join the worker channel, announce their cores and are handed attempts while
// the attempts' threads fit (jobs x threads <= cores on every worker). A worker that stays silent past
// the heartbeat timeout, leaves (bye), or stops listing an attempt it had taken, loses its attempts:
// they are reported lost, which requeues their jobs within --max-attempts; the store and the Scheduler
// never see a worker at all. Internal to runoutd.
//
// Why the server hands out work (the worker "pulls" by announcing free cores in hello and heartbeats)
// instead of workers asking for a job each: the server knows every worker's free cores, so one loop
// turn places a whole sweep without a round trip per job, and a lost assign is seen from the next
// heartbeat's list and sent again.
#pragma once

#include <chrono>
#include <deque>
#include <map>
#include <set>
#include <string>

#include "backend.h"

namespace runout::runoutd {

/// Attempts on remote workers of the worker channel.
class RemoteBackend final : public Backend {
 public:
  RemoteBackend(RemoteOptions options, double progress_interval_s)
      : options_(std::move(options)), progress_interval_s_(progress_interval_s) {}
  std::string_view name() const override { return "remote"; }
  /// The cores of the workers joined now (0 without any: jobs stay PENDING until one joins).
  int slots() const override;
  /// "jobs run on connected remote workers; 2 connected (6 cores)": slots() alone is 0 at the start.
  std::string capacity() const override;
  /// Queues the attempt for the next worker with room; "remote".
  Result<std::string> launch(const LaunchSpec& spec) override;
  /// An attempt no worker took yet ends at once (reported by the next poll); a taken one was told.
  void cancel(const std::string& identity, bool connected) override;
  /// Tells its worker to stop and ends it (its late messages are dropped: the attempt is gone).
  void kill(const std::string& identity) override;
  /// Places queued attempts, ends those of silent workers, resends assigns a worker never listed.
  std::vector<AttemptEnd> poll() override;
  /// Tells every worker to stop its attempts (the store requeues them).
  void shutdown() override;

  void attachChannel(ChannelSend send) override { send_ = std::move(send); }
  void onControl(const std::string& peer, const RemoteControl& msg) override;
  void heardFrom(const std::string& peer) override;
  std::optional<std::string> channelPeer(const std::string& identity) const override;
  void finished(const std::string& identity) override;
  bool uploads() const override { return true; }
  RemoteOptions remoteOptions() const override { return options_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct Worker {
    std::string session, secret, peer, name;
    int cores = 1;
    int used = 0;  ///< cores of the attempts it holds
    Clock::time_point last_heard;
    Clock::time_point paused_until;  ///< no assigns before (it rejected one: do not send it back at once)
    std::set<std::string> attempts;
  };
  struct Held {
    LaunchSpec spec;
    std::string config;  ///< the canonical config JSON, sent with the assign
    std::string worker;  ///< session of the worker holding it; empty: queued
    int threads = 0;     ///< cores it uses on that worker
    Clock::time_point assigned_at;
    bool seen = false;  ///< the worker listed it in a heartbeat (it has it)
  };
  void assign(Held& held, Worker& worker);
  void release(const std::string& identity);
  void loseWorker(Worker& worker, const std::string& reason);
  void sendCancel(const Held& held);
  Worker* byPeer(const std::string& peer);

  RemoteOptions options_;
  double progress_interval_s_;
  ChannelSend send_;
  std::map<std::string, Worker> workers_;  ///< by session id
  std::map<std::string, std::string> session_by_peer_;
  std::map<std::string, Held> held_;  ///< by attempt identity
  std::deque<std::string> queue_;     ///< attempts no worker holds, oldest first
  std::vector<AttemptEnd> ended_;
  std::uint64_t next_session_ = 1;
};

}  // namespace runout::runoutd
