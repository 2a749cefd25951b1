#include "shared/analysis/profile.h"

#include <algorithm>
#include <cmath>

namespace runout::analysis {

DepositProfile depositProfile(const std::vector<double>& x, const std::vector<double>& y,
                              const std::vector<double>& z, const std::vector<double>& top_m,
                              double bin_width_m) {
  DepositProfile p;
  p.bin_width_m = bin_width_m;
  const std::size_t n = x.size();
  if (n == 0 || y.size() != n || z.size() != n || top_m.size() != n || !(bin_width_m > 0.0) ||
      !std::isfinite(bin_width_m))
    return p;
  std::vector<std::size_t> bin(n);
  std::size_t n_bins = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::hypot(x[i], y[i]);
    if (!std::isfinite(r)) return DepositProfile{{}, {}, {}, bin_width_m};
    bin[i] = static_cast<std::size_t>(std::floor(r / bin_width_m));
    n_bins = std::max(n_bins, bin[i] + 1);
  }
  p.r_m.resize(n_bins);
  p.h_m.assign(n_bins, 0.0);
  p.count.assign(n_bins, 0);
  for (std::size_t k = 0; k < n_bins; ++k) p.r_m[k] = (static_cast<double>(k) + 0.5) * bin_width_m;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = bin[i];
    const double top = z[i] + top_m[i];
    // The first grain sets the bin's height even if it is below zero (a grain partly under the floor).
    p.h_m[k] = p.count[k] == 0 ? top : std::max(p.h_m[k], top);
    ++p.count[k];
  }
  return p;
}

}  // namespace runout::analysis
