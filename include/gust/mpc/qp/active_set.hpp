// Riccati-based active-set method for the OCP-structured QP of problem.hpp: the fast path for
// real-time iteration. It is a semismooth Newton method on an augmented Lagrangian (the method
// of multipliers; the same scheme as QPALM, Hermans, Themelis & Patrinos 2022, with the
// Riccati recursion as its linear solver):
//
// With multiplier estimates lam >= 0 and a penalty rho, every one-sided constraint
// y = +-v >= bound (v an input, a state or a row value C x + D u) contributes the convex,
// continuously differentiable, piecewise quadratic term
//     psi(a) = min_{s >= 0}  z s + Z s^2 / 2 + rho/2 max(0, a - s)^2,   a = bound - y + lam/rho
// (s = 0, no z or Z, for hard constraints). Its pieces are the regimes of the working set:
// free (a <= 0), held (the constraint, or a soft row's kink: weight rho) and violated (soft
// rows only: weight rho Z / (rho + Z), the slack s eliminated in closed form). Each piece adds
// stage-local terms to Q, S, R, q, r, so one Riccati recursion gives the Newton point for a
// working set; the regimes at the new point decide the next working set, and an exact line
// search on the (piecewise quadratic) augmented Lagrangian makes the iteration converge from
// any start. Since the inner problem is unconstrained, an over-determined or inconsistent
// guess of the active set can never break it down. When the working set settles, the
// multipliers are updated, lam <- psi'(a), which only changes gradients: the factorization is
// reused and the update costs one backward and one forward vector sweep. The multipliers of
// the last Newton point make it exactly stationary; the constraint residuals shrink by a
// factor ~1/(1 + rho * curvature) per update. Only stages at or below the highest changed
// one are refactorized (the recursion runs backwards from N).
//
// Real-time iteration: prepare(qp) factorizes for the warm-started working set and runs the
// backward sweep (nothing there depends on x0); solve(x0) is a forward sweep plus corrections
// only when the working set or the multipliers have to change.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "gust/core/status.hpp"
#include "gust/mpc/qp/options.hpp"
#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/riccati.hpp"
#include "gust/mpc/qp/solution.hpp"

#ifdef GUST_QP_DEBUG
#include <cstdio>
#endif

namespace gust::mpc {

namespace detail {

/// One-sided constraints (side 0: lower, y = v; side 1: upper, y = -v) on an M-vector.
template <typename Scalar, int M>
struct AlSides {
  std::array<std::int8_t, M> regime[2]{};  ///< 0 free, 1 held, 2 violated (soft rows).
  Vec<Scalar, M> lam[2];                   ///< Multiplier estimates (>= 0).
  Vec<Scalar, M> lam_new[2];               ///< Multipliers of the current Newton point.
  AlSides() {
    for (int sd = 0; sd < 2; ++sd) {
      lam[sd].setZero();
      lam_new[sd].setZero();
    }
  }
};

template <typename Scalar, int NX, int NU, int NG>
struct ActiveSetStage {
  AlSides<Scalar, NU> cu;
  AlSides<Scalar, NX> cx;
  AlSides<Scalar, NG> cg;
  Vec<Scalar, NG> slack[2];                         ///< Slacks of violated soft row sides.
  Vec<Scalar, NG> rho_g = Vec<Scalar, NG>::Zero();  ///< Row penalties (rho / |row|^2).
  Vec<Scalar, NG> row = Vec<Scalar, NG>::Zero();    ///< Row values at the Newton point.
  Vec<Scalar, NG> row_cur = Vec<Scalar, NG>::Zero();
  Vec<Scalar, NX> x_cur = Vec<Scalar, NX>::Zero();  ///< Line-search iterate.
  Vec<Scalar, NU> u_cur = Vec<Scalar, NU>::Zero();
  Vec<Scalar, NX> pi_cur = Vec<Scalar, NX>::Zero();  ///< Refinement: the point being corrected.
  bool changed = false;  ///< Regimes changed in this iteration (refactorize this stage).
  bool has_alm = false;  ///< Some side is not free (its gradient depends on lam).
  ActiveSetStage() {
    slack[0].setZero();
    slack[1].setZero();
  }
};

}  // namespace detail

template <typename Scalar, int NX, int NU, int NG>
class ActiveSetQp {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;
  using VecX = Vec<Scalar, NX>;

