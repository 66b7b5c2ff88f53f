// The solution of the OCP-structured QP (the "solution, out" part of the solver split): primal
// trajectory, multipliers, slacks and solve statistics, sized at construction.
//
// Multiplier conventions (all bound and row multipliers are >= 0 at a KKT point):
//   L = cost + sum_k pi_k'(A x_k + B u_k + b - x_{k+1})
//            + lam_x_ub'(x - x_ub) + lam_x_lb'(x_lb - x) + lam_u_ub'(u - u_ub) + lam_u_lb'(u_lb - u)
//            + lam_g_ub'(C x + D u - s_ub - g_ub) + lam_g_lb'(g_lb - s_lb - C x - D u)
// so stationarity in x_k reads  Q x + S'u + q + A'pi_k - pi_{k-1} + (lam_x_ub - lam_x_lb)
// + C'(lam_g_ub - lam_g_lb) = 0, and in a soft row's slack  Z s + z - lam_g >= 0 with equality
// when s > 0 (the slack's own bound multiplier is Z s + z - lam_g).
#pragma once

#include <cstddef>
#include <vector>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/mpc/qp/dims.hpp"
#include "gust/mpc/qp/options.hpp"

namespace gust::mpc {

template <typename Scalar>
struct QpStats {
  Status status = Status::kNotInitialized;
  QpAlgorithm algorithm = QpAlgorithm::kActiveSet;  ///< Algorithm that produced the solution.
  bool fallback = false;  ///< The active-set method failed and the interior point method ran.
  bool polished = false;  ///< The interior point solution was replaced by its active-set polish.
  int iterations = 0;     ///< Iterations of `algorithm` (working sets, or IPM iterations).
  int ipm_iterations = 0;
  int active_set_iterations = 0;
  int alm_iterations = 0;     ///< Multiplier updates of rows/state bounds held at a bound.
  int refinements = 0;        ///< Active set: iterative-refinement corrections of the final point.
  int stages_factorized = 0;  ///< Riccati stage factorizations in solve() (not prepare()).
  int active_constraints = 0;
  Scalar res_stat = Scalar(0);  ///< KKT residuals (infinity norms), if computed.
  /// Stationarity above its rounding floor (rounding_floor.hpp), the measure the tolerance
  /// applies to; at most res_stat.
  Scalar res_stat_excess = Scalar(0);
  Scalar res_eq = Scalar(0);
  Scalar res_ineq = Scalar(0);  ///< Primal: bound, row and slack violations.
  /// Dual: negative multipliers (incl. the slacks' bounds, beyond their rounding floor).
  Scalar res_dual = Scalar(0);
  /// Complementarity: max |multiplier * constraint slack|, the slack beyond its rounding floor.
  Scalar res_comp = Scalar(0);
  Scalar objective = Scalar(0);
};

template <typename Scalar, int NX_, int NU_, int NG_>
struct OcpQpSolution {
  static constexpr int NX = NX_;
  static constexpr int NU = NU_;
  static constexpr int NG = NG_;
  using Dims = QpDims<NX, NU, NG>;
  using VecX = Vec<Scalar, NX>;
  using VecU = Vec<Scalar, NU>;
  using VecG = Vec<Scalar, NG>;

  /// Sized for N = 1 when the dims are invalid (QpDims::sized_horizon()); never throws.
  explicit OcpQpSolution(const Dims& dims) : OcpQpSolution(dims.sized_horizon(), 0) {}
  explicit OcpQpSolution(int N) : OcpQpSolution(Dims{N}) {}

  int horizon() const noexcept { return static_cast<int>(u.size()); }

  /// Heap memory held (for the linear-in-N workspace checks).
  std::size_t bytes() const noexcept {
    return (x.size() * 4) * sizeof(VecX) + (u.size() * 3) * sizeof(VecU) +
           (lam_g_lb.size() * 4) * sizeof(VecG);
  }

  /// True when every entry is finite.
  bool all_finite() const noexcept {
    bool ok = true;
    auto chk = [&ok](const auto& v) {
      for (const auto& e : v) ok = ok && gust::all_finite(e);
    };
    chk(x), chk(u), chk(pi), chk(lam_x_lb), chk(lam_x_ub), chk(lam_u_lb), chk(lam_u_ub);
    chk(lam_g_lb), chk(lam_g_ub), chk(s_lb), chk(s_ub);
    return ok;
  }

  /// Sets every entry to zero (a finite, neutral state).
  void set_zero() noexcept {
    for (auto* v : {&x, &pi, &lam_x_lb, &lam_x_ub})
      for (auto& e : *v) e.setZero();
    for (auto* v : {&u, &lam_u_lb, &lam_u_ub})
      for (auto& e : *v) e.setZero();
    for (auto* v : {&lam_g_lb, &lam_g_ub, &s_lb, &s_ub})
      for (auto& e : *v) e.setZero();
  }

  std::vector<VecX> x;         ///< States, k = 0..N (x[0] = x0_hat).
  std::vector<VecU> u;         ///< Inputs, k = 0..N-1.
  std::vector<VecX> pi;        ///< Dynamics multipliers of x_{k+1} = ..., k = 0..N-1.
  std::vector<VecX> lam_x_lb;  ///< State bound multipliers, k = 0..N (zero at k = 0).
  std::vector<VecX> lam_x_ub;
  std::vector<VecU> lam_u_lb;  ///< Input bound multipliers, k = 0..N-1.
  std::vector<VecU> lam_u_ub;
  std::vector<VecG> lam_g_lb;  ///< General row multipliers, k = 0..N.
  std::vector<VecG> lam_g_ub;
  std::vector<VecG> s_lb;      ///< Slacks of soft rows (zero for hard rows), k = 0..N.
  std::vector<VecG> s_ub;
  QpStats<Scalar> stats;

 private:
  OcpQpSolution(int N, int /*tag*/)
      : x(static_cast<size_t>(N + 1), VecX::Zero()),
        u(static_cast<size_t>(N), VecU::Zero()),
        pi(static_cast<size_t>(N), VecX::Zero()),
        lam_x_lb(static_cast<size_t>(N + 1), VecX::Zero()),
        lam_x_ub(static_cast<size_t>(N + 1), VecX::Zero()),
        lam_u_lb(static_cast<size_t>(N), VecU::Zero()),
        lam_u_ub(static_cast<size_t>(N), VecU::Zero()),
        lam_g_lb(static_cast<size_t>(N + 1), VecG::Zero()),
        lam_g_ub(static_cast<size_t>(N + 1), VecG::Zero()),
        s_lb(static_cast<size_t>(N + 1), VecG::Zero()),
        s_ub(static_cast<size_t>(N + 1), VecG::Zero()) {}
};

/// Shifts a solution one stage forward in time (stage k takes stage k+1's values; the last
/// stage keeps its own), the usual warm start of a receding-horizon controller.
template <typename Scalar, int NX, int NU, int NG>
void shift(OcpQpSolution<Scalar, NX, NU, NG>& sol) noexcept {
  auto shift_vec = [](auto& v) {
    for (size_t k = 0; k + 1 < v.size(); ++k) v[k] = v[k + 1];
  };
  shift_vec(sol.x);
  shift_vec(sol.u);
  shift_vec(sol.pi);
  shift_vec(sol.lam_x_lb);
  shift_vec(sol.lam_x_ub);
  shift_vec(sol.lam_u_lb);
  shift_vec(sol.lam_u_ub);
  shift_vec(sol.lam_g_lb);
  shift_vec(sol.lam_g_ub);
  shift_vec(sol.s_lb);
  shift_vec(sol.s_ub);
}

}  // namespace gust::mpc
