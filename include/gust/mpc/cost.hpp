// The MPC's least-squares cost pieces (paper §IV-D, eq. (6)): the state and input references
// of one horizon stage from the guidance (position, velocity and the steady-state attitude and
// thrust that produce the reference acceleration under gravity, drag and the external force),
// and the terminal weight P from the discrete algebraic Riccati equation of the hover
// linearisation of the shooting model (computed once, at construction).
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/model.hpp"

namespace gust::mpc {

/// References of one stage: x_ref = [p v φ_ss θ_ss ψ], u_ref = [T_ss φ_ss/k_φ θ_ss/k_θ].
template <typename Scalar = double>
struct StageReference {
  Vec<Scalar, kNx> x = Vec<Scalar, kNx>::Zero();
  Vec<Scalar, kNu> u = Vec<Scalar, kNu>::Zero();
};

/// Steady-state feed-forward: the specific force a_ref − g − a_ext + k_drag v_ref must be
/// produced by T R(φ, θ, ψ) e_z, so T = its norm and (φ, θ) tilt e_z onto its direction in the
/// frame yawed by ψ (R e_z = Rz(ψ) [sθ cφ, −sφ, cθ cφ]); the attitude input references are the
/// steady states divided by the attitude gains. Thrust and attitude inputs are clamped to the
/// input box (then the attitude states are the clamped steady states), so every reference is
/// feasible. `yaw` is the yaw the model holds (the measured one).
template <typename Scalar>
StageReference<Scalar> steady_state_reference(const PositionReference<Scalar>& ref,
                                              const Vec3<Scalar>& a_ext, Scalar yaw,
                                              const MpcConfig<Scalar>& cfg) noexcept {
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  StageReference<Scalar> out;
  const Vec3<Scalar> f = ref.a_W - gravity_W<Scalar>() - a_ext + cfg.model.drag * ref.v_W;
  const Scalar c = cos(yaw), s = sin(yaw);
  // Rz(−ψ) f.
  const Scalar wx = c * f(0) + s * f(1), wy = -s * f(0) + c * f(1), wz = f(2);
  Scalar T = f.norm();
  Scalar phi = atan2(-wy, sqrt(wx * wx + wz * wz));
  Scalar theta = atan2(wx, wz);
  if (!(T > Scalar(0))) {  // free fall (or NaN): level
    phi = Scalar(0);
    theta = Scalar(0);
  }
  T = clamp(T, cfg.thrust_min, cfg.thrust_max);
  const Scalar phi_r = clamp(phi / cfg.model.k_roll, -cfg.roll_max, cfg.roll_max);
  const Scalar theta_r = clamp(theta / cfg.model.k_pitch, -cfg.pitch_max, cfg.pitch_max);
  seg(out.x, state_idx::pos) = ref.p_W;
  seg(out.x, state_idx::vel) = ref.v_W;
  out.x(state_idx::kRoll) = cfg.model.k_roll * phi_r;
  out.x(state_idx::kPitch) = cfg.model.k_pitch * theta_r;
  out.x(state_idx::kYaw) = yaw;
  out.u << T, phi_r, theta_r;
  return out;
}

/// Result of the terminal-weight DARE.
template <typename Scalar>
struct DareResult {
  Mat<Scalar, kNx, kNx> P = Mat<Scalar, kNx, kNx>::Zero();
  int iterations = 0;
  Status status = Status::kNotInitialized;  ///< kOk, kMaxIter or kNotPositiveDefinite
};

/// P = Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA iterated from P = Q to a fixed point, for the
/// shooting model linearised at level hover (p = v = 0, φ = θ = ψ = 0, T = g, a_ext = 0).
/// Yaw is uncontrolled and unweighted: its row and column of P stay zero.
template <typename Scalar>
DareResult<Scalar> terminal_weight_dare(const ShootingModel<Scalar>& model,
                                        const Vec<Scalar, kNx>& q_diag,
                                        const Vec<Scalar, kNu>& r_diag, int max_iter,
                                        Scalar tol) {
  using MatXX = Mat<Scalar, kNx, kNx>;
  using MatXU = Mat<Scalar, kNx, kNu>;
  DareResult<Scalar> res;
  Vec<Scalar, kNx> x0 = Vec<Scalar, kNx>::Zero(), xn;
  const Vec<Scalar, kNu> u0(Scalar(kGravity), Scalar(0), Scalar(0));
  MatXX A;
  MatXU B;
  model.step(x0, u0, Vec3<Scalar>::Zero(), xn, A, B);
  const MatXX Q = q_diag.asDiagonal();
  const Mat<Scalar, kNu, kNu> R = r_diag.asDiagonal();
  MatXX P = Q;
  for (int it = 1; it <= max_iter; ++it) {
    const MatXU PB = P * B;
    const Mat<Scalar, kNu, kNu> S = R + B.transpose() * PB;
    Eigen::LLT<Mat<Scalar, kNu, kNu>> llt(S);
    if (llt.info() != Eigen::Success) {
      res.status = Status::kNotPositiveDefinite;
      res.iterations = it;
      return res;
    }
    const Mat<Scalar, kNu, kNx> K = llt.solve(PB.transpose() * A);  // S⁻¹ BᵀPA
    MatXX Pn = Q + A.transpose() * P * A - (A.transpose() * PB) * K;
    const MatXX Pt = Pn.transpose();
    Pn = Scalar(0.5) * (Pn + Pt);
    const Scalar change = (Pn - P).cwiseAbs().maxCoeff();
    P = Pn;
    res.iterations = it;
    if (change <= tol * P.cwiseAbs().maxCoeff()) {
      res.P = P;
      res.status = Status::kOk;
      return res;
    }
  }
  res.P = P;
  res.status = Status::kMaxIter;
  return res;
}

}  // namespace gust::mpc
