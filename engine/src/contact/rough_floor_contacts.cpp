#include "contact/rough_floor_contacts.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "base/parallel.h"
#include "contact/kernel.h"
#include "contact/overlap_message.h"
#include "engine/base/assert.h"
#include "narrow/patch.h"
#include "narrow/point_core.h"
#include "narrow/sphere_gap.h"

namespace runout::engine {
namespace {

using Law = law::ContactLaw;

}  // namespace

int RoughFloorContacts::polySlots(double bound_m, const RoughFloorDef& def) {
  const double a = 2.0 * def.sphere_radius_m;
  const double rho = bound_m + def.sphere_radius_m + a / std::sqrt(3.0);
  return static_cast<int>(std::floor(kPi * rho * rho / (0.5 * std::sqrt(3.0) * a * a)));
}

void RoughFloorContacts::init(const World& w, const RoughFloorDef& def, const ContactMaterial& m) {
  lattice_ = RoughFloorLattice(def);
  m_ = m;
  poly_ = w.shape == GrainShape::kSpheroPolyhedron;
  slots_ = kSlots;
  if (poly_) {
    double bound = 0.0;
    for (int i = 0; i < w.size(); ++i) bound = std::max(bound, w.bound_radius[i]);
    slots_ = std::max(1, polySlots(bound, def));
  }
  const std::size_t slots = static_cast<std::size_t>(w.size()) * slots_;
  site_.assign(slots, -1);
  used_.assign(slots, 0);
  xi_.assign(slots, Vec3::Zero());
  roll_.assign(poly_ ? 0 : slots, Vec3::Zero());  // a polyhedron has no rolling spring
}

// The floor contact of grain i with the site at c: the sphere pair for spheres, the closest core point for
// sphero-polyhedra (narrow/point_core.h; the grain is A, the site B, the normal from the core point to c).
// False when apart; `inside` when c is in the core, where the contact has no normal.
bool RoughFloorContacts::siteGap(const World& w, int i, const Vec3& c, double r_sum, ContactGap& gap,
                                 bool& inside) const {
  if (!poly_) {
    if (!sphereGap(w.x[i], c, r_sum, gap.n, gap.overlap)) return false;
    gap.base = w.x[i];
    return true;
  }
  // The bounding ball first: forEachNear's box reaches past it in the corners.
  const double reach = w.bound_radius[i] + lattice_.sphereRadius();
  if ((c - w.x[i]).squaredNorm() >= reach * reach) return false;
  Vec3 p = Vec3::Zero();
  double dist = 0.0;
  // A world under the patch law keeps no face normals (World::keep_normal_world): this grain's, posed
  // here by updateGrainGeometry's expression (the same bits), at most kPatchMaxFaces of them there.
  const ShapeTable& s = w.shapes;
  const int f0 = s.face_begin[i], nf = s.face_begin[i + 1] - f0;
  std::array<Vec3, kPatchMaxFaces> posed;
  const Vec3* nw = w.keep_normal_world ? w.normal_world.data() + f0 : posed.data();
  if (!w.keep_normal_world) {
    RUNOUT_ASSERT(nf <= kPatchMaxFaces);
    for (int f = 0; f < nf; ++f) posed[f] = w.rot[i] * s.face_normal_body[f0 + f];
  }
  switch (closestPointCore(s, w.vert_world.data(), nw, i, c, r_sum, p, dist)) {
    case PointCore::kApart:
      return false;
    case PointCore::kInside:
      inside = true;
      return false;
    case PointCore::kNear:
      break;
  }
  gap.n = (c - p) / dist;
  gap.overlap = r_sum - dist;
  gap.base = p;
  return true;
}

std::int64_t RoughFloorContacts::evaluate(World& w, const ContactContext& ctx, GrainEnergy* energy,
                                          FailureNote& failure) {
  const int n = w.size();
  const int nt = ctx.capture ? 1 : loopThreads(ctx.threads, n);
  notes_.assign(nt, FailureNote{});
  evals_.assign(nt, 0);
  if (ctx.capture) captured_.clear();
  const double dt = ctx.dt;
  const double r_f = lattice_.sphereRadius();
  const std::vector<Vec3>& sites = lattice_.sites();
  const bool rolling = Law::RollingSlot::active(m_);
  parallelRun(nt, [&](int t, int T) {
    FailureNote& note = notes_[t];
    std::int64_t evals = 0;
    const auto [i_lo, i_hi] = blockOf(n, t, T);
    for (int i = static_cast<int>(i_lo); i < i_hi; ++i) {
      // Frozen on the floor: the springs keep their state (a capture wants every contact).
      if (ctx.asleep && !ctx.capture && ctx.asleep[i]) continue;
      const Body A{w.x[i], w.v[i], w.omega[i]};
      const double r = w.radius[i];  // sphere radius, or a polyhedron's sphero-radius r_s
      const double r_sum = r + r_f;
      const double r_eff = r * r_f / r_sum;
      // Of r_A + r_B, half the polyhedral limit, as for a sphere pair: the fixed sphere is one, and against
      // a core the contact is one point as well, whose normal only turns over when the core reaches the
      // site's centre (overlap r_sum), far past the guard.
      const double limit = ctx.max_overlap_rel * 0.5 * r_sum;
      const double g_n = Law::dampingCoefficient(m_, w.mass[i], 1);  // m_eff = m: the site does not move
      // Spheres: their contact reach. Polyhedra: the bounding radius, corners included.
      const double reach = poly_ ? w.bound_radius[i] + r_f : r_sum;
      const int slots = slots_;
      int* slot = &site_[static_cast<std::size_t>(i) * slots];
      Vec3* xi = &xi_[static_cast<std::size_t>(i) * slots];
      Vec3* roll = poly_ ? nullptr : &roll_[static_cast<std::size_t>(i) * slots];
      // used[q]: slot q touched in this evaluation (a grain's own entries: no sharing between threads).
      std::uint8_t* used = &used_[static_cast<std::size_t>(i) * slots];
      std::fill(used, used + slots, std::uint8_t{0});
      bool failed = false;
      lattice_.forEachNear(w.x[i], reach, [&](int s) {
        if (failed) return;
        ++evals;
        ContactGap gap;
        bool inside = false;
        if (!siteGap(w, i, sites[s], r_sum, gap, inside)) {
          if (inside) {  // only a grain driven through the guard, within one step, gets here
            FailureNote fn;
            fn.order = i;
            fn.kind = FailureKind::kFloorOverlap;
            fn.grain = i;
            fn.message = std::string(
                             "a fixed sphere's centre is inside the grain's core (the grain is "
                             "pressed into the fixed layer): ") +
                         kFloorOverlapHint;
            note.merge(fn);
            failed = true;
          }
          return;
        }
        int q = -1;
        for (int k = 0; k < slots; ++k)
          if (slot[k] == s) q = k;
        const bool first = q < 0;
        if (first) {
          for (int k = 0; k < slots && q < 0; ++k)
            if (slot[k] < 0) q = k;
          // See kSlots: only a sphere driven deep into the layer gets here; polySlots is a bound.
          if (q < 0) {
            FailureNote fn;
            fn.order = i;
            fn.kind = FailureKind::kFloorOverlap;
            fn.grain = i;
            std::ostringstream os;
            os << "more than " << slots << " simultaneous contacts with the rough floor's spheres (the grain "
               << "is pressed into the fixed layer): " << kFloorOverlapHint;
            fn.message = os.str();
            note.merge(fn);
            failed = true;
            return;
          }
          slot[q] = s;
          xi[q].setZero();
          if (roll) roll[q].setZero();
        }
        used[q] = 1;
        const KernelResult res = contactKernel(gap, A, nullptr, {m_, g_n, dt, limit, r, first}, xi[q]);
        if (!res.ok) {
          FailureNote fn;
          fn.order = i;
          fn.kind = FailureKind::kFloorOverlap;
          fn.grain = i;
          fn.message = overlapMessage(kFloorOverlapHint, gap.overlap, limit,
                                      approachSpeed(gap, A, nullptr, r), w.mass[i], m_.k_n);
          note.merge(fn);
          failed = true;
          return;
        }
        applyWallResult(w, i, res, energy);
        if (rolling && roll) {
          const Vec3 mr = Law::rolling(m_, r_eff, res.force.fn, w.omega[i], dt, roll[q]);
          w.torque[i] += mr;
          if (energy) energy->tr[i] += mr;
        }
        if (ctx.capture) captured_.push_back({i, kContactFloor, res.g.point, -res.force.f, res.g.overlap});
      });
      // A site that no longer touches loses its history (the sphere-pair rule).
      for (int k = 0; k < slots; ++k) {
        if (slot[k] >= 0 && !used[k]) {
          slot[k] = -1;
          xi[k].setZero();
          if (roll) roll[k].setZero();
        }
      }
    }
    evals_[t] = evals;
  });
  std::int64_t evals = 0;
  for (int t = 0; t < nt; ++t) {
    failure.merge(notes_[t]);
    evals += evals_[t];
  }
  if (ctx.capture) ctx.capture->insert(ctx.capture->end(), captured_.begin(), captured_.end());
  return evals;
}

std::array<double, 3> RoughFloorContacts::elasticParts(const World& w) const {
  std::array<double, 3> e{};
  const double r_f = lattice_.sphereRadius();
  for (int i = 0; i < w.size(); ++i) {
    const double r_sum = w.radius[i] + r_f;
    for (int k = 0; k < slots_; ++k) {
      const std::size_t q = static_cast<std::size_t>(i) * slots_ + k;
      if (site_[q] < 0) continue;
      ContactGap gap;
      bool inside = false;
      if (!siteGap(w, i, lattice_.sites()[site_[q]], r_sum, gap, inside)) continue;
      law::ContactGeom g{Vec3::Zero(), gap.overlap, Vec3::Zero()};
      e[0] += Law::normalEnergy(m_, g);
      e[1] += Law::tangentialEnergy(m_, xi_[q]);
      if (!poly_) e[2] += Law::rollingEnergy(m_, w.radius[i] * r_f / r_sum, roll_[q]);
    }
  }
  return e;
}

FailureNote RoughFloorContacts::checkExtent(const World& w) const {
  FailureNote note;
  for (int i = 0; i < w.size(); ++i) {
    if (lattice_.covers(w.x[i], w.bound_radius[i])) continue;  // = radius for a sphere
    note.order = i;
    note.grain = i;
    note.kind = FailureKind::kLeftFloor;
    std::ostringstream os;
    os << "reached the edge of the rough floor (centre " << std::hypot(w.x[i].x(), w.x[i].y())
       << " m from the axis; the fixed layer covers " << lattice_.def().extent_m
       << " m): the run-out went past the layer's extent (docs/engine.md 7.1)";
    note.message = os.str();
    return note;
  }
  return note;
}

}  // namespace runout::engine
