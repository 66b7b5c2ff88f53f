// gust's structured QP solver for the MPC: one object per horizon, sized at construction,
// that solves the OCP QP of problem.hpp with either algorithm (options.hpp) and never
// allocates or throws afterwards. Real-time iteration uses the split
//   prepare(qp)   everything that does not depend on the initial state (for the active-set
//                 method: the Riccati factorization of the warm-started working set);
//   solve(x0)     the feedback phase: forward sweep from x0 plus working-set corrections.
// Failures return a status (kNanInput, kInfeasible, kMaxIter, kNotPositiveDefinite,
// kQpFailure, kInvalidArgument) and leave a finite solution whose inputs are within their
// bounds; the next prepare() starts over.
// A solver built from invalid dims or options never throws: configured() is false,
// validation() says why and prepare()/solve() return kInvalidConfig.
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/mpc/qp/active_set.hpp"
#include "gust/mpc/qp/dims.hpp"
#include "gust/mpc/qp/interior_point.hpp"
#include "gust/mpc/qp/kkt.hpp"
#include "gust/mpc/qp/options.hpp"
#include "gust/mpc/qp/problem.hpp"
#include "gust/mpc/qp/solution.hpp"

#ifdef GUST_QP_DEBUG
#include <cstdio>
#endif

namespace gust::mpc {

template <typename Scalar, int NX_, int NU_, int NG_>
class OcpQpSolver {
 public:
  static constexpr int NX = NX_;
  static constexpr int NU = NU_;
  static constexpr int NG = NG_;
  using Dims = QpDims<NX, NU, NG>;
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;
  using Options = QpOptions<Scalar>;
  using VecX = Vec<Scalar, NX>;

  /// Never throws; see validate() for what makes the arguments invalid. An invalid solver is
  /// sized for N = 1, its algorithms get the default options, and it runs nothing. The interior
  /// point's workspace (and its polish) is allocated only when `options` can run it
  /// (uses_interior_point()): an active-set solver without fallback takes about half the memory,
  /// which is what fits a microcontroller's RAM.
  explicit OcpQpSolver(const Dims& dims, const Options& options = Options{}) noexcept
      : dims_(dims),
        configured_(validate(dims, options).ok()),
        n_(configured_ ? dims.N : 1),
        with_ipm_(!configured_ || uses_interior_point(options)),
        opt_(options),
        as_(n_, configured_ ? options : Options{}),
        ipm_(with_ipm_ ? n_ : 1, configured_ ? options : Options{}),
        guess_(n_),
        polish_(with_ipm_ ? n_ : 1) {}

  /// True when `options` may run the interior point method (as the algorithm or the fallback).
  static bool uses_interior_point(const Options& options) noexcept {
    return options.algorithm == QpAlgorithm::kInteriorPoint || options.fallback_to_ipm;
  }
  /// The interior point's workspace was allocated at construction.
  bool has_interior_point() const noexcept { return with_ipm_; }

  /// The checks of the constructor's arguments: the dims, then the options.
  static Validation validate(const Dims& dims, const Options& options) noexcept {
    Validation v = dims.validate();
    if (!v.ok()) return v;
    return options.validate();
  }
  bool configured() const noexcept { return configured_; }
  /// Why the solver is not configured (recomputed; ok() when it is).
  Validation validation() const noexcept { return validate(dims_, opt_); }

  int horizon() const noexcept { return n_; }
  const Options& options() const noexcept { return opt_; }

  /// Replaces the options; kInvalidArgument (options unchanged) when they do not validate or
  /// need the interior point method on a solver built without it, kInvalidConfig (nothing
  /// changed) on a solver that is not configured.
  Status set_options(const Options& options) noexcept {
    if (!configured_) return Status::kInvalidConfig;
    if (!options.validate().ok()) return Status::kInvalidArgument;
    if (uses_interior_point(options) && !with_ipm_) return Status::kInvalidArgument;
    opt_ = options;
    as_.set_options(opt_);
    ipm_.set_options(opt_);
    return Status::kOk;
  }

