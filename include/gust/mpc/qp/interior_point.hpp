// Riccati-based primal-dual interior point method for the OCP-structured QP of problem.hpp,
// the robust general solver: Mehrotra predictor-corrector (Mehrotra 1992) in the form HPIPM
// uses for OCP QPs (Frison & Diehl 2020): every one-sided constraint y >= bound gets a slack
// t = y - bound > 0 and a multiplier lam > 0; the Newton step on the perturbed KKT conditions
// is an LQ problem whose Hessian gains the stage-local barrier weights w = lam / t (diagonal
// on x and u, [C D]'diag(w)[C D] on the rows), solved by one Riccati factorization and two
// sweeps per iteration (predictor and corrector share the factorization).
//
// The slacks s of soft rows are eliminated stage-locally before the recursion: for a soft side
// with barrier weight w on y = +-r + s and weight w_s + Z on s, minimising over ds leaves the
// weight w (w_s + Z) / (w + w_s + Z) on the row value r, and ds is recovered in closed form
// after the sweep. Steps are computed in delta form (the new multipliers are never formed as
// differences of barrier-weighted values, which would lose ~log10(w) digits near the solution),
// and every iterate satisfies the dynamics, so the step's dynamics are homogeneous.
//
// Equality bounds (lb == ub on an input or a state, or on a hard row) are not split into two
// inequalities, whose feasible set would have no interior: they are kept as equalities by a
// proximal method of multipliers (the step's equation a'dz - dnu / rho = -(a'z - b)), which adds
// the stage-local weight rho to the Newton system and converges to the exact equality.
// All one-sided constraints of a stage (inputs, states, rows, slack bounds) live in one vector
// per quantity, and their elementwise updates are plain loops over it: one Eigen expression
// type per update and kind of constraint was most of what a file building a controller made the
// compiler instantiate for this fallback solver.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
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

template <typename Scalar, int NX, int NU, int NG>
struct IpmStage {
  // Layout of the stage's one-sided constraints y >= bnd in the side vectors; side 0 is the
  // lower (y = v), side 1 the upper (y = -v) one: inputs, states, rows (y = +-(C x + D u) + s)
  // and the bounds s >= 0 of soft row sides.
  static constexpr int kU = 0, kX = NU, kG = NU + NX, kS = NU + NX + NG, NS = NU + NX + 2 * NG;
  using VecS = Vec<Scalar, NS>;
  VecS on[2];        ///< 1 for a present side (finite bound), 0 otherwise.
  VecS bnd[2];       ///< Bound in y-coordinates: lb, -ub (0 when absent).
  VecS t[2];         ///< Constraint slack, kept > 0 (1 when absent).
  VecS lam[2];       ///< Multiplier, kept > 0 (0 when absent).
  VecS w[2];         ///< lam / t.
  VecS rp[2];        ///< Primal residual y - bnd - t.
  VecS rc[2];        ///< Complementarity right-hand side of the current system.
  VecS dt[2];
  VecS dlam[2];
  VecS dt_aff[2];
  VecS dlam_aff[2];
  Vec<Scalar, NX> x, pi;  ///< Current iterate.
  Vec<Scalar, NU> u;
  Vec<Scalar, NG> s[2];
  Vec<Scalar, NG> ds[2];
  Vec<Scalar, NG> row, drow;
  Vec<Scalar, NU> rd_u;   ///< Stationarity residuals of the current iterate.
  Vec<Scalar, NX> rd_x;
  Vec<Scalar, NG> rd_s[2];
  Vec<Scalar, NG> den[2];  ///< w + w_s + Z of soft sides.
  Vec<Scalar, NG> qs[2];   ///< Right-hand side of the eliminated slack equation.
  // Equality constraints (lb == ub on an input, a state or a hard row): mask, value, signed
  // multiplier, its step, and the residual v - bound.
  Vec<Scalar, NU> eq_u, beq_u, nu_u, dnu_u, c_u;
  Vec<Scalar, NX> eq_x, beq_x, nu_x, dnu_x, c_x;
  Vec<Scalar, NG> eq_g, beq_g, nu_g, dnu_g, c_g, rho_g;
};

}  // namespace detail

