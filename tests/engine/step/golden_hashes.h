// The stored golden hashes (FNV-1a 64 over the final state of each golden case, tests/engine/step/golden.h).
// A commit that changes one says why in its message; docs/engine.md ("Golden trajectories") lists them.
#pragma once

#include <cstdint>

namespace runout::engine {

inline constexpr std::uint64_t kVoronoiHash = 0x8cbf3cf6f18cd8dfull;
inline constexpr std::uint64_t kSphereHash = 0xef8b453d0cb5a7e3ull;
inline constexpr std::uint64_t kSphereSleepHash = 0x048e58a2e94fbcaaull;
/// The Voronoi golden column under contact_model patch (golden.h goldenVoronoiPatch).
inline constexpr std::uint64_t kVoronoiPatchHash = 0xb6b0b96fbc0c2373ull;

}  // namespace runout::engine
