// Grain-wall contacts: every grain against every present wall (floor, then tube), in parallel over
// grains. A grain's wall histories belong to it alone (one per sphere, one per core vertex), so each
// iteration writes only its own grain: no gather is needed and the sum order per grain is fixed.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "contact/contact_context.h"
#include "contact/law/patch_law.h"
#include "contact/wall.h"
#include "engine/world/world.h"
#include "world/heap_bytes.h"

namespace runout::engine {

/// Contact histories against one wall: per grain (spheres) or per core vertex (polyhedra).
struct WallHistory {
  std::vector<Vec3> xi;             ///< tangential [m]
  std::vector<Vec3> roll;           ///< rolling (spheres) [rad]
  std::vector<std::uint8_t> touch;  ///< touching at the last step
  /// The patch law (polyhedra): one tangential history per grain against this wall, and its touching flag.
  std::vector<Vec3> grain_xi;
  std::vector<law::TwistHistory> grain_twist;  ///< the patch law's twist spring per grain
  std::vector<std::uint8_t> grain_touch;
  bool sized = false;  ///< WallContacts::set allocated them (remove() frees them)
  void reset();
};

class WallContacts {
 public:
  static constexpr int kFloor = 0, kTube = 1;

  /// Note the history size for `w` (per core vertex or per sphere; per grain for polyhedra under the patch
  /// law, `patch`); a wall is absent until set().
  void init(const World& w, bool patch);
  /// Put wall k in place with zero histories (or replace it, keeping them).
  void set(int k, const Wall& wall);
  /// Remove wall k; its histories go with it.
  void remove(int k);
  bool present(int k) const { return present_[k]; }
  const Wall& wall(int k) const { return walls_[k]; }
  const WallHistory& history(int k) const { return hist_[k]; }

  /// Spheres: list the grains that may touch a present wall before they are next re-listed by the Verlet
  /// list, from their reference positions `x_ref` (VerletList::xRef) and the list's skin, with each one's
  /// damping coefficient against each wall. To be called after every Verlet rebuild (full or partial) and
  /// whenever candidatesStale() (a wall set or removed since). Polyhedra: nothing (their loop visits every
  /// grain).
  void listCandidates(const World& w, const std::vector<Vec3>& x_ref, double skin_m);
  bool candidatesStale() const { return stale_; }
  /// Spheres: the candidates' grains, in increasing order (listCandidates).
  const std::vector<int>& candidates() const { return cand_; }

  /// Add every wall force to w.force / w.torque (and to `energy`). `reach`: each grain's farthest core
  /// vertex [m]; `margin`: a polyhedral grain whose centre is farther than bound + margin from a wall is
  /// skipped [m].
  void evaluate(World& w, const std::vector<double>& reach, double margin, const ContactContext& ctx,
                GrainEnergy* energy, FailureNote& failure);

  /// Spheres, no capture: evaluate()'s work for the candidates whose grain lies in [grain_lo, grain_hi),
  /// failures into `note`; for the thread that owns those grains once their pair forces are complete
  /// (GrainContacts' sphere split, which calls it inside its parallel region: one region a step fewer).
  void evaluateGrains(World& w, const ContactContext& ctx, GrainEnergy* energy, int grain_lo, int grain_hi,
                      FailureNote& note);

  /// Its histories and candidates (walls.*), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const {
    HeapBytes h;
    for (const WallHistory& w : hist_) h.add(w.xi, w.roll, w.touch, w.grain_xi, w.grain_twist, w.grain_touch);
    addItem(out, "walls.histories", h);
    addItem(out, "walls.candidates", HeapBytes{}.add(cand_, cand_walls_, cand_gn_, notes_, captured_));
  }

 private:
  /// evaluate()'s loop over the candidates (spheres) or grains (polyhedra) j_lo .. j_hi - 1.
  void range(World& w, const std::vector<double>& reach, double margin, const ContactContext& ctx,
             GrainEnergy* energy, int j_lo, int j_hi, FailureNote& note);

  std::array<Wall, 2> walls_{};
  std::array<bool, 2> present_{false, false};
  std::array<WallHistory, 2> hist_;  ///< allocated by set(), freed by remove()
  bool poly_ = false;
  std::size_t slots_ = 0;
  std::size_t grain_slots_ = 0;
  /// Spheres, the wall candidates (listCandidates), in increasing grain order so that a grain's floor and
  /// tube forces are added in the order of the loop over every grain. Grain cand_[j] may touch wall k
  /// when bit k of cand_walls_[j] is set; cand_gn_[k][j] is its damping coefficient against that wall.
  /// Why nothing is lost: a grain stays within half the skin of its reference until it is re-listed (the
  /// Verlet trigger, checked before every force evaluation), and a wall's gap is 1-Lipschitz in the
  /// position (a plane's z; the tube's R - rho), so a grain with gap(x_ref) >= r + skin has gap(x) >=
  /// r + skin / 2 at every evaluation until then: it is apart from the wall, with a margin of half the
  /// skin against the few ulps of rounding in gap() (skin 0: x = x_ref bitwise, the same gap). The loop
  /// over every grain would take its "apart" branch, which only clears a spring that touched at the last
  /// step; a grain whose touch flag is set is therefore listed whatever its gap (so the loop clears it as
  /// before), and a grain not listed has a zero flag and history, which nothing but the loop sets.
  /// g_n is the same call on the same mass and material (fixed between re-listings: a world edited by
  /// hand goes through Solver::invalidateLists, which re-lists it), so the same bits.
  /// Rejected: a list per wall, looped one wall after the other: the thread blocks of two lists split at
  /// different grains, so one grain's floor and tube forces could be added by two threads at once.
  std::vector<int> cand_;
  std::vector<std::uint8_t> cand_walls_;
  std::array<std::vector<double>, 2> cand_gn_;
  bool stale_ = true;
  std::vector<FailureNote> notes_;
  std::array<std::vector<ContactRecord>, 2> captured_;
};

}  // namespace runout::engine
