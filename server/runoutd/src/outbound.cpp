#include "outbound.h"

#include <algorithm>

namespace runout::runoutd {

namespace {

/// What a zero-copy frame owns until ZeroMQ is done with it.
struct Held {
  std::string bytes;
  std::shared_ptr<std::atomic<std::int64_t>> peer;
  std::shared_ptr<std::atomic<std::int64_t>> total;
};

// Runs in a ZeroMQ I/O thread (or in ours when a send fails): only atomics and the frame's own memory.
void release(void* /*data*/, void* hint) {
  auto* held = static_cast<Held*>(hint);
  const auto n = static_cast<std::int64_t>(held->bytes.size());
  held->peer->fetch_sub(n);
  held->total->fetch_sub(n);
  delete held;
}

}  // namespace

std::int64_t OutboundLedger::queued(const std::string& peer) const {
  auto it = peers_.find(peer);
  return it == peers_.end() ? 0 : it->second->load();
}

std::size_t OutboundLedger::room(const std::string& peer) const {
  const auto mine = static_cast<std::int64_t>(per_peer_) - queued(peer);
  const auto all = static_cast<std::int64_t>(total_limit_) - queuedTotal();
  return static_cast<std::size_t>(std::max<std::int64_t>(0, std::min(mine, all)));
}

bool OutboundLedger::admits(const std::string& peer, std::size_t bytes) const { return bytes <= room(peer); }

zmq::message_t OutboundLedger::frame(const std::string& peer, std::string bytes) {
  auto& counter = peers_[peer];
  if (!counter) counter = std::make_shared<Counter>(0);
  const auto n = static_cast<std::int64_t>(bytes.size());
  counter->fetch_add(n);
  total_->fetch_add(n);
  auto* held = new Held{std::move(bytes), counter, total_};
  // An empty string's data() is a valid pointer; ZeroMQ takes the size 0 frame as is.
  return zmq::message_t(held->bytes.data(), held->bytes.size(), &release, held);
}

}  // namespace runout::runoutd
