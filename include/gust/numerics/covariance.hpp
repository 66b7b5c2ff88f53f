// Covariance health for the Kalman filters (the PX4 EKF2 practice): explicit symmetrisation,
// variance floors after a measurement update, variance caps after prediction, and a checked
// Cholesky factorisation that reports loss of positive definiteness as a Status instead of
// producing NaNs. All fixed-size and allocation-free.
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "gust/core/status.hpp"

namespace gust {

/// P ← (P + Pᵀ)/2, in place (upper and lower triangles averaged).
template <typename Derived>
void symmetrize(Eigen::MatrixBase<Derived>& P) {
  const Eigen::Index n = P.rows();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const auto m = (P(i, j) + P(j, i)) / 2;
      P(i, j) = m;
      P(j, i) = m;
    }
}

/// Raises every diagonal entry to at least floor_i (keeps the filter from becoming
/// over-confident through rounding); returns true when something was raised.
template <typename DerivedP, typename DerivedF>
bool apply_variance_floor(Eigen::MatrixBase<DerivedP>& P, const Eigen::MatrixBase<DerivedF>& floor) {
  bool raised = false;
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if (!(P(i, i) >= floor(i))) {  // also catches NaN
      P(i, i) = floor(i);
      raised = true;
    }
  return raised;
}

/// Caps the variances at cap_i, scaling the row and column of a capped state so the
/// correlation structure (and positive definiteness) is preserved; returns true if capped.
template <typename DerivedP, typename DerivedC>
bool apply_variance_cap(Eigen::MatrixBase<DerivedP>& P, const Eigen::MatrixBase<DerivedC>& cap) {
  bool capped = false;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    if (P(i, i) > cap(i)) {
      using std::sqrt;
      const auto s = sqrt(cap(i) / P(i, i));
      P.row(i) *= s;
      P.col(i) *= s;
      capped = true;
    }
  }
  return capped;
}

/// Cholesky factorisation with a status: kNotPositiveDefinite when P is not (numerically)
/// symmetric positive definite, kNanInput when P holds NaN/Inf.
template <typename MatrixType>
Status checked_llt(const MatrixType& P, Eigen::LLT<MatrixType>& llt) {
  if (!P.allFinite()) return Status::kNanInput;
  llt.compute(P);
  if (llt.info() != Eigen::Success) return Status::kNotPositiveDefinite;
  // LLT only reads the lower triangle and succeeds on tiny negative pivots rounded to zero;
  // insist on a strictly positive, finite factor.
  const auto& L = llt.matrixLLT();
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if (!(L(i, i) > 0) || !std::isfinite(static_cast<double>(L(i, i))))
      return Status::kNotPositiveDefinite;
  return Status::kOk;
}

/// True when P is finite, symmetric to a relative tolerance and positive definite.
template <typename MatrixType>
bool is_symmetric_positive_definite(const MatrixType& P,
                                    typename MatrixType::Scalar rel_sym_tol = 1e-9) {
  if (!P.allFinite()) return false;
  const auto scale = P.cwiseAbs().maxCoeff();
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > rel_sym_tol * (scale > 0 ? scale : 1))
    return false;
  Eigen::LLT<MatrixType> llt;
  return checked_llt(P, llt) == Status::kOk;
}

}  // namespace gust
