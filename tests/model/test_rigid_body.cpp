// Tests of gust/model/rigid_body.hpp: analytic Jacobians of the Euler-angle form against
// central differences at ≥ 200 random states (roll/pitch up to ±80°), agreement of the Euler
// and quaternion forms, free fall, and conservation of angular momentum under RK4.
#include <catch2/catch.hpp>

#include <cmath>

#include "gust/geometry.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/numerics/numerical_jacobian.hpp"
#include "helpers/random.hpp"

using gust_test::rel_error;

namespace {
gust::RigidBody<double> make_body() {
  gust::RigidBody<double>::Params p;
  p.mass = 0.7;
  p.inertia << 0.007, 0.0001, -0.0002, 0.0001, 0.0075, 0.0003, -0.0002, 0.0003, 0.012;
  return gust::RigidBody<double>(p);
}

Eigen::Matrix<double, 12, 1> random_state(gust_test::Rng& rng) {
  Eigen::Matrix<double, 12, 1> x;
  x << rng.vec<3>(-5, 5), rng.vec<3>(-3, 3), rng.uniform(-80, 80) * M_PI / 180,
      rng.uniform(-80, 80) * M_PI / 180, rng.uniform(-M_PI, M_PI), rng.vec<3>(-4, 4);
  return x;
}

gust::Wrench<double> random_wrench(gust_test::Rng& rng) {
  gust::Wrench<double> w;
  w.thrust = rng.uniform(0, 20);
  w.eta_prop_B = rng.vec<3>(-0.5, 0.5);
  w.f_ext_W = rng.vec<3>(-3, 3);
  w.eta_ext_B = rng.vec<3>(-0.2, 0.2);
  return w;
}
}  // namespace

TEST_CASE("Euler-form rigid-body Jacobians match central differences", "[model][jacobian]") {
  const auto body = make_body();
  gust_test::Rng rng(21);
  for (int i = 0; i < 300; ++i) {
    const auto x = random_state(rng);
    const auto w = random_wrench(rng);
    Eigen::Matrix<double, 12, 12> J_x;
    Eigen::Matrix<double, 12, 4> J_u;
    Eigen::Matrix<double, 12, 6> J_d;
    body.euler_jacobians(x, w, &J_x, &J_u, &J_d);

    const auto Jn_x = gust::numerical_jacobian(
        [&](const Eigen::Matrix<double, 12, 1>& xx) { return body.euler_derivative(xx, w); }, x);
    const auto Jn_u = gust::numerical_jacobian(
        [&](const Eigen::Vector4d& u) {
          auto ww = w;
          ww.thrust = u(0);
          ww.eta_prop_B = u.tail<3>();
          return body.euler_derivative(x, ww);
        },
        Eigen::Vector4d(w.thrust, w.eta_prop_B(0), w.eta_prop_B(1), w.eta_prop_B(2)));
    Eigen::Matrix<double, 6, 1> d0;
    d0 << w.f_ext_W, w.eta_ext_B;
    const auto Jn_d = gust::numerical_jacobian(
        [&](const Eigen::Matrix<double, 6, 1>& d) {
          auto ww = w;
          ww.f_ext_W = d.head<3>();
          ww.eta_ext_B = d.tail<3>();
          return body.euler_derivative(x, ww);
        },
        d0);
    INFO("sample " << i);
    REQUIRE(rel_error(J_x, Jn_x) < 1e-6);
    REQUIRE(rel_error(J_u, Jn_u) < 1e-6);
    REQUIRE(rel_error(J_d, Jn_d) < 1e-6);
  }
}

