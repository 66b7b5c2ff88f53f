// The MPC's prediction model (paper §IV-D, after Kamel et al. 2017) and its multiple-shooting
// discretisation: state x = [p v φ θ ψ] (9), input u = [T φ_ref θ_ref] (3) with T the
// mass-normalised thrust [m/s²],
//   ṗ = v,
//   v̇ = R_W_B(φ, θ, ψ) e_z T + g + a_ext − k_drag v        (paper eq. (2), a_ext = f_ext / m),
//   φ̇ = (k_φ φ_ref − φ) / τ_φ,   θ̇ = (k_θ θ_ref − θ) / τ_θ  (first-order attitude response),
//   ψ̇ = 0                                                   (yaw held at its measured value),
// with a_ext constant over the horizon. One shooting interval is one explicit RK4 step of
// length Ts; its forward sensitivities are the exact derivatives of the RK4 scheme (not of
// the exact flow), so the linearisation the SQP uses is that of the discretised NLP.
//
// Structure exploited in `step()` (measured against the dense `step_dense()` in the
// benchmark): f does not depend on p; the attitude sub-system is linear and decoupled, so its
// RK4 stage values are fixed linear combinations of (φ, φ_ref) and (θ, θ_ref) whose
// coefficients are computed once; only the 6 translational rows of the sensitivity over the 9
// columns (v, φ, θ, ψ, T, φ_ref, θ_ref) change from call to call.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "gust/core/index.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/euler.hpp"

namespace gust::mpc {

/// Layout of the MPC state x = [p v φ θ ψ].
namespace state_idx {
inline constexpr Slice<0, 3> pos{};
inline constexpr Slice<3, 3> vel{};
inline constexpr Slice<6, 3> att{};  ///< [φ θ ψ], ZYX Euler angles
inline constexpr int kRoll = 6;
inline constexpr int kPitch = 7;
inline constexpr int kYaw = 8;
inline constexpr int kDim = 9;
static_assert(tiles<kDim>(pos, vel, att), "MPC state layout must tile");
}  // namespace state_idx

/// Columns of the shooting step's live sensitivities (ShootingModel::TransSens): v, the
/// attitude φ θ ψ, and the input u.
namespace sens_col {
inline constexpr Slice<0, 3> vel{};
inline constexpr Slice<3, 3> att{};
inline constexpr Slice<6, 3> input{};
static_assert(tiles<9>(vel, att, input), "the live columns must tile");
}  // namespace sens_col

/// Layout of the MPC input u = [T φ_ref θ_ref] (T mass-normalised, [m/s²]).
namespace input_idx {
inline constexpr int kThrust = 0;
inline constexpr int kRollRef = 1;
inline constexpr int kPitchRef = 2;
inline constexpr int kDim = 3;
}  // namespace input_idx

inline constexpr int kNx = state_idx::kDim;
inline constexpr int kNu = input_idx::kDim;

/// Parameters of the prediction model (identified attitude response and linear drag). The
/// attitude defaults are identified on gust's simulated attitude loop (sim/attitude_controller.hpp
/// with its defaults) by the step test of sim/attitude_identification.hpp (docs/mpc.md,
/// "Attitude model"); tests/sim/test_attitude_identification.cpp checks that they still match.
/// A real vehicle's loop must be identified the same way (mav_control_rw's AscTec values were
/// τ = 0.20/0.23 s, k = 0.85/0.86).
template <typename Scalar = double>
struct ModelParams {
  Scalar tau_roll = Scalar(0.152);   ///< τ_φ [s]
  Scalar k_roll = Scalar(1.0);       ///< k_φ (steady-state gain of φ_ref → φ)
  Scalar tau_pitch = Scalar(0.152);  ///< τ_θ [s]
  Scalar k_pitch = Scalar(1.0);      ///< k_θ
  Scalar drag = Scalar(0.01);        ///< k_drag [1/s], linear drag per unit mass

