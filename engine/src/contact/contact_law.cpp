#include "engine/contact/contact_law.h"

#include <map>
#include <mutex>

namespace runout::engine {

double restitutionForDampingRatio(double zeta) {
  // Dimensionless: x'' + 2 zeta x' + x = 0, x(0) = 0, x'(0) = 1 (omega_0 = 1, v_0 = 1). The grain leaves
  // when the repulsive force x + 2 zeta x' reaches zero (cut-off) or the overlap x returns to zero.
  // Classical RK4 with h = 1e-4 and linear interpolation of the exit; error well below 1e-6 in e.
  const double h = 1e-4;
  double x = 0.0;
  double u = 1.0;
  auto acc = [zeta](double xx, double uu) { return -xx - 2.0 * zeta * uu; };
  for (int it = 0; it < 2000000; ++it) {
    const double k1x = u, k1u = acc(x, u);
    const double k2x = u + 0.5 * h * k1u, k2u = acc(x + 0.5 * h * k1x, u + 0.5 * h * k1u);
    const double k3x = u + 0.5 * h * k2u, k3u = acc(x + 0.5 * h * k2x, u + 0.5 * h * k2u);
    const double k4x = u + h * k3u, k4u = acc(x + h * k3x, u + h * k3u);
    const double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double un = u + h / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
    const double f0 = x + 2.0 * zeta * u;
    const double f1 = xn + 2.0 * zeta * un;
    if (it > 0 && (f1 <= 0.0 || xn <= 0.0)) {
      // Interpolate to the exit on whichever condition fired first.
      double w = 1.0;
      if (f1 <= 0.0 && f0 > f1) w = std::min(w, f0 / (f0 - f1));
      if (xn <= 0.0 && x > xn) w = std::min(w, x / (x - xn));
      return -(u + w * (un - u));
    }
    x = xn;
    u = un;
  }
  return 0.0;
}

double dampingRatioForRestitution(double e) {
  if (e >= 1.0) return 0.0;
  static std::mutex mutex;
  static std::map<double, double> cache;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(e);
    if (it != cache.end()) return it->second;
  }
  double lo = 0.0;
  double hi = 1.0;
  while (restitutionForDampingRatio(hi) > e && hi < 1e4) hi *= 2.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (restitutionForDampingRatio(mid) > e)
      lo = mid;
    else
      hi = mid;
  }
  const double zeta = 0.5 * (lo + hi);
  std::lock_guard<std::mutex> lock(mutex);
  cache[e] = zeta;
  return zeta;
}

}  // namespace runout::engine
