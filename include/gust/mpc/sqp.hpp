// gust's multiple-shooting Gauss–Newton SQP for the MPC's NLP (ocp.hpp), on gust's structured
// QP solver (qp/), in two modes (options.hpp): real-time iteration (Diehl's RTI: prepare(data)
// linearises around the shifted previous solution and lets the QP factorise; feedback(x̂_0) is
// the QP's forward sweep, then the full step), and full SQP (solve(): an ℓ1 exact-penalty
// line search until the NLP's KKT residuals meet the tolerances). The QP of a step is built in
// detail/sqp_linearize.hpp, the full SQP's iteration in detail/sqp_globalization.hpp.
// Non-finite input, a failed QP or no convergence return that status with a defined fallback
// output (the last solution advanced by its age, or level hover). Nothing allocates after
// construction and nothing throws; docs/mpc.md ("The SQP") walks through it.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/cost.hpp"
#include "gust/mpc/model.hpp"
#include "gust/mpc/ocp.hpp"
#include "gust/mpc/options.hpp"
#include "gust/mpc/qp/qp.hpp"

namespace gust::mpc {

template <typename Scalar = double, int NG = 0>
class SqpSolver {
 public:
  using Dims = OcpDims<NG>;
  using Data = OcpData<Scalar, NG>;
  using Solution = OcpSolution<Scalar, NG>;
  using Options = SqpOptions<Scalar>;
  using Stats = SqpStats<Scalar>;
  using Model = ShootingModel<Scalar>;
  using Qp = OcpQp<Scalar, kNx, kNu, NG>;
  using QpSolver = OcpQpSolver<Scalar, kNx, kNu, NG>;
  using QpSol = OcpQpSolution<Scalar, kNx, kNu, NG>;
  using VecX = Vec<Scalar, kNx>;
  using VecU = Vec<Scalar, kNu>;
  using VecG = Vec<Scalar, NG>;
  using MatXX = Mat<Scalar, kNx, kNx>;

  /// Never throws. From arguments that do not pass validate() the solver is sized for N = 1,
  /// configured() is false, validation() says why, every call returns kInvalidConfig and
  /// first_input() is level hover.
  explicit SqpSolver(const MpcConfig<Scalar>& cfg, const Options& opt = Options{}) noexcept
      : cfg_(cfg),
        opt_(opt),
        setup_(validate_arguments(cfg, opt).ok() ? Status::kOk : Status::kInvalidConfig),
        n_(setup_ == Status::kOk ? cfg.N : 1),
        model_(cfg.model, cfg.Ts),
        qp_(n_),
        qp_solver_(typename QpSolver::Dims{n_},
                   setup_ == Status::kOk ? opt.qp_for_mode() : QpOptions<Scalar>{}),
        qp_sol_(n_),
        mult_(n_),
        sol_(n_),
        trial_(n_),
        plan_u_(static_cast<size_t>(n_), VecU::Zero()) {
    if (setup_ == Status::kOk) {
      const auto dare =
          terminal_weight_dare(model_, cfg_.q_diag(), cfg_.r_u, cfg_.dare_max_iter, cfg_.dare_tol);
      setup_ = dare.status;
      if (setup_ == Status::kOk) set_up(dare.P);
    }
    reset();
  }

  /// The constructor's checks: the config, the options, `soft.enabled` against NG, and the
  /// convergence of the terminal-weight DARE (which this runs).
  static Validation validate(const MpcConfig<Scalar>& cfg, const Options& opt = Options{}) noexcept {
    Validation v = validate_arguments(cfg, opt);
    if (!v.ok()) return v;
    const ShootingModel<Scalar> model(cfg.model, cfg.Ts);
    return dare_validation(
        terminal_weight_dare(model, cfg.q_diag(), cfg.r_u, cfg.dare_max_iter, cfg.dare_tol).status);
  }
  bool configured() const noexcept { return setup_ == Status::kOk; }
  /// Why the solver is not configured (recomputed; ok() when it is).
  Validation validation() const noexcept {
    Validation v = validate_arguments(cfg_, opt_);
    return v.ok() ? dare_validation(setup_) : v;
  }

  int horizon() const noexcept { return n_; }
  const MpcConfig<Scalar>& config() const noexcept { return cfg_; }
  const Options& options() const noexcept { return opt_; }
  const Model& model() const noexcept { return model_; }
  const MatXX& terminal_weight() const noexcept { return P_; }
  /// The current iterate (after a call: the solution, or the fallback's warm start) and stats.
  const Solution& solution() const noexcept { return sol_; }
  const Stats& stats() const noexcept { return sol_.stats; }
  /// The input to apply now: u_0 of the solution, or the fallback's input.
  const VecU& first_input() const noexcept { return u_out_; }
  bool initialized() const noexcept { return initialized_; }
  /// Multipliers of the last accepted iterate (dynamics π, bounds, rows; QP conventions).
  const QpSol& multipliers() const noexcept { return mult_; }

