// Fixed-size Eigen aliases and small numeric helpers shared by every stage of gust.
#pragma once

#include <cmath>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/attributes.hpp"

namespace gust {

template <typename Scalar, int N>
using Vec = Eigen::Matrix<Scalar, N, 1>;
template <typename Scalar, int R, int C>
using Mat = Eigen::Matrix<Scalar, R, C>;

template <typename Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Vec4 = Eigen::Matrix<Scalar, 4, 1>;
template <typename Scalar>
using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
template <typename Scalar>
using Quat = Eigen::Quaternion<Scalar>;

/// Standard gravity [m/s^2]; world frame is ENU so g = [0, 0, -kGravity].
inline constexpr double kGravity = 9.81;

template <typename Scalar>
Vec3<Scalar> gravity_W() {
  return Vec3<Scalar>(Scalar(0), Scalar(0), Scalar(-kGravity));
}

/// True when every coefficient is finite (no NaN, no Inf). x − x is 0 for a finite x and NaN
/// otherwise, so one sum over the entries decides. Written as a loop rather than Eigen's
/// allFinite(), whose comparison evaluators gcc leaves out of line at -Os (a microcontroller
/// build), where the input checks then cost a third of a PID step.
template <typename Derived>
bool all_finite(const Eigen::DenseBase<Derived>& m) noexcept {
  using S = typename Derived::Scalar;
  S acc = S(0);
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) acc += m.coeff(i, j) - m.coeff(i, j);
  return acc == acc;
}

template <typename Scalar>
bool is_finite(Scalar v) noexcept {
  using std::isfinite;
  return isfinite(v);
}

/// True where Eigen's packet division of Scalar is inexact: 32-bit ARM NEON has no divide
/// instruction, and Eigen's float packet division there is a reciprocal estimate refined by a
/// single Newton step, about 16 correct bits. Its normalize(), normalized() and every vector
/// divided by a scalar go through it: a float quaternion normalised that way came out off-unit
/// by up to 1.5e-5, and the rotation built from it was wrong by as much, a hundred times float's
/// rounding. Double has no NEON packets on 32-bit ARM, and every other target divides exactly.
template <typename Scalar>
inline constexpr bool kInexactPacketDivision =
#if defined(EIGEN_VECTORIZE_NEON) && !EIGEN_ARCH_ARM64
    std::is_same<Scalar, float>::value;
#else
    false;
#endif

/// v / s for a vector or matrix v and a scalar s, exact on every target: where the packet
/// division is inexact (kInexactPacketDivision), one scalar reciprocal and a multiplication.
/// An Eigen expression, like v / s itself (so it fuses into the surrounding expression): use it
/// within one statement, or assign it to a plain matrix.
template <typename Derived>
GUST_ALWAYS_INLINE auto divided(const Eigen::MatrixBase<Derived>& v, typename Derived::Scalar s) noexcept {
  using S = typename Derived::Scalar;
  if constexpr (kInexactPacketDivision<S>) {
    return v * (S(1) / s);
  } else {
    return v / s;
  }
}

/// v /= s as divided() computes it (Eigen's own compound division where that is exact).
template <typename Derived>
GUST_ALWAYS_INLINE void divide_in_place(Eigen::MatrixBase<Derived>& v, typename Derived::Scalar s) noexcept {
  using S = typename Derived::Scalar;
  if constexpr (kInexactPacketDivision<S>) {
    v *= S(1) / s;
  } else {
    v /= s;
  }
}

/// Scales v to unit norm in place (a zero vector is left as it is, as Eigen's normalize()
/// leaves it), exact on every target: Eigen's normalize() where its division is exact, one
/// scalar reciprocal and a multiplication where it is not (kInexactPacketDivision). gust
/// normalises only this way.
template <typename Derived>
GUST_ALWAYS_INLINE void normalize_in_place(Eigen::MatrixBase<Derived>& v) noexcept {
  using S = typename Derived::Scalar;
  const S n2 = v.squaredNorm();
  if (!(n2 > S(0))) return;
  if constexpr (kInexactPacketDivision<S>) {
    v *= S(1) / Eigen::numext::sqrt(n2);
  } else {
    v /= Eigen::numext::sqrt(n2);
  }
}
template <typename Scalar>
GUST_ALWAYS_INLINE void normalize_in_place(Quat<Scalar>& q) noexcept {
  normalize_in_place(q.coeffs());
}
/// v / ‖v‖ as normalize_in_place() computes it.
template <typename Derived>
GUST_ALWAYS_INLINE typename Derived::PlainObject normalized(const Eigen::MatrixBase<Derived>& v) noexcept {
  if constexpr (kInexactPacketDivision<typename Derived::Scalar>) {
    typename Derived::PlainObject r = v;
    normalize_in_place(r);
    return r;
  } else {
    return v.normalized();
  }
}
// Spelled out rather than as Quat(normalized(q.coeffs())), which is the same arithmetic but
// cost the armv7 EKF step 1.2 % through code layout (its front end's Euler conversion).
template <typename Scalar>
GUST_ALWAYS_INLINE Quat<Scalar> normalized(const Quat<Scalar>& q) noexcept {
  if constexpr (kInexactPacketDivision<Scalar>) {
    Quat<Scalar> r = q;
    normalize_in_place(r);
    return r;
  } else {
    return q.normalized();
  }
}

template <typename Scalar>
constexpr Scalar clamp(Scalar v, Scalar lo, Scalar hi) noexcept {
  return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace gust
