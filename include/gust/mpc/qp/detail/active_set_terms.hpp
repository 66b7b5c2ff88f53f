// ActiveSetQp (active_set.hpp): how the working set enters the Riccati recursion (each
// side's penalty piece as a Hessian weight and a gradient term, al_penalty.hpp), and the test
// that decides when the working set has settled. Out-of-class definitions of ActiveSetQp's
// members; include active_set.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "gust/mpc/qp/active_set.hpp"

namespace gust::mpc {

template <typename Scalar, int NX, int NU, int NG>
inline void ActiveSetQp<Scalar, NX, NU, NG>::sanitize(int k) noexcept {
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

template <typename Scalar, int NX, int NU, int NG>
inline void ActiveSetQp<Scalar, NX, NU, NG>::apply_hessian(int k) noexcept {
  Stage& s = st(k);
  auto& r = rk_[k];
  const auto& d = (*qp_)[k];
  const Scalar rho = opt_.alm_rho;
  bool alm = false;
  for (int i = 0; i < NU; ++i) {
    const int m0 = s.cu.regime[0][static_cast<size_t>(i)], m1 = s.cu.regime[1][static_cast<size_t>(i)];
    r.diag_u(i) = Piece::weight(m0, rho, 0) + Piece::weight(m1, rho, 0);
    alm = alm || m0 || m1;
  }
  for (int i = 0; i < NX; ++i) {
    const int m0 = s.cx.regime[0][static_cast<size_t>(i)], m1 = s.cx.regime[1][static_cast<size_t>(i)];
    r.diag_x(i) = Piece::weight(m0, rho, 0) + Piece::weight(m1, rho, 0);
    alm = alm || m0 || m1;
  }
  for (int j = 0; j < NG; ++j) {
    Scalar w(0);
    for (int sd = 0; sd < 2; ++sd) {
      const int m = s.cg.regime[sd][static_cast<size_t>(j)];
      w += Piece::weight(m, s.rho_g(j), row_Z(d, j, sd));
      alm = alm || m;
    }
    r.w_g(j) = w;
  }
  s.has_alm = alm;
}

template <typename Scalar, int NX, int NU, int NG>
inline void ActiveSetQp<Scalar, NX, NU, NG>::apply_linear(int k) noexcept {
  Stage& s = st(k);
  auto& r = rk_[k];
  const auto& d = (*qp_)[k];
  const Scalar rho = opt_.alm_rho;
  auto lin = [](int m, int sd, Scalar lb, Scalar ub, Scalar lam, Scalar rh, Scalar Z, Scalar z) {
    if (m == 0) return Scalar(0);
    const Scalar c = (sd == 0 ? lb : -ub) + lam / rh;
    const Scalar l = Piece::slope(m, c, rh, Z, z);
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

template <typename Scalar, int NX, int NU, int NG>
inline void ActiveSetQp<Scalar, NX, NU, NG>::compute_rows() noexcept {
  if constexpr (NG > 0) {
    for (int k = 0; k <= n_; ++k) {
      Stage& s = st(k);
      const auto& d = (*qp_)[k];
      s.row.noalias() = d.C.lazyProduct(rk_[k].x);
      if (k < n_) s.row.noalias() += d.D.lazyProduct(rk_[k].u);
    }
  }
}

template <typename Scalar, int NX, int NU, int NG>
inline int ActiveSetQp<Scalar, NX, NU, NG>::significant_regime(int m, Scalar a, bool soft, Scalar Z, Scalar z,
                                                               Scalar rho) const noexcept {
  const int e = Piece::exact_regime(a, soft, z, rho);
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

template <typename Scalar, int NX, int NU, int NG>
inline bool ActiveSetQp<Scalar, NX, NU, NG>::significant_change() const noexcept {
  const Scalar rho = opt_.alm_rho;
  for (int k = 0; k <= n_; ++k) {
    const Stage& s = st(k);
    const auto& d = (*qp_)[k];
    const auto& r = rk_[k];
    for (int sd = 0; sd < 2; ++sd) {
      if (k < n_)
        for (int i = 0; i < NU; ++i) {
          const int m = s.cu.regime[sd][static_cast<size_t>(i)];
          const Scalar a = Piece::violation(sd, r.u(i), d.u_lb(i), d.u_ub(i), s.cu.lam[sd](i), rho);
          if (significant_regime(m, a, false, 0, 0, rho) != m) return true;
        }
      if (k > 0)
        for (int i = 0; i < NX; ++i) {
          const int m = s.cx.regime[sd][static_cast<size_t>(i)];
          const Scalar a = Piece::violation(sd, r.x(i), d.x_lb(i), d.x_ub(i), s.cx.lam[sd](i), rho);
          if (significant_regime(m, a, false, 0, 0, rho) != m) return true;
        }
      for (int j = 0; j < NG; ++j) {
        const int m = s.cg.regime[sd][static_cast<size_t>(j)];
        const Scalar rj = s.rho_g(j);
        const Scalar a = Piece::violation(sd, s.row(j), d.g_lb(j), d.g_ub(j), s.cg.lam[sd](j), rj);
        if (significant_regime(m, a, d.soft[static_cast<size_t>(j)], row_Z(d, j, sd),
                               row_z(d, j, sd), rj) != m)
          return true;
      }
    }
  }
  return false;
}


}  // namespace gust::mpc
