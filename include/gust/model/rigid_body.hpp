// Rigid-body dynamics of a multirotor with external force and torque (paper §II-A):
//   ṗ = v,   v̇ = (R_W_B T e_z + f_ext) / m + g,   ω̇_B = J⁻¹ (η_prop + η_ext − ω_B × J ω_B),
// with the attitude either as ZYX Euler angles (ė = W(e) ω_B; the EKF's form) or as a unit
// quaternion (q̇ = ½ q ⊗ [0, ω_B]; the UKF's and the simulator's form). f_ext is in the world
// frame, η_ext and η_prop in the body frame (as in the paper).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/index.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/mass_properties.hpp"
#include "gust/numerics/integrators.hpp"

namespace gust {

/// Layout of the 12-dim Euler-angle rigid-body state x = [p_W v_W e ω_B].
namespace rb_idx {
inline constexpr Slice<0, 3> pos{};
inline constexpr Slice<3, 3> vel{};
inline constexpr Slice<6, 3> att{};
inline constexpr Slice<9, 3> rate{};
inline constexpr int kDim = 12;
static_assert(tiles<kDim>(pos, vel, att, rate), "rigid-body layout must tile");
}  // namespace rb_idx

/// Quaternion-form rigid-body state (13 stored numbers, 12 degrees of freedom).
template <typename Scalar = double>
struct RigidBodyState {
  Vec3<Scalar> p_W = Vec3<Scalar>::Zero();
  Vec3<Scalar> v_W = Vec3<Scalar>::Zero();
  Quat<Scalar> q_W_B = Quat<Scalar>::Identity();
  Vec3<Scalar> omega_B = Vec3<Scalar>::Zero();
};

/// Layout of the packed quaternion-form vector [p v q(x y z w) ω] (13 numbers, 12 degrees of
/// freedom) used to run the generic RK4.
namespace rb_quat_idx {
inline constexpr Slice<0, 3> pos{};
inline constexpr Slice<3, 3> vel{};
inline constexpr Slice<6, 4> quat{};
inline constexpr Slice<10, 3> rate{};
inline constexpr int kDim = 13;
static_assert(tiles<kDim>(pos, vel, quat, rate), "quaternion-form layout must tile");
}  // namespace rb_quat_idx

template <typename Scalar>
using RigidBodyVector = Vec<Scalar, rb_quat_idx::kDim>;

/// Forces and torques acting on the body over one step.
template <typename Scalar = double>
struct Wrench {
  Scalar thrust = Scalar(0);                          ///< collective thrust T along +z_B [N]
  Vec3<Scalar> eta_prop_B = Vec3<Scalar>::Zero();     ///< propeller torque, body [N·m]
  Vec3<Scalar> f_ext_W = Vec3<Scalar>::Zero();        ///< external force, world [N]
  Vec3<Scalar> eta_ext_B = Vec3<Scalar>::Zero();      ///< external torque, body [N·m]
};

/// Mass properties and the dynamics in both attitude forms.
template <typename Scalar = double>
class RigidBody {
 public:
  using Vec12 = Vec<Scalar, 12>;
  using Mat12 = Mat<Scalar, 12, 12>;

  struct Params {
    Scalar mass = Scalar(1);                         ///< [kg]
    Mat3<Scalar> inertia = Mat3<Scalar>::Identity();  ///< about the CoM, body frame [kg m²]
    Validation validate() const {
      Validation v("rigid_body");
      validate_mass_properties(v, mass, inertia);
      return v;
    }
  };

  RigidBody() : RigidBody(Params{}) {}
  /// Never throws: invalid parameters leave the body at the default (unit mass and inertia)
  /// with configured() false, and validation() names the bad field.
  explicit RigidBody(const Params& params)
      : params_(params.validate().ok() ? params : Params{}),
        inertia_inv_(params_.inertia.inverse()),
        configured_(params.validate().ok()) {}

  bool configured() const noexcept { return configured_; }

