// The key of a feature pair inside its grain pair: (type, local feature of A, local feature of B) packed
// into 64 bits, so the lists sort by it and the history merge is a linear walk.
#pragma once

#include <cstdint>

namespace runout::engine {

/// Local feature index bits in a key (2M features per grain).
inline constexpr int kFeatureLocalBits = 21;

/// Key of a feature pair; `type` is a FeaturePairType.
inline std::uint64_t featureKey(std::uint64_t type, int la, int lb) {
  return (type << (2 * kFeatureLocalBits)) | (static_cast<std::uint64_t>(la) << kFeatureLocalBits) |
         static_cast<std::uint64_t>(lb);
}

/// The FeaturePairType stored in a key.
inline std::uint8_t featureKeyType(std::uint64_t key) {
  return static_cast<std::uint8_t>(key >> (2 * kFeatureLocalBits));
}

}  // namespace runout::engine