  Validation validate() const noexcept {
    Validation v("model");
    v.in_range("tau_roll", static_cast<double>(tau_roll), 1e-3, 10.0)
        .in_range("k_roll", static_cast<double>(k_roll), 1e-3, 100.0)
        .in_range("tau_pitch", static_cast<double>(tau_pitch), 1e-3, 10.0)
        .in_range("k_pitch", static_cast<double>(k_pitch), 1e-3, 100.0)
        .in_range("drag", static_cast<double>(drag), 0.0, 100.0);
    return v;
  }
};

/// Continuous dynamics, their analytic Jacobians and the RK4 shooting step with sensitivities.
template <typename Scalar = double>
class ShootingModel {
 public:
  using VecX = Vec<Scalar, kNx>;
  using VecU = Vec<Scalar, kNu>;
  using MatXX = Mat<Scalar, kNx, kNx>;
  using MatXU = Mat<Scalar, kNx, kNu>;
  using V3 = Vec3<Scalar>;
  /// Sensitivity of the translational rows (p, v: state_idx::pos, vel) w.r.t. the live
  /// columns (v, φ, θ, ψ, T, φ_ref, θ_ref: sens_col); everything else of [A B] is constant
  /// (see constant_*).
  using TransSens = Mat<Scalar, 6, 9>;

  static constexpr Scalar kDefaultTs = Scalar(0.1);

  ShootingModel() noexcept : ShootingModel(ModelParams<Scalar>{}, kDefaultTs) {}
  /// Never throws: from invalid parameters (see validate()) the model is built from the default
  /// parameters and Ts, configured() is false and validation() says why.
  ShootingModel(const ModelParams<Scalar>& params, Scalar Ts) noexcept
      : configured_(validate(params, Ts).ok()),
        p_(configured_ ? params : ModelParams<Scalar>{}),
        h_(configured_ ? Ts : kDefaultTs),
        given_p_(params),
        given_h_(Ts) {
    attitude_coefficients(Scalar(-1) / p_.tau_roll, p_.k_roll / p_.tau_roll, roll_);
    attitude_coefficients(Scalar(-1) / p_.tau_pitch, p_.k_pitch / p_.tau_pitch, pitch_);
  }

  /// The checks of the constructor's arguments (the model's parameters, then Ts > 0).
  static Validation validate(const ModelParams<Scalar>& params, Scalar Ts) noexcept {
    Validation v = params.validate();
    if (!v.ok()) return v;
    Validation t("shooting_model");
    t.positive("Ts", static_cast<double>(Ts));
    return t;
  }
  bool configured() const noexcept { return configured_; }
  /// Why the constructor's arguments were rejected (recomputed; ok() when configured()).
  Validation validation() const noexcept { return validate(given_p_, given_h_); }

  /// The parameters and interval the model computes with (the defaults when not configured()).
  const ModelParams<Scalar>& params() const noexcept { return p_; }
  Scalar Ts() const noexcept { return h_; }

  /// ẋ = f(x, u; a_ext).
  VecX derivative(const VecX& x, const VecU& u, const V3& a_ext) const {
    VecX dx;
    seg(dx, state_idx::pos) = seg(x, state_idx::vel);
    const Mat3<Scalar> R = rotation_from_euler(seg(x, state_idx::att));
    seg(dx, state_idx::vel) =
        R.col(2) * u(input_idx::kThrust) + gravity_W<Scalar>() + a_ext - p_.drag * seg(x, state_idx::vel);
    dx(state_idx::kRoll) = (p_.k_roll * u(input_idx::kRollRef) - x(state_idx::kRoll)) / p_.tau_roll;
    dx(state_idx::kPitch) = (p_.k_pitch * u(input_idx::kPitchRef) - x(state_idx::kPitch)) / p_.tau_pitch;
    dx(state_idx::kYaw) = Scalar(0);
    return dx;
  }

