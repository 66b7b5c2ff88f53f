// SqpSolver (sqp.hpp): the full SQP's iteration. The linear constraints (input box, soft rows
// with their slacks) hold at every iterate, so only the shooting gaps enter the ℓ1 exact-penalty
// merit φ = J + μ Σ‖gap_k‖₁, with Armijo backtracking (Nocedal & Wright 2006, ch. 18) and the
// multipliers blended with the step. The NLP's KKT residual at an iterate equals the QP's KKT
// residual at the zero step with the current multipliers, so the QP's own evaluator is reused
// for the termination test. Out-of-class definitions of SqpSolver's members; include sqp.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/mpc/sqp.hpp"

namespace gust::mpc {

template <typename Scalar, int NG>
inline Status SqpSolver<Scalar, NG>::solve(const Data& data, const VecX& x0) noexcept {
  if (!configured()) return invalid_config();
  sol_.stats = Stats{};
  prepared_ = nullptr;
  if (!data.configured()) return fallback(Status::kInvalidConfig, x0);
  if (data.horizon() != n_) return fallback(Status::kInvalidArgument, x0, &data);
  if (!gust::all_finite(x0) || !data.all_finite()) return fallback(Status::kNanInput, x0, &data);
  if (!initialized_) initialize(data, x0);
  if (!initialized_) return fallback(Status::kNanDetected, x0, &data);
  sol_.x[0] = x0;
  clamp_inputs();
  compute_slacks(data);
  mu_ = Scalar(0);
  Status status = Status::kOk;
  for (int it = 0;; ++it) {
    if (!linearize(data)) return fallback(Status::kNanDetected, x0, &data);
    evaluate_kkt();
    if (converged()) {
      sol_.stats.converged = true;
      break;
    }
    if (it >= opt_.max_iter) {
      status = Status::kMaxIter;
      break;
    }
    const Status qs = qp_solver_.solve(qp_, VecX::Zero(), qp_sol_);
    sol_.stats.qp_status = qs;
    sol_.stats.qp_iterations += qp_sol_.stats.iterations;
    sol_.stats.iterations = it + 1;
    if (qs != Status::kOk) return fallback(Status::kQpFailure, x0, &data);
    const Status ls = line_search(data);
    if (ls != Status::kOk) {
      status = ls;
      break;
    }
  }
  sol_.stats.merit_penalty = mu_;
  if (status != Status::kOk) {
    if (!opt_.accept_unconverged || !all_finite_iterate()) return fallback(status, x0, &data);
    accept();
    sol_.stats.status = status;
    return status;
  }
  return accept();
}

template <typename Scalar, int NG>
inline void SqpSolver<Scalar, NG>::evaluate_kkt() noexcept {
  if constexpr (NG > 0) {
    for (int k = 0; k <= n_; ++k) {
      mult_.s_lb[idx(k)] = sol_.s_lb[idx(k)];
      mult_.s_ub[idx(k)] = sol_.s_ub[idx(k)];
    }
  }
  kkt_.evaluate(qp_, VecX::Zero(), mult_);
  const auto& m = mult_.stats;
  // Full SQP, primal residuals met but not the dual ones: measure those beyond their rounding
  // floors (rounding_floor.hpp; they bind in float), in a second pass that only such iterates
  // pay (real-time iteration only reports the residuals).
  if (opt_.mode == SqpMode::kFull && m.res_eq <= opt_.tol_eq && m.res_ineq <= opt_.tol_ineq &&
      (m.res_stat > opt_.tol_stat || m.res_dual > opt_.tol_stat || m.res_comp > opt_.tol_comp)) {
    QpOptions<Scalar> tol;  // the NLP's tolerances, in the roles converged() gives them
    tol.tol_stat = opt_.tol_stat;
    tol.tol_ineq = opt_.tol_stat;  // the dual residual's
    tol.tol_comp = opt_.tol_comp;
    kkt_.evaluate(qp_, VecX::Zero(), mult_, &tol);
  }
  auto& s = sol_.stats;
  s.kkt_stat = mult_.stats.res_stat;
  s.kkt_eq = mult_.stats.res_eq;
  s.kkt_ineq = mult_.stats.res_ineq;
  s.kkt_dual = mult_.stats.res_dual;
  s.kkt_comp = mult_.stats.res_comp;
}

template <typename Scalar, int NG>
inline bool SqpSolver<Scalar, NG>::converged() const noexcept {
  const auto& s = sol_.stats;
  return mult_.stats.res_stat_excess <= opt_.tol_stat && s.kkt_dual <= opt_.tol_stat && s.kkt_eq <= opt_.tol_eq &&
         s.kkt_ineq <= opt_.tol_ineq && s.kkt_comp <= opt_.tol_comp;
}

template <typename Scalar, int NG>
inline void SqpSolver<Scalar, NG>::apply_full_step() noexcept {
  for (int k = 0; k <= n_; ++k) {
    sol_.x[idx(k)] += qp_sol_.x[idx(k)];
    if (k < n_) sol_.u[idx(k)] += qp_sol_.u[idx(k)];
  }
  if constexpr (NG > 0) {
    for (int k = 1; k <= n_; ++k) {
      sol_.s_lb[idx(k)] = qp_sol_.s_lb[idx(k)];
      sol_.s_ub[idx(k)] = qp_sol_.s_ub[idx(k)];
    }
  }
  clamp_inputs();
  blend_multipliers(Scalar(1));
}

template <typename Scalar, int NG>
inline void SqpSolver<Scalar, NG>::blend_multipliers(Scalar a) noexcept {
  auto blend = [a](auto& dst, const auto& src) {
    for (size_t k = 0; k < dst.size(); ++k) dst[k] += a * (src[k] - dst[k]);
  };
  blend(mult_.pi, qp_sol_.pi);
  blend(mult_.lam_u_lb, qp_sol_.lam_u_lb);
  blend(mult_.lam_u_ub, qp_sol_.lam_u_ub);
  if constexpr (NG > 0) {
    blend(mult_.lam_g_lb, qp_sol_.lam_g_lb);
    blend(mult_.lam_g_ub, qp_sol_.lam_g_ub);
  }
}

template <typename Scalar, int NG>
inline Status SqpSolver<Scalar, NG>::line_search(const Data& data) noexcept {
  Scalar pi_max(0);
  for (const auto& p : qp_sol_.pi) pi_max = std::max(pi_max, p.template lpNorm<Eigen::Infinity>());
  mu_ = std::max(mu_, opt_.merit_margin * pi_max);
  // Directional derivative of φ: ∇Jᵀ Δw − μ Σ‖gap‖₁ (the QP's step closes the linearised gaps).
  Scalar dJ(0);
  for (int k = 0; k <= n_; ++k) {
    dJ += qp_[k].q.dot(qp_sol_.x[idx(k)]);
    if (k < n_) dJ += qp_[k].r.dot(qp_sol_.u[idx(k)]);
    if constexpr (NG > 0) {
      if (k >= 1) {
        const VecG gl = (Scalar(2) * cfg_.soft.w_quad) * sol_.s_lb[idx(k)].array() + cfg_.soft.w_lin;
        const VecG gu = (Scalar(2) * cfg_.soft.w_quad) * sol_.s_ub[idx(k)].array() + cfg_.soft.w_lin;
        dJ += gl.dot(qp_sol_.s_lb[idx(k)] - sol_.s_lb[idx(k)]) +
              gu.dot(qp_sol_.s_ub[idx(k)] - sol_.s_ub[idx(k)]);
      }
    }
  }
  const Scalar phi0 = sol_.stats.objective + mu_ * gap1_;
  const Scalar dphi = dJ - mu_ * gap1_;
  // Near the solution the predicted decrease falls below what the QP's tolerance resolves
  // (a soft row's complementarity error of 1e-10 moves J by about as much): increases of the
  // merit at that level are accepted, or the line search would stall the multiplier update.
  const Scalar noise = std::max(Scalar(100) * std::numeric_limits<Scalar>::epsilon(),
                                qp_solver_.options().tol_comp) *
                       (std::abs(phi0) + Scalar(1));
  Scalar alpha(1);
  for (int t = 0; t < opt_.max_line_search; ++t) {
    const Scalar phi = trial_merit(data, alpha);
    if (std::isfinite(phi) && (phi <= phi0 + opt_.armijo * alpha * std::min(dphi, Scalar(0)) + noise)) {
      std::swap(sol_.x, trial_.x);
      std::swap(sol_.u, trial_.u);
      clamp_inputs();  // the QP meets the box to its tolerance; the iterate meets it exactly
      std::swap(sol_.s_lb, trial_.s_lb);
      std::swap(sol_.s_ub, trial_.s_ub);
      blend_multipliers(alpha);
      return Status::kOk;
    }
    ++sol_.stats.line_search_trials;
    alpha *= opt_.backtrack;
  }
  return Status::kMinStep;
}

template <typename Scalar, int NG>
inline Scalar SqpSolver<Scalar, NG>::trial_merit(const Data& data, Scalar a) noexcept {
  Scalar J(0), gap1(0);
  for (int k = 0; k <= n_; ++k) {
    trial_.x[idx(k)] = sol_.x[idx(k)] + a * qp_sol_.x[idx(k)];
    if (k < n_) trial_.u[idx(k)] = sol_.u[idx(k)] + a * qp_sol_.u[idx(k)];
    if constexpr (NG > 0) {
      trial_.s_lb[idx(k)] = sol_.s_lb[idx(k)] + a * (qp_sol_.s_lb[idx(k)] - sol_.s_lb[idx(k)]);
      trial_.s_ub[idx(k)] = sol_.s_ub[idx(k)] + a * (qp_sol_.s_ub[idx(k)] - sol_.s_ub[idx(k)]);
      J += slack_cost(trial_.s_lb[idx(k)], trial_.s_ub[idx(k)]);
    }
  }
  for (int k = 0; k < n_; ++k) {
    const VecX& x = trial_.x[idx(k)];
    const VecU& u = trial_.u[idx(k)];
    gap1 += (model_.step(x, u, data.a_ext) - trial_.x[idx(k + 1)]).template lpNorm<1>();
    const VecX ex = x - data.x_ref[idx(k)];
    const VecU eu = u - data.u_ref[idx(k)];
    J += ex.dot(q_.cwiseProduct(ex)) + eu.dot(r_.cwiseProduct(eu));
  }
  const VecX eN = trial_.x[idx(n_)] - data.x_ref[idx(n_)];
  J += eN.dot(P_.lazyProduct(eN));
  return J + mu_ * gap1;
}

template <typename Scalar, int NG>
inline Status SqpSolver<Scalar, NG>::accept() noexcept {
  u_out_ = sol_.u[0].cwiseMax(u_lb_).cwiseMin(u_ub_);
  for (int k = 0; k < n_; ++k) plan_u_[idx(k)] = sol_.u[idx(k)];
  plan_valid_ = true;
  plan_age_ = Scalar(0);
  initialized_ = true;
  sol_.stats.status = Status::kOk;
  sol_.stats.fallback = FallbackKind::kNone;
  return Status::kOk;
}

}  // namespace gust::mpc
