// The one contact kernel: every contact of the engine (sphere-sphere, feature pair, sphere-wall,
// vertex-wall) goes through contactKernel. The narrow phase gives a ContactGap (normal, overlap, the
// surface point of A's core it was measured from); the kernel guards the overlap, places the contact
// point, takes the relative velocity there, applies the law (contact/law/law.h) and returns the force on
// B with its lever arms and the energy parts. Applying the result (into per-contact storage for grain
// pairs, onto the grain for walls) is the caller's, because that is where thread safety is decided.
#pragma once

#include "contact/contact_context.h"
#include "contact/law/law.h"
#include "engine/world/world.h"

namespace runout::engine {

/// Narrow-phase output of one touching contact point.
struct ContactGap {
  Vec3 n;          ///< unit normal, A -> B
  double overlap;  ///< r_A + r_B - distance [m], > 0
  Vec3 base;       ///< the point of A's core the distance was measured from [m]
  /// Share of the grain pair's contact this point carries (law::ContactGeom::weight): 1 for a feature
  /// pair, a sphere or a wall vertex; a manifold of up to four points per grain pair gives each its own.
  double weight = 1.0;
};

/// One side of a contact: a grain's centre, velocity and angular velocity.
struct Body {
  const Vec3& x;
  const Vec3& v;
  const Vec3& omega;
};

/// Inputs of the kernel that do not come from the geometry.
struct KernelParams {
  const ContactMaterial& m;
  double g_n;       ///< damping coefficient of this point (law::ContactLaw::dampingCoefficient) [kg/s]
  double dt;        ///< [s]
  double limit;     ///< largest allowed overlap [m]: beyond it the run stops
  double r_a;       ///< A's sphere or sphero-radius: the point lies r_a - overlap/2 beyond base [m]
  bool first_step;  ///< the contact began during this step
};

/// What the kernel returns.
struct KernelResult {
  bool ok;              ///< false: the overlap exceeded the limit (nothing else is set)
  law::ContactGeom g;   ///< the contact point's geometry
  Vec3 vrel;            ///< velocity of B relative to A at the point [m/s]
  Vec3 ra, rb;          ///< lever arms from A's and B's centres (rb: zero for a wall) [m]
  law::LawForce force;  ///< the law's output; force.f acts on B, -force.f on A
};

/// The kernel. `b == nullptr`: B is a wall at rest (infinitely heavy, not moving). `Law`: the composition
/// applied (law::ContactLaw for every contact of the feature sum and of spheres; law::PatchPointLaw for the
/// points of a patch manifold, contact/law/patch_law.h).
template <class Law = law::ContactLaw>
[[gnu::always_inline]] inline KernelResult contactKernel(const ContactGap& gap, const Body& a, const Body* b,
                                                         const KernelParams& p, Vec3& xi) {
  KernelResult r;
  r.ok = gap.overlap <= p.limit;
  if (!r.ok) return r;
  r.g.n = gap.n;
  r.g.overlap = gap.overlap;
  r.g.point = gap.base + gap.n * (p.r_a - 0.5 * gap.overlap);
  r.g.weight = gap.weight;
  r.ra = r.g.point - a.x;
  if (b) {
    r.rb = r.g.point - b->x;
    r.vrel = (b->v + b->omega.cross(r.rb)) - (a.v + a.omega.cross(r.ra));
  } else {
    r.rb = Vec3::Zero();
    r.vrel = -(a.v + a.omega.cross(r.ra));  // the wall (B) relative to the grain (A)
  }
  r.force = Law::force(p.m, r.g, r.vrel, p.g_n, p.dt, p.first_step, xi);
  return r;
}

/// Normal approach speed of a contact whose overlap guard fired [m/s] (for the failure message).
inline double approachSpeed(const ContactGap& gap, const Body& a, const Body* b, double r_a) {
  const Vec3 point = gap.base + gap.n * (r_a - 0.5 * gap.overlap);
  const Vec3 va = a.v + a.omega.cross(point - a.x);
  const Vec3 vb = b ? Vec3(b->v + b->omega.cross(point - b->x)) : Vec3(Vec3::Zero());
  return -(vb - va).dot(gap.n);
}

/// Applies the result of a grain-wall contact to grain i (the wall is B, so the grain takes -f and its
/// torque), with the dissipative parts when energy is tracked. One place for the flat walls and the rough
/// floor (a wall contact is applied straight onto its grain: each grain's wall loop is its own).
inline void applyWallResult(World& w, int i, const KernelResult& res, GrainEnergy* energy) {
  const Vec3& f = res.force.f;
  w.force[i] -= f;
  w.torque[i] -= res.ra.cross(f);
  if (energy) {
    const Vec3 fd = (res.force.fn - res.force.fn_elastic) * res.g.n;
    energy->fd[i] -= fd;
    energy->td[i] -= res.ra.cross(fd);
    energy->ft[i] -= res.force.ft;
    energy->tt[i] -= res.ra.cross(res.force.ft);
  }
}

}  // namespace runout::engine
