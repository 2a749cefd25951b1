// Damping slot: the normal dashpot. Its coefficient is computed here and nowhere else (coefficient), and
// the force it adds to the spring is force(). docs/engine.md, section 5 ("damping coefficient").
#pragma once

#include <algorithm>
#include <cmath>

#include "contact/law/geometry.h"
#include "engine/contact/contact_law.h"

namespace runout::engine::law {

/// Viscous normal dashpot F_d = g_n v_n with the per-pair normalisation of the coefficient and the
/// first-step weighting.
struct ViscousDamping {
  /// g_n [kg/s] of each of `springs` simultaneous contact points of one pair of bodies with reduced mass
  /// m_eff [kg] (a wall is infinitely heavy: m_eff is the grain's mass). The s springs act as one spring
  /// of stiffness s k_n, whose critical damping is 2 sqrt(s k_n m_eff); each takes 1/s of it, so the
  /// pair rebounds with the requested restitution whatever the number of touching features.
  static double coefficient(const ContactMaterial& m, double m_eff, int springs) {
    return 2.0 * m.zeta * std::sqrt(m.k_n * m_eff / springs);
  }

  /// The dashpot force along n that the law subtracts from the spring [N]: g_n v_n (v_n > 0: separating).
  /// On its first step a contact has existed only for about overlap / |v_n| of the step, but an explicit
  /// scheme applies its dashpot for the whole step: with strong damping (e = 0.1 needs zeta = 1.24) that
  /// first-order error alone moved the rebound by up to -10 % at dt = 0.05 sqrt(m/k), depending on where
  /// in the step the grains met. The dashpot of the first step is therefore weighted by the fraction of
  /// the step spent in contact.
  static double force(double g_n, double vn, const ContactGeom& g, double dt, bool first_step) {
    if (first_step && vn < 0.0) g_n *= std::min(1.0, g.overlap / (-vn * dt));
    return g_n * vn;
  }
};

}  // namespace runout::engine::law
