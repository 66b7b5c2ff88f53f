// Small dense kernels of the MPC (gust::mpc::detail, not public API): an unpivoted Cholesky
// factorisation with its two triangular solves, and exact symmetrisation, written as plain
// loops over fixed sizes. They serve the Riccati recursion of the QP and the terminal-weight
// DARE, which share them so that neither instantiates Eigen's blocked LLT/TRSM machinery for
// 3 x 3 systems.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "gust/core/types.hpp"

namespace gust::mpc::detail {

/// In-place lower Cholesky factor of a small SPD matrix (upper part left untouched); false
/// when a pivot is not positive and finite.
template <typename Scalar, int N>
bool cholesky_in_place(Mat<Scalar, N, N>& L) noexcept {
  for (int j = 0; j < N; ++j) {
    Scalar d = L(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > Scalar(0)) || !std::isfinite(d)) return false;
    const Scalar ljj = std::sqrt(d);
    L(j, j) = ljj;
    const Scalar inv = Scalar(1) / ljj;
    for (int i = j + 1; i < N; ++i) {
      Scalar v = L(i, j);
      for (int k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
      L(i, j) = v * inv;
    }
  }
  return true;
}

/// Solves L Y = X in place (X has N rows).
template <typename Scalar, int N, typename Derived>
void forward_subst(const Mat<Scalar, N, N>& L, Eigen::MatrixBase<Derived>& X) noexcept {
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < i; ++k) X.row(i) -= L(i, k) * X.row(k);
    X.row(i) *= Scalar(1) / L(i, i);
  }
}

/// Solves L' Y = X in place.
template <typename Scalar, int N, typename Derived>
void backward_subst(const Mat<Scalar, N, N>& L, Eigen::MatrixBase<Derived>& X) noexcept {
  for (int i = N - 1; i >= 0; --i) {
    for (int k = i + 1; k < N; ++k) X.row(i) -= L(k, i) * X.row(k);
    X.row(i) *= Scalar(1) / L(i, i);
  }
}

/// Replaces P by (P + P') / 2, exactly symmetric.
template <typename Scalar, int N>
void symmetrize(Mat<Scalar, N, N>& P) noexcept {
  for (int j = 0; j < N; ++j)
    for (int i = j + 1; i < N; ++i) {
      const Scalar v = Scalar(0.5) * (P(i, j) + P(j, i));
      P(i, j) = v;
      P(j, i) = v;
    }
}

}  // namespace gust::mpc::detail
