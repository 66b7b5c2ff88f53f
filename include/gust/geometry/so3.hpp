// SO(3) basics shared by every attitude parameterisation in gust: skew/vee, angle wrapping,
// the quaternion exponential/logarithm (rotation vector ↔ unit quaternion) and the right
// Jacobian of SO(3) with its inverse (Solà, Deray, Atchuthan 2018, "A micro Lie theory",
// eqs. (143)–(146)). Quaternions are Hamilton, body→world, with q ⊗ exp(δ) a perturbation in
// the body frame ("right" perturbation).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/attributes.hpp"
#include "gust/core/types.hpp"

namespace gust {

/// [v]×, the matrix with [v]× a = v × a.
template <typename Derived>
Mat3<typename Derived::Scalar> skew(const Eigen::MatrixBase<Derived>& v) {
  using S = typename Derived::Scalar;
  Mat3<S> m;
  m << S(0), -v(2), v(1), v(2), S(0), -v(0), -v(1), v(0), S(0);
  return m;
}

/// Inverse of skew() for a skew-symmetric matrix (takes the skew part of any 3×3).
template <typename Derived>
Vec3<typename Derived::Scalar> vee(const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  return Vec3<S>(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)) * S(0.5);
}

namespace detail {
/// wrap_pi for an angle outside (−π, π] (or NaN, which stays NaN).
template <typename Scalar>
GUST_COLD Scalar wrap_pi_outside(Scalar a) {
  const Scalar pi = Scalar(EIGEN_PI);
  const Scalar two_pi = Scalar(2) * pi;
  Scalar r = std::fmod(a + pi, two_pi);  // in (−2π, 2π)
  if (r <= Scalar(0)) r += two_pi;       // in (0, 2π]
  return r - pi;
}
}  // namespace detail

/// Wraps an angle to (−π, π]. The in-range test is split from the fmod so that the compiler
/// inlines it at every call (the filters' hot paths wrap angles that are almost always in range).
template <typename Scalar>
inline Scalar wrap_pi(Scalar a) {
  const Scalar pi = Scalar(EIGEN_PI);
  if (a > -pi && a <= pi) return a;
  return detail::wrap_pi_outside(a);
}

namespace detail {
// Threshold under which the closed forms are replaced by their Taylor series. The series
// below are accurate to O(θ⁴) ≈ 1e-16 (double) for θ² < 1e-8 and to float precision too.
template <typename Scalar>
constexpr Scalar small_angle_sq() {
  return Scalar(1e-8);
}
}  // namespace detail

/// exp: rotation vector (axis·angle, rad) → unit quaternion.
template <typename Derived>
Quat<typename Derived::Scalar> quaternion_exp(const Eigen::MatrixBase<Derived>& rotvec) {
  using S = typename Derived::Scalar;
  const S theta_sq = rotvec.squaredNorm();
  S w, k;  // q = [cos(θ/2), sin(θ/2)/θ · v]
  if (theta_sq < S(1e-2)) {
    // |θ| < 0.1, the range of a filter's per-step rotation |ω dt|: the Taylor series of
    // cos(h) and sin(h)/(2h) in h² = θ²/4 up to h⁸ are exact to rounding there (the first
    // terms left out are below 3e-20 relative), and cheaper than libm's sin and cos.
    const S h2 = theta_sq / S(4);
    w = S(1) + h2 * (S(-1) / S(2) + h2 * (S(1) / S(24) + h2 * (S(-1) / S(720) + h2 * (S(1) / S(40320)))));
    k = S(0.5) * (S(1) + h2 * (S(-1) / S(6) + h2 * (S(1) / S(120) + h2 * (S(-1) / S(5040) + h2 * (S(1) / S(362880))))));
  } else {
    const S theta = std::sqrt(theta_sq);
    w = std::cos(theta / S(2));
    k = std::sin(theta / S(2)) / theta;
  }
  return Quat<S>(w, k * rotvec(0), k * rotvec(1), k * rotvec(2));
}

