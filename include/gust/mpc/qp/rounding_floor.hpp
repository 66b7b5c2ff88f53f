// The rounding floor of the QP's stationarity residual: the part of it that no solver, no
// refinement, can remove in the working precision. A residual component is a sum of terms
// (cost gradient, Hessian times the point, transposed dynamics times the costates, multipliers);
// evaluating it, and rounding the point it is evaluated at, leaves an error of a few units of
// roundoff times the sum of the terms' magnitudes (the dot-product error bound, Higham,
// "Accuracy and Stability of Numerical Algorithms", 2nd ed., §3.1). In double it sits far below
// any practical tolerance; in float it does not: multipliers of 1e3 (a soft constraint's
// penalty) put it near 1e-4, the default absolute tolerance. The solvers' stationarity tests
// accept a residual whose every component is within tol_stat of its own floor, and compute
// the floors only when the absolute test fails, so a solve that meets tol_stat pays nothing.
#pragma once

#include <algorithm>
#include <limits>

#include "gust/core/types.hpp"

namespace gust::mpc {

/// Units of roundoff the stationarity floor allows per unit of term magnitude: the residual's
/// own evaluation error (up to NX + NU + NG + 4 terms per component) plus that of the rounded
/// point, with a margin.
template <int NX, int NU, int NG>
constexpr int kStationarityFloorUlps = 2 * (NX + NU + NG + 4);

/// The floor for term magnitude `scale`.
template <typename Scalar, int NX, int NU, int NG>
constexpr Scalar stationarity_floor(Scalar scale) noexcept {
  return Scalar(kStationarityFloorUlps<NX, NU, NG>) * std::numeric_limits<Scalar>::epsilon() * scale;
}

/// The part of a nonnegative residual r beyond the rounding floor of terms of total magnitude
/// `terms` (0 when within it; NaN stays NaN).
template <typename Scalar, int NX, int NU, int NG>
Scalar beyond_rounding_floor(Scalar r, Scalar terms) noexcept {
  const Scalar f = stationarity_floor<Scalar, NX, NU, NG>(terms);
  return r > f ? r - f : (r == r ? Scalar(0) : r);
}

/// Stage k's stationarity residuals (conventions in solution.hpp) g_u (when has_u) and g_x
/// (when has_x, k >= 1) against their rounding floors, component by component: the largest
/// |g_i| - floor_i. The caller accepts the point when this is within tol_stat.
/// abs_lu, abs_lx, abs_lg: |upper| + |lower| bound or row multiplier, per component;
/// pi_prev is pi_{k-1}.
template <class Stage, class VX, class VU, class VG>
auto stationarity_excess(const Stage& d, bool has_u, bool has_x, const VX& x, const VU& u, const VX& pi_prev,
                         const VX& pi, const VU& abs_lu, const VX& abs_lx, const VG& abs_lg, const VU& g_u,
                         const VX& g_x) noexcept {
  using Scalar = typename VX::Scalar;
  constexpr int NXc = VX::SizeAtCompileTime, NUc = VU::SizeAtCompileTime, NGc = VG::SizeAtCompileTime;
  constexpr Scalar kUlps = stationarity_floor<Scalar, NXc, NUc, NGc>(Scalar(1));
  Scalar excess = -std::numeric_limits<Scalar>::infinity();
  const VX ax = x.cwiseAbs();
  if (has_u) {
    VU t = d.r.cwiseAbs() + abs_lu;
    t.noalias() += d.R.cwiseAbs().lazyProduct(u.cwiseAbs());
    t.noalias() += d.S.cwiseAbs().lazyProduct(ax);
    t.noalias() += d.B.cwiseAbs().transpose().lazyProduct(pi.cwiseAbs());
    if constexpr (NGc > 0) t.noalias() += d.D.cwiseAbs().transpose().lazyProduct(abs_lg);
    excess = std::max(excess, (g_u.cwiseAbs() - kUlps * t).maxCoeff());
  }
  if (has_x) {
    VX t = d.q.cwiseAbs() + abs_lx + pi_prev.cwiseAbs();
    t.noalias() += d.Q.cwiseAbs().lazyProduct(ax);
    if (has_u) {
      t.noalias() += d.S.cwiseAbs().transpose().lazyProduct(u.cwiseAbs());
      t.noalias() += d.A.cwiseAbs().transpose().lazyProduct(pi.cwiseAbs());
    }
    if constexpr (NGc > 0) t.noalias() += d.C.cwiseAbs().transpose().lazyProduct(abs_lg);
    excess = std::max(excess, (g_x.cwiseAbs() - kUlps * t).maxCoeff());
  }
  (void)abs_lg;
  return excess;
}

}  // namespace gust::mpc
