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

/// The pair's twist spring about its normal (docs/patch-contacts.md 7a). The centroid spring above sees no
/// tangential velocity when the grains turn relative to each other about n through the centroid, so without
/// this a grain lying on a face spins freely: a patch resists that twist with friction spread over its area.
/// History: the twist angle theta [rad] and the stiffness k_prev it was stored with [N m/rad]. Each step:
///   1. k = k_t sum_i w_i |r_i|^2, r_i the in-plane offset of point i from the centroid (for the four points
///      of a face patch sum_i w_i |r_i|^2 = J / A exactly, the polar moment per area, section 2: the twist
///      stiffness of a uniform field of tangential springs k_t / A per area);
///   2. if k > k_prev, theta *= sqrt(k_prev / k) (the stored k theta^2 / 2 is kept, never raised by a
///      stiffer manifold; a softer one keeps theta and loses energy, which the account counts as dissipated);
///   3. theta += (omega_B - omega_A) . n dt;
///   4. M = -k theta, capped at mu sum_i F_n,i |r_i| (each point's normal force times its lever: the torque
///      at which every point slides about the centroid); at the cap theta = -M / k.
/// Returns M, the torque on B about n [N m] (A gets -M n). `arm_fn` = sum_i F_n,i |r_i| [N m], `j` = sum_i
/// w_i |r_i|^2 [m^2], `wn` = (omega_B - omega_A) . n [rad/s].
/// The twist cap is separate from the tangential cap (a contact that slides and twists at once resists
/// both to their full caps, as the torsion models of sphere DEM do); for the four points of a face the cap
/// is the four-point value, 6 % above the continuum's mu F_n (1/A) int |r| dA for a disc or a square at
/// uniform pressure (0.71 a against 0.67 a; 0.41 s against 0.38 s), where the feature sum's springs at a
/// square's corners give 0.71 s.
/// Rejected: a tangential spring per manifold point (a growing weight gains energy, section 7), and a twist
/// history in torque units (then a softer manifold would raise the stored M^2 / 2k).
inline double patchTwist(const ContactMaterial& m, double j, double arm_fn, double wn, double dt,
                         double& theta, double& k_prev) {
  const double k = m.k_t * j;
  if (k > k_prev) theta = k_prev > 0.0 ? theta * std::sqrt(k_prev / k) : 0.0;
  k_prev = k;
  if (!(k > 0.0)) {
    theta = 0.0;
    return 0.0;
  }
  theta += wn * dt;
  double torque = -k * theta;
  const double cap = m.mu * arm_fn;
  if (std::abs(torque) > cap) {
    torque = std::copysign(cap, torque);
    theta = -torque / k;
  }
  return torque;
}

/// The twist spring's history where it has no record of its own (a grain against a wall).
struct TwistHistory {
  double theta = 0.0;  ///< [rad]
  double k = 0.0;      ///< the stiffness theta was stored with [N m/rad]
};

/// Energy stored in the twist spring [J].
inline double twistEnergy(double theta, double k) { return 0.5 * k * theta * theta; }

}  // namespace runout::engine::law
