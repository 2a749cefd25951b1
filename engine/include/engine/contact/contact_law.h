// The contact law's public side: the material of a pair of surfaces and the damping ratio that gives a
// restitution. The law itself (normal, damping, tangential, rolling slots) is internal to the engine:
// engine/src/contact/law/ (docs/engine.md, section 5 and "Map").
#pragma once

#include <algorithm>
#include <cmath>

#include "engine/base/math.h"

namespace runout::engine {

/// How the contacts of two sphero-polyhedra (and of one against a wall) make a force (docs/engine.md 5,
/// docs/patch-contacts.md). Spheres have one contact point per pair under either.
enum class ContactModel {
  /// MechSys' rule: every touching vertex-face and edge-edge pair (every touching core vertex against a
  /// wall) is a spring of its own; the reference, and the default.
  kFeatureSum,
  /// One contact manifold per grain pair (grain and wall): a face-face patch reduced to four weighted points,
  /// else at most four feature points; weights sum to one, so the pair's stiffness is k_n whatever touches.
  kPatch,
};

/// "feature_sum" | "patch".
inline const char* contactModelName(ContactModel m) {
  return m == ContactModel::kPatch ? "patch" : "feature_sum";
}

/// Which conventions the contact law follows (docs/engine.md 11.1).
enum class LawConventions {
  kRunout,   ///< restitution exact for any number of feature springs, history rotated (section 5)
  kMechsys,  ///< the paper's MechSys: full damping on every feature spring, projected history
};

/// Contact parameters of one pair of surfaces (grain-grain, grain-floor, grain-tube).
struct ContactMaterial {
  double k_n = 4e3;      ///< normal stiffness per contact (per feature pair) [N/m]
  double k_t = 2e3;      ///< tangential stiffness [N/m]
  double zeta = 0.0;     ///< damping ratio of the normal dashpot (see dampingRatioForRestitution)
  double mu = 0.4;       ///< Coulomb friction coefficient
  double mu_roll = 0.0;  ///< rolling-resistance coefficient (spheres only; 0 = off)
  /// kMechsys: the law of engine/src/contact/law/mechsys.h (zeta is then the linear ratio of e).
  LawConventions conventions = LawConventions::kRunout;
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

}  // namespace runout::engine
