// Tests of gust/numerics: integrator orders, numerical Jacobians, covariance health.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <algorithm>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "gust/numerics.hpp"
#include "helpers/random.hpp"

using gust_test::rel_error;

TEST_CASE("RK4 is fourth order and Euler first order", "[numerics]") {
  // Harmonic oscillator x'' = −x: exact solution (cos t, −sin t).
  const auto f = [](const Eigen::Vector2d& x) { return Eigen::Vector2d(x(1), -x(0)); };
  auto run = [&](double dt, bool rk4) {
    Eigen::Vector2d x(1, 0);
    const int n = static_cast<int>(std::lround(2.0 / dt));
    for (int i = 0; i < n; ++i) x = rk4 ? gust::rk4_step(f, x, dt) : gust::euler_step(f, x, dt);
    return (x - Eigen::Vector2d(std::cos(2.0), -std::sin(2.0))).norm();
  };
  const double r_rk4 = run(0.02, true) / run(0.01, true);
  const double r_eul = run(0.002, false) / run(0.001, false);
  REQUIRE(r_rk4 == Approx(16.0).epsilon(0.05));
  REQUIRE(r_eul == Approx(2.0).epsilon(0.05));

  // The projected variant keeps a unit vector on the sphere.
  const auto g = [](const Eigen::Vector2d& x) { return Eigen::Vector2d(-x(1), x(0)); };
  Eigen::Vector2d u(1, 0);
  for (int i = 0; i < 1000; ++i)
    u = gust::rk4_step(g, u, 0.1, [](const Eigen::Vector2d& v) -> Eigen::Vector2d { return v.normalized(); });
  REQUIRE(u.norm() == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("numerical Jacobian matches an analytic one", "[numerics]") {
  gust_test::Rng rng(11);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d x = rng.vec<3>(-10, 10);
    const auto f = [](const Eigen::Vector3d& v) {
      return Eigen::Vector2d(std::sin(v(0)) * v(1), v(2) * v(2) * std::exp(0.1 * v(0)));
    };
    Eigen::Matrix<double, 2, 3> J;
    J << std::cos(x(0)) * x(1), std::sin(x(0)), 0, 0.1 * x(2) * x(2) * std::exp(0.1 * x(0)), 0,
        2 * x(2) * std::exp(0.1 * x(0));
    REQUIRE(rel_error(gust::numerical_jacobian(f, x), J) < 1e-7);
  }
}

TEST_CASE("covariance health helpers", "[numerics]") {
  gust_test::Rng rng(12);
  Eigen::Matrix<double, 6, 6> P = rng.spd<6>(0.01, 100);
  Eigen::Matrix<double, 6, 6> A = P;
  A(0, 3) += 1e-3;
  gust::symmetrize(A);
  REQUIRE((A - A.transpose()).cwiseAbs().maxCoeff() == 0.0);
  REQUIRE(gust::is_symmetric_positive_definite(P));

  Eigen::Matrix<double, 6, 1> floor = Eigen::Matrix<double, 6, 1>::Constant(0.5);
  Eigen::Matrix<double, 6, 6> F = P;
  gust::apply_variance_floor(F, floor);
  REQUIRE(F.diagonal().minCoeff() >= 0.5);
  REQUIRE(gust::is_symmetric_positive_definite(F));

  Eigen::Matrix<double, 6, 1> cap = Eigen::Matrix<double, 6, 1>::Constant(1.0);
  Eigen::Matrix<double, 6, 6> C = P;
  gust::apply_variance_cap(C, cap);
  REQUIRE(C.diagonal().maxCoeff() <= 1.0 + 1e-12);
  REQUIRE(gust::is_symmetric_positive_definite(C));
  // Correlations are preserved by the cap.
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      REQUIRE(C(i, j) / std::sqrt(C(i, i) * C(j, j)) ==
              Approx(P(i, j) / std::sqrt(P(i, i) * P(j, j))).margin(1e-12));

  Eigen::Matrix<double, 6, 6> L;
  REQUIRE(gust::checked_cholesky(P, L) == gust::Status::kOk);
  Eigen::Matrix<double, 6, 6> N = P;
  N(2, 2) = -1.0;
  REQUIRE(gust::checked_cholesky(N, L) == gust::Status::kNotPositiveDefinite);
  REQUIRE_FALSE(gust::is_symmetric_positive_definite(N));
  N = P;
  N(1, 4) = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(gust::checked_cholesky(N, L) == gust::Status::kNanInput);
  Eigen::Matrix<double, 6, 6> Z = Eigen::Matrix<double, 6, 6>::Zero();
  REQUIRE(gust::checked_cholesky(Z, L) == gust::Status::kNotPositiveDefinite);
}

namespace {
// References by plain loops: Eigen's dynamic-size products and decompositions would cost this
// file minutes of compile time under the sanitizers.
template <int N, int K>
double max_abs_diff_lower_of_product(const Eigen::Matrix<double, N, K>& L, int m,
                                     const Eigen::Matrix<double, N, N>& P, double alpha,
                                     const Eigen::Matrix<double, N, N>& A) {
  double worst = 0.0;
  for (int j = 0; j < N; ++j)
    for (int i = j; i < N; ++i) {
      double s = P(i, j);
      for (int k = 0; k < m; ++k) s += alpha * L(i, k) * L(j, k);
      worst = std::max(worst, std::abs(A(i, j) - s) / (1.0 + std::abs(s)));
    }
  return worst;
}

template <int N>
void check_cholesky(gust_test::Rng& rng) {
  using M = Eigen::Matrix<double, N, N>;
  for (int t = 0; t < 20; ++t) {
    const M P = rng.spd<N>(1e-3, 10);
    M A = P;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < j; ++i) A(i, j) = 7.0;  // the strict upper triangle must be left alone
    REQUIRE(gust::cholesky_in_place(A));
    M L = M::Zero();
    for (int j = 0; j < N; ++j)
      for (int i = j; i < N; ++i) L(i, j) = A(i, j);
    INFO("N = " << N << ", trial " << t);
    for (int j = 0; j < N; ++j) {
      REQUIRE(L(j, j) > 0.0);
      for (int i = 0; i < j; ++i) REQUIRE(A(i, j) == 7.0);
    }
    // L Lᵀ = P on the lower triangle.
    REQUIRE(max_abs_diff_lower_of_product<N, N>(L, N, M::Zero(), 1.0, P) <= 1e-12 * 10.0);
    Eigen::Matrix<double, N, 1> b, x;
    for (int i = 0; i < N; ++i) b(i) = std::sin(1.0 + i);
    x = b;
    gust::cholesky_solve_in_place(A, x);
    for (int i = 0; i < N; ++i) {
      double r = -b(i);
      for (int k = 0; k < N; ++k) r += P(i, k) * x(k);
      REQUIRE(std::abs(r) <= 1e-9);
    }
  }
  if constexpr (N > 1) {
    // Not positive definite in its last pivot only: the last coordinate copies the first.
    M P = rng.spd<N>(1e-3, 10);
    for (int i = 0; i < N; ++i) P(i, N - 1) = P(N - 1, i) = P(i, 0);
    P(N - 1, N - 1) = P(0, 0);
    M A = P;
    REQUIRE_FALSE(gust::cholesky_in_place(A, gust::kPdRelativeTolerance<double>));
  }
}

template <int N, int K>
void check_rank_update(gust_test::Rng& rng) {
  using M = Eigen::Matrix<double, N, N>;
  for (int m = 0; m <= K; ++m) {
    const M P = rng.spd<N>(1e-3, 10);
    Eigen::Matrix<double, N, K> U;
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < N; ++i) U(i, k) = std::cos(0.3 * i + 1.7 * k + m);
    M A = P;
    gust::lower_rank_update(A, U, m, -0.25);
    INFO("N = " << N << ", K = " << K << ", m = " << m);
    REQUIRE(max_abs_diff_lower_of_product<N, K>(U, m, P, -0.25, A) <= 1e-13);
  }
}
}  // namespace

