#include "shared/analysis/runout.h"

#include <algorithm>
#include <cmath>

namespace runout::analysis {

RunoutHistogram runoutHistogram(const std::vector<double>& radial_m, const RunoutSettings& s) {
  RunoutHistogram h;
  h.bin_width_m = s.bin_width_m;
  h.n_total = static_cast<int>(radial_m.size());
  if (radial_m.empty() || !(s.bin_width_m > 0.0)) return h;
  const double r_max = *std::max_element(radial_m.begin(), radial_m.end());
  const int nbins = static_cast<int>(std::floor(r_max / s.bin_width_m)) + 1;
  h.count.assign(nbins, 0);
  for (double r : radial_m) ++h.count[std::min(nbins - 1, static_cast<int>(std::floor(r / s.bin_width_m)))];
  h.r_m.resize(nbins);
  h.p_dm.resize(nbins);
  for (int k = 0; k < nbins; ++k) {
    h.r_m[k] = (k + 0.5) * s.bin_width_m;
    h.p_dm[k] = h.count[k] / (h.r_m[k] * h.n_total);
    h.p_max = std::max(h.p_max, h.p_dm[k]);
  }
  for (int k = nbins - 1; k >= 0; --k) {
    if (h.p_dm[k] >= s.threshold * h.p_max) {
      h.R_inf_m = h.r_m[k];
      break;
    }
  }
  return h;
}

double effectiveAspectRatio(double alpha, double mu_w, double mu_p, double beta) {
  return alpha / std::sqrt(mu_w + beta * mu_p);
}

}  // namespace runout::analysis
