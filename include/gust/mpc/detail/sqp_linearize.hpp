// SqpSolver (sqp.hpp): the QP of an SQP step in the step Δw. The cost is linear least squares
// and the soft rows are linear, so the Gauss–Newton Hessian (2Q, 2R, 2P, the slacks' 2 w_quad)
// is the exact Hessian of the cost, constant, and written once (set_up); each linearisation
// writes the RK4 gaps and exact sensitivities, cost gradients, the input box and the soft rows
// (Diehl, Bock & Schlöder 2005, real-time iteration; Gros et al. 2020 for the multiple-shooting
// QP). Out-of-class definitions of SqpSolver's members; include sqp.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/mpc/sqp.hpp"

namespace gust::mpc {

template <typename Scalar, int NG>
inline void SqpSolver<Scalar, NG>::set_up(const MatXX& P) noexcept {
  P_ = P;
  q_ = cfg_.q_diag();
  r_ = cfg_.r_u;
  u_lb_ = cfg_.u_lb();
  u_ub_ = cfg_.u_ub();
  hover_ = VecU(clamp(Scalar(kGravity), cfg_.thrust_min, cfg_.thrust_max), Scalar(0), Scalar(0));
  const MatXX A0 = model_.constant_A();
  const Mat<Scalar, kNx, kNu> B0 = model_.constant_B();
  for (int k = 0; k <= n_; ++k) {
    auto& st = qp_[k];
    st.Q = (Scalar(2) * q_).asDiagonal();
    st.R = (Scalar(2) * r_).asDiagonal();
    st.S.setZero();
    st.A = A0;
    st.B = B0;
    if constexpr (NG > 0) {
      st.C.setZero();
      st.D.setZero();
      for (int j = 0; j < NG; ++j) st.soft[static_cast<size_t>(j)] = k >= 1;
      st.Z_lb.setConstant(Scalar(2) * cfg_.soft.w_quad);
      st.Z_ub.setConstant(Scalar(2) * cfg_.soft.w_quad);
      st.z_lb.setConstant(cfg_.soft.w_lin);
      st.z_ub.setConstant(cfg_.soft.w_lin);
    }
  }
  qp_[n_].Q = Scalar(2) * P_;
}

template <typename Scalar, int NG>
inline void SqpSolver<Scalar, NG>::compute_slacks(const Data& data) noexcept {
  if constexpr (NG > 0) {
    for (int k = 1; k <= n_; ++k) {
      const auto& rows = data.rows[idx(k)];
      const Vec<Scalar, 2> c = rows.C * seg(sol_.x[idx(k)], state_idx::pos);
      sol_.s_lb[idx(k)] = (rows.lo - c).cwiseMax(Scalar(0));
      sol_.s_ub[idx(k)] = (c - rows.hi).cwiseMax(Scalar(0));
    }
  } else {
    (void)data;
  }
}

template <typename Scalar, int NG>
inline bool SqpSolver<Scalar, NG>::linearize(const Data& data) noexcept {
  Scalar J(0), gap1(0);
  typename Model::TransSens D;
  VecX xn;
  for (int k = 0; k < n_; ++k) {
    auto& st = qp_[k];
    const VecX& x = sol_.x[idx(k)];
    const VecU& u = sol_.u[idx(k)];
    model_.step(x, u, data.a_ext, xn, D);
    Model::expand(D, st.A, st.B);
    st.b = xn - sol_.x[idx(k + 1)];
    gap1 += st.b.template lpNorm<1>();
    const VecX ex = x - data.x_ref[idx(k)];
    const VecU eu = u - data.u_ref[idx(k)];
    st.q = Scalar(2) * q_.cwiseProduct(ex);
    st.r = Scalar(2) * r_.cwiseProduct(eu);
    J += ex.dot(q_.cwiseProduct(ex)) + eu.dot(r_.cwiseProduct(eu));
    st.u_lb = u_lb_ - u;
    st.u_ub = u_ub_ - u;
    if (k >= 1) J += linearize_rows(data, k);
  }
  const VecX eN = sol_.x[idx(n_)] - data.x_ref[idx(n_)];
  const VecX PeN = P_.lazyProduct(eN);
  qp_[n_].q = Scalar(2) * PeN;
  J += eN.dot(PeN) + linearize_rows(data, n_);
  sol_.stats.objective = J;
  gap1_ = gap1;
  return std::isfinite(J) && std::isfinite(gap1);
}

template <typename Scalar, int NG>
inline Scalar SqpSolver<Scalar, NG>::linearize_rows(const Data& data, int k) noexcept {
  if constexpr (NG > 0) {
    auto& st = qp_[k];
    const auto& rows = data.rows[idx(k)];
    st.C.template leftCols<3>() = rows.C;
    const Vec<Scalar, 2> c = rows.C * seg(sol_.x[idx(k)], state_idx::pos);
    st.g_lb = rows.lo - c;
    st.g_ub = rows.hi - c;
    return slack_cost(sol_.s_lb[idx(k)], sol_.s_ub[idx(k)]);
  } else {
    (void)data;
    (void)k;
    return Scalar(0);
  }
}

}  // namespace gust::mpc
