// The `patch` contact law in the solver (ContactModel::kPatch; docs/patch-contacts.md): per grain pair and
// per grain and wall, the contact manifold of narrow/patch.h (a face-face or face-plane patch of four
// weighted points, else at most four feature points, blended by angle between the two) goes through the one
// kernel with law::PatchPointLaw point by point, and the pair's single tangential spring acts at the
// manifold's centroid. The grain-pair loop (grain_contacts.cpp) and the wall loop (wall_contacts.cpp) call
// in here for sphero-polyhedra when the model is kPatch and are otherwise unchanged.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "contact/contact_context.h"
#include "contact/contact_store.h"
#include "contact/kernel.h"
#include "contact/law/patch_law.h"
#include "contact/wall.h"
#include "engine/world/world.h"
#include "narrow/patch.h"

namespace runout::engine {

/// Most points a blended manifold can have: a patch's four and a feature manifold's four (section 4).
inline constexpr int kBlendMaxPoints = 2 * kManifoldMaxPoints;

/// A manifold after the angle blend: the points with their final weights (summing to one), the pair
/// normal and the weighted mean point (where the tangential spring acts: sum_i w_i x_i, so applying w_i F_t
/// at every point is the same force and torque as F_t at the centroid).
struct BlendedManifold {
  int count = 0;
  std::array<ManifoldPoint, kBlendMaxPoints> points{};
  Vec3 normal = Vec3::UnitZ();
  Vec3 centroid = Vec3::Zero();
  ManifoldKind kind = ManifoldKind::kNone;  ///< of the larger share
};

/// The twist spring's two sums over a manifold's points (law::patchTwist): j = sum_i w_i |r_i|^2 and
/// arm_fn = sum_i F_n,i |r_i|, r_i the offset of point i from the centroid in the plane normal to n.
struct TwistArms {
  double j = 0.0;       ///< [m^2]
  double arm_fn = 0.0;  ///< [N m]
  void add(const BlendedManifold& man, int i, double fn);
};

/// Blends a face patch `patch` (weight beta = patchBlendWeight of its face angle) with the feature manifold
/// `features` (1 - beta) into `out`. Either may be kNone; a kNone one gives its share to the other.
void blendManifolds(const PatchManifold& patch, const PatchManifold& features, BlendedManifold& out);

/// What a grain pair's last evaluation found, for temporal coherence (docs/patch-contacts.md 4): the face
/// pair of its patch (fa < 0: none) or the face plane that separated it. Only hints: each is confirmed on
/// the current pose before use, so a stale one costs a test, never a wrong contact.
/// 40 bytes: the faces and the plane's side and face are below kPatchMaxFaces = 64, so a byte each, and the
/// plane is held flat (a SeparatingPlane member, two ints and an axis, made it 48 bytes a listed pair).
struct FaceCache {
  int a = -1, b = -1;  ///< the grain pair it belongs to (the pair index changes at list rebuilds)
  std::int8_t fa = -1, fb = -1;
  std::int8_t sep_side = -1, sep_face = -1;  ///< SeparatingPlane::side, face
  Vec3 sep_axis = Vec3::Zero();              ///< SeparatingPlane::axis
  /// Set when the last manifold was empty because this plane separated the cores (side >= 0).
  SeparatingPlane sep() const { return {sep_side, sep_face, sep_axis}; }
  void setSep(const SeparatingPlane& s) {
    sep_side = static_cast<std::int8_t>(s.side);
    sep_face = static_cast<std::int8_t>(s.face);
    sep_axis = s.axis;
  }
};
static_assert(kPatchMaxFaces <= 127, "FaceCache holds face indices in a signed byte");

/// The manifold of grain pair (a, b), blended (computePatchManifold, and featureManifold where the patch's
/// face angle is in the blend zone). `cache`: when its separating plane still separates the cores, the
/// manifold is empty and nothing else is computed; when it names a face pair that still makes a patch at
/// full weight (face angle at most kPatchAngleTol / 2), that patch is the manifold and the search is
/// skipped; updated to what was found. Either shortcut gives the manifold the full search would give,
/// except that a kept face pair is preferred to a new one of larger overlap volume (section 4).
void pairManifold(const PosedCore& a, const PosedCore& b, BlendedManifold& out, FaceCache* cache = nullptr);

inline void TwistArms::add(const BlendedManifold& man, int i, double fn) {
  const ManifoldPoint& mp = man.points[i];
  Vec3 r = mp.point - man.centroid;
  r -= r.dot(man.normal) * man.normal;
  const double r2 = r.squaredNorm();
  j += mp.weight * r2;
  arm_fn += fn * std::sqrt(r2);
}

/// Adds point mp's share of its patch's zero-line pull, k_n * mp.tension along its normal, to the kernel's
/// result (docs/patch-contacts.md 11): after the no-tension cut-off, because the pull is the part of the
/// elastic force that the area normalisation owes (the gradient of the patch energy where the clip line
/// moves), not a spring of its own. The pair's normal force fn then is the net load the Coulomb cap uses;
/// the twist cap keeps the points' own forces (their levers are those of the springs). fn_elastic takes it
/// too, so fn - fn_elastic stays the dashpot's part, which the energy account counts as damping.
inline void addZeroLinePull(const ContactMaterial& m, const ManifoldPoint& mp, KernelResult& r) {
  if (mp.tension == 0.0) return;
  const double pull = m.k_n * mp.tension;
  r.force.fn += pull;
  r.force.fn_elastic += pull;  // elastic: fn - fn_elastic stays the dashpot's part (the energy account's)
  r.force.f += pull * r.g.n;
}

/// The manifold of grain `a` against `wall`: face-plane patch (floor) blended with the vertex contacts;
/// the tube (curved) gets the vertex contacts alone.
void wallManifold(const PosedCore& a, const Wall& wall, BlendedManifold& out);

/// The patch law's state for one run: a PatchShape per grain, the world face centres (refreshed by
/// pose()), and the normal elastic energy of each contact of the last evaluation, which
/// Solver::elasticEnergy reads (recomputing manifolds there would be a second narrow phase).
class PatchContacts {
 public:
  /// Builds the shapes of every grain of `w` (polyhedra); an error naming the grain and the bound when a
  /// core is too large for the fixed buffers of narrow/patch.h (empty on success).
  std::string init(const World& w);
  bool ready() const { return !shapes_.empty(); }
  /// Refresh the world face centres from w.x and w.rot (after updateWorldGeometry).
  void pose(const World& w, int threads);
  /// The posed core of grain i (valid until the next pose()).
  PosedCore core(const World& w, int i) const;
  const PatchShape& shape(int i) const { return shapes_[i]; }