  /// Analytic ∂f/∂x and ∂f/∂u (either pointer may be null).
  void jacobians(const VecX& x, const VecU& u, MatXX* J_x, MatXU* J_u) const {
    const auto e = seg(x, state_idx::att);
    if (J_x != nullptr) {
      J_x->setZero();
      blk(*J_x, state_idx::pos, state_idx::vel).setIdentity();
      blk(*J_x, state_idx::vel, state_idx::vel) = -p_.drag * Mat3<Scalar>::Identity();
      blk(*J_x, state_idx::vel, state_idx::att) =
          jacobian_rotated_vector_euler(e, V3(Scalar(0), Scalar(0), u(input_idx::kThrust)));
      (*J_x)(state_idx::kRoll, state_idx::kRoll) = Scalar(-1) / p_.tau_roll;
      (*J_x)(state_idx::kPitch, state_idx::kPitch) = Scalar(-1) / p_.tau_pitch;
    }
    if (J_u != nullptr) {
      J_u->setZero();
      J_u->template block<3, 1>(state_idx::vel.start, input_idx::kThrust) =
          rotation_from_euler(e).col(2);
      (*J_u)(state_idx::kRoll, input_idx::kRollRef) = p_.k_roll / p_.tau_roll;
      (*J_u)(state_idx::kPitch, input_idx::kPitchRef) = p_.k_pitch / p_.tau_pitch;
    }
  }

  /// One RK4 step x⁺ = F(x, u) without sensitivities (line search, simulation).
  VecX step(const VecX& x, const VecU& u, const V3& a_ext) const {
    VecX xn;
    integrate<false>(x, u, a_ext, xn, nullptr);
    return xn;
  }

  /// One RK4 step with the live block of its exact sensitivities (see TransSens): with
  /// D = trans, A = ∂x⁺/∂x and B = ∂x⁺/∂u are A = constant_A() with A(0:6, 3:9) = D(:, 0:6)
  /// and B = constant_B() with B(0:6, :) = D(:, 6:9).
  void step(const VecX& x, const VecU& u, const V3& a_ext, VecX& x_next, TransSens& trans) const {
    integrate<true>(x, u, a_ext, x_next, &trans);
  }

  /// One RK4 step with the full sensitivities A = ∂x⁺/∂x, B = ∂x⁺/∂u.
  void step(const VecX& x, const VecU& u, const V3& a_ext, VecX& x_next, MatXX& A, MatXU& B) const {
    TransSens D;
    integrate<true>(x, u, a_ext, x_next, &D);
    A = constant_A();
    B = constant_B();
    expand(D, A, B);
  }

  /// Writes the live block D into A and B (whose other entries must hold constant_A/B()).
  template <typename DA, typename DB>
  static void expand(const TransSens& D, Eigen::MatrixBase<DA>& A, Eigen::MatrixBase<DB>& B) {
    // Rows p, v of A's columns v, φ, θ, ψ and of B (all of u).
    A.template block<state_idx::att.start, sens_col::input.start>(state_idx::pos.start, state_idx::vel.start) =
        D.template leftCols<sens_col::input.start>();
    B.template topRows<state_idx::att.start>() = D.template rightCols<sens_col::input.size>();
  }

  /// The entries of ∂x⁺/∂x that do not depend on (x, u): ∂p⁺/∂p = I, the attitude rows.
  MatXX constant_A() const {
    MatXX A = MatXX::Zero();
    blk(A, state_idx::pos, state_idx::pos).setIdentity();
    A(state_idx::kRoll, state_idx::kRoll) = roll_.a_next;
    A(state_idx::kPitch, state_idx::kPitch) = pitch_.a_next;
    A(state_idx::kYaw, state_idx::kYaw) = Scalar(1);
    return A;
  }
  /// The entries of ∂x⁺/∂u that do not depend on (x, u): the attitude rows.
  MatXU constant_B() const {
    MatXU B = MatXU::Zero();
    B(state_idx::kRoll, input_idx::kRollRef) = roll_.b_next;
    B(state_idx::kPitch, input_idx::kPitchRef) = pitch_.b_next;
    return B;
  }