TEST_CASE("plain-loop Cholesky and rank updates at every size the filters use", "[numerics]") {
  gust_test::Rng rng(21);
  check_cholesky<1>(rng);
  check_cholesky<3>(rng);
  check_cholesky<5>(rng);
  check_cholesky<6>(rng);
  check_cholesky<12>(rng);
  check_cholesky<13>(rng);
  check_cholesky<18>(rng);
  check_rank_update<18, 3>(rng);
  check_rank_update<18, 1>(rng);
  check_rank_update<18, 12>(rng);
  check_rank_update<12, 6>(rng);
  check_rank_update<7, 4>(rng);
  check_rank_update<18, 36>(rng);
}

TEST_CASE("small dense factorisations", "[numerics]") {
  for (int t = 0; t < 30; ++t) {
    Eigen::Matrix<double, 6, 6> A;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) A(i, j) = std::sin(1.0 + 0.7 * i + 1.3 * j + t);
    A(0, 0) = 0.0;  // forces a row swap
    Eigen::Matrix<double, 6, 6> LU = A;
    int perm[6];
    REQUIRE(gust::lu_in_place(LU, perm) > 0.0);
    Eigen::Matrix<double, 6, 2> B, X;
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 6; ++i) B(i, j) = std::cos(i + 2.0 * j + t);
    X = B;
    gust::lu_solve_in_place(LU, perm, X);
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 6; ++i) {
        double r = -B(i, j);
        for (int k = 0; k < 6; ++k) r += A(i, k) * X(k, j);
        REQUIRE(std::abs(r) <= 1e-9 * (1.0 + X.cwiseAbs().maxCoeff()));
      }
  }
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  int perm4[4];
  REQUIRE_FALSE(gust::lu_in_place(S, perm4) > 0.0);
  // Eigenvalues of Q diag(l) Qᵀ for random rotations Q: the sorted l, also for repeated ones.
  for (int t = 0; t < 30; ++t) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(1.0 + t, std::sin(t), std::cos(2.0 * t), 0.3).normalized();
    const Eigen::Matrix3d Q = q.toRotationMatrix();
    const Eigen::Vector3d l(0.004 + 0.001 * (t % 3), 0.004, 0.009 + 0.002 * t);
    const Eigen::Matrix3d D = l.asDiagonal();
    const Eigen::Matrix3d J = Q * D * Q.transpose();
    Eigen::Vector3d ref = l;
    std::sort(ref.data(), ref.data() + 3);
    // Near-repeated eigenvalues make the closed form lose half the digits (√ε relative).
    REQUIRE((gust::symmetric_eigenvalues(J) - ref).cwiseAbs().maxCoeff() <= 1e-7 * ref.maxCoeff());
  }
  REQUIRE(gust::symmetric_eigenvalues(Eigen::Matrix3d(2.0 * Eigen::Matrix3d::Identity())).isApprox(Eigen::Vector3d::Constant(2.0)));
  // LDLᵀ pivots: their product is the determinant; a rank-deficient Gram matrix has a ~0 pivot.
  Eigen::Matrix<double, 4, 6> R;
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 4; ++i) R(i, j) = (i == j ? 2.0 : 0.0) + 0.3 * std::sin(2.0 + 1.1 * i + 0.37 * j * j);
  const Eigen::Matrix4d G = R * R.transpose();
  const Eigen::Vector4d d = gust::ldlt_pivots(G);
  REQUIRE(d.prod() == Approx(G.determinant()).epsilon(1e-10));
  R.row(3) = R.row(0) + R.row(1);
  const Eigen::Vector4d d0 = gust::ldlt_pivots(Eigen::Matrix4d(R * R.transpose()));
  REQUIRE(d0.minCoeff() < 1e-12 * d0.maxCoeff());
  // Null space: orthonormal rows, orthogonal to the rows of A.
  const Eigen::Matrix<double, 2, 6> Zn = gust::null_space_rows(Eigen::Matrix<double, 4, 6>(R.topRows<3>().replicate<2, 1>().topRows<4>() + Eigen::Matrix<double, 4, 6>::Identity()));
  const Eigen::Matrix<double, 4, 6> A = R.topRows<3>().replicate<2, 1>().topRows<4>() + Eigen::Matrix<double, 4, 6>::Identity();
  REQUIRE((Zn * Zn.transpose() - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff() < 1e-13);
  REQUIRE((A * Zn.transpose()).cwiseAbs().maxCoeff() < 1e-13);
}

TEST_CASE("numerics compiles for float", "[numerics]") {
  Eigen::Matrix3f P = Eigen::Matrix3f::Identity();
  gust::symmetrize(P);
  Eigen::Matrix3f L;
  REQUIRE(gust::checked_cholesky(P, L) == gust::Status::kOk);
  const auto f = [](const Eigen::Vector3f& x) -> Eigen::Vector3f { return -x; };
  const Eigen::Vector3f x = gust::rk4_step(f, Eigen::Vector3f(1, 2, 3), 0.01f);
  REQUIRE(x(0) == Approx(std::exp(-0.01f)).epsilon(1e-5));
  REQUIRE(rel_error(gust::numerical_jacobian(f, x), -Eigen::Matrix3f::Identity()) < 1e-3);
}
