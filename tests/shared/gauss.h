// A portable standard normal for the analysis tests' planted noise: Box-Muller on the 53-bit uniform of
// mt19937_64, so a seed gives the same numbers on every platform (std::normal_distribution does not).
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace runout::analysis {

struct Gauss {
  std::mt19937_64 rng;
  explicit Gauss(std::uint64_t seed) : rng(seed) {}
  double uniform() { return static_cast<double>(rng() >> 11) * 0x1p-53; }
  double operator()() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
};

}  // namespace runout::analysis