  /// What one grain pair did.
  struct PairResult {
    bool touching = false;  ///< the manifold had points (the pair's slot holds its force)
    bool ok = true;         ///< false: a point's overlap passed the guard (`failed` is its gap)
    int points = 0;
    ContactGap failed{};
  };
  /// The force of grain pair k (a, b) into `pf` (and `e` when non-null) under the patch law; updates the
  /// pair's tangential history p.xi and p.touching. `limit`: the overlap guard [m]. Captures go to
  /// ctx.capture.
  PairResult pair(const World& w, long k, GrainPair& p, const ContactMaterial& m, const ContactContext& ctx,
                  double limit, PairForce& pf, PairEnergy* e);

  /// What one grain against one wall did; the force is applied by the caller through `apply`.
  struct WallResult {
    bool touching = false;
    bool ok = true;
    ContactGap failed{};
    Vec3 twist = Vec3::Zero();  ///< the twist spring's torque on the wall (the grain takes its negative)
  };

  /// Its heap by part (patch.*), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const;

  std::vector<double> pair_energy;                 ///< (npair) k_n sum_i w_i delta_i^2 / 2 [J]
  std::vector<FaceCache> face_cache;               ///< (npair) pair k's last face pair
  std::array<std::vector<double>, 2> wall_energy;  ///< (ngrain) per wall, the same [J]

