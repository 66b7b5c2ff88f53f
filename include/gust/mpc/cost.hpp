// The MPC's least-squares cost pieces (paper §IV-D, eq. (4)): the state and input references
// of one horizon stage from the guidance (position, velocity and the steady-state attitude and
// thrust that produce the reference acceleration under gravity, drag and the external force),
// and the terminal weight P from the discrete algebraic Riccati equation of the hover
// linearisation of the shooting model (computed once, at construction).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/detail/small_dense.hpp"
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

namespace detail {

// out += alpha · lhs · rhs (alpha = ±1) as plain loops that sum every entry in the order of
// Eigen 3.4's blocked matrix-product kernel for doubles on two-lane packets without FMA (the
// x86-64 baseline): in index order from the first product, except in the rows that kernel
// takes one packet at a time (a lone row pair below the blocks of four rows) within the
// blocks of four columns, where the first 8⌊K/8⌋ products go to two accumulators, even and
// odd k, which are added before the remaining ones. See terminal_weight_dare() for why.
template <typename Scalar, int R, int K, int C>
void dare_product_add(const Mat<Scalar, R, K>& lhs, const Mat<Scalar, K, C>& rhs, Scalar alpha,
                      Mat<Scalar, R, C>& out) noexcept {
  constexpr int kPairBegin = (R / 4) * 4;
  constexpr int kPairEnd = kPairBegin + ((R - kPairBegin) / 2) * 2;
  constexpr int kCols4 = (C / 4) * 4;
  constexpr int kPeeled = (K / 8) * 8;
  for (int j = 0; j < C; ++j)
    for (int i = 0; i < R; ++i) {
      Scalar acc(0);
      int k = 0;
      if (i >= kPairBegin && i < kPairEnd && j < kCols4) {
        Scalar odd(0);
        for (; k < kPeeled; k += 2) {
          acc += lhs(i, k) * rhs(k, j);
          odd += lhs(i, k + 1) * rhs(k + 1, j);
        }
        acc += odd;
      }
      for (; k < K; ++k) acc += lhs(i, k) * rhs(k, j);
      out(i, j) += acc * alpha;
    }
}

}  // namespace detail

/// P = Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA iterated from P = Q to a fixed point, for the
/// shooting model linearised at level hover (p = v = 0, φ = θ = ψ = 0, T = g, a_ext = 0).
/// Yaw is uncontrolled and unweighted: its row and column of P stay zero.
/// It runs once, at construction, in every file that builds a controller, so it is written as
/// plain loops instead of Eigen's dense products and LLT, whose blocked kernels cost seconds of
/// compile time and hundreds of MB of compiler memory per file. The loops do the arithmetic of
/// those Eigen expressions in the same order (the products as dare_product_add(), the 3 × 3
/// Cholesky factorisation and its two triangular solves as Eigen's LLT), so P is the same to the
/// last bit as before on the x86-64 baseline: the Ipopt reference comparisons are sensitive to
/// the last bit of P (Ipopt's L-BFGS path is).
template <typename Scalar>
DareResult<Scalar> terminal_weight_dare(const ShootingModel<Scalar>& model,
                                        const Vec<Scalar, kNx>& q_diag,
                                        const Vec<Scalar, kNu>& r_diag, int max_iter,
                                        Scalar tol) {
  using MatXX = Mat<Scalar, kNx, kNx>;
  using MatXU = Mat<Scalar, kNx, kNu>;
  using MatUX = Mat<Scalar, kNu, kNx>;
  using MatUU = Mat<Scalar, kNu, kNu>;
  DareResult<Scalar> res;
  Vec<Scalar, kNx> x0 = Vec<Scalar, kNx>::Zero(), xn;
  const Vec<Scalar, kNu> u0(Scalar(kGravity), Scalar(0), Scalar(0));
  MatXX A;
  MatXU B;
  model.step(x0, u0, Vec3<Scalar>::Zero(), xn, A, B);
  const MatXX At = A.transpose();
  MatXX P = MatXX::Zero(), AtP, Pn;
  for (int i = 0; i < kNx; ++i) P(i, i) = q_diag(i);
  MatXU PB, AtPB;
  MatUX PBt, K;
  MatUU L;
  for (int it = 1; it <= max_iter; ++it) {
    res.iterations = it;
    PB.setZero();
    detail::dare_product_add(P, B, Scalar(1), PB);
    // L: the Cholesky factor of R + BᵀPB (Eigen evaluates this small product coefficient-wise).
    L = r_diag.asDiagonal();
    L.noalias() += B.transpose().lazyProduct(PB);
    for (int k = 0; k < kNu; ++k) {
      Scalar d = L(k, k);
      if (k > 0) {
        Scalar sq = L(k, 0) * L(k, 0);
        for (int c = 1; c < k; ++c) sq += L(k, c) * L(k, c);
        d -= sq;
      }
      if (!(d > Scalar(0)) || !std::isfinite(d)) {
        res.status = Status::kNotPositiveDefinite;
        return res;
      }
      d = std::sqrt(d);
      L(k, k) = d;
      for (int r = k + 1; r < kNu; ++r) {
        if (k > 0) {
          Scalar acc = L(r, 0) * L(k, 0);
          for (int c = 1; c < k; ++c) acc += L(r, c) * L(k, c);
          L(r, k) -= acc;
        }
        L(r, k) /= d;
      }
    }
    // K = (R + BᵀPB)⁻¹ BᵀPA = L⁻ᵀ L⁻¹ (PB)ᵀA: forward, then backward substitution.
    PBt = PB.transpose();
    K.setZero();
    detail::dare_product_add(PBt, A, Scalar(1), K);
    for (int i = 0; i < kNu; ++i) {
      const Scalar a = Scalar(1) / L(i, i);
      for (int j = 0; j < kNx; ++j) {
        K(i, j) *= a;
        for (int r = i + 1; r < kNu; ++r) K(r, j) -= K(i, j) * L(r, i);
      }
    }
    for (int i = kNu - 1; i >= 0; --i) {
      const Scalar a = Scalar(1) / L(i, i);
      for (int j = 0; j < kNx; ++j) {
        Scalar b(0);
        for (int c = i + 1; c < kNu; ++c) b += L(c, i) * K(c, j);
        K(i, j) = (K(i, j) - b) * a;
      }
    }
    // Pn = Q + (AᵀP)A − (AᵀPB)K, symmetrised.
    AtP.setZero();
    detail::dare_product_add(At, P, Scalar(1), AtP);
    AtPB.setZero();
    detail::dare_product_add(At, PB, Scalar(1), AtPB);
    Pn.setZero();
    for (int i = 0; i < kNx; ++i) Pn(i, i) = q_diag(i);
    detail::dare_product_add(AtP, A, Scalar(1), Pn);
    detail::dare_product_add(AtPB, K, Scalar(-1), Pn);
    detail::symmetrize(Pn);
    Scalar change(0), scale(0);
    for (int j = 0; j < kNx; ++j)
      for (int i = 0; i < kNx; ++i) {
        change = std::max(change, std::abs(Pn(i, j) - P(i, j)));
        scale = std::max(scale, std::abs(Pn(i, j)));
      }
    P = Pn;
    if (change <= tol * scale) {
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
