// Riccati-based primal-dual interior point method for the OCP-structured QP of problem.hpp,
// the robust general solver: Mehrotra predictor-corrector (Mehrotra 1992) in the form HPIPM
// uses for OCP QPs (Frison & Diehl 2020). Every one-sided constraint y >= bound gets a slack
// t = y - bound > 0 and a multiplier lam > 0; each iteration is one Riccati factorization and
// two sweeps (predictor and corrector share the factorization). The storage and setup are in
// detail/ipm_stage.hpp, the starting point in detail/interior_point_start.hpp, the residuals
// in detail/interior_point_residuals.hpp and the step in detail/interior_point_step.hpp;
// docs/mpc.md walks through the method.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "gust/core/status.hpp"
#include "gust/mpc/qp/detail/ipm_stage.hpp"
#include "gust/mpc/qp/detail/stage_vector.hpp"
#include "gust/mpc/qp/options.hpp"
#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/riccati.hpp"
#include "gust/mpc/qp/rounding_floor.hpp"
#include "gust/mpc/qp/solution.hpp"

#ifdef GUST_QP_DEBUG
#include <cstdio>
#endif

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
class InteriorPointQp {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;
  using VecX = Vec<Scalar, NX>;

  InteriorPointQp(int N, const QpOptions<Scalar>& options)
      : n_(N), opt_(options), rk_(N), st_(N) {
    rk_.set_max_regularizations(4);
  }

  void set_options(const QpOptions<Scalar>& options) noexcept { opt_ = options; }
  std::size_t bytes() const noexcept {
    return rk_.bytes() + st_.heap_bytes() + sizeof(*this);
  }