  /// Warm start for the next prepare()/solve(): working set (active set) and initial point
  /// (interior point) from `guess`, typically the previous solution after shift().
  void set_warm_start(const Solution& guess) noexcept {
    if (guess.horizon() != n_) return;
    guess_ = guess;  // same sizes: copies, no allocation
    has_guess_ = guess_.all_finite();
  }
  /// Shifts the kept working set (and a pending warm start) one stage forward in time.
  void shift_warm_start() noexcept {
    as_.shift_working_set();
    if (has_guess_) shift(guess_);
  }
  void reset_warm_start() noexcept {
    as_.reset_working_set();
    has_guess_ = false;
  }

  /// Checks the data and does the x0-independent work. `qp` must outlive the next solve() and
  /// stay unchanged until then. Returns the data status (kNanInput, kInfeasible,
  /// kInvalidArgument) or, for the active-set method, the factorization status.
  Status prepare(const Problem& qp) noexcept {
    if (!configured_) return Status::kInvalidConfig;
    qp_ = &qp;
    prep_status_ = Status::kOk;
    data_status_ = !qp.configured()      ? Status::kInvalidConfig
                   : qp.horizon() == n_ ? check_problem(qp)
                                        : Status::kInvalidArgument;
    if (data_status_ != Status::kOk) return data_status_;
    if (opt_.algorithm == QpAlgorithm::kActiveSet) {
      if (has_guess_ && opt_.warm_start) as_.set_working_set(qp, guess_);
      prep_status_ = as_.prepare(qp);
    }
    return prep_status_;
  }

  /// Feedback phase for the prepared problem and the initial state x0.
  Status solve(const VecX& x0, Solution& sol) noexcept {
    Status status = Status::kOk;
    if (!configured_) {
      sol.set_zero();
      if (!sol.x.empty() && gust::all_finite(x0)) sol.x[0] = x0;
      sol.stats = QpStats<Scalar>{};
      return sol.stats.status = Status::kInvalidConfig;
    }
    if (qp_ == nullptr) {
      status = Status::kNotInitialized;
    } else if (sol.horizon() != n_) {
      return Status::kInvalidArgument;  // cannot even write into sol
    } else if (!gust::all_finite(x0)) {
      status = Status::kNanInput;
    } else if (data_status_ != Status::kOk) {
      status = data_status_;
    }
    if (status != Status::kOk) {
      sol.set_zero();
      if (gust::all_finite(x0)) sol.x[0] = x0;
      // Rejected data: zero inputs, moved into whichever input bounds are consistent.
      if (qp_ != nullptr && qp_->configured() && qp_->horizon() == n_) clamp_consistent_inputs(*qp_, sol);
      sol.stats = QpStats<Scalar>{};
      sol.stats.status = status;
      has_guess_ = false;
      return status;
    }
    const Problem& qp = *qp_;
    bool evaluated = false;
    if (opt_.algorithm == QpAlgorithm::kActiveSet) {
      status = prep_status_ == Status::kOk ? as_.solve(x0, sol) : prep_status_;
      if (status == Status::kOk && opt_.compute_residuals) {
        kkt_.evaluate(qp, x0, sol, &opt_);
        evaluated = true;
#ifdef GUST_QP_DEBUG
        std::printf("active set: residuals stat %.2e (above floor %.2e) eq %.2e ineq %.2e dual %.2e comp %.2e\n",
                    double(sol.stats.res_stat), double(sol.stats.res_stat_excess), double(sol.stats.res_eq),
                    double(sol.stats.res_ineq), double(sol.stats.res_dual), double(sol.stats.res_comp));
#endif
        if (!within_tolerances(sol.stats)) status = Status::kMaxIter;
      }
      if (status != Status::kOk && opt_.fallback_to_ipm) {
        const int as_iters = sol.stats.active_set_iterations;
        evaluated = false;
        status = interior_point(qp, x0, sol);
        sol.stats.fallback = true;
        sol.stats.active_set_iterations += as_iters;
        // Keep the interior point's working set for the next prepare().
        if (status == Status::kOk && !sol.stats.polished) as_.set_working_set(qp, sol);
      }
    } else {
      status = interior_point(qp, x0, sol);
    }
    // The active-set method's kOk with its refinement certifies a finite solution (its finite
    // stationarity residual plus the checks of what the residual does not involve, in
    // ActiveSetQp::solve); any other point is checked here. (fuzz_qp once found a kOk with
    // non-finite slacks, residual check off: the slacks are among those checks now.)
    const bool known_finite = status == Status::kOk && !sol.stats.fallback &&
                              opt_.algorithm == QpAlgorithm::kActiveSet && opt_.max_refinement >= 0;
    if (!known_finite && !sol.all_finite()) {
      sol.set_zero();
      sol.x[0] = x0;
      if (status == Status::kOk) status = Status::kQpFailure;
      evaluated = false;
    }
    if (opt_.compute_residuals) {
      if (!evaluated) kkt_.evaluate(qp, x0, sol, &opt_);
      // A solver never claims kOk above its tolerances (the algorithms' own tests use their
      // internal residuals; this is the independent check on the returned point).
      if (status == Status::kOk && !within_tolerances(sol.stats)) status = Status::kMaxIter;
      // A point the residual check refused was not known to be finite after all.
      if (known_finite && status != Status::kOk && !sol.all_finite()) {
        sol.set_zero();
        sol.x[0] = x0;
        kkt_.evaluate(qp, x0, sol, &opt_);
      }
    }
    // Without the residual check nothing independent certifies a kOk point, and the active
    // set's kOk certifies stationarity only: on extreme data (dynamics of 1e38) it returned u
    // far outside the box (found by tests/fuzz/fuzz_qp.cpp). The box, at least, is checked.
    if (status == Status::kOk && !opt_.compute_residuals && !inputs_within_box(qp, sol)) status = Status::kMaxIter;
    // Only hard input bounds (lb <= ub, checked) and the dynamics: feasible whatever the data,
    // so an interior point "infeasible" verdict is the rounding of huge data (a reference 1e8 m
    // away) and is reported as the iteration limit it is. Checked on this failure path only.
    if (status == Status::kInfeasible && always_feasible(qp)) status = Status::kMaxIter;
    // A point from a run that stopped early (iteration limit, failure) may violate the input
    // box by far (a Newton point of the penalised problem): its inputs are projected onto it,
    // so whatever a caller applies is within bounds. A kOk point meets them to tol_ineq.
    if (status != Status::kOk) {
      project_inputs(qp, sol);
      if (opt_.compute_residuals) kkt_.evaluate(qp, x0, sol, &opt_);
    }
    sol.stats.status = status;
    has_guess_ = false;
    return status;
  }

