// gust's multiple-shooting Gauss–Newton SQP for the MPC's NLP (ocp.hpp), on gust's structured
// QP solver (qp/). Two modes (options.hpp):
//  - real-time iteration (Diehl's RTI): prepare(data) linearises around the (shifted) previous
//    solution — RK4 gaps and exact sensitivities, cost gradients, bounds and soft rows as the
//    stage data of the QP in the step Δw — and lets the QP factorise; feedback(x̂_0) is the QP's
//    forward sweep with Δx_0 = x̂_0 − x_0, after which the full step is taken;
//  - full SQP: the same QP per iteration with Δx_0 = 0 (x_0 = x̂_0 is set first), an ℓ1 exact-
//    penalty merit φ = J + μ Σ‖gap_k‖₁ with Armijo backtracking, multipliers blended with the
//    step, terminating when the NLP's KKT residuals (stationarity, gaps, inequality
//    feasibility, dual feasibility, complementarity) fall below the tolerances.
// The cost is linear least squares and the soft rows are linear, so the Gauss–Newton Hessian
// (2Q, 2R, 2P, the slacks' 2 w_quad) is the exact Hessian of the cost, constant, and written
// once; the linear constraints (input box, soft rows with their slacks) hold at every iterate,
// so only the shooting gaps enter the merit. The NLP's KKT residual at an iterate equals the QP's
// KKT residual at the zero step with the current multipliers, so the QP's own evaluator is
// reused for it.
// Robustness: non-finite input, a failed QP, or (full SQP) no convergence within the limits
// return that status; the output then is the last accepted solution advanced by its age
// (FallbackKind::kShiftedPrevious) or, when none is left, level hover. Nothing allocates after
// construction; every loop is bounded by the options' iteration limits. Nothing throws: a solver
// built from an invalid configuration (validate()) runs nothing and returns kInvalidConfig.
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

  /// Replaces the options (kInvalidArgument, options unchanged, when they do not validate;
  /// kInvalidConfig, nothing changed, on a solver that is not configured).
  Status set_options(const Options& opt) noexcept {
    if (!configured()) return Status::kInvalidConfig;
    if (!opt.validate().ok()) return Status::kInvalidArgument;
    opt_ = opt;
    return qp_solver_.set_options(opt_.qp_for_mode());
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
    if (!x0.allFinite()) return fallback(Status::kNanInput, x0, &data);
    const VecX dx0 = x0 - sol_.x[0];
    const Status qs = qp_solver_.solve(dx0, qp_sol_);
    sol_.stats.qp_status = qs;
    sol_.stats.qp_iterations += qp_sol_.stats.iterations;
    sol_.stats.iterations = 1;
    if (qs != Status::kOk) return fallback(Status::kQpFailure, x0, &data);
    const VecU u0 = sol_.u[0] + qp_sol_.u[0];
    if (!u0.allFinite()) return fallback(Status::kNanDetected, x0, &data);
    apply_full_step();
    sol_.x[0] = x0;
    return accept();
  }

  // ---------------------------------------------------------------------------------------
  // Full SQP.

  /// Solves the NLP for `data` from x̂_0 = x0 (warm-started from the current iterate).
  Status solve(const Data& data, const VecX& x0) noexcept {
    if (!configured()) return invalid_config();
    sol_.stats = Stats{};
    prepared_ = nullptr;
    if (!data.configured()) return fallback(Status::kInvalidConfig, x0);
    if (data.horizon() != n_) return fallback(Status::kInvalidArgument, x0, &data);
    if (!x0.allFinite() || !data.all_finite()) return fallback(Status::kNanInput, x0, &data);
    if (!initialized_) initialize(data, x0);
    if (!initialized_) return fallback(Status::kNanDetected, x0, &data);
    sol_.x[0] = x0;
    clamp_inputs();
    compute_slacks(data);
    mu_ = Scalar(0);
    Status status = Status::kOk;
    for (int it = 0;; ++it) {
      if (!linearize(data)) return fallback(Status::kNanDetected, x0, &data);
      evaluate_kkt();
      if (converged()) {
        sol_.stats.converged = true;
        break;
      }
      if (it >= opt_.max_iter) {
        status = Status::kMaxIter;
        break;
      }
      const Status qs = qp_solver_.solve(qp_, VecX::Zero(), qp_sol_);
      sol_.stats.qp_status = qs;
      sol_.stats.qp_iterations += qp_sol_.stats.iterations;
      sol_.stats.iterations = it + 1;
      if (qs != Status::kOk) return fallback(Status::kQpFailure, x0, &data);
      const Status ls = line_search(data);
      if (ls != Status::kOk) {
        status = ls;
        break;
      }
    }
    sol_.stats.merit_penalty = mu_;
    if (status != Status::kOk) {
      if (!opt_.accept_unconverged || !all_finite_iterate()) return fallback(status, x0, &data);
      accept();
      sol_.stats.status = status;
      return status;
    }
    return accept();
  }

  /// One control call in the configured mode: RTI prepare + feedback, or the full SQP.
  Status step(const Data& data, const VecX& x0) noexcept {
    if (!configured()) return invalid_config();
    if (opt_.mode == SqpMode::kFull) return solve(data, x0);
    if (!initialized_ && x0.allFinite()) initialize(data, x0);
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
  void set_up(const MatXX& P) noexcept {
    P_ = P;
    q_ = cfg_.q_diag();
    r_ = cfg_.r_u;
    u_lb_ = cfg_.u_lb();
    u_ub_ = cfg_.u_ub();
    hover_ = VecU(clamp(Scalar(kGravity), cfg_.thrust_min, cfg_.thrust_max), Scalar(0), Scalar(0));
    const MatXX A0 = model_.constant_A();
    const Mat<Scalar, kNx, kNu> B0 = model_.constant_B();
    for (int k = 0; k <= n_; ++k) {
      auto& st = qp_[k];
      st.Q = (Scalar(2) * q_).asDiagonal();
      st.R = (Scalar(2) * r_).asDiagonal();
      st.S.setZero();
      st.A = A0;
      st.B = B0;
      if constexpr (NG > 0) {
        st.C.setZero();
        st.D.setZero();
        for (int j = 0; j < NG; ++j) st.soft[static_cast<size_t>(j)] = k >= 1;
        st.Z_lb.setConstant(Scalar(2) * cfg_.soft.w_quad);
        st.Z_ub.setConstant(Scalar(2) * cfg_.soft.w_quad);
        st.z_lb.setConstant(cfg_.soft.w_lin);
        st.z_ub.setConstant(cfg_.soft.w_lin);
      }
    }
    qp_[n_].Q = Scalar(2) * P_;
  }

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
    for (const auto& v : sol_.x) ok = ok && v.allFinite();
    for (const auto& v : sol_.u) ok = ok && v.allFinite();
    return ok;
  }

  void clamp_inputs() noexcept {
    for (auto& u : sol_.u) u = u.cwiseMax(u_lb_).cwiseMin(u_ub_);
  }

  // The smallest feasible slacks of the current positions (also the optimal ones for fixed p).
  void compute_slacks(const Data& data) noexcept {
    if constexpr (NG > 0) {
      for (int k = 1; k <= n_; ++k) {
        const auto& rows = data.rows[idx(k)];
        const Vec<Scalar, 2> c = rows.C * seg(sol_.x[idx(k)], state_idx::pos);
        sol_.s_lb[idx(k)] = (rows.lo - c).cwiseMax(Scalar(0));
        sol_.s_ub[idx(k)] = (c - rows.hi).cwiseMax(Scalar(0));
      }
    } else {
      (void)data;
    }
  }

  // QP data of the step Δw at the current iterate; J and Σ‖gap‖₁ on the way. False on NaN.
  bool linearize(const Data& data) noexcept {
    Scalar J(0), gap1(0);
    typename Model::TransSens D;
    VecX xn;
    for (int k = 0; k < n_; ++k) {
      auto& st = qp_[k];
      const VecX& x = sol_.x[idx(k)];
      const VecU& u = sol_.u[idx(k)];
      model_.step(x, u, data.a_ext, xn, D);
      Model::expand(D, st.A, st.B);
      st.b = xn - sol_.x[idx(k + 1)];
      gap1 += st.b.template lpNorm<1>();
      const VecX ex = x - data.x_ref[idx(k)];
      const VecU eu = u - data.u_ref[idx(k)];
      st.q = Scalar(2) * q_.cwiseProduct(ex);
      st.r = Scalar(2) * r_.cwiseProduct(eu);
      J += ex.dot(q_.cwiseProduct(ex)) + eu.dot(r_.cwiseProduct(eu));
      st.u_lb = u_lb_ - u;
      st.u_ub = u_ub_ - u;
      if (k >= 1) J += linearize_rows(data, k);
    }
    const VecX eN = sol_.x[idx(n_)] - data.x_ref[idx(n_)];
    const VecX PeN = P_.lazyProduct(eN);
    qp_[n_].q = Scalar(2) * PeN;
    J += eN.dot(PeN) + linearize_rows(data, n_);
    sol_.stats.objective = J;
    gap1_ = gap1;
    return std::isfinite(J) && std::isfinite(gap1);
  }

  Scalar linearize_rows(const Data& data, int k) noexcept {
    if constexpr (NG > 0) {
      auto& st = qp_[k];
      const auto& rows = data.rows[idx(k)];
      st.C.template leftCols<3>() = rows.C;
      const Vec<Scalar, 2> c = rows.C * seg(sol_.x[idx(k)], state_idx::pos);
      st.g_lb = rows.lo - c;
      st.g_ub = rows.hi - c;
      return slack_cost(sol_.s_lb[idx(k)], sol_.s_ub[idx(k)]);
    } else {
      (void)data;
      (void)k;
      return Scalar(0);
    }
  }

  // NLP KKT residual = the QP's at the zero step with the current multipliers and slacks.
  void evaluate_kkt() noexcept {
    if constexpr (NG > 0) {
      for (int k = 0; k <= n_; ++k) {
        mult_.s_lb[idx(k)] = sol_.s_lb[idx(k)];
        mult_.s_ub[idx(k)] = sol_.s_ub[idx(k)];
      }
    }
    kkt_.evaluate(qp_, VecX::Zero(), mult_);
    auto& s = sol_.stats;
    s.kkt_stat = mult_.stats.res_stat;
    s.kkt_eq = mult_.stats.res_eq;
    s.kkt_ineq = mult_.stats.res_ineq;
    s.kkt_dual = mult_.stats.res_dual;
    s.kkt_comp = mult_.stats.res_comp;
  }

  bool converged() const noexcept {
    const auto& s = sol_.stats;
    return s.kkt_stat <= opt_.tol_stat && s.kkt_dual <= opt_.tol_stat && s.kkt_eq <= opt_.tol_eq &&
           s.kkt_ineq <= opt_.tol_ineq && s.kkt_comp <= opt_.tol_comp;
  }

  void apply_full_step() noexcept {
    for (int k = 0; k <= n_; ++k) {
      sol_.x[idx(k)] += qp_sol_.x[idx(k)];
      if (k < n_) sol_.u[idx(k)] += qp_sol_.u[idx(k)];
    }
    if constexpr (NG > 0) {
      for (int k = 1; k <= n_; ++k) {
        sol_.s_lb[idx(k)] = qp_sol_.s_lb[idx(k)];
        sol_.s_ub[idx(k)] = qp_sol_.s_ub[idx(k)];
      }
    }
    clamp_inputs();
    blend_multipliers(Scalar(1));
  }

  void blend_multipliers(Scalar a) noexcept {
    auto blend = [a](auto& dst, const auto& src) {
      for (size_t k = 0; k < dst.size(); ++k) dst[k] += a * (src[k] - dst[k]);
    };
    blend(mult_.pi, qp_sol_.pi);
    blend(mult_.lam_u_lb, qp_sol_.lam_u_lb);
    blend(mult_.lam_u_ub, qp_sol_.lam_u_ub);
    if constexpr (NG > 0) {
      blend(mult_.lam_g_lb, qp_sol_.lam_g_lb);
      blend(mult_.lam_g_ub, qp_sol_.lam_g_ub);
    }
  }

  // Armijo backtracking on φ = J + μ Σ‖gap‖₁ along the QP step; the accepted trial becomes
  // the iterate (vector swaps, no allocation).
  Status line_search(const Data& data) noexcept {
    Scalar pi_max(0);
    for (const auto& p : qp_sol_.pi) pi_max = std::max(pi_max, p.template lpNorm<Eigen::Infinity>());
    mu_ = std::max(mu_, opt_.merit_margin * pi_max);
    // Directional derivative of φ: ∇Jᵀ Δw − μ Σ‖gap‖₁ (the QP's step closes the linearised gaps).
    Scalar dJ(0);
    for (int k = 0; k <= n_; ++k) {
      dJ += qp_[k].q.dot(qp_sol_.x[idx(k)]);
      if (k < n_) dJ += qp_[k].r.dot(qp_sol_.u[idx(k)]);
      if constexpr (NG > 0) {
        if (k >= 1) {
          const VecG gl = (Scalar(2) * cfg_.soft.w_quad) * sol_.s_lb[idx(k)].array() + cfg_.soft.w_lin;
          const VecG gu = (Scalar(2) * cfg_.soft.w_quad) * sol_.s_ub[idx(k)].array() + cfg_.soft.w_lin;
          dJ += gl.dot(qp_sol_.s_lb[idx(k)] - sol_.s_lb[idx(k)]) +
                gu.dot(qp_sol_.s_ub[idx(k)] - sol_.s_ub[idx(k)]);
        }
      }
    }
    const Scalar phi0 = sol_.stats.objective + mu_ * gap1_;
    const Scalar dphi = dJ - mu_ * gap1_;
    // Near the solution the predicted decrease falls below what the QP's tolerance resolves
    // (a soft row's complementarity error of 1e-10 moves J by about as much): increases of the
    // merit at that level are accepted, or the line search would stall the multiplier update.
    const Scalar noise = std::max(Scalar(100) * std::numeric_limits<Scalar>::epsilon(),
                                  qp_solver_.options().tol_comp) *
                         (std::abs(phi0) + Scalar(1));
    Scalar alpha(1);
    for (int t = 0; t < opt_.max_line_search; ++t) {
      const Scalar phi = trial_merit(data, alpha);
      if (std::isfinite(phi) && (phi <= phi0 + opt_.armijo * alpha * std::min(dphi, Scalar(0)) + noise)) {
        std::swap(sol_.x, trial_.x);
        std::swap(sol_.u, trial_.u);
        clamp_inputs();  // the QP meets the box to its tolerance; the iterate meets it exactly
        std::swap(sol_.s_lb, trial_.s_lb);
        std::swap(sol_.s_ub, trial_.s_ub);
        blend_multipliers(alpha);
        return Status::kOk;
      }
      ++sol_.stats.line_search_trials;
      alpha *= opt_.backtrack;
    }
    return Status::kMinStep;
  }

  Scalar trial_merit(const Data& data, Scalar a) noexcept {
    Scalar J(0), gap1(0);
    for (int k = 0; k <= n_; ++k) {
      trial_.x[idx(k)] = sol_.x[idx(k)] + a * qp_sol_.x[idx(k)];
      if (k < n_) trial_.u[idx(k)] = sol_.u[idx(k)] + a * qp_sol_.u[idx(k)];
      if constexpr (NG > 0) {
        trial_.s_lb[idx(k)] = sol_.s_lb[idx(k)] + a * (qp_sol_.s_lb[idx(k)] - sol_.s_lb[idx(k)]);
        trial_.s_ub[idx(k)] = sol_.s_ub[idx(k)] + a * (qp_sol_.s_ub[idx(k)] - sol_.s_ub[idx(k)]);
        J += slack_cost(trial_.s_lb[idx(k)], trial_.s_ub[idx(k)]);
      }
    }
    for (int k = 0; k < n_; ++k) {
      const VecX& x = trial_.x[idx(k)];
      const VecU& u = trial_.u[idx(k)];
      gap1 += (model_.step(x, u, data.a_ext) - trial_.x[idx(k + 1)]).template lpNorm<1>();
      const VecX ex = x - data.x_ref[idx(k)];
      const VecU eu = u - data.u_ref[idx(k)];
      J += ex.dot(q_.cwiseProduct(ex)) + eu.dot(r_.cwiseProduct(eu));
    }
    const VecX eN = trial_.x[idx(n_)] - data.x_ref[idx(n_)];
    J += eN.dot(P_.lazyProduct(eN));
    return J + mu_ * gap1;
  }

  // The iterate is the solution: it becomes the fallback plan.
  Status accept() noexcept {
    u_out_ = sol_.u[0].cwiseMax(u_lb_).cwiseMin(u_ub_);
    for (int k = 0; k < n_; ++k) plan_u_[idx(k)] = sol_.u[idx(k)];
    plan_valid_ = true;
    plan_age_ = Scalar(0);
    initialized_ = true;
    sol_.stats.status = Status::kOk;
    sol_.stats.fallback = FallbackKind::kNone;
    return Status::kOk;
  }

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
        (data != nullptr && data->a_ext.allFinite()) ? data->a_ext : Vec3<Scalar>::Zero();
    if (x0.allFinite()) {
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
