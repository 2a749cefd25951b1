// Replicates: runs of one configuration that differ only in their seed (Man et al. 2021 ran one column per
// point; a study with seeds measures the seed-to-seed spread instead of guessing it). Grouping and the
// per-point statistics; the fits over the point means and the bootstrap over replicates are in study.h.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace runout::analysis {

/// Mean and spread of one point's replicate values.
struct ReplicateStats {
  int n = 0;          ///< replicates (finite values)
  double mean = 0.0;  ///< arithmetic mean; NaN when n = 0
  double sd = 0.0;    ///< sample standard deviation (n - 1 in the denominator); NaN when n < 2
  double se = 0.0;    ///< standard error of the mean, sd / sqrt(n); NaN when n < 2 (no error bar)
  double min = 0.0;   ///< smallest value; NaN when n = 0
  double max = 0.0;   ///< largest value; NaN when n = 0
};

/// The statistics of `values`, non-finite ones skipped. One replicate has no error: sd and se are NaN
/// rather than 0, so a caller cannot mistake a single run for a perfectly reproducible one.
ReplicateStats replicateStats(const std::vector<double>& values);

/// Groups equal keys: one list of indices into `keys` per distinct key, groups in the order of each key's
/// first appearance and indices ascending within a group. The key is the caller's identity of a
/// configuration (the client uses the config without its seed; client/analyze.h).
std::vector<std::vector<std::size_t>> groupByKey(const std::vector<std::string>& keys);

}  // namespace runout::analysis