 private:
  // The shapes are views (narrow/patch.h): vertices, face rings' offsets, normals and edge half lengths are
  // the world's ShapeTable arrays (the same values, checked at init), so the table must not change while
  // the solver lives; the rest is here, one flat array per field across grains, indexed like the table's.
  // Rejected: a PatchShapeData (eight vectors) per grain, which repeated the table's ~2 KB a Voronoi grain
  // and added 8 heap blocks and 192 bytes of vector headers to each (docs/engine.md 17).
  std::vector<PatchShape> shapes_;
  std::vector<PatchVertIndex> face_vert_;            ///< like ShapeTable::face_vert, local indices
  std::vector<Vec3> face_center_;                    ///< (nface) body frame [m]
  std::vector<double> face_radius_;                  ///< (nface) [m]
  std::vector<std::array<PatchVertIndex, 2>> edge_;  ///< (nedge) like ShapeTable::edge, local
  std::vector<Vec3> face_center_world_;              ///< (nface) indexed like w.normal_world
};

/// The wall loop's patch step for grain i against `wall` (history xi, touching flag): evaluates the
/// manifold's points through the kernel and calls apply(KernelResult) for each (its share of the
/// tangential force included). Returns the guard state.
template <class Apply>
PatchContacts::WallResult patchWallContact(const PatchContacts& pc, const World& w, int i, const Wall& wall,
                                           const ContactMaterial& m, double dt, double limit, Vec3& xi,
                                           law::TwistHistory& twist, std::uint8_t& touch, double& e_normal,
                                           Apply&& apply) {
  PatchContacts::WallResult res;
  BlendedManifold man;
  wallManifold(pc.core(w, i), wall, man);
  e_normal = 0.0;
  if (man.count == 0) {
    if (touch) xi.setZero(), twist = law::TwistHistory{}, touch = 0;
    return res;
  }
  const Body A{w.x[i], w.v[i], w.omega[i]};
  const double r = w.radius[i];
  const double g_n = law::PatchPointLaw::dampingCoefficient(m, w.mass[i], 1);
  const bool first = touch == 0;
  std::array<KernelResult, kBlendMaxPoints> kr;
  double fn_sum = 0.0;
  TwistArms arms;
  for (int j = 0; j < man.count; ++j) {
    const ManifoldPoint& mp = man.points[j];
    const ContactGap gap{mp.normal, mp.overlap, mp.point - mp.normal * (r - 0.5 * mp.overlap), mp.weight};
    Vec3 unused = Vec3::Zero();
    kr[j] = contactKernel<law::PatchPointLaw>(gap, A, nullptr, {m, g_n, dt, limit, r, first}, unused);
    if (!kr[j].ok) {
      res.ok = false;
      res.failed = gap;
      return res;
    }
    arms.add(man, j, kr[j].force.fn);
    addZeroLinePull(m, mp, kr[j]);
    fn_sum += kr[j].force.fn;
    e_normal += law::PatchPointLaw::normalEnergy(m, kr[j].g);
  }
  fn_sum = std::max(0.0, fn_sum);
  touch = 1;
  res.touching = true;
  const Vec3 vrel = -(w.v[i] + w.omega[i].cross(man.centroid - w.x[i]));
  const Vec3 vt = vrel - vrel.dot(man.normal) * man.normal;
  const Vec3 ft = law::patchTangential(m, man.normal, vt, fn_sum, dt, xi);
  // The wall is B at rest: its twist relative to the grain is -omega . n; the grain takes -M n.
  res.twist = law::patchTwist(m, arms.j, arms.arm_fn, -w.omega[i].dot(man.normal), dt, twist.theta, twist.k) *
              man.normal;
  for (int j = 0; j < man.count; ++j) {
    const Vec3 share = man.points[j].weight * ft;
    kr[j].force.ft = share;
    kr[j].force.f += share;
    apply(kr[j]);
  }
  return res;
}

}  // namespace runout::engine