  /// True when the residuals in `s` (as filled by KktEvaluator) meet the options' tolerances.
  bool within_tolerances(const QpStats<Scalar>& s) const noexcept {
    return s.res_stat_excess <= opt_.tol_stat && s.res_eq <= opt_.tol_eq &&
           s.res_ineq <= opt_.tol_ineq && s.res_dual <= opt_.tol_ineq &&
           s.res_comp <= opt_.tol_comp;
  }

  /// prepare(qp) followed by solve(x0); a failed factorization in prepare is handled (and
  /// reported) by solve, which may fall back to the interior point method.
  Status solve(const Problem& qp, const VecX& x0, Solution& sol) noexcept {
    prepare(qp);
    return solve(x0, sol);
  }

  /// Memory owned by the solver (all of it allocated at construction); grows linearly in N.
  std::size_t workspace_bytes() const noexcept {
    return sizeof(*this) + as_.bytes() + ipm_.bytes() + guess_.bytes() + polish_.bytes();
  }

 private:
  // True when no state bound and no hard row is finite: every input in the box is feasible.
  bool always_feasible(const Problem& qp) const noexcept {
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    for (int k = 0; k <= n_; ++k) {
      const auto& st = qp[k];
      if ((st.x_lb.array() > -inf).any() || (st.x_ub.array() < inf).any()) return false;
      for (int j = 0; j < NG; ++j)
        if (!st.soft[static_cast<std::size_t>(j)] && (st.g_lb(j) > -inf || st.g_ub(j) < inf)) return false;
    }
    return true;
  }

  // Every input within its bounds to tol_ineq relative to the bound (a NaN input is not).
  bool inputs_within_box(const Problem& qp, const Solution& sol) const noexcept {
    for (int k = 0; k < n_; ++k) {
      const auto& u = sol.u[static_cast<std::size_t>(k)];
      const auto& st = qp[k];
      for (int i = 0; i < NU; ++i) {
        const Scalar lb = st.u_lb(i), ub = st.u_ub(i);
        const Scalar sl = std::isfinite(lb) ? opt_.tol_ineq * (Scalar(1) + std::abs(lb)) : Scalar(0);
        const Scalar su = std::isfinite(ub) ? opt_.tol_ineq * (Scalar(1) + std::abs(ub)) : Scalar(0);
        if (!(u(i) >= lb - sl && u(i) <= ub + su)) return false;
      }
    }
    return true;
  }