  /// Solves from scratch, or from `guess` (primal and multipliers) when it is not null.
  /// Returns kOk, kMaxIter, kInfeasible (primal infeasibility persists while multipliers
  /// diverge or the steps stall), kNotPositiveDefinite, or kQpFailure (non-finite iterate).
  /// The solution always holds the last finite iterate.
  Status solve(const Problem& qp, const VecX& x0, Solution& sol, const Solution* guess) noexcept {
    qp_ = &qp;
    auto& stats = sol.stats;
    stats = QpStats<Scalar>{};
    stats.algorithm = QpAlgorithm::kInteriorPoint;
    initialize(x0, guess);
    Status status = Status::kMaxIter;
    int stalled = 0;
    int no_progress = 0;
    Scalar best_stat = std::numeric_limits<Scalar>::infinity();
    const VecX zero = VecX::Zero();
    for (int it = 0;; ++it) {
      const Residuals res = residuals();
#ifdef GUST_QP_DEBUG
      std::printf("IPM it %d stat %.3e prim %.3e comp %.3e mu %.3e lam_max %.3e\n", it,
                  double(res.stat), double(res.prim), double(res.comp), double(res.mu),
                  double(res.lam_max));
#endif
      if (!res.finite) {
        status = Status::kQpFailure;
        break;
      }
      // Stationarity within tol_stat, or within tol_stat of its rounding floor
      // (rounding_floor.hpp), evaluated only when the absolute test fails.
      if (res.prim <= opt_.tol_ineq && res.comp <= opt_.tol_comp &&
          (res.stat <= opt_.tol_stat || stationarity_excess() <= opt_.tol_stat)) {
        status = Status::kOk;
        break;
      }
      // Stationarity that no longer improves once the primal residual and complementarity are
      // met: the multipliers run off along an unbounded optimal dual set (no strictly feasible
      // point, e.g. bounds that are only feasible at equality). The iterate is then as good as
      // it gets; the caller's active-set polish can make it exact.
      if (res.prim <= opt_.tol_ineq && res.comp <= opt_.tol_comp) {
        if (res.stat < Scalar(0.5) * best_stat) {
          best_stat = res.stat;
          no_progress = 0;
        } else if (++no_progress >= 5) {
          status = Status::kMaxIter;
          break;
        }
      }
      if (it >= opt_.max_iter_ipm || stalled >= 3) {
        // Primal infeasibility that does not go away while the multipliers blow up (or the
        // steps stall) is the interior point signature of an infeasible QP.
        const bool infeasible =
            res.prim > opt_.tol_ineq &&
            (res.lam_max > Scalar(1e8) * (Scalar(1) + res.lam_scale) || stalled >= 3);
        status = infeasible ? Status::kInfeasible : Status::kMaxIter;
        break;
      }
      stats.ipm_iterations = it + 1;
      const Scalar mu = res.mu;
      for (int k = 0; k <= n_; ++k) set_weights(k);
      const Status f = rk_.factorize(qp, n_);
      if (f != Status::kOk) {
        status = f;
        break;
      }
      // Predictor (affine scaling) step.
      for (int k = 0; k <= n_; ++k) set_rhs(k, /*corrector=*/false, Scalar(0));
      rk_.backward(qp, n_, /*step=*/true);
      rk_.forward(qp, zero, n_, /*step=*/true);
      for (int k = 0; k <= n_; ++k) compute_step(k, /*affine=*/true);
      const Scalar a_aff = step_length(Scalar(1));
      const Scalar mu_aff = complementarity_after(a_aff);
      Scalar sigma = mu > Scalar(0) ? mu_aff / mu : Scalar(0);
      sigma = std::clamp(sigma * sigma * sigma, Scalar(0), Scalar(1));
      // Corrector-centering step with the same factorization. The centering target never
      // drops below a tenth of the complementarity tolerance: driving t * lam further to zero
      // buys nothing and makes the barrier weights (and the rounding of the step) explode
      // while stationarity is still being polished.
      const Scalar target = std::max(sigma * mu, Scalar(0.1) * opt_.tol_comp);
      for (int k = 0; k <= n_; ++k) set_rhs(k, /*corrector=*/true, target);
      rk_.backward(qp, n_, /*step=*/true);
      rk_.forward(qp, zero, n_, /*step=*/true);
      for (int k = 0; k <= n_; ++k) compute_step(k, /*affine=*/false);
      const Scalar alpha =
          std::min(Scalar(1), opt_.ipm_tau * step_length(Scalar(1) / opt_.ipm_tau));
      stalled = alpha < Scalar(1e-8) ? stalled + 1 : 0;
#ifdef GUST_QP_DEBUG
      std::printf("   a_aff %.3e sigma %.3e alpha %.3e\n", double(a_aff), double(sigma),
                  double(alpha));
#endif
      for (int k = 0; k <= n_; ++k) take_step(k, alpha);
    }
    stats.iterations = stats.ipm_iterations;
    write_solution(sol);
    if (!sol.all_finite()) {
      sol.set_zero();
      sol.x[0] = x0;
      if (status == Status::kOk || status == Status::kMaxIter) status = Status::kQpFailure;
    }
    stats.status = status;
    return status;
  }

 private:
  using Stage = detail::IpmStage<Scalar, NX, NU, NG>;
  using VecS = typename Stage::VecS;
  static constexpr int kU = Stage::kU, kX = Stage::kX, kG = Stage::kG, kS = Stage::kS;
  Stage& st(int k) noexcept { return st_[k]; }
  const Stage& st(int k) const noexcept { return st_[k]; }

  struct Residuals {
    Scalar stat = Scalar(0);
    Scalar prim = Scalar(0);
    Scalar comp = Scalar(0);
    Scalar mu = Scalar(0);
    Scalar lam_max = Scalar(0);
    Scalar lam_scale = Scalar(0);
    bool finite = true;
  };

  // The sum of M entries of v from `off`, summed as Eigen sums an M-vector (the complementarity
  // measure adds the kinds of constraints in a fixed order, one such sum each).
  template <int M>
  static Scalar segment_sum(const VecS& v, int off) noexcept {
    if constexpr (M == 0) {
      (void)v, (void)off;
      return Scalar(0);
    } else {
      const Vec<Scalar, M> part = v.template segment<M>(off);
      return part.sum();
    }
  }

