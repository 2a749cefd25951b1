// Giving a scratch vector's memory back. clear() keeps the capacity, which is what a per-step buffer
// wants; a buffer used only while the lists are rebuilt (every ~10^2 steps) would hold its peak size for
// the whole run, per feature pair, for nothing: the rebuild's scratch was most of the memory per grain
// (docs/engine.md section 17). One allocation per rebuild is the price (rejected: shrink_to_fit, which
// the standard lets an implementation ignore).
#pragma once

#include <vector>

namespace runout::engine {

/// Free the heap block of `v` (size and capacity 0 after).
template <class T>
void release(std::vector<T>& v) {
  std::vector<T>().swap(v);
}

}  // namespace runout::engine
