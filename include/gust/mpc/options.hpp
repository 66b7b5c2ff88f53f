// Options of the MPC's SQP (the "options" part of the solver split): real-time iteration or
// full SQP, KKT tolerances, the merit line search, fallback policy and the QP's own options.
// Validated once, at construction.
#pragma once

#include <algorithm>
#include <type_traits>

#include "gust/core/validate.hpp"
#include "gust/mpc/ocp.hpp"
#include "gust/mpc/qp/options.hpp"

namespace gust::mpc {

template <typename Scalar = double>
struct SqpOptions {
  static constexpr Scalar default_tol() noexcept {
    return std::is_same_v<Scalar, float> ? Scalar(1e-3) : Scalar(1e-8);
  }
  SqpMode mode = SqpMode::kRealTimeIteration;
  int max_iter = 50;                ///< full SQP: QP solves per call
  Scalar tol_stat = default_tol();  ///< full SQP termination (absolute, ∞-norms)
  Scalar tol_eq = default_tol();
  Scalar tol_ineq = default_tol();
  Scalar tol_comp = default_tol();
  Scalar armijo = Scalar(1e-4);     ///< sufficient decrease of the ℓ1 merit
  Scalar backtrack = Scalar(0.5);   ///< step reduction per rejected trial
  int max_line_search = 30;         ///< trials per iteration before kMinStep
  Scalar merit_margin = Scalar(1.1);  ///< μ ≥ merit_margin · ‖π‖∞ (the ℓ1 penalty weight)
  /// Full SQP: on kMaxIter / kMinStep use the last (finite) iterate instead of falling back.
  bool accept_unconverged = false;
  /// Real-time iteration: evaluate the NLP KKT residual of the linearisation point in prepare().
  bool rti_kkt = true;
  /// The QP's options (its defaults, except: no residual pass of its own — the SQP evaluates
  /// the NLP's KKT residual itself, and the QP's would cost a second sweep over all stages in
  /// the feedback phase, ~60 k instructions at N = 20 — and 100 working-set changes, which cold
  /// starts far from the solution need).
  QpOptions<Scalar> qp = default_qp_options();
  /// Full SQP: the QP's tolerances are tightened to this (the NLP's KKT tolerance cannot be met
  /// with less accurate steps: an input bound violated by δ leaves a complementarity error λδ
  /// and a stationarity error 2Rδ in the next linearisation). RTI keeps `qp`'s own tolerances.
  Scalar full_sqp_qp_tol = default_tol() / Scalar(100);

  static QpOptions<Scalar> default_qp_options() {
    QpOptions<Scalar> q;
    q.max_iter_active_set = 100;
    q.compute_residuals = false;
    return q;
  }
  /// The QP options used in `mode`.
  QpOptions<Scalar> qp_for_mode() const {
    QpOptions<Scalar> q = qp;
    if (mode == SqpMode::kFull) {
      using std::min;
      q.tol_stat = min(q.tol_stat, full_sqp_qp_tol);
      q.tol_eq = min(q.tol_eq, full_sqp_qp_tol);
      q.tol_ineq = min(q.tol_ineq, full_sqp_qp_tol);
      q.tol_comp = min(q.tol_comp, full_sqp_qp_tol);
    }
    return q;
  }

  Validation validate() const noexcept {
    Validation v("sqp_options");
    v.require(max_iter >= 1 && max_iter <= 100000, "max_iter", "must be in [1, 100000]")
        .in_range("tol_stat", static_cast<double>(tol_stat), 1e-300, 1.0)
        .in_range("tol_eq", static_cast<double>(tol_eq), 1e-300, 1.0)
        .in_range("tol_ineq", static_cast<double>(tol_ineq), 1e-300, 1.0)
        .in_range("tol_comp", static_cast<double>(tol_comp), 1e-300, 1.0)
        .in_range("armijo", static_cast<double>(armijo), 1e-12, 0.5)
        .in_range("backtrack", static_cast<double>(backtrack), 0.05, 0.95)
        .require(max_line_search >= 1 && max_line_search <= 1000, "max_line_search", "must be in [1, 1000]")
        .in_range("merit_margin", static_cast<double>(merit_margin), 1.0, 1e6);
    v.in_range("full_sqp_qp_tol", static_cast<double>(full_sqp_qp_tol), 1e-300, 1.0);
    v.merge(qp.validate());
    return v;
  }
};

}  // namespace gust::mpc
