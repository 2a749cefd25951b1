// Small math vocabulary of the engine: Eigen fixed-size types under short names.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace runout::engine {

using Vec3 = Eigen::Vector3d;     ///< 3-vector (unit: whatever the field says, SI)
using Mat3 = Eigen::Matrix3d;     ///< 3x3 matrix
using Quat = Eigen::Quaterniond;  ///< unit quaternion, body frame -> world frame

/// Gravitational acceleration magnitude [m/s^2]; gravity points along -z.
inline constexpr double kGravity = 9.81;
inline constexpr double kPi = 3.14159265358979323846;

}  // namespace runout::engine