TEST_CASE("Euler and quaternion forms agree", "[model]") {
  const auto body = make_body();
  gust_test::Rng rng(22);
  for (int i = 0; i < 200; ++i) {
    const auto x = random_state(rng);
    const auto w = random_wrench(rng);
    gust::RigidBodyState<double> s;
    s.p_W = x.segment<3>(0);
    s.v_W = x.segment<3>(3);
    s.q_W_B = gust::quaternion_from_euler(x.segment<3>(6));
    s.omega_B = x.segment<3>(9);
    const auto dq = body.quaternion_derivative(s, w);
    const auto de = body.euler_derivative(x, w);
    REQUIRE(rel_error(dq.segment<3>(0), de.segment<3>(0)) < 1e-12);
    REQUIRE(rel_error(dq.segment<3>(3), de.segment<3>(3)) < 1e-12);
    REQUIRE(rel_error(dq.segment<3>(10), de.segment<3>(9)) < 1e-12);
    // The attitude rates describe the same motion: q(e + h ė) ≈ q + h q̇.
    const double h = 1e-7;
    const Eigen::Quaterniond qe = gust::quaternion_from_euler(Eigen::Vector3d(x.segment<3>(6) + h * de.segment<3>(6)));
    Eigen::Quaterniond qq;
    qq.coeffs() = s.q_W_B.coeffs() + h * dq.segment<4>(6);
    REQUIRE(gust::rotation_distance(qe, qq.normalized()) < 1e-11);
  }
}

TEST_CASE("free fall matches g t^2 / 2", "[model]") {
  const auto body = make_body();
  gust::RigidBodyState<double> s;
  s.p_W = Eigen::Vector3d(1, 2, 100);
  const gust::Wrench<double> w;  // no thrust, no disturbance
  const double dt = 1e-3;
  for (int i = 0; i < 3000; ++i) s = body.step_rk4(s, w, dt);
  REQUIRE(s.p_W.z() == Approx(100 - 0.5 * 9.81 * 9.0).epsilon(1e-12));
  REQUIRE(s.v_W.z() == Approx(-9.81 * 3.0).epsilon(1e-12));
  REQUIRE(s.p_W.x() == 1.0);
}

TEST_CASE("torque-free rotation conserves angular momentum and energy", "[model]") {
  const auto body = make_body();
  gust::RigidBodyState<double> s;
  s.q_W_B = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  s.omega_B = Eigen::Vector3d(2.0, -1.0, 3.0);  // tumbling about all three axes
  const gust::Wrench<double> w;
  const auto L = [&](const gust::RigidBodyState<double>& st) {
    return Eigen::Vector3d(st.q_W_B * (body.inertia() * st.omega_B));
  };
  const auto E = [&](const gust::RigidBodyState<double>& st) {
    return 0.5 * st.omega_B.dot(body.inertia() * st.omega_B);
  };
  const Eigen::Vector3d L0 = L(s);
  const double E0 = E(s);
  const double dt = 1e-3;  // 1 kHz, as the simulator integrates
  for (int i = 0; i < 10000; ++i) s = body.step_rk4(s, w, dt);
  REQUIRE((L(s) - L0).norm() / L0.norm() < 1e-6);
  REQUIRE(std::abs(E(s) - E0) / E0 < 1e-6);
}

TEST_CASE("rigid-body parameters are validated", "[model]") {
  gust::RigidBody<double>::Params p;
  p.mass = 0;
  CHECK(std::string(p.validate().message()).find("rigid_body.mass") != std::string::npos);
  CHECK_FALSE(gust::RigidBody<double>(p).configured());
  CHECK(gust::RigidBody<double>(p).mass() == 1.0);  // the default body, never an invalid one
  p.mass = 1;
  p.inertia(0, 1) = 0.5;
  CHECK(std::string(p.validate().message()).find("symmetric") != std::string::npos);
  CHECK_FALSE(gust::RigidBody<double>(p).configured());
  p.inertia = -Eigen::Matrix3d::Identity();
  CHECK(std::string(p.validate().message()).find("positive definite") != std::string::npos);
  CHECK_FALSE(gust::RigidBody<double>(p).configured());
}

template class gust::RigidBody<float>;