  ActiveSetQp(int N, const QpOptions<Scalar>& options)
      : n_(N), opt_(options), rk_(N), st_(static_cast<size_t>(N + 1)) {
    // At most two breakpoints per one-sided constraint.
    breaks_.resize(static_cast<size_t>(4 * (N * NU + N * NX + (N + 1) * NG) + 4));
  }

  void set_options(const QpOptions<Scalar>& options) noexcept {
    opt_ = options;
    ready_ = false;
  }
  std::size_t bytes() const noexcept {
    return rk_.bytes() + st_.size() * sizeof(Stage) + breaks_.size() * sizeof(Break) +
           sizeof(*this);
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
            s.cu.regime[sd][static_cast<size_t>(i)] = static_cast<std::int8_t>(exact_regime(
                violation(sd, sol.u[kk](i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho), kNoSoft,
                Scalar(0), rho));
      }
      s.cx.lam[0] = sol.lam_x_lb[kk];
      s.cx.lam[1] = sol.lam_x_ub[kk];
      for (int sd = 0; sd < 2; ++sd)
        for (int i = 0; i < NX; ++i)
          s.cx.regime[sd][static_cast<size_t>(i)] = static_cast<std::int8_t>(exact_regime(
              violation(sd, sol.x[kk](i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho), kNoSoft,
              Scalar(0), rho));
      if constexpr (NG > 0) {
        s.row.noalias() = d.C.lazyProduct(sol.x[kk]);
        if (k < n_) s.row.noalias() += d.D.lazyProduct(sol.u[kk]);
        s.cg.lam[0] = sol.lam_g_lb[kk];
        s.cg.lam[1] = sol.lam_g_ub[kk];
        for (int sd = 0; sd < 2; ++sd)
          for (int j = 0; j < NG; ++j) {
            const Scalar rj = row_rho(d, k, j);
            s.cg.regime[sd][static_cast<size_t>(j)] = static_cast<std::int8_t>(exact_regime(
                violation(sd, s.row(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj),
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
    fill_solution(sol);
    // A finite stationarity residual (refine) involves every x_k (k >= 1), u_k, pi_k and
    // multiplier, and the slacks follow from finite row values: the solution is finite, and
    // the separate finiteness pass (~11 k instructions at N = 20) is only needed without it.
    if (opt_.max_refinement < 0 && !sol.all_finite()) return fail(sol, Status::kQpFailure);
    return finish(sol, Status::kOk);
  }

 private:
  using Stage = detail::ActiveSetStage<Scalar, NX, NU, NG>;
  using Break = std::pair<Scalar, Scalar>;  // (step, slope change)
  static constexpr bool kNoSoft = false;
  static constexpr int kFullSteps = 1;

  Stage& st(int k) noexcept { return st_[static_cast<size_t>(k)]; }
  const Stage& st(int k) const noexcept { return st_[static_cast<size_t>(k)]; }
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

  // a = bound - y + lam / rho with y = v (lower side) or -v (upper side); +-inf bounds give
  // -inf (never active).
  static Scalar violation(int sd, Scalar v, Scalar lb, Scalar ub, Scalar lam,
                          Scalar rho) noexcept {
    if (sd == 0) return finite(lb) ? lb - v + lam / rho : -std::numeric_limits<Scalar>::infinity();
    return finite(ub) ? v - ub + lam / rho : -std::numeric_limits<Scalar>::infinity();
  }

  // Piece of psi at a (ties resolved towards the direction da of a line search).
  static int exact_regime(Scalar a, bool soft, Scalar z, Scalar rho, Scalar da = 0) noexcept {
    if (a < Scalar(0) || (a == Scalar(0) && da <= Scalar(0))) return 0;
    if (!soft) return 1;
    const Scalar e = rho * a - z;
    return (e > Scalar(0) || (e == Scalar(0) && da > Scalar(0))) ? 2 : 1;
  }

  // Weight (psi'') and derivative psi'(a) of a piece.
  static Scalar piece_weight(int m, Scalar rho, Scalar Z) noexcept {
    return m == 0 ? Scalar(0) : (m == 1 ? rho : rho * Z / (rho + Z));
  }
  static Scalar piece_slope(int m, Scalar a, Scalar rho, Scalar Z, Scalar z) noexcept {
    return m == 0 ? Scalar(0) : (m == 1 ? rho * a : rho * (Z * a + z) / (rho + Z));
  }

  // Whether moving a side from regime m to the exact regime of a matters: changes within the
  // tolerances are ignored (a weakly active constraint must not flip-flop); this is the
  // convergence test of the inner iteration.
  int significant_regime(int m, Scalar a, bool soft, Scalar Z, Scalar z, Scalar rho) const noexcept {
    const int e = exact_regime(a, soft, z, rho);
    if (e == m) return m;
    const Scalar tp = opt_.tol_ineq, td = opt_.tol_stat;
    switch (m) {
      case 0:  // free but violated
        return a > tp ? e : m;
      case 1:  // held: multiplier negative (released) or above z (soft row's slack opens)
        return (e == 0 ? rho * a < -td : rho * a - z > td) ? e : m;
      default:  // violated: slack negative
        return (rho * a - z) / (rho + Z) < -tp ? e : m;
    }
  }

  void sanitize(int k) noexcept {
    Stage& s = st(k);
    const auto& d = (*qp_)[k];
    auto fix = [](auto& c, const auto& lb, const auto& ub, bool present) {
      for (int sd = 0; sd < 2; ++sd)
        for (int i = 0; i < c.lam[sd].size(); ++i) {
          const bool on = present && finite(sd == 0 ? lb(i) : ub(i));
          auto& m = c.regime[sd][static_cast<size_t>(i)];
          Scalar& lam = c.lam[sd](i);
          if (!on) m = 0;
          if (!on || !(lam >= Scalar(0)) || !finite(lam)) lam = Scalar(0);
        }
    };
    fix(s.cu, d.u_lb, d.u_ub, k < n_);
    fix(s.cx, d.x_lb, d.x_ub, k > 0);
    fix(s.cg, d.g_lb, d.g_ub, true);
    for (int j = 0; j < NG; ++j) {
      s.rho_g(j) = row_rho(d, k, j);
      for (int sd = 0; sd < 2; ++sd)
        if (!d.soft[static_cast<size_t>(j)] && s.cg.regime[sd][static_cast<size_t>(j)] == 2)
          s.cg.regime[sd][static_cast<size_t>(j)] = 1;
    }
    s.changed = false;
  }

  // Hessian part of the working set: the pieces' weights.
  void apply_hessian(int k) noexcept {
    Stage& s = st(k);
    auto& r = rk_[k];
    const auto& d = (*qp_)[k];
    const Scalar rho = opt_.alm_rho;
    bool alm = false;
    for (int i = 0; i < NU; ++i) {
      const int m0 = s.cu.regime[0][static_cast<size_t>(i)], m1 = s.cu.regime[1][static_cast<size_t>(i)];
      r.diag_u(i) = piece_weight(m0, rho, 0) + piece_weight(m1, rho, 0);
      alm = alm || m0 || m1;
    }
    for (int i = 0; i < NX; ++i) {
      const int m0 = s.cx.regime[0][static_cast<size_t>(i)], m1 = s.cx.regime[1][static_cast<size_t>(i)];
      r.diag_x(i) = piece_weight(m0, rho, 0) + piece_weight(m1, rho, 0);
      alm = alm || m0 || m1;
    }
    for (int j = 0; j < NG; ++j) {
      Scalar w(0);
      for (int sd = 0; sd < 2; ++sd) {
        const int m = s.cg.regime[sd][static_cast<size_t>(j)];
        w += piece_weight(m, s.rho_g(j), row_Z(d, j, sd));
        alm = alm || m;
      }
      r.w_g(j) = w;
    }
    s.has_alm = alm;
  }

  // Gradient part: a piece's derivative in v is psi'(c - sigma v) (-sigma), with
  // c = sigma * bound + lam / rho, i.e. weight * v + lin with lin = -sigma psi'(c).
  void apply_linear(int k) noexcept {
    Stage& s = st(k);
    auto& r = rk_[k];
    const auto& d = (*qp_)[k];
    const Scalar rho = opt_.alm_rho;
    auto lin = [](int m, int sd, Scalar lb, Scalar ub, Scalar lam, Scalar rh, Scalar Z, Scalar z) {
      if (m == 0) return Scalar(0);
      const Scalar c = (sd == 0 ? lb : -ub) + lam / rh;
      const Scalar l = piece_slope(m, c, rh, Z, z);
      return sd == 0 ? -l : l;
    };
    for (int i = 0; i < NU; ++i)
      r.lin_u(i) = lin(s.cu.regime[0][static_cast<size_t>(i)], 0, d.u_lb(i), d.u_ub(i), s.cu.lam[0](i), rho, 0, 0) +
                   lin(s.cu.regime[1][static_cast<size_t>(i)], 1, d.u_lb(i), d.u_ub(i), s.cu.lam[1](i), rho, 0, 0);
    for (int i = 0; i < NX; ++i)
      r.lin_x(i) = lin(s.cx.regime[0][static_cast<size_t>(i)], 0, d.x_lb(i), d.x_ub(i), s.cx.lam[0](i), rho, 0, 0) +
                   lin(s.cx.regime[1][static_cast<size_t>(i)], 1, d.x_lb(i), d.x_ub(i), s.cx.lam[1](i), rho, 0, 0);
    for (int j = 0; j < NG; ++j) {
      Scalar l(0);
      for (int sd = 0; sd < 2; ++sd)
        l += lin(s.cg.regime[sd][static_cast<size_t>(j)], sd, d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j),
                 s.rho_g(j), row_Z(d, j, sd), row_z(d, j, sd));
      r.lin_g(j) = l;
    }
  }

  int highest_alm_stage() const noexcept {
    for (int k = n_; k >= 0; --k)
      if (st(k).has_alm) return k;
    return -1;
  }

  void compute_rows() noexcept {
    if constexpr (NG > 0) {
      for (int k = 0; k <= n_; ++k) {
        Stage& s = st(k);
        const auto& d = (*qp_)[k];
        s.row.noalias() = d.C.lazyProduct(rk_[k].x);
        if (k < n_) s.row.noalias() += d.D.lazyProduct(rk_[k].u);
      }
    }
  }

  // True when the regimes at the Newton point differ significantly from those that produced
  // it (the regimes themselves are not changed here).
  bool significant_change() const noexcept {
    const Scalar rho = opt_.alm_rho;
    for (int k = 0; k <= n_; ++k) {
      const Stage& s = st(k);
      const auto& d = (*qp_)[k];
      const auto& r = rk_[k];
      for (int sd = 0; sd < 2; ++sd) {
        if (k < n_)
          for (int i = 0; i < NU; ++i) {
            const int m = s.cu.regime[sd][static_cast<size_t>(i)];
            const Scalar a = violation(sd, r.u(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho);
            if (significant_regime(m, a, false, 0, 0, rho) != m) return true;
          }
        if (k > 0)
          for (int i = 0; i < NX; ++i) {
            const int m = s.cx.regime[sd][static_cast<size_t>(i)];
            const Scalar a = violation(sd, r.x(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho);
            if (significant_regime(m, a, false, 0, 0, rho) != m) return true;
          }
        for (int j = 0; j < NG; ++j) {
          const int m = s.cg.regime[sd][static_cast<size_t>(j)];
          const Scalar rj = s.rho_g(j);
          const Scalar a = violation(sd, s.row(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj);
          if (significant_regime(m, a, d.soft[static_cast<size_t>(j)], row_Z(d, j, sd),
                                 row_z(d, j, sd), rj) != m)
            return true;
        }
      }
    }
    return false;
  }

  // Exact line search for phi(t) = L(z_cur + t (z_newton - z_cur)), a convex piecewise
  // quadratic in t: phi' is continuous and piecewise linear, with breakpoints where a side
  // crosses a = 0 or a = z / rho; the breakpoints are sorted and swept for the root of phi'.
  Scalar line_search() noexcept {
    const Problem& qp = *qp_;
    const Scalar rho = opt_.alm_rho;
    Scalar g(0), h(0);  // phi'(0) and phi''(0+)
    size_t nb = 0;
    auto side = [&](Scalar a0, Scalar da, bool soft, Scalar Z, Scalar z, Scalar rh) {
      if (!finite(a0) || da == Scalar(0)) {
        if (finite(a0)) {
          const int m = exact_regime(a0, soft, z, rh);
          g += piece_slope(m, a0, rh, Z, z) * da;
        }
        return;
      }
      const int m = exact_regime(a0, soft, z, rh, da);
      g += piece_slope(m, a0, rh, Z, z) * da;
      h += piece_weight(m, rh, Z) * da * da;
      // Breakpoints ahead (t > 0) and the weight change when crossing them.
      auto brk = [&](Scalar a_b, int m_before, int m_after) {
        const Scalar t = (a_b - a0) / da;
        if (t > Scalar(0) && nb < breaks_.size())
          breaks_[nb++] = Break(t, (piece_weight(m_after, rh, Z) - piece_weight(m_before, rh, Z)) * da * da);
      };
      const Scalar a1 = soft ? z / rh : std::numeric_limits<Scalar>::infinity();
      if (da > Scalar(0)) {
        if (m == 0) brk(Scalar(0), 0, 1);
        if (soft && m <= 1) brk(a1, 1, 2);
      } else {
        if (soft && m == 2) brk(a1, 2, 1);
        if (m >= 1) brk(Scalar(0), 1, 0);
      }
    };
    for (int k = 0; k <= n_; ++k) {
      const Stage& s = st(k);
      const auto& d = qp[k];
      const auto& r = rk_[k];
      // Quadratic cost along the segment.
      dx_ = r.x - s.x_cur;
      if (k < n_) {
        du_ = r.u - s.u_cur;
        gu_ = d.r;
        gu_.noalias() += d.R.lazyProduct(s.u_cur);
        gu_.noalias() += d.S.lazyProduct(s.x_cur);
        g += du_.dot(gu_);
        tu_.noalias() = d.R.lazyProduct(du_);
        tu_.noalias() += Scalar(2) * d.S.lazyProduct(dx_);
        h += du_.dot(tu_);
      }
      if (k > 0) {
        gx_ = d.q;
        gx_.noalias() += d.Q.lazyProduct(s.x_cur);
        if (k < n_) gx_.noalias() += d.S.transpose().lazyProduct(s.u_cur);
        g += dx_.dot(gx_);
        tx_.noalias() = d.Q.lazyProduct(dx_);
        h += dx_.dot(tx_);
      }
      for (int sd = 0; sd < 2; ++sd) {
        const Scalar sg = sd == 0 ? Scalar(-1) : Scalar(1);  // da = -sigma dv
        if (k < n_)
          for (int i = 0; i < NU; ++i)
            side(violation(sd, s.u_cur(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho),
                 sg * du_(i), false, 0, 0, rho);
        if (k > 0)
          for (int i = 0; i < NX; ++i)
            side(violation(sd, s.x_cur(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho),
                 sg * dx_(i), false, 0, 0, rho);
        for (int j = 0; j < NG; ++j) {
          const Scalar rj = s.rho_g(j);
          side(violation(sd, s.row_cur(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj),
               sg * (s.row(j) - s.row_cur(j)), d.soft[static_cast<size_t>(j)], row_Z(d, j, sd),
               row_z(d, j, sd), rj);
        }
      }
    }
    if (!(g < Scalar(0))) return Scalar(1);  // not a descent direction (rounding): full step
    std::sort(breaks_.begin(), breaks_.begin() + static_cast<std::ptrdiff_t>(nb));
    // Sweep phi' (continuous, piecewise linear) along the sorted breakpoints for its first
    // root t*, and integrate it over [0, 1] for phi(1) - phi(0) on the way.
    const Scalar g0 = g;
    Scalar t(0), t_star(-1), dphi1(0);
    bool have_dphi1 = false;
    auto advance = [&](Scalar tb) {
      // Root of g + h (t' - t) on (t, tb]?
      if (t_star < Scalar(0) && h > Scalar(0) && g + h * (tb - t) >= Scalar(0)) t_star = t - g / h;
      if (!have_dphi1 && tb >= Scalar(1)) {
        const Scalar d1 = Scalar(1) - t;
        dphi1 += g * d1 + Scalar(0.5) * h * d1 * d1;
        have_dphi1 = true;
      } else if (!have_dphi1) {
        const Scalar d1 = tb - t;
        dphi1 += g * d1 + Scalar(0.5) * h * d1 * d1;
      }
      g += h * (tb - t);
      t = tb;
    };
    for (size_t b = 0; b < nb && (t_star < Scalar(0) || !have_dphi1); ++b) {
      advance(breaks_[b].first);
      h += breaks_[b].second;
    }
    if (t_star < Scalar(0) || !have_dphi1) advance(std::max(t, Scalar(1)) + (h > Scalar(0) ? -g / h : Scalar(0)) + Scalar(1));
    // Semismooth Newton with an Armijo test on the full step: keep it when it decreases the
    // augmented Lagrangian enough, otherwise take the exact minimiser along the segment.
    if (dphi1 <= Scalar(1e-4) * g0) return Scalar(1);
    return t_star > Scalar(0) ? t_star : Scalar(1);
  }

  void take_step(Scalar t) noexcept {
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& r = rk_[k];
      if (t == Scalar(1)) {
        s.x_cur = r.x;
        if (k < n_) s.u_cur = r.u;
        s.row_cur = s.row;
      } else {
        s.x_cur += t * (r.x - s.x_cur);
        if (k < n_) s.u_cur += t * (r.u - s.u_cur);
        s.row_cur += t * (s.row - s.row_cur);
      }
    }
  }

  // Exact regimes at the line-search iterate (ties towards the Newton point, so that the
  // next model is the piece the iteration moves into); marks changed stages and returns the
  // highest one (-1: none).
  int regimes_at_current() noexcept {
    const Scalar rho = opt_.alm_rho;
    int k_changed = -1;
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = (*qp_)[k];
      const auto& r = rk_[k];
      bool changed = false;
      auto upd = [&changed](std::int8_t& m, int e) {
        if (e != m) changed = true;
        m = static_cast<std::int8_t>(e);
      };
      for (int sd = 0; sd < 2; ++sd) {
        const Scalar sg = sd == 0 ? Scalar(-1) : Scalar(1);
        if (k < n_)
          for (int i = 0; i < NU; ++i)
            upd(s.cu.regime[sd][static_cast<size_t>(i)],
                exact_regime(violation(sd, s.u_cur(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho),
                             false, 0, rho, sg * (r.u(i) - s.u_cur(i))));
        if (k > 0)
          for (int i = 0; i < NX; ++i)
            upd(s.cx.regime[sd][static_cast<size_t>(i)],
                exact_regime(violation(sd, s.x_cur(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho),
                             false, 0, rho, sg * (r.x(i) - s.x_cur(i))));
        for (int j = 0; j < NG; ++j) {
          const Scalar rj = s.rho_g(j);
          upd(s.cg.regime[sd][static_cast<size_t>(j)],
              exact_regime(violation(sd, s.row_cur(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj),
                           d.soft[static_cast<size_t>(j)], row_z(d, j, sd), rj,
                           sg * (s.row(j) - s.row_cur(j))));
        }
      }
      s.changed = changed;
      if (changed) k_changed = k;
    }
    return k_changed;
  }

  // Multipliers psi'(a) of the Newton point (they make it exactly stationary) and slacks.
  void penalty_multipliers() noexcept {
    const Scalar rho = opt_.alm_rho;
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = (*qp_)[k];
      const auto& r = rk_[k];
      for (int sd = 0; sd < 2; ++sd) {
        for (int i = 0; i < NU; ++i) {
          const int m = k < n_ ? s.cu.regime[sd][static_cast<size_t>(i)] : 0;
          s.cu.lam_new[sd](i) =
              m ? piece_slope(m, violation(sd, r.u(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho), rho, 0, 0)
                : Scalar(0);
        }
        for (int i = 0; i < NX; ++i) {
          const int m = s.cx.regime[sd][static_cast<size_t>(i)];
          s.cx.lam_new[sd](i) =
              m ? piece_slope(m, violation(sd, r.x(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho), rho, 0, 0)
                : Scalar(0);
        }
        for (int j = 0; j < NG; ++j) {
          const int m = s.cg.regime[sd][static_cast<size_t>(j)];
          const Scalar rj = s.rho_g(j);
          const Scalar Z = row_Z(d, j, sd), z = row_z(d, j, sd);
          Scalar lam(0), sl(0);
          if (m) {
            const Scalar a = violation(sd, s.row(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj);
            lam = piece_slope(m, a, rj, Z, z);
            if (m == 2) sl = (rj * a - z) / (rj + Z);
          }
          s.cg.lam_new[sd](j) = lam;
          s.slack[sd](j) = sl;
        }
      }
    }
  }

  // lam <- lam_new; returns the largest constraint residual e = |lam_new - lam| / rho of the
  // held and violated sides, scaled so that the result is <= tol_ineq exactly when both
  // e <= tol_ineq and the complementarity e * lam_new <= tol_comp hold.
  Scalar update_multipliers() noexcept {
    using std::abs;
    Scalar res(0);
    const Scalar ratio = opt_.tol_ineq / opt_.tol_comp;
    auto upd = [&res, ratio](auto& c, Scalar rho_or_zero, const Vec<Scalar, NG>* rho_g) {
      for (int sd = 0; sd < 2; ++sd) {
        for (int i = 0; i < c.lam[sd].size(); ++i) {
          const Scalar rh = rho_g != nullptr ? (*rho_g)(i) : rho_or_zero;
          const Scalar e = abs(c.lam_new[sd](i) - c.lam[sd](i)) / rh;
          const Scalar m = e * std::max(Scalar(1), ratio * c.lam_new[sd](i));
          res = finite(m) ? std::max(res, m) : std::numeric_limits<Scalar>::quiet_NaN();
          if (!finite(res)) return;
        }
        c.lam[sd] = c.lam_new[sd];
      }
    };
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      if (!s.has_alm) continue;
      upd(s.cu, opt_.alm_rho, nullptr);
      upd(s.cx, opt_.alm_rho, nullptr);
      upd(s.cg, Scalar(0), &s.rho_g);
      if (!finite(res)) return res;
    }
    return res;
  }

  // Iterative refinement of the final Newton point. The held sides carry the penalty weight
  // rho (1e6) in the Riccati factorization, which costs about log10(rho) digits: the point's
  // stationarity residual (with its own multipliers psi'(a)) can then sit at 1e-10..1e-8,
  // above tight tolerances. A correction step solves the same (already factorized) Newton
  // system with that residual as the gradient, in delta form, and moves the multipliers along
  // their pieces (lam += psi'' da, slack += rho da / (rho + Z)), which keeps every piece's
  // relation exact; the regimes are those of the converged working set. Returns false when
  // the residual stays above tol_stat after max_refinement corrections. The residual sweep
  // itself is the stationarity check, so a kOk from the active-set method is never above
  // tol_stat. It writes the Riccati gradients (prepare() rewrites them).
  bool refine(QpStats<Scalar>& stats) noexcept {
    if (opt_.max_refinement < 0) return true;  // check disabled
    const Problem& qp = *qp_;
    const Scalar rho = opt_.alm_rho;
    for (int it = 0;; ++it) {
      Scalar res(0);
      for (int k = 0; k <= n_; ++k) {
        Stage& s = st(k);
        auto& r = rk_[k];
        const auto& d = qp[k];
        if constexpr (NG > 0) nu_g_ = s.cg.lam_new[1] - s.cg.lam_new[0];
        if (k < n_) {
          gu_ = d.r + s.cu.lam_new[1] - s.cu.lam_new[0];
          gu_.noalias() += d.R.lazyProduct(r.u);
          gu_.noalias() += d.S.lazyProduct(r.x);
          gu_.noalias() += d.B.transpose().lazyProduct(r.pi);
          if constexpr (NG > 0) gu_.noalias() += d.D.transpose().lazyProduct(nu_g_);
          res = max_nan(res, inf_norm(gu_));
          r.lin_u = gu_;
        } else {
          r.lin_u.setZero();
        }
        if (k > 0) {
          gx_ = d.q + s.cx.lam_new[1] - s.cx.lam_new[0] - rk_[k - 1].pi;
          gx_.noalias() += d.Q.lazyProduct(r.x);
          if (k < n_) {
            gx_.noalias() += d.S.transpose().lazyProduct(r.u);
            gx_.noalias() += d.A.transpose().lazyProduct(r.pi);
          }
          if constexpr (NG > 0) gx_.noalias() += d.C.transpose().lazyProduct(nu_g_);
          res = max_nan(res, inf_norm(gx_));
          r.lin_x = gx_;
        } else {
          r.lin_x.setZero();
        }
        r.lin_g.setZero();
      }
      stats.res_stat = res;
      if (!finite(res)) return false;
      if (res <= opt_.tol_stat) return true;
      if (it >= opt_.max_refinement) return false;
      ++stats.refinements;
      for (int k = 0; k <= n_; ++k) {
        Stage& s = st(k);
        const auto& r = rk_[k];
        s.x_cur = r.x;
        s.u_cur = r.u;
        s.pi_cur = r.pi;
      }
      rk_.backward(qp, n_, /*step=*/true);
      rk_.forward(qp, VecX::Zero(), n_, /*step=*/true);
      for (int k = 0; k <= n_; ++k) {
        Stage& s = st(k);
        auto& r = rk_[k];
        const auto& d = qp[k];
        // r.x, r.u, r.pi hold the step.
        auto move = [rho](auto& c, const auto& dv, int i, Scalar rh, Scalar Z) {
          for (int sd = 0; sd < 2; ++sd) {
            const int m = c.regime[sd][static_cast<size_t>(i)];
            if (m == 0) continue;
            const Scalar da = sd == 0 ? -dv : dv;
            c.lam_new[sd](i) += piece_weight(m, rh, Z) * da;
            (void)rho;
          }
        };
        if (k < n_)
          for (int i = 0; i < NU; ++i) move(s.cu, r.u(i), i, rho, Scalar(0));
        if (k > 0)
          for (int i = 0; i < NX; ++i) move(s.cx, r.x(i), i, rho, Scalar(0));
        if constexpr (NG > 0) {
          drow_.noalias() = d.C.lazyProduct(r.x);
          if (k < n_) drow_.noalias() += d.D.lazyProduct(r.u);
          for (int j = 0; j < NG; ++j) {
            for (int sd = 0; sd < 2; ++sd) {
              const int m = s.cg.regime[sd][static_cast<size_t>(j)];
              if (m == 0) continue;
              const Scalar rj = s.rho_g(j), Z = row_Z(d, j, sd);
              const Scalar da = sd == 0 ? -drow_(j) : drow_(j);
              s.cg.lam_new[sd](j) += piece_weight(m, rj, Z) * da;
              if (m == 2) s.slack[sd](j) += rj * da / (rj + Z);
            }
          }
          s.row += drow_;
        }
        r.x += s.x_cur;
        r.u += s.u_cur;
        r.pi += s.pi_cur;
      }
    }
  }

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
  std::vector<Stage> st_;
  std::vector<Break> breaks_;
  const Problem* qp_ = nullptr;
  Status factor_status_ = Status::kNotInitialized;
  bool ready_ = false;
  Vec<Scalar, NU> gu_, du_, tu_;
  Vec<Scalar, NX> gx_, dx_, tx_;
  Vec<Scalar, NG> nu_g_, drow_;
};

}  // namespace gust::mpc
