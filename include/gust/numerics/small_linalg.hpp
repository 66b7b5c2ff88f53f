// Small dense factorisations for the vehicle model and the mixer (N ≤ a dozen rotors): LU with
// partial pivoting and its solve, the pivots of a diagonally pivoted LDLᵀ (a rank check), the
// eigenvalues of a symmetric 3×3 matrix (principal moments of inertia), and an orthonormal
// null-space basis by Householder reflections. Plain loops on fixed-size matrices: the same
// algorithms as Eigen's PartialPivLU, LDLT, SelfAdjointEigenSolver::computeDirect and
// HouseholderQR, at a small fraction of their compile cost. Allocation- and exception-free.
#pragma once

#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Core>

#include "gust/core/types.hpp"

namespace gust {

/// In-place LU factorisation with partial pivoting, P A = L U (L unit lower, U upper, both
/// stored in A); perm[i] is the row swapped into row i at step i. Returns the smallest |U_ii|
/// (0 or NaN: singular).
template <typename Scalar, int N>
Scalar lu_in_place(Mat<Scalar, N, N>& A, int (&perm)[N]) noexcept {
  Scalar min_pivot = std::numeric_limits<Scalar>::infinity();
  for (int k = 0; k < N; ++k) {
    int p = k;
    Scalar best = std::abs(A(k, k));
    for (int i = k + 1; i < N; ++i)
      if (std::abs(A(i, k)) > best) {
        best = std::abs(A(i, k));
        p = i;
      }
    perm[k] = p;
    if (p != k)
      for (int j = 0; j < N; ++j) {
        const Scalar t = A(k, j);
        A(k, j) = A(p, j);
        A(p, j) = t;
      }
    if (!(best > Scalar(0))) return best == best ? Scalar(0) : best;  // singular or NaN
    if (best < min_pivot) min_pivot = best;
    const Scalar inv = Scalar(1) / A(k, k);
    for (int i = k + 1; i < N; ++i) A(i, k) *= inv;
    for (int j = k + 1; j < N; ++j) {
      const Scalar f = A(k, j);
      for (int i = k + 1; i < N; ++i) A(i, j) -= A(i, k) * f;
    }
  }
  return min_pivot;
}

/// Solves A X = B in place (B ← X) from the factors of lu_in_place.
template <typename Scalar, int N, int K>
void lu_solve_in_place(const Mat<Scalar, N, N>& LU, const int (&perm)[N], Mat<Scalar, N, K>& B) noexcept {
  for (int k = 0; k < N; ++k)
    if (perm[k] != k)
      for (int c = 0; c < K; ++c) {
        const Scalar t = B(k, c);
        B(k, c) = B(perm[k], c);
        B(perm[k], c) = t;
      }
  for (int c = 0; c < K; ++c) {
    for (int i = 0; i < N; ++i) {
      Scalar s = B(i, c);
      for (int k = 0; k < i; ++k) s -= LU(i, k) * B(k, c);
      B(i, c) = s;
    }
    for (int i = N - 1; i >= 0; --i) {
      Scalar s = B(i, c);
      for (int k = i + 1; k < N; ++k) s -= LU(i, k) * B(k, c);
      B(i, c) = s / LU(i, i);
    }
  }
}

/// |D| of the LDLᵀ factorisation of a symmetric matrix with diagonal pivoting (the largest
/// remaining diagonal entry first, as Eigen's LDLT): a pivot near zero relative to the largest
/// means A is (numerically) rank deficient.
template <typename Scalar, int N>
Vec<Scalar, N> ldlt_pivots(Mat<Scalar, N, N> A) noexcept {
  Vec<Scalar, N> d;
  for (int k = 0; k < N; ++k) {
    int p = k;
    for (int i = k + 1; i < N; ++i)
      if (std::abs(A(i, i)) > std::abs(A(p, p))) p = i;
    if (p != k) {
      for (int j = 0; j < N; ++j) {
        const Scalar t = A(k, j);
        A(k, j) = A(p, j);
        A(p, j) = t;
      }
      for (int i = 0; i < N; ++i) {
        const Scalar t = A(i, k);
        A(i, k) = A(i, p);
        A(i, p) = t;
      }
    }
    const Scalar dk = A(k, k);
    d(k) = std::abs(dk);
    if (dk == Scalar(0)) continue;
    for (int j = k + 1; j < N; ++j)
      for (int i = k + 1; i < N; ++i) A(i, j) -= A(i, k) * A(k, j) / dk;
  }
  return d;
}

/// Eigenvalues of a symmetric 3×3 matrix in ascending order (the trigonometric closed form,
/// Smith 1961, on the matrix shifted and scaled to unit size). Accurate to a few ε of the
/// largest eigenvalue when they are well separated, to ~√ε when two (nearly) coincide.
template <typename Scalar>
Vec3<Scalar> symmetric_eigenvalues(const Mat3<Scalar>& A) noexcept {
  const Scalar scale = A.cwiseAbs().maxCoeff();
  if (!(scale > Scalar(0))) return Vec3<Scalar>::Zero();
  const Mat3<Scalar> B = A / scale;
  const Scalar q = B.trace() / Scalar(3);
  const Scalar p1 = B(0, 1) * B(0, 1) + B(0, 2) * B(0, 2) + B(1, 2) * B(1, 2);
  const Scalar p2 = (B(0, 0) - q) * (B(0, 0) - q) + (B(1, 1) - q) * (B(1, 1) - q) +
                    (B(2, 2) - q) * (B(2, 2) - q) + Scalar(2) * p1;
  Vec3<Scalar> l;
  if (!(p2 > Scalar(0))) {
    l.setConstant(q);
  } else {
    const Scalar p = std::sqrt(p2 / Scalar(6));
    const Mat3<Scalar> C = (B - q * Mat3<Scalar>::Identity()) / p;
    Scalar r = C.determinant() / Scalar(2);
    r = r < Scalar(-1) ? Scalar(-1) : (r > Scalar(1) ? Scalar(1) : r);
    const Scalar phi = std::acos(r) / Scalar(3);
    const Scalar two_pi_3 = Scalar(2.0943951023931954923);
    l(2) = q + Scalar(2) * p * std::cos(phi);
    l(0) = q + Scalar(2) * p * std::cos(phi + two_pi_3);
    l(1) = Scalar(3) * q - l(0) - l(2);
  }
  if (l(0) > l(1)) std::swap(l(0), l(1));
  if (l(1) > l(2)) std::swap(l(1), l(2));
  if (l(0) > l(1)) std::swap(l(0), l(1));
  return l * scale;
}

/// Rows of an orthonormal basis of the null space of a full-row-rank K×N matrix A (N > K):
/// the last N − K columns of Q in the Householder QR factorisation Aᵀ = Q R.
template <typename Scalar, int K, int N>
Mat<Scalar, N - K, N> null_space_rows(const Mat<Scalar, K, N>& A) noexcept {
  static_assert(N > K, "a null space needs more columns than rows");
  Mat<Scalar, N, K> R = A.transpose();
  Mat<Scalar, N, K> V = Mat<Scalar, N, K>::Zero();  // Householder vectors v_k (v_k(k) = 1)
  Scalar tau[K];
  for (int k = 0; k < K; ++k) {
    Scalar tail = Scalar(0);
    for (int i = k + 1; i < N; ++i) tail += R(i, k) * R(i, k);
    const Scalar c0 = R(k, k);
    V(k, k) = Scalar(1);
    if (!(tail > std::numeric_limits<Scalar>::min())) {
      tau[k] = Scalar(0);
      continue;
    }
    Scalar beta = std::sqrt(c0 * c0 + tail);
    if (c0 >= Scalar(0)) beta = -beta;
    for (int i = k + 1; i < N; ++i) V(i, k) = R(i, k) / (c0 - beta);
    tau[k] = (beta - c0) / beta;
    // R ← H_k R on the remaining columns.
    for (int j = k; j < K; ++j) {
      Scalar s = Scalar(0);
      for (int i = k; i < N; ++i) s += V(i, k) * R(i, j);
      for (int i = k; i < N; ++i) R(i, j) -= tau[k] * V(i, k) * s;
    }
  }
  // Q = H_0 H_1 … H_{K−1}; only its last N − K columns are needed.
  Mat<Scalar, N, N - K> Q = Mat<Scalar, N, N - K>::Zero();
  for (int c = 0; c < N - K; ++c) Q(K + c, c) = Scalar(1);
  for (int k = K - 1; k >= 0; --k)
    for (int c = 0; c < N - K; ++c) {
      Scalar s = Scalar(0);
      for (int i = k; i < N; ++i) s += V(i, k) * Q(i, c);
      for (int i = k; i < N; ++i) Q(i, c) -= tau[k] * V(i, k) * s;
    }
  return Q.transpose();
}

}  // namespace gust
