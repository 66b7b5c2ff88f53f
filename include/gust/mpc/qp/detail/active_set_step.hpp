// ActiveSetQp (active_set.hpp), the step between working sets: the exact line search on the
// augmented Lagrangian along the segment to the Newton point (its quadratic cost and every
// penalty side's breakpoints, minimised by detail/breakpoint_line_search.hpp), the step, and
// the regimes at the new iterate, which choose the next working set. Out-of-class
// definitions of ActiveSetQp's members; include active_set.hpp.
#pragma once

#include <cstdint>
#include <limits>

#include "gust/mpc/qp/active_set.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
inline Scalar ActiveSetQp<Scalar, NX, NU, NG>::line_search() noexcept {
  const Problem& qp = *qp_;
  const Scalar rho = opt_.alm_rho;
  Scalar g(0), h(0);  // phi'(0) and phi''(0+)
  ls_.start();
  auto side = [&](Scalar a0, Scalar da, bool soft, Scalar Z, Scalar z, Scalar rh) {
    if (!finite(a0) || da == Scalar(0)) {
      if (finite(a0)) g += Piece::slope(Piece::exact_regime(a0, soft, z, rh), a0, rh, Z, z) * da;
      return;
    }
    const int m = Piece::exact_regime(a0, soft, z, rh, da);
    g += Piece::slope(m, a0, rh, Z, z) * da;
    h += Piece::weight(m, rh, Z) * da * da;
    // Breakpoints ahead (t > 0) and the weight change when crossing them.
    auto brk = [&](Scalar a_b, int m_before, int m_after) {
      const Scalar t = (a_b - a0) / da;
      if (t > Scalar(0)) ls_.push(t, (Piece::weight(m_after, rh, Z) - Piece::weight(m_before, rh, Z)) * da * da);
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
          side(Piece::violation(sd, s.u_cur(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho),
                 sg * du_(i), false, 0, 0, rho);
      if (k > 0)
        for (int i = 0; i < NX; ++i)
          side(Piece::violation(sd, s.x_cur(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho),
                 sg * dx_(i), false, 0, 0, rho);
      for (int j = 0; j < NG; ++j) {
        const Scalar rj = s.rho_g(j);
        side(Piece::violation(sd, s.row_cur(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj),
             sg * (s.row(j) - s.row_cur(j)), d.soft[static_cast<size_t>(j)], row_Z(d, j, sd),
             row_z(d, j, sd), rj);
      }
    }
  }
  return ls_.minimize(g, h);
}

template <typename Scalar, int NX, int NU, int NG>
inline void ActiveSetQp<Scalar, NX, NU, NG>::take_step(Scalar t) noexcept {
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

template <typename Scalar, int NX, int NU, int NG>
inline int ActiveSetQp<Scalar, NX, NU, NG>::regimes_at_current() noexcept {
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
              Piece::exact_regime(Piece::violation(sd, s.u_cur(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho),
                           false, 0, rho, sg * (r.u(i) - s.u_cur(i))));
      if (k > 0)
        for (int i = 0; i < NX; ++i)
          upd(s.cx.regime[sd][static_cast<size_t>(i)],
              Piece::exact_regime(Piece::violation(sd, s.x_cur(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho),
                           false, 0, rho, sg * (r.x(i) - s.x_cur(i))));
      for (int j = 0; j < NG; ++j) {
        const Scalar rj = s.rho_g(j);
        upd(s.cg.regime[sd][static_cast<size_t>(j)],
            Piece::exact_regime(Piece::violation(sd, s.row_cur(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj),
                         d.soft[static_cast<size_t>(j)], row_z(d, j, sd), rj,
                         sg * (s.row(j) - s.row_cur(j))));
      }
    }
    s.changed = changed;
    if (changed) k_changed = k;
  }
  return k_changed;
}

}  // namespace gust::mpc
