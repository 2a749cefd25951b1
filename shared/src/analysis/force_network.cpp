#include "shared/analysis/force_network.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>

namespace runout::analysis {
namespace {

struct Pair {
  int a = 0, b = 0;  // a < b
  double f = 0.0;
};

// What the strong links have touched in one layer.
struct Coverage {
  std::vector<char> sector;
  bool centre = false;
};

struct Geometry {
  double r_band = 0.0;    // inner radius of the outer annulus [m]
  double r_centre = 0.0;  // radius of the central disc [m]
  int sectors = 1;
};

int sectorOf(double theta, int sectors) {
  const double w = 2.0 * std::numbers::pi / sectors;
  const long long s = static_cast<long long>(std::floor(theta / w));
  return static_cast<int>(((s % sectors) + sectors) % sectors);
}

// Marks what the horizontal segment (ax, ay) -> (bx, by) touches.
void cover(double ax, double ay, double bx, double by, const Geometry& g, Coverage& c) {
  const double ex = bx - ax, ey = by - ay;
  const double ee = ex * ex + ey * ey;
  // Central disc: distance from the axis to the segment.
  double s_near = ee > 0.0 ? std::clamp(-(ax * ex + ay * ey) / ee, 0.0, 1.0) : 0.0;
  if (std::hypot(ax + s_near * ex, ay + s_near * ey) <= g.r_centre) c.centre = true;
  // Outer annulus: the parameter intervals with |a + s e| >= r_band, at most two.
  auto markArc = [&](double s0, double s1) {
    const double ux = ax + s0 * ex, uy = ay + s0 * ey, vx = ax + s1 * ex, vy = ay + s1 * ey;
    const double tu = std::atan2(uy, ux);
    // The sub-segment stays outside the disc r < r_band (r_band > 0), so it misses the axis and its azimuth
    // changes monotonically by less than pi: the signed sweep from u to v.
    const double sweep = std::atan2(ux * vy - uy * vx, ux * vx + uy * vy);
    const double lo = std::min(tu, tu + sweep), hi = std::max(tu, tu + sweep);
    const double w = 2.0 * std::numbers::pi / g.sectors;
    const long long k0 = static_cast<long long>(std::floor(lo / w)),
                    k1 = static_cast<long long>(std::floor(hi / w));
    for (long long k = k0; k <= k1 && k - k0 < g.sectors; ++k)
      c.sector[static_cast<std::size_t>(((k % g.sectors) + g.sectors) % g.sectors)] = 1;
  };
  const double rb2 = g.r_band * g.r_band;
  if (!(ee > 1e-30 * (rb2 + ax * ax + ay * ay))) {  // a vertical link: one point
    if (ax * ax + ay * ay >= rb2)
      c.sector[static_cast<std::size_t>(sectorOf(std::atan2(ay, ax), g.sectors))] = 1;
    return;
  }
  // |a + s e|^2 - r_band^2 = ee s^2 + 2 p s + q
  const double p = ax * ex + ay * ey, q = ax * ax + ay * ay - rb2;
  const double disc = p * p - ee * q;
  if (disc <= 0.0) {
    markArc(0.0, 1.0);
    return;
  }
  const double sq = std::sqrt(disc);
  const double s1 = (-p - sq) / ee, s2 = (-p + sq) / ee;
  if (s1 > 0.0) markArc(0.0, std::min(s1, 1.0));
  if (s2 < 1.0) markArc(std::max(s2, 0.0), 1.0);
}

}  // namespace

StrongNetwork strongForceNetwork(const std::vector<ForceLink>& links, const std::vector<double>& x,
                                 const std::vector<double>& y, const std::vector<double>& z, double R_i_m,
                                 double d_m, const StrongNetworkSettings& settings) {
  StrongNetwork out;
  const int n = static_cast<int>(x.size());
  if (y.size() != x.size() || z.size() != x.size()) {
    out.message = "x, y and z differ in size";
    return out;
  }
  if (!(R_i_m > 0.0) || !(d_m > 0.0) || settings.sectors < 1 || settings.layer_m < 0.0 ||
      settings.wall_band_m < 0.0 || settings.centre_radius_m < 0.0) {
    out.message = "needs R_i > 0, d > 0, sectors >= 1 and non-negative lengths in the settings";
    return out;
  }
  std::vector<Pair> pairs;
  pairs.reserve(links.size());
  for (const ForceLink& l : links) {
    if (l.i < 0 || l.i >= n || l.j >= n || l.i == l.j || !std::isfinite(l.f_N)) {
      out.message = "link with a grain index out of range, i == j, or a non-finite force";
      return out;
    }
    if (l.j < 0) {
      ++out.n_walls;
      continue;
    }
    pairs.push_back({std::min(l.i, l.j), std::max(l.i, l.j), l.f_N});
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& p, const Pair& q) { return std::tie(p.a, p.b) < std::tie(q.a, q.b); });
  std::vector<Pair> merged;
  for (const Pair& p : pairs) {
    if (!merged.empty() && merged.back().a == p.a && merged.back().b == p.b)
      merged.back().f += p.f;
    else
      merged.push_back(p);
  }
  std::erase_if(merged, [](const Pair& p) { return !(p.f > 0.0); });
  out.n_links = static_cast<int>(merged.size());
  if (merged.empty()) {
    out.message = "no grain-grain contact with a positive force";
    return out;
  }
  double sum = 0.0, z_top = 0.0;
  for (const Pair& p : merged) {
    sum += p.f;
    z_top = std::max({z_top, z[static_cast<std::size_t>(p.a)], z[static_cast<std::size_t>(p.b)]});
  }
  out.mean_force_N = sum / static_cast<double>(merged.size());

