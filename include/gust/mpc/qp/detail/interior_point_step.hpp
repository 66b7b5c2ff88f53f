// InteriorPointQp (interior_point.hpp): one Mehrotra predictor-corrector step. The Newton
// step on the perturbed KKT conditions is an LQ problem whose Hessian gains the stage-local
// barrier weights w = lam / t; the slacks of soft rows are eliminated stage-locally before the
// recursion (a soft side with weight w on y = +-r + s and w_s + Z on s leaves the weight
// w (w_s + Z) / (w + w_s + Z) on r; ds is recovered after the sweep). Steps are in delta form
// (new multipliers are never differences of barrier-weighted values, which would lose
// ~log10(w) digits near the solution), and every iterate satisfies the dynamics. Equalities
// add the proximal weight rho (step equation a'dz - dnu / rho = -(a'z - b)). Out-of-class
// definitions of InteriorPointQp's members; include interior_point.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "gust/mpc/qp/interior_point.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
inline void InteriorPointQp<Scalar, NX, NU, NG>::set_weights(int k) noexcept {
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

template <typename Scalar, int NX, int NU, int NG>
inline void InteriorPointQp<Scalar, NX, NU, NG>::set_rhs(int k, bool corrector, Scalar sigma_mu) noexcept {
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

template <typename Scalar, int NX, int NU, int NG>
inline void InteriorPointQp<Scalar, NX, NU, NG>::compute_step(int k, bool affine) noexcept {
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

template <typename Scalar, int NX, int NU, int NG>
inline Scalar InteriorPointQp<Scalar, NX, NU, NG>::step_length(Scalar a_max) const noexcept {
  Scalar a = a_max;
  for (const Stage& s : st_)
    for (int sd = 0; sd < 2; ++sd)
      for (int i = 0; i < Stage::NS; ++i) {
        if (s.dt[sd](i) < Scalar(0)) a = std::min(a, -s.t[sd](i) / s.dt[sd](i));
        if (s.dlam[sd](i) < Scalar(0)) a = std::min(a, -s.lam[sd](i) / s.dlam[sd](i));
      }
  return a;
}

template <typename Scalar, int NX, int NU, int NG>
inline Scalar InteriorPointQp<Scalar, NX, NU, NG>::complementarity_after(Scalar a) noexcept {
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

template <typename Scalar, int NX, int NU, int NG>
inline void InteriorPointQp<Scalar, NX, NU, NG>::take_step(int k, Scalar a) noexcept {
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

}  // namespace gust::mpc
