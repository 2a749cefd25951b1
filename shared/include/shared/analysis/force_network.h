// Strong force network at the start of the collapse and the height h_s of the region it fills (Man et al.
// 2021, section 3 and figure 3(a)-(d); PHYSICS.md 5, "Strong force network"). Works on plain data (contact
// list and grain centres), not on the engine.
#pragma once

#include <string>
#include <vector>

namespace runout::analysis {

/// One contact force, as recorded by the engine. Several links may join the same grain pair (the feature
/// springs of two sphero-polyhedra: vertex-face, edge-edge, ...); strongForceNetwork merges them.
struct ForceLink {
  int i = 0;       ///< first grain (index into x, y, z)
  int j = 0;       ///< second grain; j < 0: a wall contact (floor -1, tube -2)
  double f_N = 0;  ///< magnitude of the contact force [N] (normal or total: one choice for all links)
};

/// How the layers and the cross-section are cut. Zeros select the defaults in terms of the grain size d.
struct StrongNetworkSettings {
  double layer_m = 0;  ///< layer thickness [m]; 0: d
  int sectors = 8;  ///< azimuthal sectors of the outer annulus; sector s: azimuth in [s, s+1) 2 pi / sectors
  double wall_band_m = 0;      ///< width of the outer annulus r >= R_i - wall_band_m [m]; 0: 1.5 d
  bool require_centre = true;  ///< a spanned layer must also reach the central disc r <= centre_radius_m
  double centre_radius_m = 0;  ///< radius of the central disc [m]; 0: d
};

/// The strong network and the heights the paper reads off it.
struct StrongNetwork {
  double mean_force_N = 0;        ///< <f> over the merged grain-grain links [N]
  int n_links = 0;                ///< merged grain-grain links with f > 0
  int n_walls = 0;                ///< wall links (j < 0) seen; never part of the network or of <f>
  int n_strong = 0;               ///< merged grain-grain links with f > <f>
  double h_s_m = 0;               ///< height of the fully occupied strong region [m] (paper fig. 3, red box)
  double strong_top_m = 0;        ///< highest centre z of any strong link [m] (paper fig. 3, blue line)
  std::vector<double> layer_z_m;  ///< bottom of each layer, k layer_m [m]
  std::vector<bool> layer_spanned;  ///< whether the strong links span layer k (definition below)
  bool ok = false;                  ///< false: bad input, or no grain-grain link with f > 0; see message
  std::string message;              ///< why it failed; empty when ok
};

/// Strong force network of one snapshot (the paper takes it "at the very beginning of the collapse").
///
/// Links: links with the same unordered grain pair {i, j}, j >= 0, are merged into one by summing f_N (exact
/// for the parallel normal forces of a face-face contact, an upper bound otherwise; a caller that has the
/// vector sum per pair passes one link per pair and the merge does nothing). Links with f_N <= 0 after the
/// merge are not contacts and are dropped. Wall links (j < 0) are counted in n_walls and otherwise ignored:
/// the paper draws the network as segments "linking the centroids of contacting particle pairs", and a wall
/// has no centroid; they are left out of <f> too, so that the floor's large contacts under a tall column do
/// not raise the threshold of the grain network they support.
///
/// Strong links: f > <f>, the mean over the merged grain-grain links (paper: "larger than the mean contact
/// force"). A strong link is the straight segment between the two grain centres.
///
/// Layers: z >= 0 is cut into layers [k layer_m, (k+1) layer_m), k = 0..K-1, up to the highest grain centre
/// of any grain-grain link. The part of a strong link inside layer k is the part of its segment with z in
/// that layer (a horizontal link lies in the one layer that holds its z). Layer k is spanned when those
/// parts, projected onto the horizontal plane, together
///  - touch every one of the `sectors` azimuthal sectors within the outer annulus r >= R_i - wall_band_m
///    (a part touches sector s when some point of it has r >= R_i - wall_band_m and azimuth in sector s), and
///  - when require_centre, come within centre_radius_m of the axis.
/// That is "the strong force network occupies the whole cross-section" at the resolution of one grain: it
/// reaches the confining wall in every direction and passes through the middle. A ring of strong links along
/// the wall alone, or strong links on one side only (the paper's small columns), does not span. We chose
/// coverage over a connected-cluster criterion because links that cross a layer boundary are cut in two
/// there, so a cluster test within one layer would depend on where the boundaries fall; coverage of a
/// fixed partition does not.
///
/// Heights: h_s = min((k+1) layer_m, strong_top_m) for the highest k such that layers 0..k are all spanned,
/// and 0 when layer 0 is not (a spanned layer above an unspanned one does not count: the paper's region
/// starts on the floor). x, y, z: grain centres [m], the column axis at x = y = 0; R_i_m: column radius [m];
/// d_m: grain size [m]. R_i_m > 0, d_m > 0, sectors >= 1, every index in range.
StrongNetwork strongForceNetwork(const std::vector<ForceLink>& links, const std::vector<double>& x,
                                 const std::vector<double>& y, const std::vector<double>& z, double R_i_m,
                                 double d_m, const StrongNetworkSettings& settings = {});

}  // namespace runout::analysis