  const Params& params() const noexcept { return params_; }
  Scalar mass() const noexcept { return params_.mass; }
  const Mat3<Scalar>& inertia() const noexcept { return params_.inertia; }
  const Mat3<Scalar>& inertia_inverse() const noexcept { return inertia_inv_; }

  /// ω̇_B from Euler's equation.
  Vec3<Scalar> angular_acceleration(const Vec3<Scalar>& omega_B, const Vec3<Scalar>& torque_B) const {
    return inertia_inv_ * (torque_B - omega_B.cross(params_.inertia * omega_B));
  }

  /// Euler-angle form ẋ = f(x, T, η_prop, f_ext, η_ext), x = [p v e ω] (rb_idx).
  Vec12 euler_derivative(const Vec12& x, const Wrench<Scalar>& w) const {
    const EulerTrig<Scalar> t(x(rb_idx::att.start), x(rb_idx::att.start + 1), x(rb_idx::att.start + 2));
    const Vec3<Scalar> omega = seg(x, rb_idx::rate);
    const Mat3<Scalar> R = rotation_from_euler(t);
    const Mat3<Scalar> W = euler_rates_from_body_rates_matrix(t);
    const Vec3<Scalar> torque = w.eta_prop_B + w.eta_ext_B;
    Vec12 dx;
    for (int i = 0; i < 3; ++i) {
      dx(rb_idx::pos.start + i) = x(rb_idx::vel.start + i);
      dx(rb_idx::vel.start + i) = (R(i, 2) * w.thrust + w.f_ext_W(i)) / params_.mass + gravity_W<Scalar>()(i);
    }
    seg(dx, rb_idx::att) = W * omega;
    seg(dx, rb_idx::rate) = angular_acceleration(omega, torque);
    return dx;
  }

  /// The state-dependent 3×3 blocks of J_x = ∂f/∂x of euler_derivative() (all other blocks
  /// are 0 or the identity ∂ṗ/∂v): what a structured covariance prediction needs.
  struct EulerJacobianBlocks {
    Mat3<Scalar> vel_att;    ///< ∂v̇/∂e = ∂(R e_z)/∂e · T / m
    Mat3<Scalar> att_att;    ///< ∂ė/∂e = ∂(W ω)/∂e
    Mat3<Scalar> att_rate;   ///< ∂ė/∂ω = W(e)
    Mat3<Scalar> rate_rate;  ///< ∂ω̇/∂ω = −J⁻¹ ([ω]× J − [Jω]×)
  };
  EulerJacobianBlocks euler_jacobian_blocks(const Vec12& x, Scalar thrust) const {
    const EulerTrig<Scalar> t(x(rb_idx::att.start), x(rb_idx::att.start + 1), x(rb_idx::att.start + 2));
    const Vec3<Scalar> omega = seg(x, rb_idx::rate);
    EulerJacobianBlocks b;
    b.vel_att = jacobian_rotated_vector_euler(t, Vec3<Scalar>(Scalar(0), Scalar(0), thrust));
    divide_in_place(b.vel_att, params_.mass);
    b.att_att = jacobian_euler_rates_euler(t, omega);
    b.att_rate = euler_rates_from_body_rates_matrix(t);
    const Vec3<Scalar> h = params_.inertia * omega;
    const Mat3<Scalar> S_w = skew(omega), S_h = skew(h);
    Mat3<Scalar> M = S_w * params_.inertia;
    M -= S_h;
    b.rate_rate = inertia_inv_ * M;
    b.rate_rate = -b.rate_rate;
    return b;
  }

