// KKT residuals and objective of a QP solution (written into its stats), computed from the
// problem data alone, independently of the algorithm that produced the solution. Used after
// every solve when QpOptions::compute_residuals is set. Conventions in solution.hpp.
#pragma once

#include <algorithm>
#include <cmath>

#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/solution.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
class KktEvaluator {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;

  /// Fills sol.stats.res_{stat,eq,ineq,dual,comp} and sol.stats.objective.
  void evaluate(const Problem& qp, const Vec<Scalar, NX>& x0, Solution& sol) noexcept {
    using std::abs;
    using std::max;
    const int N = qp.horizon();
    Scalar r_stat(0), r_eq(0), r_ineq(0), r_dual(0), r_comp(0), obj(0);
    r_eq = (sol.x[0] - x0).template lpNorm<Eigen::Infinity>();
    auto box = [&](const auto& v, const auto& lb, const auto& ub, const auto& ll, const auto& lu) {
      for (int i = 0; i < v.size(); ++i) {
        r_ineq = max(r_ineq, max(lb(i) - v(i), v(i) - ub(i)));
        r_dual = max(r_dual, max(-ll(i), -lu(i)));
        if (std::isfinite(lb(i))) r_comp = max(r_comp, abs(ll(i) * (v(i) - lb(i))));
        else r_dual = max(r_dual, abs(ll(i)));  // an absent side has no multiplier
        if (std::isfinite(ub(i))) r_comp = max(r_comp, abs(lu(i) * (ub(i) - v(i))));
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
      if (k < N) {
        const auto& u = sol.u[static_cast<size_t>(k)];
        row_.noalias() += d.D.lazyProduct(u);
        // Stationarity in u_k.
        gu_ = d.r + sol.lam_u_ub[static_cast<size_t>(k)] - sol.lam_u_lb[static_cast<size_t>(k)];
        gu_.noalias() += d.R.lazyProduct(u);
        gu_.noalias() += d.S.lazyProduct(x);
        gu_.noalias() += d.B.transpose().lazyProduct(sol.pi[static_cast<size_t>(k)]);
        if constexpr (NG > 0) gu_.noalias() += d.D.transpose().lazyProduct(nu_g_);
        r_stat = max(r_stat, gu_.template lpNorm<Eigen::Infinity>());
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
        r_stat = max(r_stat, gx_.template lpNorm<Eigen::Infinity>());
        box(x, d.x_lb, d.x_ub, sol.lam_x_lb[static_cast<size_t>(k)],
            sol.lam_x_ub[static_cast<size_t>(k)]);
      }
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
          const Scalar msl = d.Z_lb(j) * sl + d.z_lb(j) - ll;
          const Scalar msu = d.Z_ub(j) * su + d.z_ub(j) - lu;
          if (std::isfinite(d.g_lb(j))) {
            r_dual = max(r_dual, -msl);
            r_comp = max(r_comp, abs(msl * sl));
          }
          if (std::isfinite(d.g_ub(j))) {
            r_dual = max(r_dual, -msu);
            r_comp = max(r_comp, abs(msu * su));
          }
          obj += Scalar(0.5) * (d.Z_lb(j) * sl * sl + d.Z_ub(j) * su * su) + d.z_lb(j) * sl +
                 d.z_ub(j) * su;
        }
        const Scalar tl = row_(j) + sl - d.g_lb(j);
        const Scalar tu = d.g_ub(j) + su - row_(j);
        r_ineq = max(r_ineq, max(-tl, -tu));
        if (std::isfinite(d.g_lb(j))) r_comp = max(r_comp, abs(ll * tl));
        else r_dual = max(r_dual, abs(ll));
        if (std::isfinite(d.g_ub(j))) r_comp = max(r_comp, abs(lu * tu));
        else r_dual = max(r_dual, abs(lu));
      }
    }
    sol.stats.res_stat = r_stat;
    sol.stats.res_eq = r_eq;
    sol.stats.res_ineq = r_ineq;
    sol.stats.res_dual = r_dual;
    sol.stats.res_comp = r_comp;
    sol.stats.objective = obj;
  }

 private:
  Vec<Scalar, NU> gu_;
  Vec<Scalar, NX> gx_, dx_;
  Vec<Scalar, NG> row_, nu_g_;
};

}  // namespace gust::mpc