  void project_inputs(const Problem& qp, Solution& sol) const noexcept {
    for (int k = 0; k < n_; ++k) {
      auto& u = sol.u[static_cast<std::size_t>(k)];
      const auto& st = qp[k];
      for (int i = 0; i < NU; ++i)
        u(i) = std::min(std::max(u(i), st.u_lb(i)), st.u_ub(i));  // bounds are never NaN (check_problem)
    }
  }

  // project_inputs() for data that failed check_problem(): only the input bounds with
  // lb <= ub (neither NaN nor crossed) and a finite value between them are applied, so a rejected call still returns inputs
  // within every bound that has a meaning (found by tests/fuzz/fuzz_qp.cpp).
  void clamp_consistent_inputs(const Problem& qp, Solution& sol) const noexcept {
    for (int k = 0; k < n_; ++k) {
      auto& u = sol.u[static_cast<std::size_t>(k)];
      const auto& st = qp[k];
      for (int i = 0; i < NU; ++i) {
        const Scalar c = std::min(std::max(u(i), st.u_lb(i)), st.u_ub(i));
        if (st.u_lb(i) <= st.u_ub(i) && std::isfinite(c)) u(i) = c;
      }
    }
  }

  Status interior_point(const Problem& qp, const VecX& x0, Solution& sol) noexcept {
    const Solution* guess = (has_guess_ && opt_.warm_start) ? &guess_ : nullptr;
    Status status = ipm_.solve(qp, x0, sol, guess);
    // An interior point run that ended on its iteration limit may still have identified the
    // active set (degenerate problems): the polish below then certifies and fixes it.
    if (!(status == Status::kOk || status == Status::kMaxIter) || !opt_.polish) return status;
    // Polish: the active-set method started from the interior point's working set usually
    // confirms it in one Riccati solve and returns the vertex solution, exact where the
    // interior point one is only accurate to ~sqrt(mu) (degenerate constraints). It is kept
    // when its worst KKT residual is within the tolerances (with a factor 10 for the rounding
    // of its penalty-weighted Riccati solve) or no worse than the interior point solution's.
    // The polish is kept only when it meets every tolerance (checked by the independent KKT
    // evaluator); otherwise the interior point solution stands.
    // First with the interior point multipliers as estimates (usually exact at once), then,
    // if that fails, with the same working set but multipliers restarted from zero.
    for (int attempt = 0; attempt < 2; ++attempt) {
      as_.set_working_set(qp, sol, /*keep_multipliers=*/attempt == 0);
      if (as_.prepare(qp) != Status::kOk) break;
      if (as_.solve(x0, polish_) != Status::kOk) continue;
      kkt_.evaluate(qp, x0, polish_, &opt_);
      const auto& p = polish_.stats;
#ifdef GUST_QP_DEBUG
      std::printf("polish %d: newton %d alm %d residuals %.2e %.2e %.2e %.2e %.2e\n", attempt,
                  p.active_set_iterations, p.alm_iterations, double(p.res_stat),
                  double(p.res_eq), double(p.res_ineq), double(p.res_dual), double(p.res_comp));
#endif
      if (within_tolerances(p)) {
        const QpStats<Scalar> ipm_stats = sol.stats;
        sol = polish_;
        sol.stats = ipm_stats;
        sol.stats.polished = true;
        sol.stats.active_set_iterations = p.active_set_iterations;
        sol.stats.alm_iterations = p.alm_iterations;
        sol.stats.active_constraints = p.active_constraints;
        return Status::kOk;
      }
    }
    return status;
  }

  Dims dims_;  // as given
  bool configured_;
  int n_;
  bool with_ipm_;  // the interior point's workspace is sized for n_
  Options opt_;  // as given (the algorithms hold the defaults when not configured)
  ActiveSetQp<Scalar, NX, NU, NG> as_;
  InteriorPointQp<Scalar, NX, NU, NG> ipm_;
  KktEvaluator<Scalar, NX, NU, NG> kkt_;
  Solution guess_;
  Solution polish_;
  bool has_guess_ = false;
  const Problem* qp_ = nullptr;
  Status data_status_ = Status::kNotInitialized;
  Status prep_status_ = Status::kNotInitialized;
};

}  // namespace gust::mpc
