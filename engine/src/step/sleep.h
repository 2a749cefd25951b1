// Grain sleeping (SolverParams::sleep_speed_m_s, docs/engine.md 14): a grain whose speed stays below the
// threshold for sleep_time_s is frozen; a touching neighbour moving faster wakes it (flagged by the
// contact gather, applied here after the step).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/world/world.h"
#include "world/heap_bytes.h"

namespace runout::engine {

class Sleep {
 public:
  /// Off unless speed_m_s > 0. `reach`: each grain's farthest core vertex [m].
  void init(const World& w, double speed_m_s, double time_s, const std::vector<double>& reach);
  bool on() const { return on_; }
  bool asleep(int i) const { return on_ && asleep_[i] != 0; }
  const std::uint8_t* asleepFlags() const { return on_ ? asleep_.data() : nullptr; }
  std::uint8_t* wakeFlags() { return on_ ? wake_.data() : nullptr; }
  const double* speeds() const { return on_ ? speed_.data() : nullptr; }
  double threshold() const { return speed_m_s_; }

  /// Wake every grain.
  void wakeAll();

  /// After the second half kick: wake the flagged grains (their force of this step is dropped), put to
  /// sleep the ones slow for sleep_time_s. The kinetic energy a grain has when it falls asleep is
  /// subtracted from *damping_work (null: no account). Returns the number asleep; counts wakes.
  std::int64_t update(World& w, double dt_s, double* damping_work, std::int64_t& wakes);

  /// Its per-grain arrays (sleep), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const {
    addItem(out, "sleep", HeapBytes{}.add(asleep_, wake_, still_s_, speed_, lever_));
  }

 private:
  bool on_ = false;
  double speed_m_s_ = 0.0, time_s_ = 0.0;
  std::vector<std::uint8_t> asleep_, wake_;  ///< (ngrain)
  std::vector<double> still_s_;              ///< (ngrain) time slow so far [s]
  std::vector<double> speed_;                ///< (ngrain) |v| + |omega| l after the last step [m/s]
  std::vector<double> lever_;                ///< (ngrain) l: centre to farthest surface point [m]
};

}  // namespace runout::engine
