// Riccati-based active-set method for the OCP-structured QP of problem.hpp, the fast path for
// real-time iteration: a semismooth Newton method on the augmented Lagrangian (the method of
// multipliers, as in QPALM, Hermans, Themelis & Patrinos 2022), with the Riccati recursion as
// its linear solver. Each working set is one factorization; an exact line search
// (detail/breakpoint_line_search.hpp) makes the iteration converge from any start, and only
// stages at or below the highest changed one are refactorized. prepare(qp) does everything
// that does not depend on x0; solve(x0) is a forward sweep plus corrections only when the
// working set or the multipliers change. The penalty term is in detail/al_penalty.hpp, the
// iteration's parts in detail/active_set_terms.hpp and detail/active_set_multipliers.hpp;
// docs/mpc.md walks through the method.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/mpc/qp/detail/al_penalty.hpp"
#include "gust/mpc/qp/detail/breakpoint_line_search.hpp"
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
class ActiveSetQp {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;
  using VecX = Vec<Scalar, NX>;

  ActiveSetQp(int N, const QpOptions<Scalar>& options)
      : n_(N), opt_(options), rk_(N), st_(N),
        // At most two breakpoints per one-sided constraint.
        ls_(static_cast<size_t>(4 * (N * NU + N * NX + (N + 1) * NG) + 4)) {}

  void set_options(const QpOptions<Scalar>& options) noexcept {
    opt_ = options;
    ready_ = false;
  }
  std::size_t bytes() const noexcept {
    return rk_.bytes() + st_.heap_bytes() + ls_.heap_bytes() + sizeof(*this);
  }

  /// Forgets the working set and multipliers (cold start: every constraint free).
  void reset_working_set() noexcept {
    auto clear = [](auto& c) {
      for (int sd = 0; sd < 2; ++sd) {
        c.regime[sd].fill(0);
        c.lam[sd].setZero();
      }
    };
    for (auto& s : st_) {
      clear(s.cu);
      clear(s.cx);
      clear(s.cg);
    }
    ready_ = false;
  }

  /// Moves the working set and multipliers one stage forward in time (the last stage keeps
  /// its own).
  void shift_working_set() noexcept {
    for (int k = 0; k < n_; ++k) {
      Stage& s = st(k);
      const Stage& s1 = st(k + 1);
      for (int sd = 0; sd < 2; ++sd) {
        if (k + 1 < n_) {
          s.cu.regime[sd] = s1.cu.regime[sd];
          s.cu.lam[sd] = s1.cu.lam[sd];
        }
        s.cx.regime[sd] = s1.cx.regime[sd];
        s.cx.lam[sd] = s1.cx.lam[sd];
        s.cg.regime[sd] = s1.cg.regime[sd];
        s.cg.lam[sd] = s1.cg.lam[sd];
      }
    }
    ready_ = false;
  }

