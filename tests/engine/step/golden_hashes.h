// The stored golden hashes (FNV-1a 64 over the final state of each golden case, tests/engine/step/golden.h).
// A commit that changes one says why in its message; docs/engine.md ("Golden trajectories") lists them.
#pragma once

#include <cstdint>

namespace runout::engine {

inline constexpr std::uint64_t kVoronoiHash = 0x8cbf3cf6f18cd8dfull;
inline constexpr std::uint64_t kSphereHash = 0x4dca35dc4cba44d0ull;
inline constexpr std::uint64_t kSphereSleepHash = 0xb72787421d6f4f6cull;

}  // namespace runout::engine
