// KKT residuals and objective of a QP solution (written into its stats), computed from the
// problem data alone, independently of the algorithm that produced the solution. Used after
// every solve when QpOptions::compute_residuals is set. Conventions in solution.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/mpc/qp/options.hpp"
#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/rounding_floor.hpp"
#include "gust/mpc/qp/solution.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
class KktEvaluator {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;

  /// Fills sol.stats.res_{stat,eq,ineq,dual,comp}, res_stat_excess and objective. Given the
  /// tolerances `tol`, a residual above its tolerance is measured beyond its rounding floor
  /// (rounding_floor.hpp): stationarity in res_stat_excess (otherwise bounded by res_stat
  /// itself), complementarity and the slacks' bound multipliers in res_comp and res_dual. The
  /// floors cost only the residuals that exceed a tolerance.
  void evaluate(const Problem& qp, const Vec<Scalar, NX>& x0, Solution& sol,
                const QpOptions<Scalar>* tol = nullptr) noexcept {
    // Without tolerances the plain pass (the SQP's real-time iteration reports residuals).
    if (tol != nullptr)
      evaluate_impl<true>(qp, x0, sol, tol);
    else
      evaluate_impl<false>(qp, x0, sol, tol);
  }

 private:
  template <bool kFloors>
  void evaluate_impl(const Problem& qp, const Vec<Scalar, NX>& x0, Solution& sol,
                     const QpOptions<Scalar>* tol) noexcept {
    using std::abs;
    using std::max;
    const int N = qp.horizon();
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    const Scalar stat_tol = kFloors ? tol->tol_stat : inf;
    const Scalar comp_tol = kFloors ? tol->tol_comp : inf;
    const Scalar dual_tol = kFloors ? tol->tol_ineq : inf;
    auto cmp = [comp_tol](Scalar lam, Scalar c, Scalar t1, Scalar t2, Scalar t3) {
      if constexpr (kFloors) return comp(lam, c, t1, t2, t3, comp_tol);
      (void)t1, (void)t2, (void)t3, (void)comp_tol;
      return abs(lam * c);
    };
    auto dual = [dual_tol](Scalar r, Scalar t1, Scalar t2, Scalar t3) {
      if constexpr (kFloors) return beyond(r, t1, t2, t3, dual_tol);
      (void)t1, (void)t2, (void)t3, (void)dual_tol;
      return r;
    };
    Scalar r_stat(0), r_excess(0), r_eq(0), r_ineq(0), r_dual(0), r_comp(0), obj(0);
    r_eq = (sol.x[0] - x0).template lpNorm<Eigen::Infinity>();
    auto box = [&](const auto& v, const auto& lb, const auto& ub, const auto& ll, const auto& lu) {
      for (int i = 0; i < v.size(); ++i) {
        r_ineq = max(r_ineq, max(lb(i) - v(i), v(i) - ub(i)));
        r_dual = max(r_dual, max(-ll(i), -lu(i)));
        if (std::isfinite(lb(i))) r_comp = max(r_comp, cmp(ll(i), v(i) - lb(i), v(i), lb(i), Scalar(0)));
        else r_dual = max(r_dual, abs(ll(i)));  // an absent side has no multiplier
        if (std::isfinite(ub(i))) r_comp = max(r_comp, cmp(lu(i), ub(i) - v(i), v(i), ub(i), Scalar(0)));
        else r_dual = max(r_dual, abs(lu(i)));
      }
    };
    for (int k = 0; k <= N; ++k) {
      const auto& d = qp[k];
      const auto& x = sol.x[static_cast<size_t>(k)];
      const auto& lgl = sol.lam_g_lb[static_cast<size_t>(k)];
      const auto& lgu = sol.lam_g_ub[static_cast<size_t>(k)];
      nu_g_ = lgu - lgl;
      row_.noalias() = d.C.lazyProduct(x);
      Scalar stage_stat(0);
      if (k < N) {
        const auto& u = sol.u[static_cast<size_t>(k)];
        row_.noalias() += d.D.lazyProduct(u);
        // Stationarity in u_k.
        gu_ = d.r + sol.lam_u_ub[static_cast<size_t>(k)] - sol.lam_u_lb[static_cast<size_t>(k)];
        gu_.noalias() += d.R.lazyProduct(u);
        gu_.noalias() += d.S.lazyProduct(x);
        gu_.noalias() += d.B.transpose().lazyProduct(sol.pi[static_cast<size_t>(k)]);
        if constexpr (NG > 0) gu_.noalias() += d.D.transpose().lazyProduct(nu_g_);
        stage_stat = gu_.template lpNorm<Eigen::Infinity>();
        // Dynamics.
        dx_ = d.b - sol.x[static_cast<size_t>(k + 1)];
        dx_.noalias() += d.A.lazyProduct(x);
        dx_.noalias() += d.B.lazyProduct(u);
        r_eq = max(r_eq, dx_.template lpNorm<Eigen::Infinity>());
        box(u, d.u_lb, d.u_ub, sol.lam_u_lb[static_cast<size_t>(k)],
            sol.lam_u_ub[static_cast<size_t>(k)]);
        obj += u.dot(d.S.lazyProduct(x)) + Scalar(0.5) * u.dot(d.R.lazyProduct(u)) + d.r.dot(u);
      }
      obj += Scalar(0.5) * x.dot(d.Q.lazyProduct(x)) + d.q.dot(x);
      if (k > 0) {
        // Stationarity in x_k (x_0 is a parameter).
        gx_ = d.q + sol.lam_x_ub[static_cast<size_t>(k)] - sol.lam_x_lb[static_cast<size_t>(k)] -
              sol.pi[static_cast<size_t>(k - 1)];
        gx_.noalias() += d.Q.lazyProduct(x);
        if (k < N) {
          gx_.noalias() += d.S.transpose().lazyProduct(sol.u[static_cast<size_t>(k)]);
          gx_.noalias() += d.A.transpose().lazyProduct(sol.pi[static_cast<size_t>(k)]);
        }
        if constexpr (NG > 0) gx_.noalias() += d.C.transpose().lazyProduct(nu_g_);
        stage_stat = max(stage_stat, gx_.template lpNorm<Eigen::Infinity>());
        box(x, d.x_lb, d.x_ub, sol.lam_x_lb[static_cast<size_t>(k)],
            sol.lam_x_ub[static_cast<size_t>(k)]);
      }
      r_stat = max(r_stat, stage_stat);
      if constexpr (kFloors) r_excess = max(r_excess, stage_stat > stat_tol ? stage_excess(qp, sol, k) : stage_stat);
      for (int j = 0; j < NG; ++j) {
        const bool soft = d.soft[static_cast<size_t>(j)];
        const Scalar sl = sol.s_lb[static_cast<size_t>(k)](j);
        const Scalar su = sol.s_ub[static_cast<size_t>(k)](j);
        const Scalar ll = lgl(j), lu = lgu(j);
        r_dual = max(r_dual, max(-ll, -lu));
        if (!soft) {
          r_ineq = max(r_ineq, max(abs(sl), abs(su)));
        } else {
          r_ineq = max(r_ineq, max(-sl, -su));
          // The slacks' bound multipliers Z s + z - lam_g must be >= 0 and complementary.
          // Its sign is measured beyond the rounding floor of its three terms (rounding_floor.hpp):
          // with a linear penalty z of 1e3, float rounding alone leaves it at -1e-4.
          const Scalar msl = d.Z_lb(j) * sl + d.z_lb(j) - ll;
          const Scalar msu = d.Z_ub(j) * su + d.z_ub(j) - lu;
          if (std::isfinite(d.g_lb(j))) {
            r_dual = max(r_dual, dual(-msl, d.Z_lb(j) * sl, d.z_lb(j), ll));
            r_comp = max(r_comp, abs(msl * sl));
          }
          if (std::isfinite(d.g_ub(j))) {
            r_dual = max(r_dual, dual(-msu, d.Z_ub(j) * su, d.z_ub(j), lu));
            r_comp = max(r_comp, abs(msu * su));
          }
          obj += Scalar(0.5) * (d.Z_lb(j) * sl * sl + d.Z_ub(j) * su * su) + d.z_lb(j) * sl +
                 d.z_ub(j) * su;
        }
        const Scalar tl = row_(j) + sl - d.g_lb(j);
        const Scalar tu = d.g_ub(j) + su - row_(j);
        r_ineq = max(r_ineq, max(-tl, -tu));
        if (std::isfinite(d.g_lb(j))) r_comp = max(r_comp, cmp(ll, tl, row_(j), sl, d.g_lb(j)));
        else r_dual = max(r_dual, abs(ll));
        if (std::isfinite(d.g_ub(j))) r_comp = max(r_comp, cmp(lu, tu, row_(j), su, d.g_ub(j)));
        else r_dual = max(r_dual, abs(lu));
      }
    }
    sol.stats.res_stat = r_stat;
    sol.stats.res_stat_excess = kFloors ? r_excess : r_stat;
    sol.stats.res_eq = r_eq;
    sol.stats.res_ineq = r_ineq;
    sol.stats.res_dual = r_dual;
    sol.stats.res_comp = r_comp;
    sol.stats.objective = obj;
  }

