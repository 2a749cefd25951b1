// Rolling slot (spheres): an elastic-plastic spring on the relative rotation, capped at mu_roll R_eff F_n.
// Its history slice is theta [rad]. docs/engine.md, section 5.
#pragma once

#include <cmath>

#include "engine/contact/contact_law.h"

namespace runout::engine::law {

/// k_r = k_t R_eff^2, |M| <= mu_roll R_eff F_n. It acts on the whole relative rotation, rolling and
/// twisting (spin about n) alike: without the twisting part, spheres knocked into spin about the vertical
/// keep spinning on the floor forever and the pile never reaches the kinetic-energy stop threshold
/// (measured on the example sphere column).
struct ElasticPlasticRolling {
  /// Whether the slot acts for this material at all (mu_roll = 0: off, no history kept).
  static bool active(const ContactMaterial& m) { return m.mu_roll > 0.0; }
  /// Torque on A [N m] (B gets its negative); wrel = omega_A - omega_B [1/s].
  static Vec3 torque(const ContactMaterial& m, double r_eff, double fn, const Vec3& wrel, double dt,
                     Vec3& theta) {
    const double k_r = m.k_t * r_eff * r_eff;
    theta += wrel * dt;
    Vec3 t = -k_r * theta;
    const double cap = m.mu_roll * r_eff * fn;
    const double t2 = t.squaredNorm();
    if (t2 > cap * cap) {
      t *= cap / std::sqrt(t2);
      theta = k_r > 0.0 ? Vec3(-t / k_r) : Vec3::Zero();
    }
    return t;
  }
  /// Energy stored in the spring [J].
  static double energy(const ContactMaterial& m, double r_eff, const Vec3& theta) {
    return active(m) ? 0.5 * m.k_t * r_eff * r_eff * theta.squaredNorm() : 0.0;
  }
};

}  // namespace runout::engine::law