  /// Replaces the options (kInvalidArgument, options unchanged, when they do not validate or
  /// need the QP's interior point method on a solver built without it; kInvalidConfig,
  /// nothing changed, on a solver that is not configured).
  Status set_options(const Options& opt) noexcept {
    if (!configured()) return Status::kInvalidConfig;
    if (!opt.validate().ok()) return Status::kInvalidArgument;
    const Status s = qp_solver_.set_options(opt.qp_for_mode());
    if (s == Status::kOk) opt_ = opt;
    return s;
  }

  /// Forgets the warm start and the fallback plan.
  void reset() noexcept {
    initialized_ = false;
    plan_valid_ = false;
    plan_age_ = Scalar(0);
    prepared_ = nullptr;
    mult_.set_zero();
    qp_solver_.reset_warm_start();
    sol_.stats = Stats{};
    u_out_ = hover_;
  }

  /// Cold start: x_0 = x̂_0, u_k = the input references (clamped), x_{k+1} = F(x_k, u_k).
  void initialize(const Data& data, const VecX& x0) noexcept {
    if (!configured() || !data.configured() || data.horizon() != n_) return;
    sol_.x[0] = x0;
    for (int k = 0; k < n_; ++k) {
      sol_.u[idx(k)] = data.u_ref[idx(k)].cwiseMax(u_lb_).cwiseMin(u_ub_);
      sol_.x[idx(k + 1)] = model_.step(sol_.x[idx(k)], sol_.u[idx(k)], data.a_ext);
    }
    mult_.set_zero();
    qp_solver_.reset_warm_start();
    initialized_ = all_finite_iterate();
  }

  /// Advances the warm start by `stages` shooting intervals (dt / Ts for a controller running
  /// faster than 1/Ts; at most 1 is interpolated) by linear interpolation along the previous
  /// solution; the state past the horizon is the RK4 prediction with the last input. The
  /// fallback plan ages by all of `stages`: a plan older than its horizon is never replayed.
  void shift(Scalar stages, const Vec3<Scalar>& a_ext) noexcept {
    if (!(stages > Scalar(0)) || !configured()) return;
    const Scalar s = std::min(stages, Scalar(1));
    plan_age_ = std::min(plan_age_ + stages, Scalar(n_));  // bounded: it is cast to int
    if (!initialized_) return;
    const VecX x_end = model_.step(sol_.x[idx(n_)], sol_.u[idx(n_ - 1)], a_ext);
    interpolate(sol_.x, s, x_end);
    interpolate(sol_.u, s, sol_.u[idx(n_ - 1)]);
    interpolate(mult_.pi, s, mult_.pi[idx(n_ - 1)]);
    interpolate(mult_.lam_u_lb, s, mult_.lam_u_lb[idx(n_ - 1)]);
    interpolate(mult_.lam_u_ub, s, mult_.lam_u_ub[idx(n_ - 1)]);
    if constexpr (NG > 0) {
      interpolate(mult_.lam_g_lb, s, mult_.lam_g_lb[idx(n_)]);
      interpolate(mult_.lam_g_ub, s, mult_.lam_g_ub[idx(n_)]);
    }
    if (s >= Scalar(0.5)) qp_solver_.shift_warm_start();
  }

  // ---------------------------------------------------------------------------------------
  // Real-time iteration.

  /// Preparation phase: linearises at the current iterate for `data` (which must stay alive and
  /// unchanged until feedback()) and prepares the QP. Without a warm start the iterate is a
  /// forward simulation of the input references from x_ref,0.
  Status prepare(const Data& data) noexcept {
    if (!configured()) return invalid_config();
    sol_.stats = Stats{};
    prepared_ = &data;
    prep_status_ = Status::kOk;
    if (!data.configured()) return prep_status_ = Status::kInvalidConfig;
    if (data.horizon() != n_) return prep_status_ = Status::kInvalidArgument;
    if (!data.all_finite()) return prep_status_ = Status::kNanInput;
    if (!initialized_) initialize(data, data.x_ref[0]);
    if (!initialized_) return prep_status_ = Status::kNanDetected;
    clamp_inputs();
    compute_slacks(data);
    if (!linearize(data)) return prep_status_ = Status::kNanDetected;
    if (opt_.rti_kkt) evaluate_kkt();
    const Status qs = qp_solver_.prepare(qp_);
    // A factorisation failure is handled by the QP's solve (it may fall back to its IPM).
    if (qs == Status::kNanInput || qs == Status::kInvalidArgument || qs == Status::kInfeasible)
      prep_status_ = qs;
    return prep_status_;
  }

