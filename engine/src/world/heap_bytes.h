// What a container holds on the heap, for Solver::memoryUse (docs/engine.md 17, "Memory per grain"):
// capacity x element size and the number of heap blocks. The allocator adds a header and rounding per
// block (16 B and up to 15 B with glibc), which the RSS sees and these bytes do not; the block count says
// how much of that to expect.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "engine/world/memory.h"

namespace runout::engine {

struct HeapBytes {
  std::size_t bytes = 0;
  std::size_t blocks = 0;

  template <class T>
  HeapBytes& add(const std::vector<T>& v) {
    bytes += v.capacity() * sizeof(T);
    blocks += v.capacity() > 0 ? 1 : 0;
    return *this;
  }
  template <class T>
  HeapBytes& add(const std::vector<std::vector<T>>& v) {
    bytes += v.capacity() * sizeof(std::vector<T>);
    blocks += v.capacity() > 0 ? 1 : 0;
    for (const std::vector<T>& e : v) add(e);
    return *this;
  }
  template <class T, std::size_t N>
  HeapBytes& add(const std::array<std::vector<T>, N>& a) {
    for (const std::vector<T>& e : a) add(e);
    return *this;
  }
  template <class T, class... Rest>
  HeapBytes& add(const T& first, const Rest&... rest) {
    add(first);
    return add(rest...);
  }
};

/// Appends `h` to `out` as the item `name`.
inline void addItem(std::vector<MemoryItem>& out, const char* name, const HeapBytes& h) {
  out.push_back({name, h.bytes, h.blocks});
}

}  // namespace runout::engine
