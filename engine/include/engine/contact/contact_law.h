// The contact law: Hookean normal spring with viscous damping and a no-tension cut-off, a tangential
// spring with a Coulomb cap, and (spheres) an elastic-plastic rolling spring. Each slot is a small pure
// function of a geometry record and its own slice of the contact history; all are evaluated by
// evalContact in one fixed order. PHYSICS.md section 3; Galindo-Torres et al. (2010) for the
// sphero-polyhedral feature sum.
#pragma once

#include <algorithm>
#include <cmath>

#include "engine/base/math.h"

namespace runout::engine {

/// Contact parameters of one pair of surfaces (grain-grain, grain-floor, grain-tube).
struct ContactMaterial {
  double k_n = 4e3;      ///< normal stiffness per contact (per feature pair) [N/m]
  double k_t = 2e3;      ///< tangential stiffness [N/m]
  double zeta = 0.0;     ///< damping ratio of the normal dashpot (see dampingRatioForRestitution)
  double mu = 0.4;       ///< Coulomb friction coefficient
  double mu_roll = 0.0;  ///< rolling-resistance coefficient (spheres only; 0 = off)
};

/// Damping ratio zeta that gives restitution `e` for a head-on impact under the law as integrated:
/// F = k delta + 2 zeta sqrt(k m) d(delta)/dt, with the total never attractive (the grain leaves when
/// F reaches zero, before delta does). The textbook zeta = -ln e / sqrt(pi^2 + ln^2 e) assumes the
/// dashpot may pull and gives e ~ 0.25 when 0.1 is asked for under the cut-off. Monotone; solved by
/// bisection on restitutionForDampingRatio. e in (0, 1].
double dampingRatioForRestitution(double e);

/// Restitution of the cut-off spring-dashpot with damping ratio zeta >= 0 (dimensionless integral).
double restitutionForDampingRatio(double zeta);

/// The textbook damping ratio -ln e / sqrt(pi^2 + ln^2 e) (no cut-off), for comparison and docs.
inline double linearDampingRatio(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(kPi * kPi + l * l);
}

/// Geometry of one touching feature pair: unit normal from body A to body B, overlap, contact point.
struct ContactGeom {
  Vec3 n;          ///< unit normal, A -> B
  double overlap;  ///< r_A + r_B - distance [m], > 0
  Vec3 point;      ///< contact point [m]
};

/// Normal and tangential force on body B (the force on A is its negative), advancing the tangential
/// history xi. `vrel` is the velocity of B's material point relative to A's at the contact [m/s].
/// `g_n` is the normal damping coefficient [kg/s]. `first_step`: the contact began during this step.
/// Returns the normal force magnitude through fn_out.
///
/// On its first step a contact has existed only for about overlap / |v_n| of the step, but an explicit
/// scheme applies its dashpot for the whole step: with strong damping (e = 0.1 needs zeta = 1.24) that
/// first-order error alone moved the rebound by up to -10 % at dt = 0.05 sqrt(m/k), depending on where
/// in the step the grains met. The dashpot of the first step is therefore weighted by the fraction of
/// the step spent in contact.
[[gnu::always_inline]] inline Vec3 evalContact(const ContactGeom& g, const ContactMaterial& m, double g_n,
                                               const Vec3& vrel, double dt, bool first_step, Vec3& xi,
                                               double& fn_out) {
  const double vn = vrel.dot(g.n);  // > 0: separating
  if (first_step && vn < 0.0) g_n *= std::min(1.0, g.overlap / (-vn * dt));
  double fn = m.k_n * g.overlap - g_n * vn;
  if (fn < 0.0) fn = 0.0;  // no tension
  fn_out = fn;
  // Tangential spring: keep the history in the current tangent plane at its length (rotate, not
  // just project, so the stored elastic displacement does not shrink as the contact turns).
  const double xi_len2 = xi.squaredNorm();
  if (xi_len2 > 0.0) {
    Vec3 xt = xi - xi.dot(g.n) * g.n;
    const double xt2 = xt.squaredNorm();
    xi = xt2 > 1e-300 ? Vec3(xt * std::sqrt(xi_len2 / xt2)) : Vec3::Zero();
  }
  const Vec3 vt = vrel - vn * g.n;
  xi += vt * dt;
  Vec3 ft = -m.k_t * xi;
  const double cap = m.mu * fn;
  const double ft2 = ft.squaredNorm();
  if (ft2 > cap * cap) {
    ft *= cap / std::sqrt(ft2);
    xi = m.k_t > 0.0 ? Vec3(-ft / m.k_t) : Vec3::Zero();
  }
  return fn * g.n + ft;
}

/// Elastic-plastic rolling spring (spheres): torque on A (B gets its negative), advancing the rolling
/// history theta [rad]. k_r = k_t R_eff^2; |M| <= mu_roll R_eff F_n. `wrel` = omega_A - omega_B.
/// It acts on the whole relative rotation, rolling and twisting (spin about n) alike: without the
/// twisting part, spheres knocked into spin about the vertical keep spinning on the floor forever and
/// the pile never reaches the kinetic-energy stop threshold (measured on the example sphere column).
[[gnu::always_inline]] inline Vec3 evalRolling(const Vec3& n, double k_t, double mu_roll, double r_eff,
                                               double fn, const Vec3& wrel, double dt, Vec3& theta) {
  (void)n;
  const double k_r = k_t * r_eff * r_eff;
  theta += wrel * dt;
  Vec3 m = -k_r * theta;
  const double cap = mu_roll * r_eff * fn;
  const double m2 = m.squaredNorm();
  if (m2 > cap * cap) {
    m *= cap / std::sqrt(m2);
    theta = k_r > 0.0 ? Vec3(-m / k_r) : Vec3::Zero();
  }
  return m;
}

}  // namespace runout::engine
