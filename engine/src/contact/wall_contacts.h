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
  void reset();
};

class WallContacts {
 public:
  static constexpr int kFloor = 0, kTube = 1;

  /// Note the history size for `w` (per core vertex or per sphere); a wall is absent until set().
  void init(const World& w);
  /// Put wall k in place with zero histories (or replace it, keeping them).
  void set(int k, const Wall& wall);
  /// Remove wall k; its histories go with it.
  void remove(int k);
  bool present(int k) const { return present_[k]; }
  const Wall& wall(int k) const { return walls_[k]; }
  const WallHistory& history(int k) const { return hist_[k]; }

  /// Add every wall force to w.force / w.torque (and to `energy`). `reach`: each grain's farthest core
  /// vertex [m]; `margin`: a polyhedral grain whose centre is farther than bound + margin from a wall is
  /// skipped [m].
  void evaluate(World& w, const std::vector<double>& reach, double margin, const ContactContext& ctx,
                GrainEnergy* energy, FailureNote& failure);

 private:
  std::array<Wall, 2> walls_{};
  std::array<bool, 2> present_{false, false};
  std::array<WallHistory, 2> hist_;  ///< allocated by set(), freed by remove()
  bool poly_ = false;
  std::size_t slots_ = 0;
  std::size_t grain_slots_ = 0;
  std::vector<FailureNote> notes_;
  std::array<std::vector<ContactRecord>, 2> captured_;
};

}  // namespace runout::engine