  /// Reference implementation: the RK4 scheme differentiated with dense 9 × 12 products of
  /// the analytic Jacobians, dk_i = [f_x f_u](ξ_i) [dξ_i; 0 I], dξ_i = [I 0] + c_i h dk_{i−1}.
  /// Same result as step(); kept for the tests and to measure what the structure saves.
  void step_dense(const VecX& x, const VecU& u, const V3& a_ext, VecX& x_next, MatXX& A,
                  MatXU& B) const {
    using G = Mat<Scalar, kNx, kNx + kNu>;
    const Scalar c[4] = {Scalar(0), h_ / Scalar(2), h_ / Scalar(2), h_};
    const Scalar w[4] = {Scalar(1), Scalar(2), Scalar(2), Scalar(1)};
    G I0 = G::Zero();
    I0.template leftCols<kNx>().setIdentity();
    VecX k = VecX::Zero(), sum = VecX::Zero();
    G dk = G::Zero(), dsum = G::Zero();
    MatXX fx;
    MatXU fu;
    for (int i = 0; i < 4; ++i) {
      const VecX xi = x + c[i] * k;
      const G dxi = I0 + c[i] * dk;
      jacobians(xi, u, &fx, &fu);
      k = derivative(xi, u, a_ext);
      dk.noalias() = fx * dxi;
      dk.template rightCols<kNu>() += fu;
      sum += w[i] * k;
      dsum += w[i] * dk;
    }
    x_next = x + (h_ / Scalar(6)) * sum;
    const G J = I0 + (h_ / Scalar(6)) * dsum;
    A = J.template leftCols<kNx>();
    B = J.template rightCols<kNu>();
  }

 private:
  // RK4 of the scalar system y' = a y + b r: the stage arguments are ξ_i = α_i y + β_i r and
  // the step y⁺ = a_next y + b_next r.
  struct AttitudeCoeffs {
    Scalar alpha[4], beta[4];
    Scalar a_next, b_next;
  };
  void attitude_coefficients(Scalar a, Scalar b, AttitudeCoeffs& co) const {
    const Scalar c[4] = {Scalar(0), h_ / Scalar(2), h_ / Scalar(2), h_};
    const Scalar w[4] = {Scalar(1), Scalar(2), Scalar(2), Scalar(1)};
    // k_i = a ξ_i + b r = ka_i y + kb_i r.
    Scalar ka = Scalar(0), kb = Scalar(0), sa = Scalar(0), sb = Scalar(0);
    for (int i = 0; i < 4; ++i) {
      co.alpha[i] = Scalar(1) + c[i] * ka;
      co.beta[i] = c[i] * kb;
      ka = a * co.alpha[i];
      kb = a * co.beta[i] + b;
      sa += w[i] * ka;
      sb += w[i] * kb;
    }
    co.a_next = Scalar(1) + h_ / Scalar(6) * sa;
    co.b_next = h_ / Scalar(6) * sb;
  }