/// log: unit quaternion → rotation vector of the shortest rotation (angle in [0, π]).
template <typename Scalar>
Vec3<Scalar> quaternion_log(const Quat<Scalar>& q_in) {
  // q and −q are the same rotation; taking w ≥ 0 gives the angle in [0, π].
  const Quat<Scalar> q = q_in.w() < Scalar(0) ? Quat<Scalar>(-q_in.coeffs()) : q_in;
  const Scalar n_sq = q.vec().squaredNorm();
  if (n_sq < detail::small_angle_sq<Scalar>()) {
    // θ/sin(θ/2) · (1/…) expanded: 2/w · (1 − n²/(3w²)) keeps O(n³) accuracy.
    const Scalar w = q.w();
    return (Scalar(2) / w) * (Scalar(1) - n_sq / (Scalar(3) * w * w)) * q.vec();
  }
  const Scalar n = std::sqrt(n_sq);
  return (Scalar(2) * std::atan2(n, q.w()) / n) * q.vec();
}

/// Right Jacobian of SO(3): exp(θ + dθ) ≈ exp(θ) ⊗ exp(J_r(θ) dθ).
template <typename Derived>
Mat3<typename Derived::Scalar> so3_right_jacobian(const Eigen::MatrixBase<Derived>& theta_v) {
  using S = typename Derived::Scalar;
  const S t2 = theta_v.squaredNorm();
  const Mat3<S> K = skew(theta_v);
  S a, b;  // J_r = I − a K + b K²
  if (t2 < detail::small_angle_sq<S>()) {
    a = S(0.5) - t2 / S(24);
    b = S(1) / S(6) - t2 / S(120);
  } else {
    const S t = std::sqrt(t2);
    a = (S(1) - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  return Mat3<S>::Identity() - a * K + b * K * K;
}

/// Inverse of the right Jacobian of SO(3) (valid for |θ| < 2π).
template <typename Derived>
Mat3<typename Derived::Scalar> so3_right_jacobian_inverse(
    const Eigen::MatrixBase<Derived>& theta_v) {
  using S = typename Derived::Scalar;
  const S t2 = theta_v.squaredNorm();
  const Mat3<S> K = skew(theta_v);
  S c;  // J_r⁻¹ = I + K/2 + c K²
  if (t2 < detail::small_angle_sq<S>()) {
    c = S(1) / S(12) + t2 / S(720);
  } else {
    const S t = std::sqrt(t2);
    c = S(1) / t2 - (S(1) + std::cos(t)) / (S(2) * t * std::sin(t));
  }
  return Mat3<S>::Identity() + S(0.5) * K + c * K * K;
}

/// The quaternion with w ≥ 0 among q and −q (same rotation), for comparisons and logging.
template <typename Scalar>
Quat<Scalar> canonical(const Quat<Scalar>& q) {
  return q.w() < Scalar(0) ? Quat<Scalar>(-q.coeffs()) : q;
}

/// Angle [rad] of the rotation between two unit quaternions (0 … π), sign-insensitive.
template <typename Scalar>
Scalar rotation_distance(const Quat<Scalar>& a, const Quat<Scalar>& b) {
  return quaternion_log(Quat<Scalar>(a.conjugate() * b)).norm();
}

/// Body-rate quaternion kinematics q̇ = ½ q ⊗ [0, ω_B] (paper §II-A written for body rates),
/// returned as coefficients in Eigen's (x, y, z, w) order.
template <typename Scalar, typename Derived>
Vec4<Scalar> quaternion_derivative(const Quat<Scalar>& q_W_B,
                                   const Eigen::MatrixBase<Derived>& omega_B) {
  const Quat<Scalar> w(Scalar(0), omega_B(0), omega_B(1), omega_B(2));
  return Scalar(0.5) * (q_W_B * w).coeffs();
}

/// Exact propagation for a constant body rate over dt: q ⊗ exp(ω dt). This is the discrete
/// quaternion propagation of Crassidis & Markley 2003, eq. (24), in product form.
template <typename Scalar, typename Derived>
GUST_ALWAYS_INLINE Quat<Scalar> integrate_body_rate(const Quat<Scalar>& q_W_B,
                                                    const Eigen::MatrixBase<Derived>& omega_B, Scalar dt) {
  Quat<Scalar> q = q_W_B * quaternion_exp(Vec3<Scalar>(omega_B * dt));
  normalize_in_place(q);
  return q;
}

}  // namespace gust