  // Slack and multiplier of side entry i from its current y: t = max(y - bnd, t_min),
  // lam = mu0 / t, or the guess's multiplier when that is larger.
  void start_side(Stage& s, int sd, int i, Scalar y, Scalar lam_guess) noexcept;

  void initialize(const VecX& x0, const Solution* guess) noexcept;

  // y of both sides of stage k (into y_[0], y_[1]) from v = (u, x, row) and the slacks.
  void side_values(int k, const Vec<Scalar, NU>& u, const VecX& x, const Vec<Scalar, NG>& row,
                   const Vec<Scalar, NG>* s) noexcept;

  // Stationarity residuals (stored for the step), primal residuals, complementarity.
  Residuals residuals() noexcept;
  Scalar stationarity_excess() const noexcept;

  // Barrier weights of stage k into the Riccati stage (soft slacks eliminated).
  void set_weights(int k) noexcept;

  // Right-hand side of the Newton step: the LQ gradient is the stationarity residual minus
  // sigma * a * (rc - lam rp) / t per side, where rc = -t lam (predictor) or
  // -t lam + sigma mu - dt_aff dlam_aff (corrector).
  void set_rhs(int k, bool corrector, Scalar sigma_mu) noexcept;

  void compute_step(int k, bool affine) noexcept;

  // Largest alpha <= a_max keeping t and lam non-negative.
  Scalar step_length(Scalar a_max) const noexcept;

  Scalar complementarity_after(Scalar a) noexcept;

  void take_step(int k, Scalar a) noexcept;

  // The bound multipliers of M entries from `off`: the sides' plus the equality multiplier nu
  // (its negative part on the lower, its positive part on the upper side).
  template <int M>
  static void write_sides(const Stage& s, int off, const Vec<Scalar, M>& nu, Vec<Scalar, M>& lb,
                          Vec<Scalar, M>& ub) noexcept {
    for (int i = 0; i < M; ++i) {
      lb(i) = s.lam[0](off + i) + std::max(-nu(i), Scalar(0));
      ub(i) = s.lam[1](off + i) + std::max(nu(i), Scalar(0));
    }
  }

  void write_solution(Solution& sol) const noexcept {
    for (int k = 0; k <= n_; ++k) {
      const Stage& s = st(k);
      const auto kk = static_cast<size_t>(k);
      sol.x[kk] = s.x;
      if (k < n_) {
        sol.u[kk] = s.u;
        sol.pi[kk] = s.pi;
        write_sides(s, kU, s.nu_u, sol.lam_u_lb[kk], sol.lam_u_ub[kk]);
      }
      write_sides(s, kX, s.nu_x, sol.lam_x_lb[kk], sol.lam_x_ub[kk]);
      write_sides(s, kG, s.nu_g, sol.lam_g_lb[kk], sol.lam_g_ub[kk]);
      for (int j = 0; j < NG; ++j) {
        sol.s_lb[kk](j) = s.on[0](kS + j) * s.s[0](j);
        sol.s_ub[kk](j) = s.on[1](kS + j) * s.s[1](j);
      }
    }
  }

  static constexpr Scalar kTmin = Scalar(1);

  int n_;
  QpOptions<Scalar> opt_;
  detail::Riccati<Scalar, NX, NU, NG> rk_;
  detail::StageVector<Stage> st_;
  const Problem* qp_ = nullptr;
  Vec<Scalar, NG> nu_g_;
  Scalar sides_ = Scalar(0);  // present one-sided constraints (fixed by initialize())
  VecS y_[2], tl_[2];  // scratch: side values or steps, and complementarity products
};

}  // namespace gust::mpc

#include "gust/mpc/qp/detail/interior_point_residuals.hpp"
#include "gust/mpc/qp/detail/interior_point_start.hpp"
#include "gust/mpc/qp/detail/interior_point_step.hpp"