  /// Feedback phase: the QP's solve with the measured state, then the full step.
  Status feedback(const VecX& x0) noexcept {
    if (!configured()) return invalid_config();
    if (prepared_ == nullptr) return fallback(Status::kNotInitialized, x0);
    const Data& data = *prepared_;
    prepared_ = nullptr;
    if (prep_status_ != Status::kOk) return fallback(prep_status_, x0, &data);
    if (!gust::all_finite(x0)) return fallback(Status::kNanInput, x0, &data);
    const VecX dx0 = x0 - sol_.x[0];
    const Status qs = qp_solver_.solve(dx0, qp_sol_);
    sol_.stats.qp_status = qs;
    sol_.stats.qp_iterations += qp_sol_.stats.iterations;
    sol_.stats.iterations = 1;
    if (qs != Status::kOk) return fallback(Status::kQpFailure, x0, &data);
    const VecU u0 = sol_.u[0] + qp_sol_.u[0];
    if (!gust::all_finite(u0)) return fallback(Status::kNanDetected, x0, &data);
    apply_full_step();
    sol_.x[0] = x0;
    return accept();
  }

  // ---------------------------------------------------------------------------------------
  // Full SQP.

  /// Solves the NLP for `data` from x̂_0 = x0 (warm-started from the current iterate).
  Status solve(const Data& data, const VecX& x0) noexcept;

  /// One control call in the configured mode: RTI prepare + feedback, or the full SQP.
  Status step(const Data& data, const VecX& x0) noexcept {
    if (!configured()) return invalid_config();
    if (opt_.mode == SqpMode::kFull) return solve(data, x0);
    if (!initialized_ && gust::all_finite(x0)) initialize(data, x0);
    prepare(data);
    return feedback(x0);
  }

  /// J at the current iterate for `data` (for reports and tests).
  Scalar objective(const Data& data) const noexcept {
    if (!configured() || data.horizon() != n_) return std::numeric_limits<Scalar>::quiet_NaN();
    Scalar J(0);
    for (int k = 0; k <= n_; ++k) {
      const VecX e = sol_.x[idx(k)] - data.x_ref[idx(k)];
      J += k < n_ ? e.dot(q_.cwiseProduct(e)) : e.dot(P_.lazyProduct(e));
      if (k < n_) {
        const VecU eu = sol_.u[idx(k)] - data.u_ref[idx(k)];
        J += eu.dot(r_.cwiseProduct(eu));
      }
      J += slack_cost(sol_.s_lb[idx(k)], sol_.s_ub[idx(k)]);
    }
    return J;
  }

 private:
  static size_t idx(int k) noexcept { return static_cast<size_t>(k); }

  // Config, options and the variant (soft.enabled must match NG), without the DARE.
  static Validation validate_arguments(const MpcConfig<Scalar>& cfg, const Options& opt) noexcept {
    Validation v = cfg.validate();
    if (!v.ok()) return v;
    v = opt.validate();
    if (!v.ok()) return v;
    Validation g("mpc");
    if constexpr (NG > 0)
      g.require(cfg.soft.enabled, "soft.enabled", "must be true for a solver with NG = 2 (soft rows)");
    else
      g.require(!cfg.soft.enabled, "soft.enabled", "must be false for a solver with NG = 0 (no soft rows)");
    return g;
  }
  static Validation dare_validation(Status dare) noexcept {
    Validation v("mpc");
    v.require(dare != Status::kMaxIter, "dare_max_iter",
              "is too small (or dare_tol too tight): the terminal-weight DARE did not converge");
    v.require(dare == Status::kOk || dare == Status::kMaxIter, "r_u",
              "is too small for the terminal-weight DARE: R + B'PB lost positive definiteness");
    return v;
  }

  // The constant QP data of a configured solver: Hessians, the constant blocks of A and B,
  // slack penalties, bounds and hover.
  void set_up(const MatXX& P) noexcept;

  // Every call of a solver that is not configured: level hover, nothing else.
  Status invalid_config() noexcept {
    sol_.stats = Stats{};
    sol_.stats.status = Status::kInvalidConfig;
    sol_.stats.fallback = FallbackKind::kHover;
    u_out_ = hover_;
    prepared_ = nullptr;
    return Status::kInvalidConfig;
  }

  template <typename V>
  static void interpolate(std::vector<V>& v, Scalar s, const V& last) noexcept {
    const size_t n = v.size();
    for (size_t k = 0; k + 1 < n; ++k) v[k] = (Scalar(1) - s) * v[k] + s * v[k + 1];
    if (n > 0) v[n - 1] = (Scalar(1) - s) * v[n - 1] + s * last;
  }

