// Tests of gust/numerics: integrator orders, numerical Jacobians, covariance health.
#include <catch2/catch.hpp>

#include <cmath>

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

  Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt;
  REQUIRE(gust::checked_llt(P, llt) == gust::Status::kOk);
  Eigen::Matrix<double, 6, 6> N = P;
  N(2, 2) = -1.0;
  REQUIRE(gust::checked_llt(N, llt) == gust::Status::kNotPositiveDefinite);
  REQUIRE_FALSE(gust::is_symmetric_positive_definite(N));
  N = P;
  N(1, 4) = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(gust::checked_llt(N, llt) == gust::Status::kNanInput);
  Eigen::Matrix<double, 6, 6> Z = Eigen::Matrix<double, 6, 6>::Zero();
  REQUIRE(gust::checked_llt(Z, llt) == gust::Status::kNotPositiveDefinite);
}

TEST_CASE("numerics compiles for float", "[numerics]") {
  Eigen::Matrix3f P = Eigen::Matrix3f::Identity();
  gust::symmetrize(P);
  Eigen::LLT<Eigen::Matrix3f> llt;
  REQUIRE(gust::checked_llt(P, llt) == gust::Status::kOk);
  const auto f = [](const Eigen::Vector3f& x) -> Eigen::Vector3f { return -x; };
  const Eigen::Vector3f x = gust::rk4_step(f, Eigen::Vector3f(1, 2, 3), 0.01f);
  REQUIRE(x(0) == Approx(std::exp(-0.01f)).epsilon(1e-5));
  REQUIRE(rel_error(gust::numerical_jacobian(f, x), -Eigen::Matrix3f::Identity()) < 1e-3);
}
