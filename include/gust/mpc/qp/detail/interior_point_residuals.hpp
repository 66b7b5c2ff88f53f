// InteriorPointQp (interior_point.hpp): the side values y of an iterate and its KKT
// residuals (stationarity, primal, complementarity), the termination and infeasibility
// tests' measures. Out-of-class definitions of InteriorPointQp's members; include
// interior_point.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/mpc/qp/interior_point.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
inline void InteriorPointQp<Scalar, NX, NU, NG>::side_values(int k, const Vec<Scalar, NU>& u, const VecX& x,
                                                             const Vec<Scalar, NG>& row,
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

template <typename Scalar, int NX, int NU, int NG>
inline auto InteriorPointQp<Scalar, NX, NU, NG>::residuals() noexcept -> Residuals {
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

// The stationarity residuals of the last residuals() call (rd_u, rd_x, rd_s) against their
// rounding floors, component by component: the largest excess (rounding_floor.hpp).
template <typename Scalar, int NX, int NU, int NG>
inline Scalar InteriorPointQp<Scalar, NX, NU, NG>::stationarity_excess() const noexcept {
  using std::abs;
  const Problem& qp = *qp_;
  constexpr Scalar kUlps = stationarity_floor<Scalar, NX, NU, NG>(Scalar(1));
  Scalar excess = -std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k <= n_; ++k) {
    const Stage& s = st(k);
    const auto& d = qp[k];
    const Vec<Scalar, NU> lu = s.lam[0].template segment<NU>(kU).cwiseAbs() +
                               s.lam[1].template segment<NU>(kU).cwiseAbs() + s.nu_u.cwiseAbs();
    const VecX lx = s.lam[0].template segment<NX>(kX).cwiseAbs() + s.lam[1].template segment<NX>(kX).cwiseAbs() +
                    s.nu_x.cwiseAbs();
    Vec<Scalar, NG> lg;
    if constexpr (NG > 0) {
      lg = s.lam[0].template segment<NG>(kG).cwiseAbs() + s.lam[1].template segment<NG>(kG).cwiseAbs() +
           s.nu_g.cwiseAbs();
      for (int sd = 0; sd < 2; ++sd)
        for (int j = 0; j < NG; ++j) {
          const Scalar Z = sd == 0 ? d.Z_lb(j) : d.Z_ub(j), z = sd == 0 ? d.z_lb(j) : d.z_ub(j);
          const Scalar t = abs(Z * s.s[sd](j)) + abs(z) + abs(s.lam[sd](kG + j)) + abs(s.lam[sd](kS + j));
          excess = std::max(excess, abs(s.rd_s[sd](j)) - kUlps * t);
        }
    }
    const VecX& pi_prev = k > 0 ? st(k - 1).pi : s.pi;
    excess = std::max(excess, gust::mpc::stationarity_excess(d, k < n_, k > 0, s.x, s.u, pi_prev, s.pi, lu, lx, lg,
                                                             s.rd_u, s.rd_x));
  }
  return excess;
}

}  // namespace gust::mpc
