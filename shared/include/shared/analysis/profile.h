// Deposit profile h(r) of a pile (PHYSICS.md 5, "Also expected by users"). Works on plain data (grain
// centres and their heights above the centre), not on the engine.
#pragma once

#include <vector>

namespace runout::analysis {

/// Height of the deposit surface on annular bins around the column axis.
struct DepositProfile {
  std::vector<double> r_m;  ///< bin centres (k + 1/2) dr [m]
  std::vector<double> h_m;  ///< height of the deposit surface in the bin [m]; 0 for an empty bin
  std::vector<int> count;   ///< grains whose centre falls in the bin
  double bin_width_m = 0;   ///< dr [m]
};

/// Annular bins of width dr = bin_width_m from the axis (x = y = 0): grain i falls in bin
/// k = floor(r_i / dr), r_i = sqrt(x_i^2 + y_i^2) its centre's horizontal distance, and
/// h(r_k) = max over the grains in bin k of (z_i + top_i) [m], with top_i the height of grain i's top above
/// its centre [m] (its bounding radius, or the highest world vertex plus sphero-radius for a polyhedron).
/// Bins run from the axis to the outermost grain's bin; empty bins have h = 0. The surface is the top of the
/// highest grain over the bin's centres, not an area-weighted mean: one loose grain on a bare floor shows
/// up at its own height, which is what a laser profile of the pile would see. x, y, z, top_m: one entry per
/// grain [m]; bin_width_m > 0. Empty input, different sizes or bin_width_m <= 0 give an empty profile
/// (with bin_width_m still recorded).
DepositProfile depositProfile(const std::vector<double>& x, const std::vector<double>& y,
                              const std::vector<double>& z, const std::vector<double>& top_m,
                              double bin_width_m);

}  // namespace runout::analysis
