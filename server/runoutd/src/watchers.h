// The watches of runoutd's clients (PROTOCOL.md 5.6): who gets a job's events. Bounded per job, per user
// and in total, with O(1) insertion and removal by watch, by job (the job ended) and by client (its
// connection went away or idled out). Used from the poll-loop thread only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// A client that watches a job: its events go to this routing id with the watch's request_id.
struct Watcher {
  std::string routing_id;
  bool delimiter = false;  ///< a REQ client: echo the empty frame
  std::string request_id;
  std::string job_id;
  std::string user;
};

/// The limits of a WatcherRegistry.
struct WatcherLimits {
  std::size_t total = 10000;    ///< watches in all
  std::size_t per_user = 1000;  ///< watches of one user
  std::size_t per_job = 100;    ///< watches of one job
};

/// Every watch, indexed by id, job, client and user.
///
/// Why hash sets of ids and not one vector per job: a vector erased from the front (a dead watcher found
/// while sending) made one event cost O(watchers^2) (40,000 dead watchers froze the server for 23 s). The
/// hash indexes make every removal O(1); iteration order over a job's watchers is irrelevant (each gets
/// the same event).
class WatcherRegistry {
 public:
  explicit WatcherRegistry(WatcherLimits limits) : limits_(limits) {}

  /// Adds a watch, or a limit_exceeded error naming the limit (path /job_id). A client that watches the
  /// same job again with the same request_id replaces nothing and counts once.
  Result<std::uint64_t> add(Watcher w);

  /// The ids of a job's watches (a copy: the caller may remove while it sends).
  std::vector<std::uint64_t> ofJob(const std::string& job_id) const;

  /// One watch; nullptr when it was removed.
  const Watcher* find(std::uint64_t id) const;

  /// Removes one watch (no-op when absent).
  void remove(std::uint64_t id);
  /// Removes every watch of a job (it reached a terminal state).
  void removeJob(const std::string& job_id);
  /// Removes every watch of a client (its connection is gone or it idled out).
  void removePeer(const std::string& routing_id);

  /// Whether a client holds any watch.
  bool hasPeer(const std::string& routing_id) const { return by_peer_.count(routing_id) != 0; }

  std::size_t size() const { return by_id_.size(); }
  std::size_t ofUser(const std::string& user) const;

 private:
  WatcherLimits limits_;
  std::uint64_t next_id_ = 1;
  std::unordered_map<std::uint64_t, Watcher> by_id_;
  std::unordered_map<std::string, std::unordered_set<std::uint64_t>> by_job_;
  std::unordered_map<std::string, std::unordered_set<std::uint64_t>> by_peer_;
  std::unordered_map<std::string, std::size_t> per_user_;
};

}  // namespace runout::runoutd
