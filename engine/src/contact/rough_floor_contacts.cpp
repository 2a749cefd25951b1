#include "contact/rough_floor_contacts.h"

#include <sstream>

#include "base/parallel.h"
#include "contact/kernel.h"
#include "contact/overlap_message.h"
#include "narrow/sphere_gap.h"

namespace runout::engine {
namespace {

using Law = law::ContactLaw;

}  // namespace

void RoughFloorContacts::init(const World& w, const RoughFloorDef& def, const ContactMaterial& m) {
  lattice_ = RoughFloorLattice(def);
  m_ = m;
  const std::size_t slots = static_cast<std::size_t>(w.size()) * kSlots;
  site_.assign(slots, -1);
  xi_.assign(slots, Vec3::Zero());
  roll_.assign(slots, Vec3::Zero());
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
      const double r = w.radius[i];
      const double r_sum = r + r_f;
      const double r_eff = r * r_f / r_sum;
      // Spheres: of r_A + r_B, half the polyhedral limit, as for a grain pair (the fixed sphere is one).
      const double limit = ctx.max_overlap_rel * 0.5 * r_sum;
      const double g_n = Law::dampingCoefficient(m_, w.mass[i], 1);  // m_eff = m: the site does not move
      int* slot = &site_[static_cast<std::size_t>(i) * kSlots];
      Vec3* xi = &xi_[static_cast<std::size_t>(i) * kSlots];
      Vec3* roll = &roll_[static_cast<std::size_t>(i) * kSlots];
      unsigned used = 0;  // bit q: slot q touched in this evaluation
      bool failed = false;
      lattice_.forEachNear(w.x[i], r_sum, [&](int s) {
        if (failed) return;
        ++evals;
        ContactGap gap;
        if (!sphereGap(w.x[i], sites[s], r_sum, gap.n, gap.overlap)) return;
        gap.base = w.x[i];
        int q = -1;
        for (int k = 0; k < kSlots; ++k)
          if (slot[k] == s) q = k;
        const bool first = q < 0;
        if (first) {
          for (int k = 0; k < kSlots && q < 0; ++k)
            if (slot[k] < 0) q = k;
          if (q < 0) {  // see kSlots: only a grain driven deep into the layer gets here
            FailureNote fn;
            fn.order = i;
            fn.kind = FailureKind::kFloorOverlap;
            fn.grain = i;
            std::ostringstream os;
            os << "more than " << kSlots
               << " simultaneous contacts with the rough floor's spheres (the grain "
               << "is pressed into the fixed layer): " << kFloorOverlapHint;
            fn.message = os.str();
            note.merge(fn);
            failed = true;
            return;
          }
          slot[q] = s;
          xi[q].setZero();
          roll[q].setZero();
        }
        used |= 1u << q;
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
        if (rolling) {
          const Vec3 mr = Law::rolling(m_, r_eff, res.force.fn, w.omega[i], dt, roll[q]);
          w.torque[i] += mr;
          if (energy) energy->tr[i] += mr;
        }
        if (ctx.capture) captured_.push_back({i, kContactFloor, res.g.point, -res.force.f, res.g.overlap});
      });
      // A site that no longer touches loses its history (the sphere-pair rule).
      for (int k = 0; k < kSlots; ++k) {
        if (slot[k] >= 0 && !(used & (1u << k))) {
          slot[k] = -1;
          xi[k].setZero();
          roll[k].setZero();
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
    for (int k = 0; k < kSlots; ++k) {
      const std::size_t q = static_cast<std::size_t>(i) * kSlots + k;
      if (site_[q] < 0) continue;
      const double dist = (lattice_.sites()[site_[q]] - w.x[i]).norm();
      if (dist >= r_sum) continue;
      law::ContactGeom g{Vec3::Zero(), r_sum - dist, Vec3::Zero()};
      e[0] += Law::normalEnergy(m_, g);
      e[1] += Law::tangentialEnergy(m_, xi_[q]);
      e[2] += Law::rollingEnergy(m_, w.radius[i] * r_f / r_sum, roll_[q]);
    }
  }
  return e;
}

FailureNote RoughFloorContacts::checkExtent(const World& w) const {
  FailureNote note;
  for (int i = 0; i < w.size(); ++i) {
    if (lattice_.covers(w.x[i], w.radius[i])) continue;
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
