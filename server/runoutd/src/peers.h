// The client connections runoutd serves, by ZeroMQ routing id, with the time each was last heard from.
// A ROUTER cannot refuse or close a TCP connection, so the bound is on what the server keeps and answers
// for: a peer beyond --max-clients gets `unavailable` to every request until a slot frees; a peer silent
// for --client-idle-s that holds no watch is forgotten. Dead TCP connections are closed by ZeroMQ's
// heartbeats (ZMQ_HEARTBEAT_IVL / _TIMEOUT on the client socket). Used from the poll-loop thread only.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <list>
#include <string>
#include <unordered_map>
#include <vector>

namespace runout::runoutd {

/// Known client peers in least-recently-heard order: touch and remove are O(1), expiry O(expired).
class PeerTable {
 public:
  using Clock = std::chrono::steady_clock;

  /// At most `max_peers` at once; a peer silent for `idle` may be forgotten.
  PeerTable(std::size_t max_peers, std::chrono::milliseconds idle) : max_(max_peers), idle_(idle) {}

  /// A message from `routing_id` at `now`: true when the peer is (now) known, false when the table is
  /// full and the peer is new (answer it `unavailable`).
  bool touch(const std::string& routing_id, Clock::time_point now);

  /// Forgets the peers silent since before now - idle for which `keep` is false (a peer holding watches is
  /// kept: it waits for events, not silent by choice) and returns them. A kept one counts as heard now.
  std::vector<std::string> expire(Clock::time_point now, const std::function<bool(const std::string&)>& keep);

  /// Forgets one peer (its connection is gone).
  void remove(const std::string& routing_id);

  std::size_t size() const { return by_id_.size(); }
  std::size_t capacity() const { return max_; }

 private:
  struct Entry {
    Clock::time_point last_seen;
    std::list<std::string>::iterator pos;
  };
  std::size_t max_;
  std::chrono::milliseconds idle_;
  std::list<std::string> order_;  ///< least recently heard first
  std::unordered_map<std::string, Entry> by_id_;
};

}  // namespace runout::runoutd