template <typename Scalar, int NX, int NU, int NG>
class InteriorPointQp {
 public:
  using Problem = OcpQp<Scalar, NX, NU, NG>;
  using Solution = OcpQpSolution<Scalar, NX, NU, NG>;
  using VecX = Vec<Scalar, NX>;

  InteriorPointQp(int N, const QpOptions<Scalar>& options)
      : n_(N), opt_(options), rk_(N), st_(static_cast<size_t>(N + 1)) {
    rk_.set_max_regularizations(4);
  }

  void set_options(const QpOptions<Scalar>& options) noexcept { opt_ = options; }
  std::size_t bytes() const noexcept {
    return rk_.bytes() + st_.size() * sizeof(Stage) + sizeof(*this);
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
      if (res.stat <= opt_.tol_stat && res.prim <= opt_.tol_ineq && res.comp <= opt_.tol_comp) {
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
  Stage& st(int k) noexcept { return st_[static_cast<size_t>(k)]; }
  const Stage& st(int k) const noexcept { return st_[static_cast<size_t>(k)]; }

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

  // Sides of the bounds lb <= v <= ub of the M entries from `off`.
  template <int M>
  static void setup_bounds(Stage& s, int off, const Vec<Scalar, M>& lb, const Vec<Scalar, M>& ub,
                           bool present) noexcept {
    for (int i = 0; i < M; ++i) {
      const bool l = present && std::isfinite(lb(i));
      const bool u = present && std::isfinite(ub(i));
      s.on[0](off + i) = l ? Scalar(1) : Scalar(0);
      s.on[1](off + i) = u ? Scalar(1) : Scalar(0);
      s.bnd[0](off + i) = l ? lb(i) : Scalar(0);
      s.bnd[1](off + i) = u ? -ub(i) : Scalar(0);
    }
  }

  // Equality bounds leave the inequality sides (both marked absent).
  template <int M>
  static void setup_eq(Vec<Scalar, M>& eq, Vec<Scalar, M>& beq, Stage& s, int off,
                       const Vec<Scalar, M>& lb, const Vec<Scalar, M>& ub, bool present) noexcept {
    for (int i = 0; i < M; ++i) {
      const bool e = present && std::isfinite(lb(i)) && lb(i) == ub(i);
      eq(i) = e ? Scalar(1) : Scalar(0);
      beq(i) = e ? lb(i) : Scalar(0);
      if (e) {
        s.on[0](off + i) = s.on[1](off + i) = Scalar(0);
        s.bnd[0](off + i) = s.bnd[1](off + i) = Scalar(0);
      }
    }
  }

  // Slack and multiplier of side entry i from its current y: t = max(y - bnd, t_min),
  // lam = mu0 / t, or the guess's multiplier when that is larger.
  void start_side(Stage& s, int sd, int i, Scalar y, Scalar lam_guess) noexcept {
    if (s.on[sd](i) == Scalar(0)) {
      s.t[sd](i) = Scalar(1);
      s.lam[sd](i) = Scalar(0);
      return;
    }
    const Scalar t = std::max(y - s.bnd[sd](i), kTmin);
    Scalar lam = opt_.ipm_mu0 / t;
    if (std::isfinite(lam_guess)) lam = std::max(lam, lam_guess);
    s.t[sd](i) = t;
    s.lam[sd](i) = lam;
  }

  void initialize(const VecX& x0, const Solution* guess) noexcept {
    const Problem& qp = *qp_;
    const Scalar none = std::numeric_limits<Scalar>::quiet_NaN();
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = qp[k];
      setup_bounds(s, kU, d.u_lb, d.u_ub, k < n_);
      setup_bounds(s, kX, d.x_lb, d.x_ub, k > 0);
      setup_bounds(s, kG, d.g_lb, d.g_ub, true);
      for (int sd = 0; sd < 2; ++sd) {
        for (int i = 0; i < Stage::NS; ++i)
          s.rp[sd](i) = s.rc[sd](i) = s.w[sd](i) = s.dt[sd](i) = s.dlam[sd](i) = s.dt_aff[sd](i) =
              s.dlam_aff[sd](i) = Scalar(0);
        for (int j = 0; j < NG; ++j) {
          s.on[sd](kS + j) = d.soft[static_cast<size_t>(j)] ? s.on[sd](kG + j) : Scalar(0);
          s.bnd[sd](kS + j) = Scalar(0);
        }
        s.s[sd].setZero();
        s.ds[sd].setZero();
        s.den[sd].setOnes();
        s.qs[sd].setZero();
        s.rd_s[sd].setZero();
      }
      s.rd_u.setZero();
      s.rd_x.setZero();
      setup_eq(s.eq_u, s.beq_u, s, kU, d.u_lb, d.u_ub, k < n_);
      setup_eq(s.eq_x, s.beq_x, s, kX, d.x_lb, d.x_ub, k > 0);
      s.eq_g.setZero();
      s.beq_g.setZero();
      for (int j = 0; j < NG; ++j) {
        if (d.soft[static_cast<size_t>(j)] || !(d.g_lb(j) == d.g_ub(j)) || !std::isfinite(d.g_lb(j)))
          continue;
        s.eq_g(j) = Scalar(1);
        s.beq_g(j) = d.g_lb(j);
        s.on[0](kG + j) = s.on[1](kG + j) = Scalar(0);
        s.bnd[0](kG + j) = s.bnd[1](kG + j) = Scalar(0);
        s.on[0](kS + j) = s.on[1](kS + j) = Scalar(0);
      }
      for (int j = 0; j < NG; ++j) {
        Scalar n2 = d.C.row(j).squaredNorm();
        if (k < n_) n2 += d.D.row(j).squaredNorm();
        s.rho_g(j) = n2 > Scalar(0) ? opt_.alm_rho / n2 : opt_.alm_rho;
      }
      s.nu_u.setZero();
      s.nu_x.setZero();
      s.nu_g.setZero();
      s.dnu_u.setZero();
      s.dnu_x.setZero();
      s.dnu_g.setZero();
      s.c_u.setZero();
      s.c_x.setZero();
      s.c_g.setZero();
      if (guess != nullptr) {
        const auto kk = static_cast<size_t>(k);
        if (k < n_) s.nu_u = s.eq_u.cwiseProduct(guess->lam_u_ub[kk] - guess->lam_u_lb[kk]);
        s.nu_x = s.eq_x.cwiseProduct(guess->lam_x_ub[kk] - guess->lam_x_lb[kk]);
        s.nu_g = s.eq_g.cwiseProduct(guess->lam_g_ub[kk] - guess->lam_g_lb[kk]);
        if (!(s.nu_u.allFinite() && s.nu_x.allFinite() && s.nu_g.allFinite())) {
          s.nu_u.setZero();
          s.nu_x.setZero();
          s.nu_g.setZero();
        }
      }
    }
    sides_ = Scalar(0);
    for (const Stage& s : st_)
      for (int sd = 0; sd < 2; ++sd) sides_ += s.on[sd].sum();
    // Primal start: the guess's inputs (or zero), clipped to the bounds, and the states they
    // produce, so that every iterate satisfies the dynamics.
    st(0).x = x0;
    for (int k = 0; k < n_; ++k) {
      Stage& s = st(k);
      const auto& d = qp[k];
      const auto kk = static_cast<size_t>(k);
      s.u = guess != nullptr ? guess->u[kk] : Vec<Scalar, NU>::Zero();
      if (!s.u.allFinite()) s.u.setZero();
      for (int i = 0; i < NU; ++i) s.u(i) = std::min(std::max(s.u(i), d.u_lb(i)), d.u_ub(i));
      s.pi = (guess != nullptr && guess->pi[kk].allFinite()) ? guess->pi[kk] : VecX::Zero();
      st(k + 1).x = d.b;
      st(k + 1).x.noalias() += d.A.lazyProduct(s.x);
      st(k + 1).x.noalias() += d.B.lazyProduct(s.u);
    }
    st(n_).u.setZero();
    st(n_).pi.setZero();
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = qp[k];
      const auto kk = static_cast<size_t>(k);
      const bool g = guess != nullptr;
      for (int i = 0; i < NU; ++i) {
        start_side(s, 0, kU + i, s.u(i), g && k < n_ ? guess->lam_u_lb[kk](i) : none);
        start_side(s, 1, kU + i, -s.u(i), g && k < n_ ? guess->lam_u_ub[kk](i) : none);
      }
      for (int i = 0; i < NX; ++i) {
        start_side(s, 0, kX + i, s.x(i), g ? guess->lam_x_lb[kk](i) : none);
        start_side(s, 1, kX + i, -s.x(i), g ? guess->lam_x_ub[kk](i) : none);
      }
      if constexpr (NG > 0) {
        s.row.noalias() = d.C.lazyProduct(s.x);
        if (k < n_) s.row.noalias() += d.D.lazyProduct(s.u);
        for (int sd = 0; sd < 2; ++sd)
          for (int j = 0; j < NG; ++j) {
            const Scalar y = sd == 0 ? s.row(j) : -s.row(j);
            if (s.on[sd](kS + j) != Scalar(0)) {
              // Soft rows start with the slack that puts the row kTmin inside its bound.
              Scalar sl = std::max(s.bnd[sd](kG + j) - y, Scalar(0)) + kTmin;
              if (g) {
                const Scalar gs = sd == 0 ? guess->s_lb[kk](j) : guess->s_ub[kk](j);
                if (std::isfinite(gs)) sl = std::max(sl, gs);
              }
              s.s[sd](j) = sl;
            }
            const Scalar lg = g ? (sd == 0 ? guess->lam_g_lb[kk](j) : guess->lam_g_ub[kk](j)) : none;
            start_side(s, sd, kG + j, y + s.s[sd](j), lg);
            start_side(s, sd, kS + j, s.s[sd](j), none);
            if (s.on[sd](kS + j) != Scalar(0)) {
              // Split the slack's cost gradient Z s + z between the row's and the slack bound's
              // multipliers, so that the slack equation starts satisfied (a large exact-penalty
              // weight z would otherwise block the first steps).
              const Scalar Z = sd == 0 ? d.Z_lb(j) : d.Z_ub(j);
              const Scalar z = sd == 0 ? d.z_lb(j) : d.z_ub(j);
              const Scalar half = Scalar(0.5) * (Z * s.s[sd](j) + z);
              Scalar& lam_g = s.lam[sd](kG + j);
              Scalar& lam_s = s.lam[sd](kS + j);
              if (half > std::max(lam_g, lam_s)) {
                lam_g = std::max(half, lam_g);
                lam_s = Z * s.s[sd](j) + z - lam_g;
                if (lam_s < opt_.ipm_mu0 / s.t[sd](kS + j)) lam_s = opt_.ipm_mu0 / s.t[sd](kS + j);
              }
            }
          }
      }
    }
  }