  Scalar slack_cost(const VecG& sl, const VecG& su) const noexcept {
    if constexpr (NG > 0) {
      return cfg_.soft.w_lin * (sl.sum() + su.sum()) +
             cfg_.soft.w_quad * (sl.squaredNorm() + su.squaredNorm());
    } else {
      (void)sl;
      (void)su;
      return Scalar(0);
    }
  }

  bool all_finite_iterate() const noexcept {
    bool ok = true;
    for (const auto& v : sol_.x) ok = ok && gust::all_finite(v);
    for (const auto& v : sol_.u) ok = ok && gust::all_finite(v);
    return ok;
  }

  void clamp_inputs() noexcept {
    for (auto& u : sol_.u) u = u.cwiseMax(u_lb_).cwiseMin(u_ub_);
  }

  // The smallest feasible slacks of the current positions (also the optimal ones for fixed p).
  void compute_slacks(const Data& data) noexcept;

  // QP data of the step Δw at the current iterate; J and Σ‖gap‖₁ on the way. False on NaN.
  bool linearize(const Data& data) noexcept;

  Scalar linearize_rows(const Data& data, int k) noexcept;

  // NLP KKT residual = the QP's at the zero step with the current multipliers and slacks.
  void evaluate_kkt() noexcept;

  bool converged() const noexcept;

  void apply_full_step() noexcept;

  void blend_multipliers(Scalar a) noexcept;

  // Armijo backtracking on φ = J + μ Σ‖gap‖₁ along the QP step; the accepted trial becomes
  // the iterate (vector swaps, no allocation).
  Status line_search(const Data& data) noexcept;

  Scalar trial_merit(const Data& data, Scalar a) noexcept;

  // The iterate is the solution: it becomes the fallback plan.
  Status accept() noexcept;

  // Output from the last accepted solution advanced by its age, else hover; the warm start for
  // the next call is that plan simulated from x0 (when finite).
  Status fallback(Status cause, const VecX& x0, const Data* data = nullptr) noexcept {
    sol_.stats.status = cause;
    const int age = static_cast<int>(std::floor(plan_age_));
    const bool plan_ok = plan_valid_ && age < n_;
    if (plan_ok) {
      u_out_ = plan_u_[idx(age)];
      sol_.stats.fallback = FallbackKind::kShiftedPrevious;
    } else {
      u_out_ = hover_;
      sol_.stats.fallback = FallbackKind::kHover;
      plan_valid_ = false;
    }
    mult_.set_zero();
    qp_solver_.reset_warm_start();
    const Vec3<Scalar> a_ext =
        (data != nullptr && gust::all_finite(data->a_ext)) ? data->a_ext : Vec3<Scalar>::Zero();
    if (gust::all_finite(x0)) {
      sol_.x[0] = x0;
      for (int k = 0; k < n_; ++k) {
        const VecU& u = plan_ok ? plan_u_[idx(std::min(k + age, n_ - 1))] : hover_;
        sol_.u[idx(k)] = u;
        sol_.x[idx(k + 1)] = model_.step(sol_.x[idx(k)], u, a_ext);
      }
      initialized_ = all_finite_iterate();
    } else {
      initialized_ = false;
    }
    for (auto& s : sol_.s_lb) s.setZero();
    for (auto& s : sol_.s_ub) s.setZero();
    return cause;
  }

  MpcConfig<Scalar> cfg_;  // as given (validation() recomputes from it)
  Options opt_;
  Status setup_;  // kOk, kInvalidConfig (arguments) or the DARE's failure
  int n_;
  Model model_;
  MatXX P_ = MatXX::Zero();
  VecX q_ = VecX::Zero();
  VecU r_ = VecU::Zero(), u_lb_ = VecU::Zero(), u_ub_ = VecU::Zero();
  VecU hover_ = VecU(Scalar(kGravity), Scalar(0), Scalar(0));
  VecU u_out_ = hover_;
  Qp qp_;
  QpSolver qp_solver_;
  QpSol qp_sol_;
  QpSol mult_;  // multipliers of the iterate; its x, u stay zero (the zero step of evaluate_kkt)
  KktEvaluator<Scalar, kNx, kNu, NG> kkt_;
  Solution sol_;
  Solution trial_;
  std::vector<VecU> plan_u_;
  bool plan_valid_ = false;
  Scalar plan_age_ = Scalar(0);
  bool initialized_ = false;
  const Data* prepared_ = nullptr;
  Status prep_status_ = Status::kNotInitialized;
  Scalar mu_ = Scalar(0);
  Scalar gap1_ = Scalar(0);
};

}  // namespace gust::mpc

#include "gust/mpc/detail/sqp_globalization.hpp"
#include "gust/mpc/detail/sqp_linearize.hpp"
