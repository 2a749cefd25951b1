// What runoutd has queued for its clients and not yet written to their sockets, per client and in total
// [bytes]: credit-based flow control for replies (zguide ch.7, "Transferring Files"). Every outgoing
// frame is handed to ZeroMQ zero-copy with a free callback; ZeroMQ calls it (from its I/O thread) once
// the bytes are written to the TCP socket or dropped, which is when they stop counting. A reply that
// would pass a bound is not queued: a fetch chunk becomes an `unavailable` error ("read the chunks you
// asked for first"), an event is dropped (the client sees a seq gap, PROTOCOL.md 5.6).
//
// Why not ZMQ_SNDHWM alone: it counts messages, not bytes, so 300 unread 4 MiB chunks fitted under any
// useful HWM and took 1.46 GB. The HWM is still set, as a second bound on many small messages.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <zmq.hpp>

namespace runout::runoutd {

/// Bytes queued per peer and in total, counted up on send and down by ZeroMQ's free callback.
class OutboundLedger {
 public:
  /// At most `per_peer` bytes queued for one peer and `total` for all.
  OutboundLedger(std::size_t per_peer, std::size_t total)
      : per_peer_(per_peer), total_limit_(total), total_(std::make_shared<std::atomic<std::int64_t>>(0)) {}

  /// Whether `bytes` more may be queued for `peer` now.
  bool admits(const std::string& peer, std::size_t bytes) const;

  /// The room left for `peer` [bytes] (the smaller of its own and the total's).
  std::size_t room(const std::string& peer) const;

  /// A zero-copy frame holding `bytes`, counted for `peer` until ZeroMQ frees it.
  zmq::message_t frame(const std::string& peer, std::string bytes);

  /// Bytes queued for one peer, and in total.
  std::int64_t queued(const std::string& peer) const;
  std::int64_t queuedTotal() const { return total_->load(); }

  /// Drops the bookkeeping of a peer that is gone (frames still in flight keep their counter alive).
  void forget(const std::string& peer) { peers_.erase(peer); }

 private:
  using Counter = std::atomic<std::int64_t>;
  std::size_t per_peer_;
  std::size_t total_limit_;
  std::shared_ptr<Counter> total_;
  std::unordered_map<std::string, std::shared_ptr<Counter>> peers_;
};

}  // namespace runout::runoutd