  const double layer = settings.layer_m > 0.0 ? settings.layer_m : d_m;
  Geometry g;
  g.sectors = settings.sectors;
  // A positive floor on r_band keeps every annulus piece off the axis (see cover()); for a column thinner
  // than the band the annulus is then the whole disc less a point.
  g.r_band = std::max(R_i_m - (settings.wall_band_m > 0.0 ? settings.wall_band_m : 1.5 * d_m), 1e-9 * d_m);
  g.r_centre =
      settings.require_centre ? (settings.centre_radius_m > 0.0 ? settings.centre_radius_m : d_m) : -1.0;
  const int K = std::max(1, static_cast<int>(std::ceil(z_top / layer)));
  std::vector<Coverage> cov(static_cast<std::size_t>(K));
  for (Coverage& c : cov) c.sector.assign(static_cast<std::size_t>(g.sectors), 0);

  for (const Pair& p : merged) {
    if (!(p.f > out.mean_force_N)) continue;
    ++out.n_strong;
    const auto a = static_cast<std::size_t>(p.a), b = static_cast<std::size_t>(p.b);
    const double za = z[a], zb = z[b], dz = zb - za;
    out.strong_top_m = std::max({out.strong_top_m, za, zb});
    const double zlo = std::min(za, zb), zhi = std::max(za, zb);
    if (zhi < 0.0) continue;
    const int k0 = std::max(0, static_cast<int>(std::floor(zlo / layer)));
    const int k1 = std::min(K - 1, static_cast<int>(std::floor(zhi / layer)));
    for (int k = k0; k <= k1; ++k) {
      const double z0 = k * layer, z1 = (k + 1) * layer;
      double t0 = 0.0, t1 = 1.0;
      if (std::abs(dz) > 1e-12 * layer) {
        t0 = std::clamp((z0 - za) / dz, 0.0, 1.0);
        t1 = std::clamp((z1 - za) / dz, 0.0, 1.0);
        if (t0 > t1) std::swap(t0, t1);
        if (!(t1 > t0)) continue;  // touches the layer in one boundary point only
      }
      const double ex = x[b] - x[a], ey = y[b] - y[a];
      cover(x[a] + t0 * ex, y[a] + t0 * ey, x[a] + t1 * ex, y[a] + t1 * ey, g,
            cov[static_cast<std::size_t>(k)]);
    }
  }

  out.layer_z_m.resize(static_cast<std::size_t>(K));
  out.layer_spanned.resize(static_cast<std::size_t>(K));
  bool contiguous = true;
  for (int k = 0; k < K; ++k) {
    const Coverage& c = cov[static_cast<std::size_t>(k)];
    const bool spanned = (!settings.require_centre || c.centre) &&
                         std::all_of(c.sector.begin(), c.sector.end(), [](char s) { return s != 0; });
    out.layer_z_m[static_cast<std::size_t>(k)] = k * layer;
    out.layer_spanned[static_cast<std::size_t>(k)] = spanned;
    contiguous = contiguous && spanned;
    if (contiguous) out.h_s_m = std::min((k + 1) * layer, out.strong_top_m);
  }
  out.ok = true;
  return out;
}

}  // namespace runout::analysis
