// The stored golden hashes (FNV-1a 64 over the final state of each golden case, tests/engine/step/golden.h).
// A commit that changes one says why in its message; docs/engine.md ("Golden trajectories") lists them.
#pragma once

#include <cstdint>

namespace runout::engine {

inline constexpr std::uint64_t kVoronoiHash = 0x8cbf3cf6f18cd8dfull;
inline constexpr std::uint64_t kSphereHash = 0xef8b453d0cb5a7e3ull;
inline constexpr std::uint64_t kSphereSleepHash = 0x048e58a2e94fbcaaull;
/// The Voronoi golden column under contact_model patch (golden.h goldenVoronoiPatch). Taken at main
/// 8a68059 as 0xb6b0b96fbc0c2373 (branch patch-clip); changed by the zero-line pull (merge fd219e5,
/// docs/patch-contacts.md 11), which adds a force wherever the no-tension clip cuts a patch; the
/// closed-form patch tests (restitution, incline, at rest, twist, the strip's energy gradient) hold.
inline constexpr std::uint64_t kVoronoiPatchHash = 0x9aef4098e9d9576dull;

}  // namespace runout::engine
