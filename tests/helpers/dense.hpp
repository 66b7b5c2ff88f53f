// Dense reference arithmetic for tests, as plain loops: an 18×18 Eigen product instantiates
// Eigen's blocked GEMM, which costs a test file seconds of compile time per product type under
// the sanitizers, for a reference that runs once.
#pragma once

#include <Eigen/Core>

namespace gust_test {

/// A B for fixed-size matrices.
template <int R, int K, int C>
Eigen::Matrix<double, R, C> product(const Eigen::Matrix<double, R, K>& A, const Eigen::Matrix<double, K, C>& B) {
  Eigen::Matrix<double, R, C> out;
  for (int c = 0; c < C; ++c)
    for (int r = 0; r < R; ++r) {
      double s = 0.0;
      for (int k = 0; k < K; ++k) s += A(r, k) * B(k, c);
      out(r, c) = s;
    }
  return out;
}

/// A M Aᵀ for fixed-size matrices.
template <int R, int K>
Eigen::Matrix<double, R, R> congruence(const Eigen::Matrix<double, R, K>& A, const Eigen::Matrix<double, K, K>& M) {
  const Eigen::Matrix<double, K, R> At = A.transpose();
  return product<R, K, R>(product<R, K, K>(A, M), At);
}

}  // namespace gust_test
