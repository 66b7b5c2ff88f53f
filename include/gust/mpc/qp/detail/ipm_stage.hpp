// The interior point QP's (interior_point.hpp) per-stage storage: every one-sided constraint
// of a stage (inputs, states, rows, slack bounds) in one vector per quantity, so that the
// elementwise updates are plain loops (one Eigen expression type per update and kind of
// constraint was most of what a controller's file made the compiler instantiate for this
// fallback solver), and the setup of a stage's sides from its bounds.
#pragma once

#include <cmath>

#include "gust/core/types.hpp"

namespace gust::mpc::detail {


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


// Sides of the bounds lb <= v <= ub of the M entries from `off`.
template <typename Scalar, int NX, int NU, int NG, int M>
inline void ipm_setup_bounds(IpmStage<Scalar, NX, NU, NG>& s, int off, const Vec<Scalar, M>& lb,
                             const Vec<Scalar, M>& ub, bool present) noexcept {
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
template <typename Scalar, int NX, int NU, int NG, int M>
inline void ipm_setup_eq(Vec<Scalar, M>& eq, Vec<Scalar, M>& beq, IpmStage<Scalar, NX, NU, NG>& s, int off,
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

}  // namespace gust::mpc::detail
