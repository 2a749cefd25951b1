#include "watchers.h"

namespace runout::runoutd {

namespace {

Error limitError(const std::string& what, std::size_t limit, const char* flag) {
  return Error{ErrorCode::kLimitExceeded,
               what + " already has " + std::to_string(limit) + " watches, the limit (" + flag +
                   "); end some (close their connections) or poll with status",
               "/job_id"};
}

}  // namespace

Result<std::uint64_t> WatcherRegistry::add(Watcher w) {
  if (auto it = by_peer_.find(w.routing_id); it != by_peer_.end()) {
    for (std::uint64_t id : it->second) {
      const Watcher& old = by_id_.at(id);
      if (old.job_id == w.job_id && old.request_id == w.request_id) return id;  // a retried watch
    }
  }
  if (by_id_.size() >= limits_.total) return limitError("the server", limits_.total, "--max-watchers");
  if (ofUser(w.user) >= limits_.per_user) {
    return limitError("user " + w.user, limits_.per_user, "--max-watchers-per-user");
  }
  if (auto it = by_job_.find(w.job_id); it != by_job_.end() && it->second.size() >= limits_.per_job) {
    return limitError("job " + w.job_id, limits_.per_job, "--max-watchers-per-job");
  }
  const std::uint64_t id = next_id_++;
  by_job_[w.job_id].insert(id);
  by_peer_[w.routing_id].insert(id);
  ++per_user_[w.user];
  by_id_.emplace(id, std::move(w));
  return id;
}

std::vector<std::uint64_t> WatcherRegistry::ofJob(const std::string& job_id) const {
  auto it = by_job_.find(job_id);
  if (it == by_job_.end()) return {};
  return {it->second.begin(), it->second.end()};
}

const Watcher* WatcherRegistry::find(std::uint64_t id) const {
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : &it->second;
}

std::size_t WatcherRegistry::ofUser(const std::string& user) const {
  auto it = per_user_.find(user);
  return it == per_user_.end() ? 0 : it->second;
}

void WatcherRegistry::remove(std::uint64_t id) {
  auto it = by_id_.find(id);
  if (it == by_id_.end()) return;
  const Watcher& w = it->second;
  auto unindex = [id](auto& index, const std::string& key) {
    auto set = index.find(key);
    if (set == index.end()) return;
    set->second.erase(id);
    if (set->second.empty()) index.erase(set);
  };
  unindex(by_job_, w.job_id);
  unindex(by_peer_, w.routing_id);
  if (auto u = per_user_.find(w.user); u != per_user_.end() && --u->second == 0) per_user_.erase(u);
  by_id_.erase(it);
}

void WatcherRegistry::removeJob(const std::string& job_id) {
  for (std::uint64_t id : ofJob(job_id)) remove(id);
}

void WatcherRegistry::removePeer(const std::string& routing_id) {
  auto it = by_peer_.find(routing_id);
  if (it == by_peer_.end()) return;
  const std::vector<std::uint64_t> ids(it->second.begin(), it->second.end());
  for (std::uint64_t id : ids) remove(id);
}

}  // namespace runout::runoutd
