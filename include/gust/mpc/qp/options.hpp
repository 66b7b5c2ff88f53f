// Options of gust's structured QP solver (the "options" part of the solver split): algorithm,
// tolerances, iteration limits and warm start. Validated once, at construction or in
// set_options(); the hot path never checks them again.
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

#include "gust/core/validate.hpp"

namespace gust::mpc {

enum class QpAlgorithm : std::uint8_t {
  /// Riccati-based primal-dual active-set method (semismooth Newton) with a warm-started
  /// working set and a prepare()/solve(x0) split; falls back to the interior point method.
  kActiveSet,
  /// Riccati-based primal-dual interior point method (Mehrotra predictor-corrector).
  kInteriorPoint,
};

constexpr const char* to_string(QpAlgorithm a) noexcept {
  return a == QpAlgorithm::kActiveSet ? "active_set" : "interior_point";
}

template <typename Scalar = double>
struct QpOptions {
  /// Default tolerance: 1e-8 in double, about 1e-4 in float.
  static constexpr Scalar default_tol() noexcept {
    return std::is_same_v<Scalar, float> ? Scalar(1e-4) : Scalar(1e-8);
  }

  QpAlgorithm algorithm = QpAlgorithm::kActiveSet;

  // Termination (absolute, infinity norms): stationarity of the Lagrangian, equality
  // residuals (dynamics, active rows), inequality violation, complementarity.
  Scalar tol_stat = default_tol();
  Scalar tol_eq = default_tol();
  Scalar tol_ineq = default_tol();
  Scalar tol_comp = default_tol();

  /// Active set: keep the final working set (and row multipliers) for the next prepare();
  /// shift it with OcpQpSolver::shift_warm_start() or replace it with set_warm_start().
  /// Interior point: start from the solution passed to set_warm_start(), if any.
  bool warm_start = true;
  /// Active set: run the interior point method when the active-set iteration fails. Off at
  /// construction (with the active-set algorithm), the solver does not allocate the interior
  /// point's workspace, about half its memory, and refuses later options that need it.
  bool fallback_to_ipm = true;
  /// Interior point: polish the converged solution with the active-set method (exact
  /// solution of the identified working set; kept only when it satisfies the tolerances).
  bool polish = true;
  /// Compute the KKT residuals and objective into the solution's stats after each solve.
  bool compute_residuals = true;

  int max_iter_active_set = 100;  ///< Working-set changes per solve (cold random QPs: up to ~50).
  int max_iter_alm = 60;         ///< Multiplier updates per working set (active rows/state bounds).
  int max_iter_ipm = 60;
  /// Active set: iterative-refinement corrections of the final point when its stationarity
  /// residual exceeds tol_stat (each: one backward and one forward sweep with the existing
  /// factorization). The residual is always evaluated (that is the check that makes kOk mean
  /// "within tol_stat"); -1 skips the check and the refinement (then kOk only certifies the
  /// primal and complementarity residuals, stationarity is exact up to rounding).
  int max_refinement = 2;

  /// Active set: augmented-Lagrangian penalty for rows and state bounds held at a bound, per
  /// unit row norm. Larger converges in fewer multiplier updates but conditions P worse.
  Scalar alm_rho = Scalar(1e8);
  /// Interior point: initial complementarity and fraction-to-boundary factor.
  Scalar ipm_mu0 = Scalar(1);
  Scalar ipm_tau = Scalar(0.995);

  Validation validate() const noexcept {
    Validation v("qp_options");
    // Iteration limits bound the time of a call: above 1e5 a solve is no longer real time.
    v.in_range("tol_stat", static_cast<double>(tol_stat), 1e-300, 1.0)
        .in_range("tol_eq", static_cast<double>(tol_eq), 1e-300, 1.0)
        .in_range("tol_ineq", static_cast<double>(tol_ineq), 1e-300, 1.0)
        .in_range("tol_comp", static_cast<double>(tol_comp), 1e-300, 1.0)
        .require(max_iter_active_set >= 1 && max_iter_active_set <= 100000, "max_iter_active_set",
                 "must be in [1, 100000]")
        .require(max_iter_alm >= 1 && max_iter_alm <= 100000, "max_iter_alm", "must be in [1, 100000]")
        .require(max_iter_ipm >= 1 && max_iter_ipm <= 100000, "max_iter_ipm", "must be in [1, 100000]")
        .require(max_refinement >= -1 && max_refinement <= 100, "max_refinement", "must be in [-1, 100]")
        .in_range("alm_rho", static_cast<double>(alm_rho), 1e-300, 1e16)
        .in_range("ipm_mu0", static_cast<double>(ipm_mu0), 1e-300, 1e12)
        .in_range("ipm_tau", static_cast<double>(ipm_tau), 0.5, 0.999999);
    return v;
  }
};

}  // namespace gust::mpc
