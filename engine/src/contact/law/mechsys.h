// The paper's engine conventions (MechSys, which ran the paper) as a contact law of its own: selected per
// material by ContactMaterial::conventions == LawConventions::kMechsys (config `conventions: "mechsys"`).
// docs/engine.md 11.1 states each choice with its formula; tests/engine/contact/law/test_mechsys.cpp pins
// each against it. What it reproduces, from MechSys's interacton source (CInteracton::UpdateParameters and
// _update_disp_calc_force, read, not run):
//   1. damping: Gn = 2 zeta sqrt(Kn m_eff) on every feature spring, zeta the linear (no cut-off) ratio
//      -ln e / sqrt(pi^2 + ln^2 e): a pair of s equal springs has damping ratio zeta sqrt(s);
//   2. stiffness: the pair value 2 Kn1 Kn2 / (Kn1 + Kn2) of the particle values (mechsysPairStiffness);
//   3. tangential history: xi += v_t dt, then projected onto the tangent plane (it shrinks as the contact
//      turns), capped at mu Kn delta / Kt (the elastic normal force, not the damped one).
// Why a law of its own and not flags in the runout slots: the runout law stays the expression it was (its
// golden bits and its speed), and the variant is readable in one place.
#pragma once

#include <algorithm>
#include <cmath>

#include "contact/law/geometry.h"
#include "contact/law/normal.h"
#include "contact/law/rolling.h"
#include "engine/contact/contact_law.h"

namespace runout::engine::law {

/// MechSys's pair value of a particle property: 2 a b / (a + b), i.e. twice ReducedValue(a, b) (0 when
/// either is 0). Equal particles give the particle value; docs/engine.md 11 once said a b / (a + b).
inline double mechsysPairValue(double a, double b) {
  const double p = a * b;
  return p > 0.0 ? 2.0 * p / (a + b) : 0.0;
}

/// Normal stiffness of a MechSys pair from the two particles' k_n [N/m].
inline double mechsysPairStiffness(double k1, double k2) { return mechsysPairValue(k1, k2); }

/// Damping slot: every feature spring gets the full coefficient, whatever the number of springs.
struct FullSpringDamping {
  /// g_n [kg/s] of each spring: 2 zeta sqrt(k_n m_eff), `springs` ignored (the MechSys convention).
  static double coefficient(const ContactMaterial& m, double m_eff, int /*springs*/) {
    return 2.0 * m.zeta * std::sqrt(m.k_n * m_eff);
  }
};

/// Tangential slot: the projected history of MechSys.
struct ProjectedCoulombSpring {
  /// Tangential force on B [N]: xi += vt dt, xi -= (xi . n) n, |xi| capped at mu fn_elastic / k_t.
  static Vec3 force(const ContactMaterial& m, const ContactGeom& g, const Vec3& vt, double fn_elastic,
                    double dt, Vec3& xi) {
    xi += vt * dt;
    xi -= xi.dot(g.n) * g.n;
    if (m.k_t > 0.0) {
      const double cap = m.mu * fn_elastic / m.k_t;
      const double len2 = xi.squaredNorm();
      if (len2 > cap * cap) xi *= cap / std::sqrt(len2);
    } else {
      xi.setZero();
    }
    return -m.k_t * xi;
  }
};

/// What MechsysLaw::force returns: law.h's LawForce, field for field (law.h includes this file, so it
/// cannot name LawForce here).
struct MechsysForce {
  Vec3 f;             ///< total contact force on B [N]
  double fn;          ///< normal force magnitude after the no-tension cut-off [N]
  double fn_elastic;  ///< the spring part k_n delta [N]
  Vec3 ft;            ///< tangential part of f [N]
};

/// The MechSys law, with the interface of ContactLawOf (law.h) so the dispatch there can call either.
struct MechsysLaw {
  using NormalSlot = HookeNormal;
  using RollingSlot = ElasticPlasticRolling;

  static double dampingCoefficient(const ContactMaterial& m, double m_eff, int springs) {
    return FullSpringDamping::coefficient(m, m_eff, springs);
  }

  /// MechSys's order: F = k delta n + F_t + g_n v_n n, then the normal part removed where it pulls; the
  /// tangential part is capped by the elastic normal force and kept when the normal part is cut. The
  /// first step's dashpot is weighted by the time in contact as in the runout law (ViscousDamping::force):
  /// a correction of the explicit scheme, not a convention, without which e depends on the entry phase.
  [[gnu::always_inline]] static MechsysForce force(const ContactMaterial& m, const ContactGeom& g,
                                                   const Vec3& vrel, double g_n, double dt, bool first_step,
                                                   Vec3& xi) {
    const double vn = vrel.dot(g.n);  // > 0: separating
    const double fn_el = HookeNormal::force(m, g);
    double gd = g_n;
    if (first_step && vn < 0.0) gd *= std::min(1.0, g.overlap / (-vn * dt));
    double fn = fn_el - gd * vn;
    if (fn < 0.0) fn = 0.0;  // no tension
    const Vec3 vt = vrel - vn * g.n;
    const Vec3 ft = ProjectedCoulombSpring::force(m, g, vt, fn_el, dt, xi);
    return {fn * g.n + ft, fn, fn_el, ft};
  }
};

}  // namespace runout::engine::law