  /// Analytic Jacobians of euler_derivative(): J_x = ∂f/∂x (12×12), J_u = ∂f/∂[T η_prop]
  /// (12×4), J_d = ∂f/∂[f_ext η_ext] (12×6). Any pointer may be null.
  void euler_jacobians(const Vec12& x, const Wrench<Scalar>& w, Mat12* J_x, Mat<Scalar, 12, 4>* J_u,
                       Mat<Scalar, 12, 6>* J_d) const {
    if (J_x != nullptr) {
      const EulerJacobianBlocks b = euler_jacobian_blocks(x, w.thrust);
      J_x->setZero();
      blk(*J_x, rb_idx::pos, rb_idx::vel).setIdentity();
      blk(*J_x, rb_idx::vel, rb_idx::att) = b.vel_att;
      blk(*J_x, rb_idx::att, rb_idx::att) = b.att_att;
      blk(*J_x, rb_idx::att, rb_idx::rate) = b.att_rate;
      blk(*J_x, rb_idx::rate, rb_idx::rate) = b.rate_rate;
    }
    if (J_u != nullptr) {
      J_u->setZero();
      const Mat3<Scalar> R = rotation_from_euler(EulerTrig<Scalar>(seg(x, rb_idx::att)));
      for (int i = 0; i < 3; ++i) (*J_u)(rb_idx::vel.start + i, 0) = R(i, 2) / params_.mass;
      J_u->template block<3, 3>(rb_idx::rate.start, 1) = inertia_inv_;
    }
    if (J_d != nullptr) {
      J_d->setZero();
      for (int i = 0; i < 3; ++i) (*J_d)(rb_idx::vel.start + i, i) = Scalar(1) / params_.mass;
      J_d->template block<3, 3>(rb_idx::rate.start, 3) = inertia_inv_;
    }
  }

  /// Quaternion form: returns (ṗ, v̇, q̇ as coefficients, ω̇).
  RigidBodyVector<Scalar> quaternion_derivative(const RigidBodyState<Scalar>& s,
                                                const Wrench<Scalar>& w) const {
    RigidBodyVector<Scalar> d;
    seg(d, rb_quat_idx::pos) = s.v_W;
    seg(d, rb_quat_idx::vel) =
        divided(s.q_W_B * Vec3<Scalar>(Scalar(0), Scalar(0), w.thrust) + w.f_ext_W, params_.mass) + gravity_W<Scalar>();
    seg(d, rb_quat_idx::quat) = gust::quaternion_derivative(s.q_W_B, s.omega_B);
    seg(d, rb_quat_idx::rate) = angular_acceleration(s.omega_B, w.eta_prop_B + w.eta_ext_B);
    return d;
  }

  /// One RK4 step of the quaternion form with the wrench held constant over dt.
  RigidBodyState<Scalar> step_rk4(const RigidBodyState<Scalar>& s, const Wrench<Scalar>& w,
                                  Scalar dt) const {
    const auto f = [&](const RigidBodyVector<Scalar>& v) { return quaternion_derivative(unpack(v), w); };
    return unpack(rk4_step(f, pack(s), dt, &project));
  }

  static RigidBodyVector<Scalar> pack(const RigidBodyState<Scalar>& s) {
    RigidBodyVector<Scalar> v;
    seg(v, rb_quat_idx::pos) = s.p_W;
    seg(v, rb_quat_idx::vel) = s.v_W;
    seg(v, rb_quat_idx::quat) = s.q_W_B.coeffs();
    seg(v, rb_quat_idx::rate) = s.omega_B;
    return v;
  }
  static RigidBodyState<Scalar> unpack(const RigidBodyVector<Scalar>& v) {
    RigidBodyState<Scalar> s;
    s.p_W = seg(v, rb_quat_idx::pos);
    s.v_W = seg(v, rb_quat_idx::vel);
    s.q_W_B.coeffs() = seg(v, rb_quat_idx::quat);
    s.omega_B = seg(v, rb_quat_idx::rate);
    return s;
  }
  /// Projection onto the state manifold: renormalises the quaternion block.
  static RigidBodyVector<Scalar> project(const RigidBodyVector<Scalar>& v) {
    RigidBodyVector<Scalar> r = v;
    auto q = seg(r, rb_quat_idx::quat);
    normalize_in_place(q);
    return r;
  }

 private:
  Params params_;
  Mat3<Scalar> inertia_inv_;  // 3×3: an explicit inverse is allowed and computed once
  bool configured_ = true;
};

}  // namespace gust
