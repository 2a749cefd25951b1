#include "shared/analysis/replicates.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace runout::analysis {

ReplicateStats replicateStats(const std::vector<double>& values) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  ReplicateStats s;
  s.mean = s.sd = s.se = s.min = s.max = kNaN;
  double sum = 0.0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    ++s.n;
    sum += v;
    s.min = s.n == 1 ? v : std::min(s.min, v);
    s.max = s.n == 1 ? v : std::max(s.max, v);
  }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  if (s.n < 2) return s;
  // Two passes (sum of squared deviations about the mean), not sum(x^2) - n mean^2, which cancels for
  // replicates that agree to many digits.
  double q = 0.0;
  for (double v : values)
    if (std::isfinite(v)) q += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(q / (s.n - 1));
  s.se = s.sd / std::sqrt(static_cast<double>(s.n));
  return s;
}

std::vector<std::vector<std::size_t>> groupByKey(const std::vector<std::string>& keys) {
  std::vector<std::vector<std::size_t>> groups;
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    auto [it, fresh] = index.try_emplace(keys[i], groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(i);
  }
  return groups;
}

}  // namespace runout::analysis
