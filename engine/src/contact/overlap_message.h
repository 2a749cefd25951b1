// The failure message of an overlap guard: how deep, how fast, and about which stiffness would have held
// it.
#pragma once

#include <string>

namespace runout::engine {

inline constexpr char kGrainOverlapHint[] =
    "overlap beyond the allowed fraction of the sphero-radii (time step too large, stiffness too low for "
    "the load, or grains too fast: lower dt_safety, raise k_n_N_m or sphero_radius_rel)";
inline constexpr char kFloorOverlapHint[] =
    "overlap with the floor beyond the limit (impact too fast for the contact stiffness, or the time step "
    "too large: raise k_n_N_m, lower dt_safety)";
inline constexpr char kTubeOverlapHint[] =
    "overlap with the tube beyond the limit (pressed too hard for the contact stiffness, or the time step "
    "too large: raise k_n_N_m, lower dt_safety)";
inline constexpr char kCoresTouchHint[] =
    "the cores touch (overlap reached the sum of the sphero-radii): time step too large or stiffness too "
    "low";

/// An undamped contact stores the impact energy 1/2 m_eff v_n^2 + 1/2 k_n delta^2 (the state now) as
/// 1/2 k delta_max^2, so k_n >= (m_eff v_n^2 + k_n delta^2) / limit^2 keeps delta_max within the limit.
std::string overlapMessage(const char* hint, double overlap, double limit, double v_n, double m_eff,
                           double k_n);

}  // namespace runout::engine