  template <bool kSens>
  void integrate(const VecX& x, const VecU& u, const V3& a_ext, VecX& xn, TransSens* D) const {
    using std::abs;
    const Scalar T = u(input_idx::kThrust);
    const Scalar phi = x(state_idx::kRoll), theta = x(state_idx::kPitch), psi = x(state_idx::kYaw);
    const Scalar phi_r = u(input_idx::kRollRef), theta_r = u(input_idx::kPitchRef);
    const V3 v0 = seg(x, state_idx::vel);
    const V3 c_acc = gravity_W<Scalar>() + a_ext;
    const Scalar c[4] = {Scalar(0), h_ / Scalar(2), h_ / Scalar(2), h_};
    const Scalar w[4] = {Scalar(1), Scalar(2), Scalar(2), Scalar(1)};
    const Scalar kd = p_.drag;
    // Columns of the live sensitivity block.
    constexpr int cV = sens_col::vel.start, cPhi = sens_col::att.start, cTheta = cPhi + 1, cPsi = cPhi + 2;
    constexpr int cT = sens_col::input.start, cPhiR = cT + 1, cThetaR = cT + 2;

    V3 kv = V3::Zero();
    V3 sum_v = V3::Zero();  // Σ w_i kv_i
    V3 sum_p = V3::Zero();  // kv_1 + kv_2 + kv_3 (p⁺ = p + h v + h²/6 Σ)
    Mat<Scalar, 3, 9> dkv = Mat<Scalar, 3, 9>::Zero();
    Mat<Scalar, 3, 9> dsum_v = Mat<Scalar, 3, 9>::Zero();
    Mat<Scalar, 3, 9> dsum_p = Mat<Scalar, 3, 9>::Zero();
    for (int i = 0; i < 4; ++i) {
      const V3 xi_v = v0 + c[i] * kv;
      const V3 e(roll_.alpha[i] * phi + roll_.beta[i] * phi_r,
                 pitch_.alpha[i] * theta + pitch_.beta[i] * theta_r, psi);
      const V3 n = rotation_from_euler(e).col(2);
      kv = T * n + c_acc - kd * xi_v;
      if constexpr (kSens) {
        const Mat3<Scalar> Jn = jacobian_rotated_vector_euler(e, V3(Scalar(0), Scalar(0), T));
        // dξv = [I 0] + c_i dkv_{i−1}; dkv_i = −k_d dξv + T ∂n/∂e dξe + n e_Tᵀ.
        Mat<Scalar, 3, 9> dk_new = (-kd * c[i]) * dkv;
        dk_new.template middleCols<3>(cV).diagonal().array() -= kd;
        dk_new.col(cPhi) += roll_.alpha[i] * Jn.col(0);
        dk_new.col(cPhiR) += roll_.beta[i] * Jn.col(0);
        dk_new.col(cTheta) += pitch_.alpha[i] * Jn.col(1);
        dk_new.col(cThetaR) += pitch_.beta[i] * Jn.col(1);
        dk_new.col(cPsi) += Jn.col(2);
        dk_new.col(cT) += n;
        dkv = dk_new;
        dsum_v += w[i] * dkv;
        if (i < 3) dsum_p += dkv;
      }
      sum_v += w[i] * kv;
      if (i < 3) sum_p += kv;
    }
    const Scalar h2_6 = h_ * h_ / Scalar(6);
    seg(xn, state_idx::pos) = seg(x, state_idx::pos) + h_ * v0 + h2_6 * sum_p;
    seg(xn, state_idx::vel) = v0 + (h_ / Scalar(6)) * sum_v;
    xn(state_idx::kRoll) = roll_.a_next * phi + roll_.b_next * phi_r;
    xn(state_idx::kPitch) = pitch_.a_next * theta + pitch_.b_next * theta_r;
    xn(state_idx::kYaw) = psi;
    if constexpr (kSens) {
      D->template topRows<3>() = h2_6 * dsum_p;
      blk(*D, state_idx::pos, sens_col::vel).diagonal().array() += h_;
      D->template bottomRows<3>() = (h_ / Scalar(6)) * dsum_v;
      blk(*D, state_idx::vel, sens_col::vel).diagonal().array() += Scalar(1);
    }
  }

  bool configured_;
  ModelParams<Scalar> p_;
  Scalar h_;
  // The constructor's arguments as given, for validation() (a few scalars, no message).
  ModelParams<Scalar> given_p_;
  Scalar given_h_;
  AttitudeCoeffs roll_{}, pitch_{};
};

}  // namespace gust::mpc
