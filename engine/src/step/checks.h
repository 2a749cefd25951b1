// The state checks after a step (every 16 steps): a typed failure for a non-finite state or a grain that
// tunnelled through the floor.
#pragma once

#include "contact/contact_context.h"
#include "engine/world/world.h"

namespace runout::engine {

/// The first grain (in index order) whose state is not finite or whose centre is below -floor_escape_m
/// (when there is a floor); an empty note when none.
FailureNote checkState(const World& w, bool floor, double floor_escape_m);

/// checkState on grains [lo, hi) alone (the sphere split's blocks, each by its owner at the end of the
/// fused step): the first of the blocks' notes (FailureNote::merge, by grain) is checkState's.
FailureNote checkStateRange(const World& w, bool floor, double floor_escape_m, int lo, int hi);

}  // namespace runout::engine
