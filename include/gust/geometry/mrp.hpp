// Modified Rodrigues Parameters (MRP) σ = q_v / (1 + q_w) with shadow-set switching, and the
// 3-vector chart the UKF uses for attitude uncertainty (Crassidis & Markley 2003, "Unscented
// filtering for spacecraft attitude estimation", generalized Rodrigues parameters with a = 1,
// f = 4; the multiplicative approach of Tagliabue et al. 2017):
//     q ⊞ δ = q ⊗ q(σ = δ/4),      p ⊟ q = 4 σ(q⁻¹ ⊗ p)   (shadow set: |σ| ≤ 1),
// so δ ≈ the body-frame rotation vector for small rotations (covariances stay in rad²) and the
// chart covers every rotation up to 180° without singularity.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/types.hpp"
#include "gust/geometry/so3.hpp"

namespace gust {

/// Scale between the UKF chart vector δ and the MRP σ: δ = kMrpChartScale · σ.
template <typename Scalar>
constexpr Scalar kMrpChartScale = Scalar(4);

/// The MRP of q on the principal set |σ| ≤ 1 (switches to the shadow set when q_w < 0).
template <typename Scalar>
Vec3<Scalar> mrp_from_quaternion(const Quat<Scalar>& q) {
  if (q.w() >= Scalar(0)) return q.vec() / (Scalar(1) + q.w());
  return -q.vec() / (Scalar(1) - q.w());
}

/// The unit quaternion of any MRP (principal or shadow; both give the same rotation).
template <typename Derived>
Quat<typename Derived::Scalar> quaternion_from_mrp(const Eigen::MatrixBase<Derived>& sigma) {
  using S = typename Derived::Scalar;
  const S n = sigma.squaredNorm();
  const S d = S(1) / (S(1) + n);
  return Quat<S>((S(1) - n) * d, S(2) * d * sigma(0), S(2) * d * sigma(1), S(2) * d * sigma(2));
}

/// The shadow MRP σ_s = −σ / |σ|², the other MRP of the same rotation (undefined at σ = 0).
template <typename Derived>
Vec3<typename Derived::Scalar> mrp_shadow(const Eigen::MatrixBase<Derived>& sigma) {
  return -sigma / sigma.squaredNorm();
}

/// The MRP of the same rotation on the principal set |σ| ≤ 1.
template <typename Derived>
Vec3<typename Derived::Scalar> mrp_principal(const Eigen::MatrixBase<Derived>& sigma) {
  using S = typename Derived::Scalar;
  const S n = sigma.squaredNorm();
  if (n <= S(1)) return sigma;
  return -sigma / n;
}

/// ∂q/∂σ of quaternion_from_mrp, rows in Eigen's coefficient order (x, y, z, w).
template <typename Derived>
Mat<typename Derived::Scalar, 4, 3> jacobian_quaternion_mrp(
    const Eigen::MatrixBase<Derived>& sigma) {
  using S = typename Derived::Scalar;
  const Vec3<S> s = sigma;
  const S n = s.squaredNorm();
  const S d = S(1) / (S(1) + n);
  Mat<S, 4, 3> J;
  J.template topRows<3>() = S(2) * d * Mat3<S>::Identity() - S(4) * d * d * s * s.transpose();
  J.template bottomRows<1>() = -S(4) * d * d * s.transpose();
  return J;
}

/// ∂σ/∂q of mrp_from_quaternion (columns in Eigen's order x, y, z, w), on the branch the
/// function takes for this q.
template <typename Scalar>
Mat<Scalar, 3, 4> jacobian_mrp_quaternion(const Quat<Scalar>& q) {
  Mat<Scalar, 3, 4> J;
  if (q.w() >= Scalar(0)) {
    const Scalar d = Scalar(1) / (Scalar(1) + q.w());
    J.template leftCols<3>() = d * Mat3<Scalar>::Identity();
    J.col(3) = -q.vec() * d * d;
  } else {
    const Scalar d = Scalar(1) / (Scalar(1) - q.w());
    J.template leftCols<3>() = -d * Mat3<Scalar>::Identity();
    J.col(3) = -q.vec() * d * d;
  }
  return J;
}

/// Chart vector δ → quaternion q(σ = δ/4).
template <typename Derived>
Quat<typename Derived::Scalar> quaternion_from_chart(const Eigen::MatrixBase<Derived>& delta) {
  using S = typename Derived::Scalar;
  return quaternion_from_mrp(Vec3<S>(delta / kMrpChartScale<S>));
}

/// Quaternion → chart vector δ = 4σ on the principal set (|δ| ≤ 4, rotations up to 180°).
template <typename Scalar>
Vec3<Scalar> chart_from_quaternion(const Quat<Scalar>& q) {
  return kMrpChartScale<Scalar> * mrp_from_quaternion(q);
}

/// q ⊞ δ = q ⊗ q(δ): a body-frame (right) perturbation of q by the chart vector δ.
template <typename Scalar, typename Derived>
Quat<Scalar> boxplus(const Quat<Scalar>& q, const Eigen::MatrixBase<Derived>& delta) {
  Quat<Scalar> r = q * quaternion_from_chart(delta);
  normalize_in_place(r);
  return r;
}

/// p ⊟ q = δ such that q ⊞ δ = p (the shortest such δ: the shadow set is used past 180°).
template <typename Scalar>
Vec3<Scalar> boxminus(const Quat<Scalar>& p, const Quat<Scalar>& q) {
  return chart_from_quaternion(Quat<Scalar>(q.conjugate() * p));
}

/// Right Jacobian of the chart: q(δ + dδ) ≈ q(δ) ⊗ exp(J_r(δ) dδ). From the MRP kinematics
/// σ̇ = ¼ B(σ) ω_B, B = (1 − σᵀσ) I + 2[σ]× + 2σσᵀ, and BᵀB = (1 + σᵀσ)² I (Shuster 1993):
/// J_r = Bᵀ / (1 + σᵀσ)².
template <typename Derived>
Mat3<typename Derived::Scalar> chart_right_jacobian(const Eigen::MatrixBase<Derived>& delta) {
  using S = typename Derived::Scalar;
  const Vec3<S> s = delta / kMrpChartScale<S>;
  const S n = s.squaredNorm();
  const Mat3<S> B = (S(1) - n) * Mat3<S>::Identity() + S(2) * skew(s) + S(2) * s * s.transpose();
  return B.transpose() / ((S(1) + n) * (S(1) + n));
}

/// Inverse of chart_right_jacobian(): dδ = B(σ) · (body rotation increment).
template <typename Derived>
Mat3<typename Derived::Scalar> chart_right_jacobian_inverse(
    const Eigen::MatrixBase<Derived>& delta) {
  using S = typename Derived::Scalar;
  const Vec3<S> s = delta / kMrpChartScale<S>;
  const S n = s.squaredNorm();
  return (S(1) - n) * Mat3<S>::Identity() + S(2) * skew(s) + S(2) * s * s.transpose();
}

/// Tangent Jacobians of r = q ⊞ δ: ∂r/∂δ = J_r(δ), ∂r/∂q = R(q(δ))ᵀ (perturbations of q and r
/// are body-frame rotation vectors, r ⊗ exp(·)).
template <typename Scalar, typename Derived>
void boxplus_jacobians(const Quat<Scalar>& /*q*/, const Eigen::MatrixBase<Derived>& delta,
                       Mat3<Scalar>* J_r_q, Mat3<Scalar>* J_r_delta) {
  if (J_r_q != nullptr) *J_r_q = quaternion_from_chart(delta).toRotationMatrix().transpose();
  if (J_r_delta != nullptr) *J_r_delta = chart_right_jacobian(delta);
}

/// Tangent Jacobians of d = p ⊟ q: ∂d/∂p = J_r⁻¹(d), ∂d/∂q = −J_r⁻¹(d) R(q(d))ᵀ.
template <typename Scalar>
void boxminus_jacobians(const Quat<Scalar>& p, const Quat<Scalar>& q, Mat3<Scalar>* J_d_p,
                        Mat3<Scalar>* J_d_q) {
  const Vec3<Scalar> d = boxminus(p, q);
  const Mat3<Scalar> Jinv = chart_right_jacobian_inverse(d);
  if (J_d_p != nullptr) *J_d_p = Jinv;
  if (J_d_q != nullptr)
    *J_d_q = -Jinv * quaternion_from_chart(d).toRotationMatrix().transpose();
}

}  // namespace gust
