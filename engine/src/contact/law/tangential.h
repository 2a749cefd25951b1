// Tangential slot: a linear spring on the accumulated tangential displacement xi, capped by Coulomb
// friction. Its history slice is xi [m]. docs/engine.md, section 5.
#pragma once

#include <cmath>

#include "contact/law/geometry.h"
#include "engine/contact/contact_law.h"

namespace runout::engine::law {

/// F_t = -k_t xi, |F_t| <= mu F_n; at the cap xi is shortened to -F_t / k_t (sliding).
struct CoulombSpring {
  /// Tangential force on B [N], advancing xi by the tangential relative velocity vt [m/s] over dt.
  static Vec3 force(const ContactMaterial& m, const ContactGeom& g, const Vec3& vt, double fn, double dt,
                    Vec3& xi) {
    // Keep the history in the current tangent plane at its length (rotate, not just project, so the
    // stored elastic displacement does not shrink as the contact turns).
    const double xi_len2 = xi.squaredNorm();
    if (xi_len2 > 0.0) {
      Vec3 xt = xi - xi.dot(g.n) * g.n;
      const double xt2 = xt.squaredNorm();
      xi = xt2 > 1e-300 ? Vec3(xt * std::sqrt(xi_len2 / xt2)) : Vec3::Zero();
    }
    xi += vt * dt;
    Vec3 ft = -m.k_t * xi;
    const double cap = m.mu * fn;
    const double ft2 = ft.squaredNorm();
    if (ft2 > cap * cap) {
      ft *= cap / std::sqrt(ft2);
      xi = m.k_t > 0.0 ? Vec3(-ft / m.k_t) : Vec3::Zero();
    }
    return ft;
  }
  /// Energy stored in the spring [J].
  static double energy(const ContactMaterial& m, const Vec3& xi) { return 0.5 * m.k_t * xi.squaredNorm(); }
};

}  // namespace runout::engine::law
