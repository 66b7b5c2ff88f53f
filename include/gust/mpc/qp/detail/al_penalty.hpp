// The augmented-Lagrangian penalty term of the active-set QP (active_set.hpp) for one
// one-sided constraint, and the per-stage storage of its working set. With a multiplier
// estimate lam >= 0 and a penalty rho, a constraint y >= bound (y = v or -v) contributes
//     psi(a) = min_{s >= 0}  z s + Z s^2 / 2 + rho/2 max(0, a - s)^2,   a = bound - y + lam/rho,
// (s = 0 for hard constraints), a convex piecewise quadratic whose pieces are the regimes
// free, held and violated (soft rows only; the slack eliminated in closed form). Hermans,
// Themelis & Patrinos, "QPALM", Math. Program. Comput. 2022.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "gust/core/types.hpp"

namespace gust::mpc::detail {

/// One-sided constraints (side 0: lower, y = v; side 1: upper, y = -v) on an M-vector.
template <typename Scalar, int M>
struct AlSides {
  std::array<std::int8_t, M> regime[2]{};  ///< 0 free, 1 held, 2 violated (soft rows).
  Vec<Scalar, M> lam[2];                   ///< Multiplier estimates (>= 0).
  Vec<Scalar, M> lam_new[2];               ///< Multipliers of the current Newton point.
  AlSides() {
    for (int sd = 0; sd < 2; ++sd) {
      lam[sd].setZero();
      lam_new[sd].setZero();
    }
  }
};

template <typename Scalar, int NX, int NU, int NG>
struct ActiveSetStage {
  AlSides<Scalar, NU> cu;
  AlSides<Scalar, NX> cx;
  AlSides<Scalar, NG> cg;
  Vec<Scalar, NG> slack[2];                         ///< Slacks of violated soft row sides.
  Vec<Scalar, NG> rho_g = Vec<Scalar, NG>::Zero();  ///< Row penalties (rho / |row|^2).
  Vec<Scalar, NG> row = Vec<Scalar, NG>::Zero();    ///< Row values at the Newton point.
  Vec<Scalar, NG> row_cur = Vec<Scalar, NG>::Zero();
  Vec<Scalar, NX> x_cur = Vec<Scalar, NX>::Zero();  ///< Line-search iterate.
  Vec<Scalar, NU> u_cur = Vec<Scalar, NU>::Zero();
  Vec<Scalar, NX> pi_cur = Vec<Scalar, NX>::Zero();  ///< Refinement: the point being corrected.
  bool changed = false;  ///< Regimes changed in this iteration (refactorize this stage).
  bool has_alm = false;  ///< Some side is not free (its gradient depends on lam).
  ActiveSetStage() {
    slack[0].setZero();
    slack[1].setZero();
  }
};

/// The pieces of psi (static functions of a struct, so that integer literals need no casts).
template <typename Scalar>
struct AlPiece {
  // a = bound - y + lam / rho with y = v (lower side) or -v (upper side); +-inf bounds give
  // -inf (never active).
  static Scalar violation(int sd, Scalar v, Scalar lb, Scalar ub, Scalar lam, Scalar rho) noexcept {
    if (sd == 0) return std::isfinite(lb) ? lb - v + lam / rho : -std::numeric_limits<Scalar>::infinity();
    return std::isfinite(ub) ? v - ub + lam / rho : -std::numeric_limits<Scalar>::infinity();
  }

  // Piece of psi at a (ties resolved towards the direction da of a line search).
  static int exact_regime(Scalar a, bool soft, Scalar z, Scalar rho, Scalar da = 0) noexcept {
    if (a < Scalar(0) || (a == Scalar(0) && da <= Scalar(0))) return 0;
    if (!soft) return 1;
    const Scalar e = rho * a - z;
    return (e > Scalar(0) || (e == Scalar(0) && da > Scalar(0))) ? 2 : 1;
  }

  // Weight (psi'') and derivative psi'(a) of a piece.
  static Scalar weight(int m, Scalar rho, Scalar Z) noexcept {
    return m == 0 ? Scalar(0) : (m == 1 ? rho : rho * Z / (rho + Z));
  }
  static Scalar slope(int m, Scalar a, Scalar rho, Scalar Z, Scalar z) noexcept {
    return m == 0 ? Scalar(0) : (m == 1 ? rho * a : rho * (Z * a + z) / (rho + Z));
  }
};

}  // namespace gust::mpc::detail
