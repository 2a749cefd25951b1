#include "contact/wall_contacts.h"

#include <algorithm>

#include "base/parallel.h"
#include "base/release.h"
#include "contact/kernel.h"
#include "contact/overlap_message.h"
#include "contact/patch_contacts.h"
#include "engine/base/assert.h"

namespace runout::engine {
namespace {

using Law = law::ContactLaw;

}  // namespace

void WallHistory::reset() {
  for (auto& x : xi) x.setZero();
  for (auto& x : roll) x.setZero();
  for (auto& x : touch) x = 0;
  for (auto& x : grain_xi) x.setZero();
  for (auto& x : grain_twist) x = law::TwistHistory{};
  for (auto& x : grain_touch) x = 0;
}

void WallContacts::init(const World& w, bool patch) {
  stale_ = true;
  poly_ = w.shape == GrainShape::kSpheroPolyhedron;
  // A law's histories only: the feature sum's per core vertex (25 B each, ~680 B a Voronoi grain a wall)
  // or the patch law's per grain (41 B); both were held for polyhedra, one of them unused.
  const bool per_grain = poly_ && patch;
  slots_ = per_grain ? 0
           : poly_   ? static_cast<std::size_t>(w.shapes.vertCount())
                     : static_cast<std::size_t>(w.size());
  grain_slots_ =
      per_grain ? static_cast<std::size_t>(w.size()) : 0;  // the patch law's per-grain wall springs
}

// A wall's history exists while the wall does: the tube's (49 bytes a sphere, 25 a core vertex) is freed
// when the column is released rather than held, zero, for the whole run-out.
void WallContacts::set(int k, const Wall& wall) {
  walls_[k] = wall;
  stale_ = true;
  present_[k] = true;
  WallHistory& h = hist_[k];
  if (h.sized) return;  // replaced: the histories stay
  h.sized = true;
  h.xi.assign(slots_, Vec3::Zero());
  h.roll.assign(poly_ ? 0 : slots_, Vec3::Zero());
  h.touch.assign(slots_, 0);
  h.grain_xi.assign(grain_slots_, Vec3::Zero());
  h.grain_twist.assign(grain_slots_, law::TwistHistory{});
  h.grain_touch.assign(grain_slots_, 0);
}

void WallContacts::remove(int k) {
  present_[k] = false;
  stale_ = true;
  WallHistory& h = hist_[k];
  h.sized = false;
  release(h.xi);
  release(h.roll);
  release(h.touch);
  release(h.grain_xi);
  release(h.grain_twist);
  release(h.grain_touch);
}

void WallContacts::listCandidates(const World& w, const std::vector<Vec3>& x_ref, double skin_m) {
  stale_ = false;
  cand_.clear();
  cand_walls_.clear();
  for (auto& g : cand_gn_) g.clear();
  if (poly_) return;
  const int n = w.size();
  for (int i = 0; i < n; ++i) {
    const double r = w.radius[i];
    const double reach = r + skin_m;
    std::uint8_t bits = 0;
    for (int k = 0; k < 2; ++k) {
      if (!present_[k]) continue;
      const Wall& wall = walls_[k];
      const bool near = !wall.surelyApart(x_ref[i], reach) && wall.gap(x_ref[i]) < reach;
      if (near || hist_[k].touch[i]) bits |= static_cast<std::uint8_t>(1u << k);
    }
    if (bits == 0) continue;
    cand_.push_back(i);
    cand_walls_.push_back(bits);
    for (int k = 0; k < 2; ++k)
      cand_gn_[k].push_back((bits >> k) & 1u ? Law::dampingCoefficient(walls_[k].material, w.mass[i], 1)
                                             : 0.0);
  }
}

void WallContacts::evaluate(World& w, const std::vector<double>& reach, double margin,
                            const ContactContext& ctx, GrainEnergy* energy, FailureNote& failure) {
  const int n = w.size();
  const bool poly = w.shape == GrainShape::kSpheroPolyhedron;
  // Spheres visit only the wall candidates (listCandidates), polyhedra every grain.
  const int items = poly ? n : static_cast<int>(cand_.size());
  RUNOUT_ASSERT(poly || !stale_);
  const int nt = ctx.capture ? 1 : loopThreads(ctx.threads, items);
  notes_.assign(nt, FailureNote{});
  if (ctx.capture) captured_[0].clear(), captured_[1].clear();
  if (ctx.patch && poly)
    for (int k = 0; k < 2; ++k) ctx.patch->wall_energy[k].assign(n, 0.0);  // walls absent store none
  parallelRun(nt, [&](int t, int T) {
    const auto [j_lo, j_hi] = blockOf(items, t, T);
    range(w, reach, margin, ctx, energy, static_cast<int>(j_lo), static_cast<int>(j_hi), notes_[t]);
  });
  for (const FailureNote& note : notes_) failure.merge(note);
  if (ctx.capture)
    for (const auto& c : captured_) ctx.capture->insert(ctx.capture->end(), c.begin(), c.end());
}

void WallContacts::range(World& w, const std::vector<double>& reach, double margin, const ContactContext& ctx,
                         GrainEnergy* energy, int j_lo, int j_hi, FailureNote& note) {
  const int n = w.size();
  const bool poly = w.shape == GrainShape::kSpheroPolyhedron;
  const double dt = ctx.dt;
  const ShapeTable& s = w.shapes;
  const std::vector<Vec3>& vw = w.vert_world;
  for (int j = j_lo; j < j_hi; ++j) {
    const int i = poly ? j : cand_[j];
    // Frozen on the wall: the springs keep their state (a capture wants every contact).
    if (ctx.asleep && !ctx.capture && ctx.asleep[i]) continue;
    const Body A{w.x[i], w.v[i], w.omega[i]};
    const double r = w.radius[i];
    const unsigned bits = poly ? 3u : cand_walls_[j];
    for (int k = 0; k < 2; ++k) {
      if (!present_[k] || !((bits >> k) & 1u)) continue;
      const Wall& wall = walls_[k];
      const ContactMaterial& m = wall.material;
      WallHistory& h = hist_[k];
      auto fail = [&](const ContactGap& gap, double limit, double m_eff) {
        FailureNote fn;
        fn.order = static_cast<std::int64_t>(k) * n + i;
        fn.kind = wall.overlap_kind;
        fn.grain = i;
        fn.message = overlapMessage(wall.overlap_hint, gap.overlap, limit, approachSpeed(gap, A, nullptr, r),
                                    m_eff, m.k_n);
        note.merge(fn);
      };
      auto apply = [&](const KernelResult& res) {
        applyWallResult(w, i, res, energy);
        if (ctx.capture)
          captured_[k].push_back({i, wall.record_id, res.g.point, -res.force.f, res.g.overlap});
      };
      if (!poly) {
        const bool apart = wall.surelyApart(w.x[i], r);
        const double gap_c = apart ? r : wall.gap(w.x[i]);
        if (apart || gap_c >= r) {
          if (h.touch[i]) {
            h.xi[i].setZero();
            h.roll[i].setZero();
            h.touch[i] = 0;
          }
          continue;
        }
        const bool first = h.touch[i] == 0;
        h.touch[i] = 1;
        const ContactGap gap{wall.normal(w.x[i]), r - gap_c, w.x[i], 1.0};
        const double limit = ctx.max_overlap_rel * r;
        const KernelResult res =
            contactKernel(gap, A, nullptr, {m, cand_gn_[k][j], dt, limit, r, first}, h.xi[i]);
        if (!res.ok) {
          fail(gap, limit, w.mass[i]);
          continue;
        }
        apply(res);
        if (Law::RollingSlot::active(m)) {
          const Vec3 mr = Law::rolling(m, r, res.force.fn, w.omega[i], dt, h.roll[i]);
          w.torque[i] += mr;
          if (energy) energy->tr[i] += mr;
        }
        continue;
      }
      if (ctx.patch) {  // the patch law: one manifold per grain and wall (contact/patch_contacts.h)
        if (wall.surelyApart(w.x[i], w.bound_radius[i] + margin) ||
            wall.gap(w.x[i]) >= w.bound_radius[i] + margin) {
          if (h.grain_touch[i])
            h.grain_xi[i].setZero(), h.grain_twist[i] = law::TwistHistory{}, h.grain_touch[i] = 0;
          continue;
        }
        const double limit = ctx.max_overlap_rel * (r + reach[i]);
        const PatchContacts::WallResult res =
            patchWallContact(*ctx.patch, w, i, wall, m, dt, limit, h.grain_xi[i], h.grain_twist[i],
                             h.grain_touch[i], ctx.patch->wall_energy[k][i], apply);
        if (!res.ok) {
          fail(res.failed, limit, w.mass[i]);
          continue;
        }
        w.torque[i] -= res.twist;  // after the points' forces, in the same order every step
        if (energy) energy->tt[i] -= res.twist;
        continue;
      }
      if (wall.gap(w.x[i]) >= w.bound_radius[i] + margin) continue;
      const int v0 = s.vert_begin[i], v1 = s.vert_begin[i + 1];
      // For a convex core against a plane or the inside of a cylinder the nearest core point is a
      // vertex (the gap is concave along any edge), so vertex contacts are exact; a face lying flat
      // gives one contact per vertex of that face.
      int springs = 0;
      for (int v = v0; v < v1; ++v) {
        if (wall.gap(vw[v]) < r) {
          ++springs;
        } else if (h.touch[v]) {
          h.xi[v].setZero();
          h.touch[v] = 0;
        }
      }
      if (springs == 0) continue;
      // A plane or a cylinder keeps its normal however deep a vertex goes, so nothing flips when the
      // core itself crosses the wall (unlike a feature pair): the guard only catches a grain driven into
      // the wall by a fraction of its own size. Against r_s alone it would stop a sphero-cube landing on
      // a vertex at 0.7 m/s with the paper's k_n (test_extremes, FastGrains...).
      const double limit = ctx.max_overlap_rel * (r + reach[i]);
      const double g_n = Law::dampingCoefficient(m, w.mass[i], springs);
      for (int v = v0; v < v1; ++v) {
        const double gap_v = wall.gap(vw[v]);
        if (gap_v >= r) continue;
        const ContactGap gap{wall.normal(vw[v]), r - gap_v, vw[v], 1.0};
        const KernelResult res =
            contactKernel(gap, A, nullptr, {m, g_n, dt, limit, r, h.touch[v] == 0}, h.xi[v]);
        if (!res.ok) {
          fail(gap, limit, w.mass[i] / springs);
          break;
        }
        h.touch[v] = 1;
        apply(res);
      }
    }
  }
}

void WallContacts::evaluateGrains(World& w, const ContactContext& ctx, GrainEnergy* energy, int grain_lo,
                                  int grain_hi, FailureNote& note) {
  RUNOUT_ASSERT(w.shape != GrainShape::kSpheroPolyhedron && !stale_ && !ctx.capture);
  const auto j_lo = std::lower_bound(cand_.begin(), cand_.end(), grain_lo) - cand_.begin();
  const auto j_hi = std::lower_bound(cand_.begin() + j_lo, cand_.end(), grain_hi) - cand_.begin();
  static const std::vector<double> kNoReach;  // spheres: read only by the polyhedral branches
  range(w, kNoReach, 0.0, ctx, energy, static_cast<int>(j_lo), static_cast<int>(j_hi), note);
}

}  // namespace runout::engine
