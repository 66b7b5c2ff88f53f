// ZYX Euler angles e = [roll φ, pitch θ, yaw ψ] (the attitude of the paper's EKF, §III-A):
// R_W_B = Rz(ψ) Ry(θ) Rx(φ), conversions to and from rotation matrices and Hamilton
// quaternions, the Euler-rate ↔ body-rate matrices, and the Jacobians the EKF and the MPC
// linearisation need. Singular at θ = ±π/2 (gimbal lock), as the paper notes.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/types.hpp"
#include "gust/geometry/so3.hpp"

namespace gust {

/// The sines and cosines of (φ, θ, ψ) (and tan θ), computed once and shared by the
/// rotation, the rate matrices and their Jacobians below.
template <typename Scalar>
struct EulerTrig {
  Scalar cf, sf, ct, st, cp, sp, tt;
  EulerTrig(Scalar roll, Scalar pitch, Scalar yaw) noexcept
      : cf(std::cos(roll)), sf(std::sin(roll)), ct(std::cos(pitch)), st(std::sin(pitch)),
        cp(std::cos(yaw)), sp(std::sin(yaw)), tt(std::tan(pitch)) {}
  template <typename Derived>
  explicit EulerTrig(const Eigen::MatrixBase<Derived>& rpy) noexcept : EulerTrig(rpy(0), rpy(1), rpy(2)) {}
};

/// R_W_B = Rz(ψ) Ry(θ) Rx(φ).
template <typename S>
Mat3<S> rotation_from_euler(const EulerTrig<S>& t) {
  Mat3<S> R;
  R << t.cp * t.ct, t.cp * t.st * t.sf - t.sp * t.cf, t.cp * t.st * t.cf + t.sp * t.sf,  //
      t.sp * t.ct, t.sp * t.st * t.sf + t.cp * t.cf, t.sp * t.st * t.cf - t.cp * t.sf,   //
      -t.st, t.ct * t.sf, t.ct * t.cf;
  return R;
}
/// R_W_B = Rz(ψ) Ry(θ) Rx(φ) for rpy = [φ, θ, ψ].
template <typename Derived>
Mat3<typename Derived::Scalar> rotation_from_euler(const Eigen::MatrixBase<Derived>& rpy) {
  return rotation_from_euler(EulerTrig<typename Derived::Scalar>(rpy));
}

/// Inverse of rotation_from_euler(): φ, ψ ∈ (−π, π], θ ∈ [−π/2, π/2]. At gimbal lock
/// (cos θ below √ε) only φ ∓ ψ is observable; φ = 0 is chosen, which reproduces R.
template <typename Derived>
Vec3<typename Derived::Scalar> euler_from_rotation(const Eigen::MatrixBase<Derived>& R) {
  using S = typename Derived::Scalar;
  const S c_theta = std::hypot(R(0, 0), R(1, 0));
  const S theta = std::atan2(-R(2, 0), c_theta);
  // Below √ε the independent rounding of φ and ψ (≈ ε / cos θ) exceeds the error of assuming
  // cos θ = 0 (≈ cos θ), so the gimbal-lock branch is the more accurate one.
  if (c_theta > std::sqrt(std::numeric_limits<S>::epsilon())) {
    return Vec3<S>(std::atan2(R(2, 1), R(2, 2)), theta, std::atan2(R(1, 0), R(0, 0)));
  }
  // θ = ±π/2: R01 = ∓sin(ψ ∓ φ)… with φ = 0 both cases give ψ = atan2(−R01, R11).
  return Vec3<S>(S(0), theta, std::atan2(-R(0, 1), R(1, 1)));
}

/// q_W_B = qz(ψ) ⊗ qy(θ) ⊗ qx(φ).
template <typename Derived>
Quat<typename Derived::Scalar> quaternion_from_euler(const Eigen::MatrixBase<Derived>& rpy) {
  using S = typename Derived::Scalar;
  const S cf = std::cos(rpy(0) / S(2)), sf = std::sin(rpy(0) / S(2));
  const S ct = std::cos(rpy(1) / S(2)), st = std::sin(rpy(1) / S(2));
  const S cp = std::cos(rpy(2) / S(2)), sp = std::sin(rpy(2) / S(2));
  return Quat<S>(cf * ct * cp + sf * st * sp, sf * ct * cp - cf * st * sp,
                 cf * st * cp + sf * ct * sp, cf * ct * sp - sf * st * cp);
}

template <typename Scalar>
Vec3<Scalar> euler_from_quaternion(const Quat<Scalar>& q_W_B) {
  return euler_from_rotation(normalized(q_W_B).toRotationMatrix());
}

/// W(φ, θ) with ė = W ω_B: Euler-angle rates from body rates (singular at cos θ = 0).
template <typename S>
Mat3<S> euler_rates_from_body_rates_matrix(const EulerTrig<S>& t) {
  Mat3<S> W;
  W << S(1), t.sf * t.tt, t.cf * t.tt,  //
      S(0), t.cf, -t.sf,                 //
      S(0), t.sf / t.ct, t.cf / t.ct;
  return W;
}
template <typename Derived>
Mat3<typename Derived::Scalar> euler_rates_from_body_rates_matrix(const Eigen::MatrixBase<Derived>& rpy) {
  return euler_rates_from_body_rates_matrix(EulerTrig<typename Derived::Scalar>(rpy));
}

/// E(φ, θ) with ω_B = E ė: body rates from Euler-angle rates (the inverse of W).
template <typename Derived>
Mat3<typename Derived::Scalar> body_rates_from_euler_rates_matrix(
    const Eigen::MatrixBase<Derived>& rpy) {
  using S = typename Derived::Scalar;
  const S cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  const S ct = std::cos(rpy(1)), st = std::sin(rpy(1));
  Mat3<S> E;
  E << S(1), S(0), -st,  //
      S(0), cf, sf * ct,  //
      S(0), -sf, cf * ct;
  return E;
}

/// ∂(R_W_B(e) a)/∂e for a fixed body vector a. Uses ∂R/∂φ = R[e_x]×,
/// ∂R/∂θ = Rz Ry [e_y]× Rx, ∂R/∂ψ = [e_z]× R.
template <typename S>
Mat3<S> jacobian_rotated_vector_euler(const EulerTrig<S>& t, const Vec3<S>& a_B) {
  const S cf = t.cf, sf = t.sf, ct = t.ct, st = t.st, cp = t.cp, sp = t.sp;
  // b = Rx a, c = Ry b: the partial products the three columns need.
  const Vec3<S> b(a_B(0), cf * a_B(1) - sf * a_B(2), sf * a_B(1) + cf * a_B(2));
  const Vec3<S> c(ct * b(0) + st * b(2), b(1), -st * b(0) + ct * b(2));
  // ∂b/∂φ = [0, −sf a1 − cf a2, cf a1 − sf a2]; ∂c/∂θ = [−st b0 + ct b2, 0, −ct b0 − st b2].
  const Vec3<S> db(S(0), -b(2), b(1));
  const Vec3<S> dc_dphi(st * db(2), db(1), ct * db(2));
  const Vec3<S> dc_dtheta(-st * b(0) + ct * b(2), S(0), -ct * b(0) - st * b(2));
  Mat3<S> J;
  J << cp * dc_dphi(0) - sp * dc_dphi(1), cp * dc_dtheta(0) - sp * dc_dtheta(1), -sp * c(0) - cp * c(1),  //
      sp * dc_dphi(0) + cp * dc_dphi(1), sp * dc_dtheta(0) + cp * dc_dtheta(1), cp * c(0) - sp * c(1),    //
      dc_dphi(2), dc_dtheta(2), S(0);
  return J;
}
template <typename DerivedE, typename DerivedA>
Mat3<typename DerivedE::Scalar> jacobian_rotated_vector_euler(const Eigen::MatrixBase<DerivedE>& rpy,
                                                              const Eigen::MatrixBase<DerivedA>& a_B) {
  using S = typename DerivedE::Scalar;
  return jacobian_rotated_vector_euler(EulerTrig<S>(rpy), Vec3<S>(a_B));
}

/// ∂(R_W_B(e)ᵀ a_W)/∂e for a fixed world vector a (world → body rotation of a).
template <typename DerivedE, typename DerivedA>
Mat3<typename DerivedE::Scalar> jacobian_inverse_rotated_vector_euler(
    const Eigen::MatrixBase<DerivedE>& rpy, const Eigen::MatrixBase<DerivedA>& a_W) {
  using S = typename DerivedE::Scalar;
  // d(Rᵀa) = (dR)ᵀ a: ∂/∂φ = −[e_x]× Rᵀa, ∂/∂θ = Rxᵀ (−[e_y]×) Ryᵀ Rzᵀ a, ∂/∂ψ = Rᵀ(−[e_z]× a)…
  // written through the rotation matrix, which is clearer than expanding it by hand.
  const Mat3<S> R = rotation_from_euler(rpy);
  const S cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  Mat3<S> Rx;
  Rx << S(1), S(0), S(0), S(0), cf, -sf, S(0), sf, cf;
  const Vec3<S> body = R.transpose() * a_W;
  const Vec3<S> ex(S(1), S(0), S(0)), ey(S(0), S(1), S(0)), ez(S(0), S(0), S(1));
  Mat3<S> J;
  J.col(0) = -ex.cross(body);
  J.col(1) = -Rx.transpose() * ey.cross(Rx * body);
  J.col(2) = -R.transpose() * ez.cross(Vec3<S>(a_W));
  return J;
}

/// ∂(W(e) ω)/∂e for fixed body rates ω (the ψ column is zero: W does not depend on ψ).
template <typename S>
Mat3<S> jacobian_euler_rates_euler(const EulerTrig<S>& t, const Vec3<S>& omega_B) {
  const S cf = t.cf, sf = t.sf, ct = t.ct, st = t.st;
  const S q = omega_B(1), r = omega_B(2);
  const S a = sf * q + cf * r;  // appears in θ-derivatives
  const S b = cf * q - sf * r;  // ∂a/∂φ
  Mat3<S> J;
  J << b * st / ct, a / (ct * ct), S(0),  //
      -a, S(0), S(0),                      //
      b / ct, a * st / (ct * ct), S(0);
  return J;
}
template <typename DerivedE, typename DerivedW>
Mat3<typename DerivedE::Scalar> jacobian_euler_rates_euler(const Eigen::MatrixBase<DerivedE>& rpy,
                                                           const Eigen::MatrixBase<DerivedW>& omega_B) {
  using S = typename DerivedE::Scalar;
  return jacobian_euler_rates_euler(EulerTrig<S>(rpy), Vec3<S>(omega_B));
}

}  // namespace gust
