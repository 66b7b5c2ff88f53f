// Conversions between gust's frames (world ENU, body FLU; REP-103 and the paper's g = −9.81 e_z)
// and PX4's (world NED, body FRD), for vectors, quaternions and Euler angles.
//   ENU → NED: (x, y, z) ↦ (y, x, −z)       FLU → FRD: (x, y, z) ↦ (x, −y, −z)
// Both maps are proper rotations and their own inverses, so the same functions convert back.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/types.hpp"
#include "gust/geometry/euler.hpp"

namespace gust {

/// A world vector (position, velocity, force) from ENU to NED, or back.
template <typename Derived>
Vec3<typename Derived::Scalar> enu_to_ned(const Eigen::MatrixBase<Derived>& v) {
  return Vec3<typename Derived::Scalar>(v(1), v(0), -v(2));
}
template <typename Derived>
Vec3<typename Derived::Scalar> ned_to_enu(const Eigen::MatrixBase<Derived>& v) {
  return enu_to_ned(v);
}

/// A body vector (rates, torque, acceleration) from FLU to FRD, or back.
template <typename Derived>
Vec3<typename Derived::Scalar> flu_to_frd(const Eigen::MatrixBase<Derived>& v) {
  return Vec3<typename Derived::Scalar>(v(0), -v(1), -v(2));
}
template <typename Derived>
Vec3<typename Derived::Scalar> frd_to_flu(const Eigen::MatrixBase<Derived>& v) {
  return flu_to_frd(v);
}

namespace detail {
// q_NED_ENU: rotation taking ENU coordinates to NED ones (π about the axis (1, 1, 0)/√2).
template <typename Scalar>
Quat<Scalar> q_ned_enu() {
  const Scalar h = Scalar(0.70710678118654752440);
  return Quat<Scalar>(Scalar(0), h, h, Scalar(0));
}
// q_FLU_FRD: π about body x.
template <typename Scalar>
Quat<Scalar> q_flu_frd() {
  return Quat<Scalar>(Scalar(0), Scalar(1), Scalar(0), Scalar(0));
}
}  // namespace detail

/// Attitude q_ENU_FLU (gust) → q_NED_FRD (PX4): q_NED_FRD = q_NED_ENU ⊗ q_ENU_FLU ⊗ q_FLU_FRD.
template <typename Scalar>
Quat<Scalar> attitude_enu_flu_to_ned_frd(const Quat<Scalar>& q_enu_flu) {
  return canonical(Quat<Scalar>(detail::q_ned_enu<Scalar>() * q_enu_flu * detail::q_flu_frd<Scalar>()));
}

/// Attitude q_NED_FRD (PX4) → q_ENU_FLU (gust).
template <typename Scalar>
Quat<Scalar> attitude_ned_frd_to_enu_flu(const Quat<Scalar>& q_ned_frd) {
  return canonical(Quat<Scalar>(detail::q_ned_enu<Scalar>().conjugate() * q_ned_frd *
                                detail::q_flu_frd<Scalar>().conjugate()));
}

/// ZYX Euler angles in ENU/FLU → ZYX Euler angles in NED/FRD (through the quaternion; for a
/// small tilt this is roll ↦ roll, pitch ↦ −pitch, yaw ↦ π/2 − yaw).
template <typename Derived>
Vec3<typename Derived::Scalar> euler_enu_flu_to_ned_frd(const Eigen::MatrixBase<Derived>& rpy) {
  return euler_from_quaternion(attitude_enu_flu_to_ned_frd(quaternion_from_euler(rpy)));
}
template <typename Derived>
Vec3<typename Derived::Scalar> euler_ned_frd_to_enu_flu(const Eigen::MatrixBase<Derived>& rpy) {
  return euler_from_quaternion(attitude_ned_frd_to_enu_flu(quaternion_from_euler(rpy)));
}

}  // namespace gust
