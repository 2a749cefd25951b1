// Normal slot: the elastic normal force of a contact point and its stored energy. Hookean, one spring of
// stiffness k_n per contact point (per feature pair for sphero-polyhedra, docs/engine.md, section 5).
#pragma once

#include "contact/law/geometry.h"
#include "engine/contact/contact_law.h"

namespace runout::engine::law {

/// F_n,el = k_n delta. Linear rather than Hertzian: the paper's law, and a feature-pair sum of Hertzian
/// springs would make the pair stiffness depend on how many features touch.
struct HookeNormal {
  /// Elastic normal force magnitude [N].
  static double force(const ContactMaterial& m, const ContactGeom& g) { return m.k_n * g.overlap; }
  /// Energy stored in the spring [J].
  static double energy(const ContactMaterial& m, const ContactGeom& g) {
    return 0.5 * m.k_n * g.overlap * g.overlap;
  }
};

}  // namespace runout::engine::law
