// The poured sphere column (issue 12, docs/engine.md 10.1 "Poured columns"): a random loose cloud settles
// in the tube under gravity, the grains above the asked height are trimmed and the rest settles again.
// Internal to the scene: buildColumn calls it for ColumnDef::sphere_build == SphereBuild::kPoured.
#pragma once

#include <functional>

#include "engine/scene/column.h"

namespace runout::engine {

/// Solver parameters of the scene for a lightest grain of m_min [kg] (the time step depends on it).
using SceneParamsFn = std::function<SolverParams(double m_min_kg)>;

/// Fill `scene.world` (shape kSphere, empty) with a poured column for `def` and record the build in
/// `scene.info` (H_i_m is the settled height; build_error is set when the settling failed numerically).
/// The settling uses the run's materials and tube (`params` of the cloud's lightest grain). Deterministic
/// for a given def: the settle's bits do not depend on the thread count.
void pourSpheres(const ColumnDef& def, const SceneParamsFn& params, ColumnScene& scene);

}  // namespace runout::engine
