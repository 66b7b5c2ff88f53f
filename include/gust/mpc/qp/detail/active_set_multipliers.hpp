// ActiveSetQp (active_set.hpp): the method of multipliers' outer update lam <- psi'(a)
// (Hestenes 1969, Powell 1969; in the form of QPALM, Hermans et al. 2022) and the
// iterative refinement of the final Newton point. Out-of-class definitions of ActiveSetQp's
// members; include active_set.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "gust/mpc/qp/active_set.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
inline void ActiveSetQp<Scalar, NX, NU, NG>::penalty_multipliers() noexcept {
  const Scalar rho = opt_.alm_rho;
  for (int k = 0; k <= n_; ++k) {
    Stage& s = st(k);
    const auto& d = (*qp_)[k];
    const auto& r = rk_[k];
    for (int sd = 0; sd < 2; ++sd) {
      for (int i = 0; i < NU; ++i) {
        const int m = k < n_ ? s.cu.regime[sd][static_cast<size_t>(i)] : 0;
        s.cu.lam_new[sd](i) =
            m ? Piece::slope(m, Piece::violation(sd, r.u(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho), rho, 0, 0)
              : Scalar(0);
      }
      for (int i = 0; i < NX; ++i) {
        const int m = s.cx.regime[sd][static_cast<size_t>(i)];
        s.cx.lam_new[sd](i) =
            m ? Piece::slope(m, Piece::violation(sd, r.x(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho), rho, 0, 0)
              : Scalar(0);
      }
      for (int j = 0; j < NG; ++j) {
        const int m = s.cg.regime[sd][static_cast<size_t>(j)];
        const Scalar rj = s.rho_g(j);
        const Scalar Z = row_Z(d, j, sd), z = row_z(d, j, sd);
        Scalar lam(0), sl(0);
        if (m) {
          const Scalar a = Piece::violation(sd, s.row(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj);
          lam = Piece::slope(m, a, rj, Z, z);
          if (m == 2) {
            sl = (rj * a - z) / (rj + Z);
            if (!std::isfinite(sl)) {  // rho a overflowed: the same slack, rearranged
              sl = (a - z / rj) * (rj / (rj + Z));
              slack_overflow_ = slack_overflow_ || !std::isfinite(sl);
            }
          }
        }
        s.cg.lam_new[sd](j) = lam;
        s.slack[sd](j) = sl;
      }
    }
  }
}

template <typename Scalar, int NX, int NU, int NG>
inline Scalar ActiveSetQp<Scalar, NX, NU, NG>::update_multipliers() noexcept {
  using std::abs;
  Scalar res(0);
  const Scalar ratio = opt_.tol_ineq / opt_.tol_comp;
  // e is a held side's constraint residual |bound - y|; the part of it within the rounding
  // floor of y and the bound (rounding_floor.hpp) is not a violation: in float a bound of 10
  // is only resolved to 1e-6, which a multiplier of 1e3 would turn into a complementarity
  // error of 1e-3. The floor costs only the sides above the tolerance.
  const Scalar tol = opt_.tol_ineq;
  auto upd = [&res, ratio, tol](auto& c, Scalar rho_or_zero, const Vec<Scalar, NG>* rho_g, const auto& y,
                                const auto& lb, const auto& ub) {
    for (int sd = 0; sd < 2; ++sd) {
      for (int i = 0; i < c.lam[sd].size(); ++i) {
        const Scalar rh = rho_g != nullptr ? (*rho_g)(i) : rho_or_zero;
        const Scalar e = abs(c.lam_new[sd](i) - c.lam[sd](i)) / rh;
        const Scalar w = std::max(Scalar(1), ratio * c.lam_new[sd](i));
        Scalar m = e * w;
        if (m > tol) m = beyond_rounding_floor<Scalar, NX, NU, NG>(e, abs(y(i)) + abs(sd == 0 ? lb(i) : ub(i))) * w;
        res = finite(m) ? std::max(res, m) : std::numeric_limits<Scalar>::quiet_NaN();
        if (!finite(res)) return;
      }
      c.lam[sd] = c.lam_new[sd];
    }
  };
  for (int k = 0; k <= n_; ++k) {
    Stage& s = st(k);
    if (!s.has_alm) continue;
    const auto& d = (*qp_)[k];
    const auto& r = rk_[k];
    upd(s.cu, opt_.alm_rho, nullptr, r.u, d.u_lb, d.u_ub);
    upd(s.cx, opt_.alm_rho, nullptr, r.x, d.x_lb, d.x_ub);
    upd(s.cg, Scalar(0), &s.rho_g, s.row, d.g_lb, d.g_ub);
    if (!finite(res)) return res;
  }
  return res;
}

// The stationarity residual of the last refine() sweep (in lin_u, lin_x) against its rounding
// floor, component by component (rounding_floor.hpp): the largest excess.
template <typename Scalar, int NX, int NU, int NG>
inline Scalar ActiveSetQp<Scalar, NX, NU, NG>::stationarity_excess() const noexcept {
  const Problem& qp = *qp_;
  Scalar excess = -std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k <= n_; ++k) {
    const Stage& s = st(k);
    const auto& r = rk_[k];
    const Vec<Scalar, NU> lu = s.cu.lam_new[0].cwiseAbs() + s.cu.lam_new[1].cwiseAbs();
    const VecX lx = s.cx.lam_new[0].cwiseAbs() + s.cx.lam_new[1].cwiseAbs();
    const Vec<Scalar, NG> lg = s.cg.lam_new[0].cwiseAbs() + s.cg.lam_new[1].cwiseAbs();
    const VecX& pi_prev = k > 0 ? rk_[k - 1].pi : r.pi;
    excess = std::max(excess, gust::mpc::stationarity_excess(qp[k], k < n_, k > 0, r.x, r.u, pi_prev, r.pi, lu, lx,
                                                             lg, r.lin_u, r.lin_x));
  }
  return excess;
}

// Iterative refinement of the final Newton point. The held sides carry the penalty weight
// rho in the Riccati factorization, which costs about log10(rho) digits: the point's
// stationarity residual (with its own multipliers psi'(a)) can then sit at 1e-10..1e-8,
// above tight tolerances. A correction step solves the same (already factorized) Newton
// system with that residual as the gradient, in delta form, and moves the multipliers along
// their pieces (lam += psi'' da, slack += rho da / (rho + Z)), which keeps every piece's
// relation exact; the regimes are those of the converged working set. Returns false when
// the residual stays above tol_stat after max_refinement corrections. The residual sweep
// itself is the stationarity check, so a kOk from the active-set method is never above
// tol_stat. It writes the Riccati gradients (prepare() rewrites them).
template <typename Scalar, int NX, int NU, int NG>
inline bool ActiveSetQp<Scalar, NX, NU, NG>::refine(QpStats<Scalar>& stats) noexcept {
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
    // Out of corrections: a residual at the rounding floor of its own terms is as stationary
    // as the precision allows (rounding_floor.hpp; in float, with large multipliers).
    if (it >= opt_.max_refinement) {
      const Scalar excess = stationarity_excess();
#ifdef GUST_QP_DEBUG
      std::printf("AS refinement: stationarity %.3e, above its rounding floor by %.3e\n", double(res),
                  double(excess));
#endif
      return excess <= opt_.tol_stat;
    }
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
          c.lam_new[sd](i) += Piece::weight(m, rh, Z) * da;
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
            s.cg.lam_new[sd](j) += Piece::weight(m, rj, Z) * da;
            if (m == 2) {
              Scalar step = rj * da / (rj + Z);
              if (!std::isfinite(step)) step = da * (rj / (rj + Z));  // rho da overflowed
              s.slack[sd](j) += step;
              slack_overflow_ = slack_overflow_ || !std::isfinite(s.slack[sd](j));
            }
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

}  // namespace gust::mpc
