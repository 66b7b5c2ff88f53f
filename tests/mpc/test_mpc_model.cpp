// The MPC's prediction model: analytic Jacobians and the exact RK4 sensitivities against
// central differences, the structured sensitivities against the dense reference, the
// steady-state references, and the terminal-weight DARE.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "gust/mpc/cost.hpp"
#include "gust/mpc/model.hpp"
#include "gust/numerics/numerical_jacobian.hpp"
#include "gust/numerics/small_linalg.hpp"

#include <Eigen/Eigenvalues>  // the closed loop's spectral radius (nonsymmetric)
#include "helpers/random.hpp"

namespace {

using Model = gust::mpc::ShootingModel<double>;
using VecX = Model::VecX;
using VecU = Model::VecU;

struct Sample {
  VecX x;
  VecU u;
  Eigen::Vector3d a_ext;
};

Sample random_sample(gust_test::Rng& rng) {
  Sample s;
  s.x.segment<3>(0) = rng.vec<3>(-5, 5);
  s.x.segment<3>(3) = rng.vec<3>(-3, 3);
  s.x.segment<3>(6) = Eigen::Vector3d(rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-3, 3));
  s.u = VecU(rng.uniform(5, 20), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
  s.a_ext = rng.vec<3>(-4, 4);
  return s;
}

}  // namespace

TEST_CASE("mpc model: analytic continuous Jacobians equal central differences", "[mpc][model]") {
  gust_test::Rng rng(601);
  const Model model;
  for (int t = 0; t < 50; ++t) {
    const Sample s = random_sample(rng);
    Model::MatXX Jx;
    Model::MatXU Ju;
    model.jacobians(s.x, s.u, &Jx, &Ju);
    const auto fx = [&](const VecX& x) { return model.derivative(x, s.u, s.a_ext); };
    const auto fu = [&](const VecU& u) { return model.derivative(s.x, u, s.a_ext); };
    CHECK(gust_test::rel_error(Jx, gust::numerical_jacobian(fx, s.x)) < 1e-8);
    CHECK(gust_test::rel_error(Ju, gust::numerical_jacobian(fu, s.u)) < 1e-8);
  }
}

