#include "peers.h"

#include <iterator>

namespace runout::runoutd {

bool PeerTable::touch(const std::string& routing_id, Clock::time_point now) {
  if (auto it = by_id_.find(routing_id); it != by_id_.end()) {
    it->second.last_seen = now;
    order_.splice(order_.end(), order_, it->second.pos);
    return true;
  }
  if (by_id_.size() >= max_) return false;
  order_.push_back(routing_id);
  by_id_.emplace(routing_id, Entry{now, std::prev(order_.end())});
  return true;
}

std::vector<std::string> PeerTable::expire(Clock::time_point now,
                                           const std::function<bool(const std::string&)>& keep) {
  std::vector<std::string> gone;
  // Each kept peer moves to the back with a fresh time, so one call looks at each peer at most once.
  for (std::size_t looked = 0, n = order_.size(); looked < n && !order_.empty(); ++looked) {
    const std::string id = order_.front();
    Entry& e = by_id_.at(id);
    if (now - e.last_seen < idle_) break;
    if (keep(id)) {
      touch(id, now);
      continue;
    }
    order_.pop_front();
    by_id_.erase(id);
    gone.push_back(id);
  }
  return gone;
}

void PeerTable::remove(const std::string& routing_id) {
  auto it = by_id_.find(routing_id);
  if (it == by_id_.end()) return;
  order_.erase(it->second.pos);
  by_id_.erase(it);
}

}  // namespace runout::runoutd