  // y of both sides of stage k (into y_[0], y_[1]) from v = (u, x, row) and the slacks.
  void side_values(int k, const Vec<Scalar, NU>& u, const VecX& x, const Vec<Scalar, NG>& row,
                   const Vec<Scalar, NG>* s) noexcept {
    for (int sd = 0; sd < 2; ++sd) {
      const Scalar sign = sd == 0 ? Scalar(1) : Scalar(-1);
      VecS& y = y_[sd];
      if (k < n_)
        y.template segment<NU>(kU) = sign * u;
      else
        y.template segment<NU>(kU).setZero();
      if (k > 0)
        y.template segment<NX>(kX) = sign * x;
      else
        y.template segment<NX>(kX).setZero();
      if constexpr (NG > 0) {
        y.template segment<NG>(kG) = sign * row + s[sd];
        y.template segment<NG>(kS) = s[sd];
      } else {
        (void)row, (void)s;
      }
    }
  }

  // Stationarity residuals (stored for the step), primal residuals, complementarity.
  Residuals residuals() noexcept {
    using std::abs;
    using std::max;
    const Problem& qp = *qp_;
    Residuals r;
    Scalar comp_sum(0);
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = qp[k];
      if constexpr (NG > 0) {
        s.row.noalias() = d.C.lazyProduct(s.x);
        if (k < n_) s.row.noalias() += d.D.lazyProduct(s.u);
        nu_g_ = s.lam[1].template segment<NG>(kG) - s.lam[0].template segment<NG>(kG) + s.nu_g;
        s.c_g = s.eq_g.cwiseProduct(s.row - s.beq_g);
        r.prim = max(r.prim, s.c_g.template lpNorm<Eigen::Infinity>());
      }
      side_values(k, s.u, s.x, s.row, s.s);
      for (int sd = 0; sd < 2; ++sd) {
        for (int i = 0; i < Stage::NS; ++i) {
          s.rp[sd](i) = s.on[sd](i) * ((y_[sd](i) - s.bnd[sd](i)) - s.t[sd](i));
          tl_[sd](i) = s.t[sd](i) * s.lam[sd](i);
        }
        r.prim = max(r.prim, s.rp[sd].template lpNorm<Eigen::Infinity>());
        r.comp = max(r.comp, tl_[sd].template lpNorm<Eigen::Infinity>());
        r.lam_max = max(r.lam_max, s.lam[sd].template lpNorm<Eigen::Infinity>());
      }
      // Rows, their slack bounds, inputs, states: the order in which the measure is summed.
      comp_sum += segment_sum<NG>(tl_[0], kG);
      comp_sum += segment_sum<NG>(tl_[1], kG);
      comp_sum += segment_sum<NG>(tl_[0], kS);
      comp_sum += segment_sum<NG>(tl_[1], kS);
      if (k < n_) {
        comp_sum += segment_sum<NU>(tl_[0], kU);
        comp_sum += segment_sum<NU>(tl_[1], kU);
      }
      if (k > 0) {
        comp_sum += segment_sum<NX>(tl_[0], kX);
        comp_sum += segment_sum<NX>(tl_[1], kX);
      }
      if constexpr (NG > 0) {
        for (int sd = 0; sd < 2; ++sd) {
          for (int j = 0; j < NG; ++j) {
            const Scalar Z = sd == 0 ? d.Z_lb(j) : d.Z_ub(j);
            const Scalar z = sd == 0 ? d.z_lb(j) : d.z_ub(j);
            const bool soft = s.on[sd](kS + j) != Scalar(0);
            s.rd_s[sd](j) = soft ? Z * s.s[sd](j) + z - s.lam[sd](kG + j) - s.lam[sd](kS + j) : Scalar(0);
            if (soft) r.lam_scale = max(r.lam_scale, z);
          }
          r.stat = max(r.stat, s.rd_s[sd].template lpNorm<Eigen::Infinity>());
        }
      }
      if (k < n_) {
        s.c_u = s.eq_u.cwiseProduct(s.u - s.beq_u);
        r.prim = max(r.prim, s.c_u.template lpNorm<Eigen::Infinity>());
        s.rd_u = d.r + s.lam[1].template segment<NU>(kU) - s.lam[0].template segment<NU>(kU) + s.nu_u;
        s.rd_u.noalias() += d.R.lazyProduct(s.u);
        s.rd_u.noalias() += d.S.lazyProduct(s.x);
        s.rd_u.noalias() += d.B.transpose().lazyProduct(s.pi);
        if constexpr (NG > 0) s.rd_u.noalias() += d.D.transpose().lazyProduct(nu_g_);
        r.stat = max(r.stat, s.rd_u.template lpNorm<Eigen::Infinity>());
        r.lam_scale = max(r.lam_scale, d.r.template lpNorm<Eigen::Infinity>());
      }
      if (k > 0) {
        s.c_x = s.eq_x.cwiseProduct(s.x - s.beq_x);
        r.prim = max(r.prim, s.c_x.template lpNorm<Eigen::Infinity>());
        s.rd_x = d.q + s.lam[1].template segment<NX>(kX) - s.lam[0].template segment<NX>(kX) + s.nu_x -
                 st(k - 1).pi;
        s.rd_x.noalias() += d.Q.lazyProduct(s.x);
        if (k < n_) {
          s.rd_x.noalias() += d.S.transpose().lazyProduct(s.u);
          s.rd_x.noalias() += d.A.transpose().lazyProduct(s.pi);
        }
        if constexpr (NG > 0) s.rd_x.noalias() += d.C.transpose().lazyProduct(nu_g_);
        r.stat = max(r.stat, s.rd_x.template lpNorm<Eigen::Infinity>());
        r.lam_scale = max(r.lam_scale, d.q.template lpNorm<Eigen::Infinity>());
      }
    }
    r.mu = sides_ > Scalar(0) ? comp_sum / sides_ : Scalar(0);
    r.finite = std::isfinite(r.stat) && std::isfinite(r.prim) && std::isfinite(r.comp) &&
               std::isfinite(r.lam_max);
    return r;
  }

  // Barrier weights of stage k into the Riccati stage (soft slacks eliminated).
  void set_weights(int k) noexcept {
    Stage& s = st(k);
    auto& r = rk_[k];
    const auto& d = (*qp_)[k];
    for (int sd = 0; sd < 2; ++sd)
      for (int i = 0; i < Stage::NS; ++i) s.w[sd](i) = s.on[sd](i) * (s.lam[sd](i) / s.t[sd](i));
    for (int i = 0; i < NU; ++i)
      r.diag_u(i) = (s.w[0](kU + i) + s.w[1](kU + i)) + opt_.alm_rho * s.eq_u(i);
    for (int i = 0; i < NX; ++i)
      r.diag_x(i) = (s.w[0](kX + i) + s.w[1](kX + i)) + opt_.alm_rho * s.eq_x(i);
    for (int j = 0; j < NG; ++j) {
      Scalar W = s.eq_g(j) * s.rho_g(j);
      for (int sd = 0; sd < 2; ++sd) {
        const Scalar w = s.w[sd](kG + j);
        if (s.on[sd](kS + j) != Scalar(0)) {
          const Scalar b = s.w[sd](kS + j) + (sd == 0 ? d.Z_lb(j) : d.Z_ub(j));
          s.den[sd](j) = w + b;
          W += w * b / s.den[sd](j);
        } else {
          W += w;
        }
      }
      r.w_g(j) = W;
    }
  }

  // Right-hand side of the Newton step: the LQ gradient is the stationarity residual minus
  // sigma * a * (rc - lam rp) / t per side, where rc = -t lam (predictor) or
  // -t lam + sigma mu - dt_aff dlam_aff (corrector).
  void set_rhs(int k, bool corrector, Scalar sigma_mu) noexcept {
    Stage& s = st(k);
    auto& r = rk_[k];
    for (int sd = 0; sd < 2; ++sd) {
      for (int i = 0; i < Stage::NS; ++i) s.rc[sd](i) = -(s.t[sd](i) * s.lam[sd](i));
      if (corrector)
        for (int i = 0; i < Stage::NS; ++i)
          s.rc[sd](i) += s.on[sd](i) * (sigma_mu - s.dt_aff[sd](i) * s.dlam_aff[sd](i));
    }
    // (rc - lam rp) / t, the "g" of each side.
    auto gsd = [&s](int sd, int i) {
      return (s.rc[sd](i) - s.lam[sd](i) * s.rp[sd](i)) / s.t[sd](i);
    };
    // Equalities: the eliminated dnu = rho (a'dz + c) adds rho c to the gradient.
    r.lin_u = s.rd_u + opt_.alm_rho * s.c_u;
    r.lin_x = s.rd_x + opt_.alm_rho * s.c_x;
    for (int i = 0; i < NU; ++i) r.lin_u(i) += -gsd(0, kU + i) + gsd(1, kU + i);
    for (int i = 0; i < NX; ++i) r.lin_x(i) += -gsd(0, kX + i) + gsd(1, kX + i);
    for (int j = 0; j < NG; ++j) {
      Scalar l = s.rho_g(j) * s.c_g(j);
      for (int sd = 0; sd < 2; ++sd) {
        const Scalar sign = sd == 0 ? Scalar(1) : Scalar(-1);
        Scalar g = gsd(sd, kG + j);
        if (s.on[sd](kS + j) != Scalar(0)) {
          // Eliminated slack: (Z + w + w_s) ds + w sigma dv = qs.
          s.qs[sd](j) = -s.rd_s[sd](j) + g + gsd(sd, kS + j);
          g -= s.w[sd](kG + j) * s.qs[sd](j) / s.den[sd](j);
        }
        l -= sign * g;
      }
      r.lin_g(j) = l;
    }
  }

  void compute_step(int k, bool affine) noexcept {
    Stage& s = st(k);
    const auto& r = rk_[k];
    const auto& d = (*qp_)[k];
    if (k < n_) s.dnu_u = opt_.alm_rho * s.eq_u.cwiseProduct(r.u + s.c_u);
    if (k > 0) s.dnu_x = opt_.alm_rho * s.eq_x.cwiseProduct(r.x + s.c_x);
    if constexpr (NG > 0) {
      s.drow.noalias() = d.C.lazyProduct(r.x);
      if (k < n_) s.drow.noalias() += d.D.lazyProduct(r.u);
      s.dnu_g = s.rho_g.cwiseProduct(s.eq_g.cwiseProduct(s.drow + s.c_g));
      for (int sd = 0; sd < 2; ++sd) {
        const Scalar sign = sd == 0 ? Scalar(1) : Scalar(-1);
        for (int j = 0; j < NG; ++j)
          s.ds[sd](j) = s.on[sd](kS + j) != Scalar(0)
                            ? (s.qs[sd](j) - s.w[sd](kG + j) * sign * s.drow(j)) / s.den[sd](j)
                            : Scalar(0);
      }
    }
    side_values(k, r.u, r.x, s.drow, s.ds);
    // dt = dy + rp,  dlam = (rc - lam dt) / t  (zero on absent sides).
    for (int sd = 0; sd < 2; ++sd) {
      for (int i = 0; i < Stage::NS; ++i) {
        s.dt[sd](i) = s.on[sd](i) * (y_[sd](i) + s.rp[sd](i));
        s.dlam[sd](i) = s.on[sd](i) * ((s.rc[sd](i) - s.lam[sd](i) * s.dt[sd](i)) / s.t[sd](i));
      }
      if (affine) {
        s.dt_aff[sd] = s.dt[sd];
        s.dlam_aff[sd] = s.dlam[sd];
      }
    }
  }

  // Largest alpha <= a_max keeping t and lam non-negative.
  Scalar step_length(Scalar a_max) const noexcept {
    Scalar a = a_max;
    for (const Stage& s : st_)
      for (int sd = 0; sd < 2; ++sd)
        for (int i = 0; i < Stage::NS; ++i) {
          if (s.dt[sd](i) < Scalar(0)) a = std::min(a, -s.t[sd](i) / s.dt[sd](i));
          if (s.dlam[sd](i) < Scalar(0)) a = std::min(a, -s.lam[sd](i) / s.dlam[sd](i));
        }
    return a;
  }

  Scalar complementarity_after(Scalar a) noexcept {
    Scalar sum(0);
    for (const Stage& s : st_) {
      for (int sd = 0; sd < 2; ++sd)
        for (int i = 0; i < Stage::NS; ++i)
          tl_[sd](i) = (s.t[sd](i) + a * s.dt[sd](i)) * (s.lam[sd](i) + a * s.dlam[sd](i));
      // Inputs, states, rows, slack bounds: the order in which the measure is summed.
      for (int sd = 0; sd < 2; ++sd) sum += segment_sum<NU>(tl_[sd], kU);
      for (int sd = 0; sd < 2; ++sd) sum += segment_sum<NX>(tl_[sd], kX);
      for (int sd = 0; sd < 2; ++sd) sum += segment_sum<NG>(tl_[sd], kG);
      for (int sd = 0; sd < 2; ++sd) sum += segment_sum<NG>(tl_[sd], kS);
    }
    return sides_ > Scalar(0) ? sum / sides_ : Scalar(0);
  }

  void take_step(int k, Scalar a) noexcept {
    Stage& s = st(k);
    const auto& r = rk_[k];
    // Present sides stay strictly positive (rounding); absent ones stay at t=1, lam=0.
    for (int sd = 0; sd < 2; ++sd)
      for (int i = 0; i < Stage::NS; ++i) {
        s.t[sd](i) = std::max(s.t[sd](i) + a * s.dt[sd](i), std::numeric_limits<Scalar>::min());
        s.lam[sd](i) = std::max(s.lam[sd](i) + a * s.dlam[sd](i), Scalar(0));
      }
    if (k > 0) s.x += a * r.x;
    if (k < n_) {
      s.u += a * r.u;
      s.pi += a * r.pi;
    }
    for (int sd = 0; sd < 2; ++sd) s.s[sd] += a * s.ds[sd];
    s.nu_u += a * s.dnu_u;
    s.nu_x += a * s.dnu_x;
    s.nu_g += a * s.dnu_g;
  }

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
  std::vector<Stage> st_;
  const Problem* qp_ = nullptr;
  Vec<Scalar, NG> nu_g_;
  Scalar sides_ = Scalar(0);  // present one-sided constraints (fixed by initialize())
  VecS y_[2], tl_[2];  // scratch: side values or steps, and complementarity products
};

}  // namespace gust::mpc
