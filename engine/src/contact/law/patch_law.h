// The `patch` law (ContactModel::kPatch, docs/patch-contacts.md 3, 6, 7) as slots of ContactLawOf: the law
// of one manifold point. Each point carries the share `weight` of its grain pair's contact (the weights of a
// pair sum to one), so the normal spring and the dashpot are scaled by it and the pair acts as one spring of
// stiffness k_n and one dashpot of 2 zeta sqrt(k_n m_eff), however many points touch. The tangential spring
// is not per point but one per grain pair at the manifold's centroid (patchTangential below): a per-point
// spring k_t w_i whose weight grows as the manifold changes would gain k_t dw |xi|^2 / 2 from nothing.
#pragma once

#include <algorithm>
#include <cmath>

#include "contact/law/law.h"

namespace runout::engine::law {

/// F_n,el = w k_n delta: the point's share of the pair's one spring.
struct WeightedHooke {
  static double force(const ContactMaterial& m, const ContactGeom& g) { return g.weight * m.k_n * g.overlap; }
  /// w k_n delta^2 / 2: the four points of a patch sum to (k_n / 2A) int delta^2 dA (docs/patch-contacts.md
  /// 3).
  static double energy(const ContactMaterial& m, const ContactGeom& g) {
    return 0.5 * g.weight * m.k_n * g.overlap * g.overlap;
  }
};

/// F_d = w g_n v_n with g_n = 2 zeta sqrt(k_n m_eff) for the pair (no division by a spring count: the
/// weights do it), and the first-step fraction of ViscousDamping. Under the cut-off per point,
/// max(0, w (k_n delta - g_n v_n)), a face-down impact (all points alike) is one cut-off oscillator of
/// stiffness k_n, dashpot g_n and mass m_eff: its restitution is e by construction of zeta(e).
struct WeightedViscous {
  static double coefficient(const ContactMaterial& m, double m_eff, int /*springs*/) {
    return 2.0 * m.zeta * std::sqrt(m.k_n * m_eff);
  }
  static double force(double g_n, double vn, const ContactGeom& g, double dt, bool first_step) {
    return g.weight * ViscousDamping::force(g_n, vn, g, dt, first_step);
  }
};

/// No tangential force per point: the pair's one tangential spring is applied at the centroid.
struct NoTangential {
  static Vec3 force(const ContactMaterial&, const ContactGeom&, const Vec3&, double, double, Vec3&) {
    return Vec3::Zero();
  }
  static double energy(const ContactMaterial&, const Vec3&) { return 0.0; }
};

/// The law of one point of a patch manifold.
using PatchPointLaw = ContactLawOf<WeightedHooke, WeightedViscous, NoTangential, ElasticPlasticRolling>;

/// The pair's tangential spring (docs/patch-contacts.md 7): one history xi per grain pair (per grain and
/// wall), at the manifold's centroid with the pair normal n, capped by mu times the pair's normal force
/// fn_pair (the sum over its points). CoulombSpring keeps |xi| when it turns xi into the new tangent plane
/// and only shortens it at the cap, so a change of manifold (points, centroid, normal) adds no energy.
/// `vt`: tangential velocity of B relative to A at the centroid [m/s]. Returns the force on B [N].
inline Vec3 patchTangential(const ContactMaterial& m, const Vec3& n, const Vec3& vt, double fn_pair,
                            double dt, Vec3& xi) {
  ContactGeom g;
  g.n = n;
  g.overlap = 0.0;
  g.point = Vec3::Zero();
  return CoulombSpring::force(m, g, vt, fn_pair, dt, xi);
}

}  // namespace runout::engine::law
