// No heap allocation in predict/update: every hot path of the estimation stage runs under an
// AllocGuard that counts global operator new. This is the one translation unit of
// gust_tests_estimation that defines the counting operator new/delete.
#include "helpers/alloc_counter.hpp"

#include <catch2/catch.hpp>

#include <limits>
#include <vector>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "helpers/hover_sim.hpp"

namespace {

// The disturbance UKF with the full 2N + 1-point transform instead of the exact shortcut.
using FullUkf = gust::DisturbanceUkf<double, false, gust::FullUnscentedTransform<gust::DisturbanceUkfModel<double>>>;

// A small model exercising the generic paths the disturbance filters do not use: full Q,
// numerical transition Jacobian, dense measurement with numerical H, unscented update.
struct Pendulum {
  using Scalar = double;
  static constexpr int kStateDim = 2;
  static constexpr int kInputDim = 1;
  Eigen::Vector2d transition(const Eigen::Vector2d& x, const Eigen::Matrix<double, 1, 1>& u, double dt) const {
    return Eigen::Vector2d(x(0) + dt * x(1), x(1) + dt * (-9.81 * std::sin(x(0)) + u(0)));
  }
  void process_noise(const Eigen::Vector2d&, const Eigen::Matrix<double, 1, 1>&, double dt, Eigen::Matrix2d& Q) const {
    Q << 1e-6 * dt, 0, 0, 1e-3 * dt;
  }
};
struct TipHeight {  // nonlinear, not a selection
  static constexpr int kDim = 2;
  Eigen::Vector2d innovation(const Eigen::Vector2d& x, const Eigen::Vector2d& z) const {
    return z - Eigen::Vector2d(std::sin(x(0)), -std::cos(x(0)));
  }
  Eigen::Vector2d noise_variance() const { return Eigen::Vector2d(1e-3, 1e-3); }
  double gate_threshold() const { return 100.0; }
};

}  // namespace

TEST_CASE("disturbance filters allocate nothing in predict/update", "[estimation][alloc]") {
  REQUIRE(gust_test::counting_operators_installed());
  gust::DisturbanceFilterConfig<double> cfg;
  cfg.body = gust_test::HoverSim::params();
  cfg.gate_pos = cfg.gate_vel = cfg.gate_att = cfg.gate_rate = 16.0;
  cfg.gate_reset_count = 2;
  gust::DisturbanceEkf<double> ekf(cfg);
  gust::DisturbanceUkf<double> ukf(cfg);
  auto full_cfg = cfg;
  full_cfg.pd_check = gust::PdCheck::kAlways;
  FullUkf ukf_full(full_cfg);
  gust_test::HoverSim sim(3);
  // Inputs prepared outside the guarded region.
  std::vector<gust::DisturbanceInput<double>> u;
  std::vector<gust::VehicleMeasurement<double>> z;
  for (int k = 0; k < 300; ++k) {
    u.push_back(sim.input());
    sim.step(0.01);
    z.push_back(sim.measure());
    if (k == 0) continue;
    if (k % 7 == 3) z.back().mask = gust::dist_meas::kPositionBits | gust::dist_meas::kAttitudeBits;
    if (k % 11 == 5) z.back().p_W(0) += 50.0;  // gated, then reset after two in a row
    if (k % 13 == 0) z.back().v_W(1) = std::numeric_limits<double>::quiet_NaN();
    if (k % 17 == 0) z.back() = gust::VehicleMeasurement<double>::from_quaternion(
                         z.back().p_W, z.back().v_W, z.back().quaternion(), z.back().omega_B);
  }
  REQUIRE(ekf.initialize(z[0]) == gust::Status::kOk);
  REQUIRE(ukf.initialize(z[0]) == gust::Status::kOk);
  REQUIRE(ukf_full.initialize(z[0]) == gust::Status::kOk);
  gust_test::AllocationGuard guard;
  for (std::size_t k = 1; k < z.size(); ++k) {
    ekf.step(u[k - 1], 0.01, z[k]);
    ukf.step(u[k - 1], 0.01, z[k]);
    ukf_full.step(u[k - 1], 0.01, z[k]);
    ekf.predict(u[k - 1], -1.0);  // rejected paths too
    ukf.predict(u[k - 1], std::numeric_limits<double>::quiet_NaN());
    (void)ekf.wrench_estimate();
    (void)ukf.covariance();
  }
  CHECK(guard.count() == 0);
  CHECK(ekf.initialized());
}

TEST_CASE("generic filters allocate nothing on their dense and unscented paths", "[estimation][alloc]") {
  REQUIRE(gust_test::counting_operators_installed());
  gust::Ekf<Pendulum> ekf;
  gust::Ukf<Pendulum> ukf;
  const Eigen::Matrix2d P0 = Eigen::Vector2d(0.1, 0.1).asDiagonal();
  REQUIRE(ekf.initialize(Eigen::Vector2d(0.3, 0), P0) == gust::Status::kOk);
  REQUIRE(ukf.initialize(Eigen::Vector2d(0.3, 0), P0) == gust::Status::kOk);
  gust_test::AllocationGuard guard;
  double th = 0.5, w = 0;
  for (int k = 0; k < 500; ++k) {
    w += 0.01 * (-9.81 * std::sin(th));
    th += 0.01 * w;
    const Eigen::Matrix<double, 1, 1> u = Eigen::Matrix<double, 1, 1>::Zero();
    const Eigen::Vector2d z(std::sin(th), -std::cos(th));
    ekf.predict(u, 0.01);
    ukf.predict(u, 0.01);
    ekf.update(TipHeight{}, z);
    ukf.update(TipHeight{}, z, k % 3 == 0 ? 0x1u : gust::kAllComponents);
  }
  CHECK(guard.count() == 0);
  CHECK(std::abs(ekf.state()(0) - th) < 0.05);
  CHECK(std::abs(ukf.state()(0) - th) < 0.05);
}
