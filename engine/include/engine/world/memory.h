// What a solver and its world hold on the heap, per component (Solver::memoryUse; docs/engine.md 17,
// "Memory per grain"). Its own header, below the solver's, so that the layers that account for their own
// containers (broad, contact, step: engine/src/world/heap_bytes.h) need not include the solver's header,
// which sits above them (deploy/check_includes.sh).
#pragma once

#include <cstddef>
#include <string>

namespace runout::engine {

/// One component of the heap a solver and its world hold (Solver::memoryUse): the capacity x element size
/// of its containers and the number of heap blocks they take (each costs the allocator a header and
/// rounding on top, which the process RSS sees and `bytes` does not).
struct MemoryItem {
  std::string name;
  std::size_t bytes = 0;
  std::size_t blocks = 0;
};

}  // namespace runout::engine