TEST_CASE("mpc model: RK4 sensitivities equal finite differences (rel < 1e-6)", "[mpc][model]") {
  gust_test::Rng rng(602);
  for (double Ts : {0.02, 0.1, 0.25}) {
    const Model model(gust::mpc::ModelParams<double>{}, Ts);
    double worst = 0.0;
    for (int t = 0; t < 50; ++t) {
      const Sample s = random_sample(rng);
      VecX xn;
      Model::MatXX A;
      Model::MatXU B;
      model.step(s.x, s.u, s.a_ext, xn, A, B);
      REQUIRE(gust_test::rel_error(xn, model.step(s.x, s.u, s.a_ext)) < 1e-15);
      const auto Fx = [&](const VecX& x) { return model.step(x, s.u, s.a_ext); };
      const auto Fu = [&](const VecU& u) { return model.step(s.x, u, s.a_ext); };
      const double ex = gust_test::rel_error(A, gust::numerical_jacobian(Fx, s.x));
      const double eu = gust_test::rel_error(B, gust::numerical_jacobian(Fu, s.u));
      worst = std::max({worst, ex, eu});
      CHECK(ex < 1e-6);
      CHECK(eu < 1e-6);
    }
    INFO("Ts = " << Ts << ", worst relative error " << worst);
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("mpc model: structured sensitivities equal the dense differentiation of RK4",
          "[mpc][model]") {
  gust_test::Rng rng(603);
  const Model model;
  for (int t = 0; t < 100; ++t) {
    const Sample s = random_sample(rng);
    VecX x1, x2;
    Model::MatXX A1, A2;
    Model::MatXU B1, B2;
    model.step(s.x, s.u, s.a_ext, x1, A1, B1);
    model.step_dense(s.x, s.u, s.a_ext, x2, A2, B2);
    CHECK(gust_test::rel_error(x1, x2) < 1e-14);
    CHECK(gust_test::rel_error(A1, A2) < 1e-13);
    CHECK(gust_test::rel_error(B1, B2) < 1e-13);
  }
}

TEST_CASE("mpc model: the attitude rows are the RK4 of a first-order lag", "[mpc][model]") {
  const Model model;
  VecX x = VecX::Zero();
  x(6) = 0.2;
  const VecU u(9.81, 0.3, 0.0);
  const VecX xn = model.step(x, u, Eigen::Vector3d::Zero());
  // y' = (k r − y)/τ: one RK4 step of the scalar ODE, written out.
  const double tau = model.params().tau_roll, k = model.params().k_roll, h = model.Ts();
  auto f = [&](double y) { return (k * 0.3 - y) / tau; };
  const double k1 = f(0.2), k2 = f(0.2 + h / 2 * k1), k3 = f(0.2 + h / 2 * k2), k4 = f(0.2 + h * k3);
  CHECK(xn(6) == Approx(0.2 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)).epsilon(1e-14));
  CHECK(xn(8) == 0.0);
}

TEST_CASE("mpc cost: steady-state references reproduce the reference acceleration",
          "[mpc][cost]") {
  gust_test::Rng rng(604);
  const auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  const Model model(cfg.model, cfg.Ts);
  for (int t = 0; t < 50; ++t) {
    gust::PositionReference<double> ref;
    ref.p_W = rng.vec<3>(-3, 3);
    ref.v_W = rng.vec<3>(-2, 2);
    ref.a_W = rng.vec<3>(-1.5, 1.5);
    const Eigen::Vector3d a_ext = rng.vec<3>(-1.5, 1.5);
    const double yaw = rng.uniform(-3, 3);
    const auto r = gust::mpc::steady_state_reference(ref, a_ext, yaw, cfg);
    const VecX xdot = model.derivative(r.x, r.u, a_ext);
    CHECK((xdot.segment<3>(3) - ref.a_W).norm() < 1e-12);
    CHECK(std::abs(xdot(6)) < 1e-12);
    CHECK(std::abs(xdot(7)) < 1e-12);
    CHECK(r.x(8) == yaw);
  }
  // Beyond the input box: clamped, still consistent with the attitude gains.
  gust::PositionReference<double> ref;
  ref.a_W = Eigen::Vector3d(30, 0, 0);
  const Eigen::Vector3d no_force = Eigen::Vector3d::Zero();
  const auto r = gust::mpc::steady_state_reference(ref, no_force, 0.0, cfg);
  CHECK(r.u(2) == Approx(cfg.pitch_max));
  CHECK(r.x(7) == Approx(cfg.model.k_pitch * cfg.pitch_max));
  CHECK(r.u(0) == Approx(cfg.thrust_max));
}

TEST_CASE("mpc cost: the terminal weight solves the DARE of the hover model", "[mpc][cost]") {
  const auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  const Model model(cfg.model, cfg.Ts);
  const auto res = gust::mpc::terminal_weight_dare(model, cfg.q_diag(), cfg.r_u, cfg.dare_max_iter,
                                                   cfg.dare_tol);
  REQUIRE(res.status == gust::Status::kOk);
  INFO("DARE iterations: " << res.iterations);
  VecX x0 = VecX::Zero(), xn;
  Model::MatXX A;
  Model::MatXU B;
  model.step(x0, VecU(9.81, 0, 0), Eigen::Vector3d::Zero(), xn, A, B);
  const Model::MatXX Q = cfg.q_diag().asDiagonal();
  const Eigen::Matrix3d R = cfg.r_u.asDiagonal();
  const auto& P = res.P;
  const Eigen::Matrix3d S = R + B.transpose() * P * B;
  const Model::MatXX residual =
      Q + A.transpose() * P * A - A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A) - P;
  CHECK(residual.cwiseAbs().maxCoeff() < 1e-9 * P.cwiseAbs().maxCoeff());
  CHECK((P - P.transpose()).cwiseAbs().maxCoeff() == 0.0);
  // P ⪰ Q on the weighted states, zero on the unweighted, uncontrolled yaw.
  // (inertia of P − Q from its diagonally pivoted LDLᵀ: no negative pivot)
  const Model::MatXX PQ = P - Q;
  CHECK(gust::ldlt_pivots(PQ).minCoeff() > -1e-9 * P.cwiseAbs().maxCoeff());
  CHECK(P.row(8).cwiseAbs().maxCoeff() == 0.0);
  // The LQR gain stabilises the hover model (the DARE solution is the stabilising one).
  const Eigen::Matrix<double, 3, 9> K = S.ldlt().solve(B.transpose() * P * A);
  const Model::MatXX Acl = A - B * K;
  const Eigen::Matrix<double, 8, 8> Acl8 = Acl.topLeftCorner<8, 8>();
  CHECK(Acl8.eigenvalues().cwiseAbs().maxCoeff() < 1.0);
}

TEST_CASE("mpc model: invalid parameters leave the default model and say why", "[mpc][model]") {
  gust::mpc::ModelParams<double> p;
  p.tau_roll = -1;
  const Model bad(p, 0.1);
  CHECK_FALSE(bad.configured());
  CHECK(bad.validation().message() == Model::validate(p, 0.1).message());
  CHECK(std::string(bad.validation().message()).find("model.tau_roll") != std::string::npos);
  CHECK(bad.params().tau_roll == gust::mpc::ModelParams<double>{}.tau_roll);
  const Model bad_ts(gust::mpc::ModelParams<double>{}, -0.1);
  CHECK_FALSE(bad_ts.configured());
  CHECK(std::string(bad_ts.validation().message()).find("shooting_model.Ts") != std::string::npos);
  CHECK(bad_ts.Ts() == 0.1);
  const Model good;
  CHECK(good.configured());
  CHECK(good.validation().ok());
  const VecX x = VecX::Constant(0.1);
  const VecU u(9.81, 0.1, -0.1);
  CHECK(bad.step(x, u, Eigen::Vector3d::Zero()) == good.step(x, u, Eigen::Vector3d::Zero()));
}