  /// Working set and multipliers from a solution (the previous one, shifted, or an interior
  /// point solution): its multipliers become the estimates, the regimes follow from them and
  /// from the solution's values. With `keep_multipliers` false the estimates restart from zero
  /// (the regimes are kept): the method of multipliers then converges to bounded multipliers
  /// even when the guess's had diverged along an unbounded optimal dual set.
  void set_working_set(const Problem& qp, const Solution& sol, bool keep_multipliers = true) noexcept {
    const Scalar rho = opt_.alm_rho;
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = qp[k];
      const auto kk = static_cast<size_t>(k);
      if (k < n_) {
        s.cu.lam[0] = sol.lam_u_lb[kk];
        s.cu.lam[1] = sol.lam_u_ub[kk];
        for (int sd = 0; sd < 2; ++sd)
          for (int i = 0; i < NU; ++i)
            s.cu.regime[sd][static_cast<size_t>(i)] = static_cast<std::int8_t>(Piece::exact_regime(
                Piece::violation(sd, sol.u[kk](i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho), kNoSoft,
                Scalar(0), rho));
      }
      s.cx.lam[0] = sol.lam_x_lb[kk];
      s.cx.lam[1] = sol.lam_x_ub[kk];
      for (int sd = 0; sd < 2; ++sd)
        for (int i = 0; i < NX; ++i)
          s.cx.regime[sd][static_cast<size_t>(i)] = static_cast<std::int8_t>(Piece::exact_regime(
              Piece::violation(sd, sol.x[kk](i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho), kNoSoft,
              Scalar(0), rho));
      if constexpr (NG > 0) {
        s.row.noalias() = d.C.lazyProduct(sol.x[kk]);
        if (k < n_) s.row.noalias() += d.D.lazyProduct(sol.u[kk]);
        s.cg.lam[0] = sol.lam_g_lb[kk];
        s.cg.lam[1] = sol.lam_g_ub[kk];
        for (int sd = 0; sd < 2; ++sd)
          for (int j = 0; j < NG; ++j) {
            const Scalar rj = row_rho(d, k, j);
            s.cg.regime[sd][static_cast<size_t>(j)] = static_cast<std::int8_t>(Piece::exact_regime(
                Piece::violation(sd, s.row(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj),
                d.soft[static_cast<size_t>(j)], row_z(d, j, sd), rj));
          }
      }
      if (!keep_multipliers)
        for (int sd = 0; sd < 2; ++sd) {
          s.cu.lam[sd].setZero();
          s.cx.lam[sd].setZero();
          s.cg.lam[sd].setZero();
        }
    }
    ready_ = false;
  }

  /// Factorizes for the current working set and runs the backward sweep: everything that does
  /// not depend on x0. `qp` must stay alive and unchanged until the matching solve().
  Status prepare(const Problem& qp) noexcept {
    qp_ = &qp;
    if (!opt_.warm_start) reset_working_set();
    for (int k = 0; k <= n_; ++k) {
      sanitize(k);
      apply_hessian(k);
      apply_linear(k);
    }
    factor_status_ = rk_.factorize(qp, n_);
    if (factor_status_ == Status::kOk) rk_.backward(qp, n_);
    ready_ = factor_status_ == Status::kOk;
    return factor_status_;
  }

  /// Feedback phase: forward sweep from x0, then Newton steps on the working set and
  /// multiplier updates until the KKT conditions hold to the tolerances. Returns kOk,
  /// kMaxIter, kNotPositiveDefinite or kQpFailure; writes the (last) iterate.
  Status solve(const VecX& x0, Solution& sol) noexcept {
    auto& stats = sol.stats;
    stats = QpStats<Scalar>{};
    stats.algorithm = QpAlgorithm::kActiveSet;
    slack_overflow_ = false;
    if (qp_ == nullptr) return finish(sol, Status::kNotInitialized);
    if (!ready_) {
      const Status s = prepare(*qp_);
      if (s != Status::kOk) return finish(sol, s);
    }
    const Problem& qp = *qp_;
    int newton = 0;  // working-set changes (refactorizations)
    int outer = 0;   // multiplier updates
    bool have_cur = false;
    rk_.forward(qp, x0, n_);
    for (;;) {
      compute_rows();
      if (!significant_change()) {
        // The Newton point minimises the augmented Lagrangian for the current multipliers.
        penalty_multipliers();
        const Scalar res = update_multipliers();
#ifdef GUST_QP_DEBUG
        std::printf("AS newton %d outer %d: multiplier update, primal residual %.3e\n", newton,
                    outer, double(res));
#endif
        if (!std::isfinite(res)) return fail(sol, Status::kQpFailure);
        if (res <= opt_.tol_ineq) break;
        if (++outer > opt_.max_iter_alm) return fail(sol, Status::kMaxIter);
        const int k_top = highest_alm_stage();
        for (int k = 0; k <= k_top; ++k)
          if (st(k).has_alm) apply_linear(k);
        rk_.backward(qp, k_top);
        rk_.forward(qp, x0, n_);
        have_cur = false;  // a new inner problem starts at its Newton point
        continue;
      }
      if (++newton > opt_.max_iter_active_set) return fail(sol, Status::kMaxIter);
      // Globalization: the next iterate is the minimiser of the augmented Lagrangian on the
      // segment from the current iterate to the Newton point (the first Newton point of an
      // inner problem is taken as it is).
      // Plain primal-dual active-set steps (full Newton steps) first: they usually settle the
      // working set in a few iterations; if not, the line search takes over, which rules out
      // cycling.
      Scalar t(1);
      if (have_cur && newton > kFullSteps) t = line_search();
      take_step(t);
      have_cur = true;
      const int k_changed = regimes_at_current();
#ifdef GUST_QP_DEBUG
      std::printf("AS newton %d outer %d: step %.3e, highest changed stage %d\n", newton, outer,
                  double(t), k_changed);
#endif
      if (k_changed >= 0) {
        for (int k = 0; k <= k_changed; ++k)
          if (st(k).changed) {
            apply_hessian(k);
            apply_linear(k);
          }
        const Status f = rk_.factorize(qp, k_changed);
        stats.stages_factorized += k_changed + 1;
        if (f != Status::kOk) return fail(sol, f);
        rk_.backward(qp, k_changed);
      }
      rk_.forward(qp, x0, n_);
    }
    stats.active_set_iterations = newton + 1;
    stats.alm_iterations = outer;
    stats.iterations = newton + 1;
    if (!refine(stats)) return fail(sol, finite(stats.res_stat) ? Status::kMaxIter : Status::kQpFailure);
    // A finite stationarity residual (refine) involves every x_k (k >= 1), u_k, pi_k and
    // multiplier, so the full finiteness pass is only needed without it. Not in the residual,
    // so checked here: the slacks (a finite row far outside a soft bound can still overflow its
    // slack; fuzz_qp: a row bound of 1.8e308 with a zero penalty) and the state-bound
    // multipliers of stage 0 (x_0 is a parameter: it has no stationarity row). x_0 itself is
    // the caller's finite x0. So a kOk with refinement certifies a finite solution, and the
    // solver does not scan it again.
    if (opt_.max_refinement >= 0 &&
        (slack_overflow_ || !gust::all_finite(st(0).cx.lam_new[0]) || !gust::all_finite(st(0).cx.lam_new[1])))
      return fail(sol, Status::kQpFailure);
    fill_solution(sol);
    if (opt_.max_refinement < 0 && !sol.all_finite()) return fail(sol, Status::kQpFailure);
    return finish(sol, Status::kOk);
  }

 private:
  using Stage = detail::ActiveSetStage<Scalar, NX, NU, NG>;
  using Piece = detail::AlPiece<Scalar>;
  static constexpr bool kNoSoft = false;
  static constexpr int kFullSteps = 1;

  Stage& st(int k) noexcept { return st_[k]; }
  const Stage& st(int k) const noexcept { return st_[k]; }
  static bool finite(Scalar v) noexcept { return std::isfinite(v); }
  // The refinement's max norm must keep a NaN (std::max and Eigen's default maxCoeff may drop
  // it): a finite residual is what certifies a finite kOk solution (found by
  // tests/fuzz/fuzz_qp.cpp: kOk with u = NaN).
  template <class V>
  static Scalar inf_norm(const V& v) noexcept {
    return v.cwiseAbs().template maxCoeff<Eigen::PropagateNaN>();
  }
  static Scalar max_nan(Scalar a, Scalar b) noexcept { return (a != a || b <= a) ? a : b; }

  Scalar row_rho(const typename Problem::Stage& d, int k, int j) const noexcept {
    if constexpr (NG > 0) {
      Scalar n2 = d.C.row(j).squaredNorm();
      if (k < n_) n2 += d.D.row(j).squaredNorm();
      return n2 > Scalar(0) ? opt_.alm_rho / n2 : opt_.alm_rho;
    } else {
      (void)d, (void)k, (void)j;
      return opt_.alm_rho;
    }
  }
  static Scalar row_z(const typename Problem::Stage& d, int j, int sd) noexcept {
    return sd == 0 ? d.z_lb(j) : d.z_ub(j);
  }
  static Scalar row_Z(const typename Problem::Stage& d, int j, int sd) noexcept {
    return sd == 0 ? d.Z_lb(j) : d.Z_ub(j);
  }

  void sanitize(int k) noexcept;

  // Hessian part of the working set: the pieces' weights.
  void apply_hessian(int k) noexcept;

  // Gradient part: a piece's derivative in v is psi'(c - sigma v) (-sigma), with
  // c = sigma * bound + lam / rho, i.e. weight * v + lin with lin = -sigma psi'(c).
  void apply_linear(int k) noexcept;

  int highest_alm_stage() const noexcept {
    for (int k = n_; k >= 0; --k)
      if (st(k).has_alm) return k;
    return -1;
  }

  void compute_rows() noexcept;

  // True when the regimes at the Newton point differ significantly from those that produced
  // it (the regimes themselves are not changed here).
  bool significant_change() const noexcept;

  // Whether moving a side from regime m to the exact regime of a matters: changes within the
  // tolerances are ignored (a weakly active constraint must not flip-flop); this is the
  // convergence test of the inner iteration.
  int significant_regime(int m, Scalar a, bool soft, Scalar Z, Scalar z, Scalar rho) const noexcept;

  // Exact line search for phi(t) = L(z_cur + t (z_newton - z_cur)) (breakpoint_line_search.hpp):
  // the quadratic cost along the segment and every penalty side's breakpoints.
  Scalar line_search() noexcept;

  void take_step(Scalar t) noexcept;

  // Exact regimes at the line-search iterate (ties towards the Newton point, so that the
  // next model is the piece the iteration moves into); marks changed stages and returns the
  // highest one (-1: none).
  int regimes_at_current() noexcept;

  // Multipliers psi'(a) of the Newton point (they make it exactly stationary) and slacks.
  void penalty_multipliers() noexcept;

  // lam <- lam_new; returns the largest constraint residual e = |lam_new - lam| / rho of the
  // held and violated sides, scaled so that the result is <= tol_ineq exactly when both
  // e <= tol_ineq and the complementarity e * lam_new <= tol_comp hold.
  Scalar update_multipliers() noexcept;

  // Iterative refinement of the final Newton point (see the definition); false when the
  // stationarity residual stays above tol_stat.
  bool refine(QpStats<Scalar>& stats) noexcept;
  Scalar stationarity_excess() const noexcept;

  void fill_solution(Solution& sol) const noexcept {
    int active = 0;
    for (int k = 0; k <= n_; ++k) {
      const Stage& s = st(k);
      const auto& r = rk_[k];
      const auto kk = static_cast<size_t>(k);
      sol.x[kk] = r.x;
      if (k < n_) {
        sol.u[kk] = r.u;
        sol.pi[kk] = r.pi;
        sol.lam_u_lb[kk] = s.cu.lam_new[0];
        sol.lam_u_ub[kk] = s.cu.lam_new[1];
      }
      sol.lam_x_lb[kk] = s.cx.lam_new[0];
      sol.lam_x_ub[kk] = s.cx.lam_new[1];
      sol.lam_g_lb[kk] = s.cg.lam_new[0];
      sol.lam_g_ub[kk] = s.cg.lam_new[1];
      sol.s_lb[kk] = s.slack[0];
      sol.s_ub[kk] = s.slack[1];
      for (int sd = 0; sd < 2; ++sd) {
        for (auto m : s.cu.regime[sd]) active += m != 0;
        for (auto m : s.cx.regime[sd]) active += m != 0;
        for (auto m : s.cg.regime[sd]) active += m != 0;
      }
    }
    sol.stats.active_constraints = active;
  }

  Status fail(Solution& sol, Status s) noexcept {
    // Report the last Newton point (the caller sanitizes it if it is not finite); the working
    // set that failed is no guide for the next problem.
    penalty_multipliers();
    fill_solution(sol);
    reset_working_set();
    return finish(sol, s);
  }
  Status finish(Solution& sol, Status s) noexcept {
    sol.stats.status = s;
    return s;
  }

  int n_;
  QpOptions<Scalar> opt_;
  detail::Riccati<Scalar, NX, NU, NG> rk_;
  detail::StageVector<Stage> st_;
  detail::BreakpointLineSearch<Scalar> ls_;
  const Problem* qp_ = nullptr;
  Status factor_status_ = Status::kNotInitialized;
  bool ready_ = false;
  bool slack_overflow_ = false;  // a slack of this solve() overflowed (slacks are not in the residual)
  Vec<Scalar, NU> gu_, du_, tu_;
  Vec<Scalar, NX> gx_, dx_, tx_;
  Vec<Scalar, NG> nu_g_, drow_;
};

}  // namespace gust::mpc

#include "gust/mpc/qp/detail/active_set_multipliers.hpp"
#include "gust/mpc/qp/detail/active_set_step.hpp"
#include "gust/mpc/qp/detail/active_set_terms.hpp"
