// A contact law as a composition of four slots (normal, damping, tangential, rolling), each a small pure
// function of the contact geometry and its own history slice (law/normal.h, damping.h, tangential.h,
// rolling.h). The kernel (contact/kernel.h) applies `ContactLaw` to every contact, grain-grain and
// grain-wall alike, so a new law is a new composition here (or a new slot next to the others) and nothing
// else changes. Why templates and not virtual slots: the law runs in the innermost loop, a few 10^7 times
// a second; static slots inline to the hand-written expression, virtual calls would not.
#pragma once

#include "contact/law/damping.h"
#include "contact/law/geometry.h"
#include "contact/law/mechsys.h"
#include "contact/law/normal.h"
#include "contact/law/rolling.h"
#include "contact/law/tangential.h"

namespace runout::engine::law {

/// What a law returns for one contact point: the force on B (A gets its negative) and the parts the
/// energy account needs.
struct LawForce {
  Vec3 f;             ///< total contact force on B [N]
  double fn;          ///< normal force magnitude after the no-tension cut-off [N]
  double fn_elastic;  ///< the normal slot's spring part [N]
  Vec3 ft;            ///< tangential part of f [N]
};

/// The slots composed in the fixed order normal, damping (cut-off at no tension), tangential; rolling is
/// evaluated separately by the kernel because only sphere contacts carry its history.
template <class Normal, class Damping, class Tangential, class Rolling>
struct ContactLawOf {
  using NormalSlot = Normal;
  using DampingSlot = Damping;
  using TangentialSlot = Tangential;
  using RollingSlot = Rolling;

  /// Damping coefficient of each of `springs` simultaneous contact points [kg/s].
  static double dampingCoefficient(const ContactMaterial& m, double m_eff, int springs) {
    return Damping::coefficient(m, m_eff, springs);
  }

  /// Force of one contact point. `vrel`: velocity of B's material point relative to A's [m/s]; `g_n`
  /// from dampingCoefficient; `first_step`: the contact began during this step; `xi`: the tangential
  /// history slice.
  [[gnu::always_inline]] static LawForce force(const ContactMaterial& m, const ContactGeom& g,
                                               const Vec3& vrel, double g_n, double dt, bool first_step,
                                               Vec3& xi) {
    const double vn = vrel.dot(g.n);  // > 0: separating
    const double fn_el = Normal::force(m, g);
    double fn = fn_el - Damping::force(g_n, vn, g, dt, first_step);
    if (fn < 0.0) fn = 0.0;  // no tension
    const Vec3 vt = vrel - vn * g.n;
    const Vec3 ft = Tangential::force(m, g, vt, fn, dt, xi);
    return {fn * g.n + ft, fn, fn_el, ft};
  }

  /// Rolling torque on A [N m], for a contact that carries a rolling history.
  [[gnu::always_inline]] static Vec3 rolling(const ContactMaterial& m, double r_eff, double fn,
                                             const Vec3& wrel, double dt, Vec3& theta) {
    return Rolling::torque(m, r_eff, fn, wrel, dt, theta);
  }

  /// Elastic energy stored by one contact point [J]: normal, tangential.
  static double normalEnergy(const ContactMaterial& m, const ContactGeom& g) { return Normal::energy(m, g); }
  static double tangentialEnergy(const ContactMaterial& m, const Vec3& xi) {
    return Tangential::energy(m, xi);
  }
  static double rollingEnergy(const ContactMaterial& m, double r_eff, const Vec3& theta) {
    return Rolling::energy(m, r_eff, theta);
  }
};

/// The runout law (docs/engine.md, section 5).
using RunoutLaw = ContactLawOf<HookeNormal, ViscousDamping, CoulombSpring, ElasticPlasticRolling>;

/// The law of every contact of the engine: the runout law, or the paper's MechSys conventions where the
/// material asks for them (ContactMaterial::conventions, law/mechsys.h, docs/engine.md 11.1). One branch
/// on a field of the material the contact already reads; the runout path is the expression it was.
/// Rejected: templating every contact loop on the law (a second copy of each loop for a study option).
struct ContactLaw {
  using RollingSlot = ElasticPlasticRolling;  // the same slot in both conventions

  static bool mechsys(const ContactMaterial& m) { return m.conventions == LawConventions::kMechsys; }

  static double dampingCoefficient(const ContactMaterial& m, double m_eff, int springs) {
    return mechsys(m) ? MechsysLaw::dampingCoefficient(m, m_eff, springs)
                      : RunoutLaw::dampingCoefficient(m, m_eff, springs);
  }
  [[gnu::always_inline]] static LawForce force(const ContactMaterial& m, const ContactGeom& g,
                                               const Vec3& vrel, double g_n, double dt, bool first_step,
                                               Vec3& xi) {
    if (mechsys(m)) [[unlikely]] {
      const MechsysForce r = MechsysLaw::force(m, g, vrel, g_n, dt, first_step, xi);
      return {r.f, r.fn, r.fn_elastic, r.ft};
    }
    return RunoutLaw::force(m, g, vrel, g_n, dt, first_step, xi);
  }
  [[gnu::always_inline]] static Vec3 rolling(const ContactMaterial& m, double r_eff, double fn,
                                             const Vec3& wrel, double dt, Vec3& theta) {
    return RunoutLaw::rolling(m, r_eff, fn, wrel, dt, theta);
  }
  static double normalEnergy(const ContactMaterial& m, const ContactGeom& g) {
    return RunoutLaw::normalEnergy(m, g);
  }
  static double tangentialEnergy(const ContactMaterial& m, const Vec3& xi) {
    return RunoutLaw::tangentialEnergy(m, xi);
  }
  static double rollingEnergy(const ContactMaterial& m, double r_eff, const Vec3& theta) {
    return RunoutLaw::rollingEnergy(m, r_eff, theta);
  }
};

}  // namespace runout::engine::law