  // A residual r computed from terms t1..t3; above `tol`, only its part beyond their rounding
  // floor (rounding_floor.hpp) counts. NaN stays NaN.
  static Scalar beyond(Scalar r, Scalar t1, Scalar t2, Scalar t3, Scalar tol) noexcept {
    using std::abs;
    if (!(r > tol)) return r;
    return beyond_rounding_floor<Scalar, NX, NU, NG>(r, abs(t1) + abs(t2) + abs(t3));
  }
  // |lam * c| for a constraint slack c = t1 - t2 (- t3); above `tol`, only the part of c beyond
  // the rounding floor of its terms counts: a bound held to within rounding is held.
  static Scalar comp(Scalar lam, Scalar c, Scalar t1, Scalar t2, Scalar t3, Scalar tol) noexcept {
    using std::abs;
    const Scalar raw = abs(lam * c);
    if (!(raw > tol)) return raw;
    return abs(lam) * beyond(abs(c), t1, t2, t3, Scalar(0));
  }

  // Stage k's stationarity residuals (in gu_, gx_; gx_ only for k >= 1) above their rounding floors.
  Scalar stage_excess(const Problem& qp, const Solution& sol, int k) const noexcept {
    const auto kk = static_cast<size_t>(k);
    const int N = qp.horizon();
    const bool has_u = k < N;
    const auto& u = has_u ? sol.u[kk] : sol.u[kk - 1];  // unused without has_u
    const auto& pi = has_u ? sol.pi[kk] : sol.pi[kk - 1];
    const Vec<Scalar, NU> lu = has_u ? Vec<Scalar, NU>(sol.lam_u_lb[kk].cwiseAbs() + sol.lam_u_ub[kk].cwiseAbs())
                                     : Vec<Scalar, NU>::Zero();
    const Vec<Scalar, NX> lx = sol.lam_x_lb[kk].cwiseAbs() + sol.lam_x_ub[kk].cwiseAbs();
    const Vec<Scalar, NG> lg = sol.lam_g_lb[kk].cwiseAbs() + sol.lam_g_ub[kk].cwiseAbs();
    const auto& pi_prev = k > 0 ? sol.pi[kk - 1] : pi;
    return stationarity_excess(qp[k], has_u, k > 0, sol.x[kk], u, pi_prev, pi, lu, lx, lg, gu_, gx_);
  }

  Vec<Scalar, NU> gu_;
  Vec<Scalar, NX> gx_, dx_;
  Vec<Scalar, NG> row_, nu_g_;
};

}  // namespace gust::mpc
