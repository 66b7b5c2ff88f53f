// Tests of the paper's disturbance filters (gust/estimation/disturbance_{ekf,ukf}.hpp):
// analytic Jacobians against central differences at ≥ 200 random states (roll/pitch ±80°),
// the block-sparse covariance prediction against the dense F P Fᵀ + Q, the UKF's linear
// substructure against the full unscented transform, Euler canonicalisation and yaw wrap,
// partial measurements, EKF/UKF agreement, and force/torque step responses in closed loop.
#include <catch2/catch.hpp>

#include "helpers/config_check.hpp"
#include "helpers/dense.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/geometry.hpp"
#include "gust/numerics/numerical_jacobian.hpp"
#include "helpers/hover_sim.hpp"
#include "helpers/random.hpp"

using gust_test::rel_error;

namespace {

// The disturbance UKF with the full 2N + 1-point transform instead of the exact shortcut.
using FullUkf = gust::DisturbanceUkf<double, false, gust::FullUnscentedTransform<gust::DisturbanceUkfModel<double>>>;

using Vec18 = Eigen::Matrix<double, 18, 1>;
using Mat18 = Eigen::Matrix<double, 18, 18>;
using Vec19 = Eigen::Matrix<double, 19, 1>;
using Input = gust::DisturbanceInput<double>;

gust::DisturbanceFilterConfig<double> config() {
  gust::DisturbanceFilterConfig<double> c;
  c.body.mass = 0.7;
  c.body.inertia << 0.007, 0.0001, -0.0002, 0.0001, 0.0075, 0.0003, -0.0002, 0.0003, 0.012;
  return c;
}

// A consistent filter's 99.9 % gates reject about one update in a thousand per group: a step
// is accepted when it is kOk or kGated, and the gated share is checked afterwards.
struct GateCount {
  int steps = 0, gated = 0;
  bool accept(gust::Status s) {
    ++steps;
    if (s == gust::Status::kGated) ++gated;
    return s == gust::Status::kOk || s == gust::Status::kGated;
  }
  double share() const { return steps > 0 ? double(gated) / steps : 0.0; }
};

Vec18 random_state(gust_test::Rng& rng) {
  Vec18 x;
  x << rng.vec<3>(-5, 5), rng.vec<3>(-3, 3), rng.uniform(-80, 80) * M_PI / 180,
      rng.uniform(-80, 80) * M_PI / 180, rng.uniform(-M_PI, M_PI), rng.vec<3>(-4, 4), rng.vec<3>(-3, 3),
      rng.vec<3>(-0.2, 0.2);
  return x;
}

Input random_input(gust_test::Rng& rng) {
  Input u;
  u << rng.uniform(0, 20), rng.vec<3>(-0.5, 0.5);
  return u;
}

Vec19 to_ukf_state(const Vec18& x) {
  return gust::DisturbanceUkfModel<double>::pack(
      x.segment<3>(0), x.segment<3>(3), gust::quaternion_from_euler(Eigen::Vector3d(x.segment<3>(6))),
      x.segment<3>(9), x.segment<3>(12), x.segment<3>(15));
}

}  // namespace

TEST_CASE("disturbance EKF Jacobians match central differences", "[estimation][ekf][jacobian]") {
  const auto model = gust::DisturbanceEkfModel<double>::from_config(config());
  gust_test::Rng rng(31);
  for (int i = 0; i < 250; ++i) {
    const Vec18 x = random_state(rng);
    const Input u = random_input(rng);
    Mat18 A;
    gust::DisturbanceEkfModel<double>::InputJacobian B;
    model.continuous_jacobians(x, u, &A, &B);
    const auto An = gust::numerical_jacobian([&](const Vec18& xx) { return model.derivative(xx, u); }, x);
    const auto Bn = gust::numerical_jacobian([&](const Input& uu) { return model.derivative(x, uu); }, u);
    const double dt = 0.01;
    Mat18 F;
    model.transition_jacobian(x, u, dt, F);
    const auto Fn = gust::numerical_jacobian([&](const Vec18& xx) { return model.transition(xx, u, dt); }, x);
    INFO("sample " << i);
    REQUIRE(rel_error(A, An) < 1e-6);
    REQUIRE(rel_error(B, Bn) < 1e-6);
    REQUIRE(rel_error(F, Fn) < 1e-6);
    // The structure the block prediction relies on: rows of f_ext and η_ext are zero.
    REQUIRE(A.bottomRows<6>().isZero(0));
  }
}

TEST_CASE("block-sparse F P Fᵀ equals the dense product", "[estimation][ekf][structure]") {
  const auto model = gust::DisturbanceEkfModel<double>::from_config(config());
  gust_test::Rng rng(32);
  for (int i = 0; i < 50; ++i) {
    const Vec18 x = random_state(rng);
    const Input u = random_input(rng);
    const Mat18 P = rng.spd<18>(1e-4, 10.0);
    const double dt = rng.uniform(0.001, 0.1);
    Mat18 F;
    model.transition_jacobian(x, u, dt, F);
    const Mat18 dense = gust_test::congruence<18, 18>(F, P);
    Mat18 blocks;
    model.predict_covariance(x, u, dt, P, blocks);
    gust::mirror_lower(blocks);  // the hook fills the lower triangle
    INFO("sample " << i);
    REQUIRE(rel_error(blocks, dense) < 1e-12);
  }
}

TEST_CASE("UKF linear substructure equals the full unscented transform", "[estimation][ukf][structure]") {
  auto cfg = config();
  auto full_cfg = cfg;
  gust_test::Rng rng(33);
  for (int i = 0; i < 20; ++i) {
    gust::DisturbanceUkf<double> reduced(cfg);
    FullUkf full(full_cfg);
    const Vec19 x = to_ukf_state(random_state(rng));
    const Mat18 P = rng.spd<18>(1e-4, 0.05);
    REQUIRE(reduced.initialize(x, P) == gust::Status::kOk);
    REQUIRE(full.initialize(x, P) == gust::Status::kOk);
    for (int k = 0; k < 3; ++k) {
      const Input u = random_input(rng);
      REQUIRE(reduced.predict(u, 0.01) == gust::Status::kOk);
      REQUIRE(full.predict(u, 0.01) == gust::Status::kOk);
    }
    INFO("sample " << i);
    REQUIRE((reduced.state() - full.state()).cwiseAbs().maxCoeff() < 1e-10);
    REQUIRE(rel_error(reduced.covariance(), full.covariance()) < 1e-10);
  }
}

TEST_CASE("UKF model: the declared linear coordinates enter affinely with B C Bᵀ", "[estimation][ukf][structure]") {
  const auto model = gust::DisturbanceUkfModel<double>::from_config(config());
  gust_test::Rng rng(34);
  const std::array<int, 12> lin{{0, 1, 2, 3, 4, 5, 12, 13, 14, 15, 16, 17}};
  for (int i = 0; i < 20; ++i) {
    const Vec19 x = to_ukf_state(random_state(rng));
    const Input u = random_input(rng);
    const double dt = 0.02;
    const Vec19 y0 = model.transition(x, u, dt);
    // B by differences; exact for an affine map, so a large step is fine.
    Eigen::Matrix<double, 18, 12> B;
    for (int c = 0; c < 12; ++c) {
      Vec18 d = Vec18::Zero();
      d(lin[static_cast<std::size_t>(c)]) = 1.0;
      B.col(c) = model.boxminus(model.transition(model.boxplus(x, d), u, dt), y0);
    }
    // Affinity: a random combination is reproduced by B.
    Eigen::Matrix<double, 12, 1> a = rng.vec<12>(-2, 2);
    Vec18 d = Vec18::Zero();
    for (int c = 0; c < 12; ++c) d(lin[static_cast<std::size_t>(c)]) = a(c);
    REQUIRE((model.boxminus(model.transition(model.boxplus(x, d), u, dt), y0) - B * a).cwiseAbs().maxCoeff() < 1e-12);
    const Eigen::Matrix<double, 12, 12> C = rng.spd<12>(0.01, 1.0);
    Mat18 out;
    model.propagate_linear_covariance(C, u, dt, out);
    REQUIRE(rel_error(out, gust_test::congruence<18, 12>(B, C)) < 1e-12);
  }
}

TEST_CASE("Euler state is canonicalised past gimbal lock", "[estimation][ekf]") {
  const auto model = gust::DisturbanceEkfModel<double>::from_config(config());
  gust_test::Rng rng(35);
  for (int i = 0; i < 20; ++i) {
    Vec18 x = random_state(rng);
    x(7) = (i % 2 == 0 ? 1 : -1) * (M_PI / 2 + rng.uniform(0.01, 1.0));
    x(6) = rng.uniform(-3 * M_PI, 3 * M_PI);
    const Eigen::Matrix3d R = gust::rotation_from_euler(Eigen::Vector3d(x.segment<3>(6)));
    Mat18 P = rng.spd<18>(0.01, 1.0);
    const Mat18 P0 = P;
    model.normalize(x, P);
    CHECK(std::abs(x(7)) <= M_PI / 2);
    CHECK(x(6) > -M_PI);
    CHECK(x(6) <= M_PI);
    CHECK(x(8) > -M_PI);
    CHECK(x(8) <= M_PI);
    CHECK((gust::rotation_from_euler(Eigen::Vector3d(x.segment<3>(6))) - R).cwiseAbs().maxCoeff() < 1e-12);
    Mat18 D = Mat18::Identity();
    D(7, 7) = -1;
    CHECK(P == D * P0 * D);
  }
}

TEST_CASE("yaw innovation is wrapped so that -pi < e <= pi", "[estimation][ekf]") {
  gust::DisturbanceEkf<double> ekf(config());
  auto z = gust::VehicleMeasurement<double>::from_euler(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                        Eigen::Vector3d(0, 0, 3.1), Eigen::Vector3d::Zero());
  REQUIRE(ekf.initialize(z) == gust::Status::kOk);
  const double yaw_meas = -3.1;  // 0.083 rad further counter-clockwise, across ±π
  const gust::EulerAttitudeMeasurement<double, 6> att = [] {
    gust::EulerAttitudeMeasurement<double, 6> m;
    m.variance.setConstant(1e-4);
    return m;
  }();
  const Vec18 x = ekf.state();
  CHECK(att.innovation(x, Eigen::Vector3d(0, 0, yaw_meas))(2) == Approx(2 * M_PI - 6.2));
  z.rpy(2) = yaw_meas;
  REQUIRE(ekf.update(z) == gust::Status::kOk);
  // The estimate moved across +π (now just below −3.1 or above 3.1), never back through 0.
  CHECK(std::abs(ekf.state()(8)) > 3.1);
  CHECK(ekf.state()(8) <= M_PI);
}

TEST_CASE("partial measurements: masks per component and per group", "[estimation][mask]") {
  gust_test::HoverSim sim(5);
  sim.f_ext_W = Eigen::Vector3d(0.3, -0.2, 0.5);
  gust::DisturbanceEkf<double> ekf(config());
  gust::DisturbanceUkf<double> ukf(config());
  auto z = sim.measure();
  REQUIRE(ekf.initialize(z) == gust::Status::kOk);
  REQUIRE(ukf.initialize(z) == gust::Status::kOk);
  const double dt = 0.01;
  // Position + attitude only (no velocity, no rates), yaw missing every other step (EKF).
  GateCount gates;
  for (int k = 0; k < 1500; ++k) {
    const Input u = sim.input();
    sim.step(dt);
    z = sim.measure();
    z.mask = gust::dist_meas::kPositionBits | gust::dist_meas::kAttitudeBits;
    REQUIRE(gates.accept(ukf.step(u, dt, z)));
    if (k % 2 == 1) z.mask &= ~(1u << 8);  // yaw absent
    REQUIRE(gates.accept(ekf.step(u, dt, z)));
    CHECK(ekf.group_info(gust::dist_meas::kVelocity).dof == 0);
    CHECK(ekf.group_info(gust::dist_meas::kAttitude).dof == (k % 2 == 1 ? 2 : 3));
  }
  CHECK(gates.share() < 0.01);
  // Force is observable from positions alone (p̈ = f/m + ...): both converge.
  CHECK((ekf.force() - sim.f_ext_W).norm() < 0.1);
  CHECK((ukf.force() - sim.f_ext_W).norm() < 0.1);
  // A UKF attitude must be complete.
  z.mask = gust::dist_meas::kAll & ~(1u << 7);
  CHECK(ukf.update(z) == gust::Status::kInvalidArgument);
}

TEST_CASE("disturbance filters reject bad input with the state untouched", "[estimation][robust]") {
  gust::DisturbanceEkf<double> ekf(config());
  gust::DisturbanceUkf<double> ukf(config());
  gust_test::HoverSim sim(6);
  auto z = sim.measure();
  CHECK(ekf.update(z) == gust::Status::kNotInitialized);
  REQUIRE(ekf.initialize(z) == gust::Status::kOk);
  REQUIRE(ukf.initialize(z) == gust::Status::kOk);
  const Vec18 xe = ekf.state();
  const Mat18 Pe = ekf.covariance();
  const Vec19 xu = ukf.state();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Input u = sim.input();
  CHECK(ekf.predict(u, 0.6) == gust::Status::kInvalidDt);  // above max_dt
  CHECK(ukf.predict(u, -0.01) == gust::Status::kInvalidDt);
  u(0) = 1e5;  // beyond max_thrust
  CHECK(ekf.predict(u, 0.01) == gust::Status::kInvalidArgument);
  CHECK(ukf.predict(u, 0.01) == gust::Status::kInvalidArgument);
  u(0) = nan;
  CHECK(ekf.predict(u, 0.01) == gust::Status::kNanInput);
  auto zb = z;
  zb.p_W(1) = 1e9;  // beyond max_position
  zb.mask = gust::dist_meas::kPositionBits;
  CHECK(ekf.update(zb) == gust::Status::kInvalidArgument);
  CHECK(ekf.group_info(gust::dist_meas::kPosition).status == gust::Status::kInvalidArgument);
  zb = z;
  zb.omega_B(2) = nan;
  zb.mask = gust::dist_meas::kRateBits;
  CHECK(ukf.update(zb) == gust::Status::kNanInput);
  zb = gust::VehicleMeasurement<double>::from_quaternion(z.p_W, z.v_W, Eigen::Quaterniond(2, 0, 0, 0), z.omega_B);
  zb.mask = gust::dist_meas::kAttitudeBits;
  CHECK(ukf.update(zb) == gust::Status::kInvalidArgument);  // not a unit quaternion
  CHECK(ekf.state() == xe);
  CHECK(ekf.covariance() == Pe);
  CHECK(ukf.state() == xu);
  // With all groups present only the offending one is skipped; the others are fused.
  zb = z;
  zb.v_W(0) = nan;
  CHECK(ekf.update(zb) == gust::Status::kNanInput);
  CHECK(ekf.group_info(gust::dist_meas::kVelocity).status == gust::Status::kNanInput);
  CHECK(ekf.group_info(gust::dist_meas::kPosition).status == gust::Status::kOk);
  CHECK(ekf.group_info(gust::dist_meas::kRate).status == gust::Status::kOk);
  // Config validation names the field.
  auto bad = config();
  bad.force_accel_density = -1;
  gust_test::check_unconfigured(gust::DisturbanceEkf<double>(bad), "force_accel_density");
  {
    gust::DisturbanceEkf<double> unconfigured(bad);
    const auto z0 = gust::VehicleMeasurement<double>::from_euler(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                                 Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    CHECK(unconfigured.initialize(z0) == gust::Status::kInvalidConfig);
    CHECK(unconfigured.predict(Input::Zero(), 0.01) == gust::Status::kInvalidConfig);
    CHECK(unconfigured.update(z0) == gust::Status::kInvalidConfig);
    CHECK_FALSE(unconfigured.initialized());
  }
  bad = config();
  bad.body.mass = 0;
  gust_test::check_unconfigured(gust::DisturbanceUkf<double>(bad), "mass");
  bad = config();
  bad.ukf_alpha = 2;
  gust_test::check_unconfigured(gust::DisturbanceUkf<double>(bad), "alpha");
}

TEST_CASE("EKF and UKF agree on an open-loop scenario", "[estimation][ekf][ukf]") {
  // Open loop: constant thrust slightly above hover and small constant torques, a force and
  // torque that change half-way; both filters with the same noise settings and measurements.
  auto cfg = config();
  // The open-loop vehicle ends near 90° of roll at 15 m/s, where the one-step (Euler) transition
  // lags the truth by several position σ: the position gate would rightly fire and re-initialise
  // both filters, which is not what this test compares.
  cfg.gate_pos = 0;
  gust_test::HoverSim sim(7);
  sim.body = gust::RigidBody<double>(cfg.body);
  gust::DisturbanceEkf<double> ekf(cfg);
  gust::DisturbanceUkf<double> ukf(cfg);
  auto z = sim.measure();
  REQUIRE(ekf.initialize(z) == gust::Status::kOk);
  REQUIRE(ukf.initialize(z) == gust::Status::kOk);
  const double dt = 0.01;
  double sq_f = 0, sq_t = 0, sq_truth_f = 0;
  int n = 0;
  GateCount gates;
  for (int k = 0; k < 600; ++k) {
    sim.thrust = 0.7 * 9.81 * 1.02;
    sim.eta_prop = Eigen::Vector3d(0.002, -0.001, 0.0005);
    sim.f_ext_W = k < 300 ? Eigen::Vector3d(0.2, 0, -0.3) : Eigen::Vector3d(-0.1, 0.3, 0.2);
    sim.eta_ext_B = k < 300 ? Eigen::Vector3d(0.0, 0.003, 0) : Eigen::Vector3d(-0.002, 0, 0.001);
    const Input u = gust::make_disturbance_input(sim.thrust, sim.eta_prop);
    gust::Wrench<double> w{sim.thrust, sim.eta_prop, sim.f_ext_W, sim.eta_ext_B};
    for (int i = 0; i < 10; ++i) sim.x = sim.body.step_rk4(sim.x, w, dt / 10);
    z = sim.measure();
    const gust::Status se = ekf.step(u, dt, z), su = ukf.step(u, dt, z);
    INFO("step " << k << ": EKF " << gust::to_string(se) << ", UKF " << gust::to_string(su));
    REQUIRE(gates.accept(se));
    REQUIRE(gates.accept(su));
    if (k >= 50) {
      sq_f += (ekf.force() - ukf.force()).squaredNorm();
      sq_t += (ekf.torque() - ukf.torque()).squaredNorm();
      sq_truth_f += (ekf.force() - sim.f_ext_W).squaredNorm();
      ++n;
    }
  }
  CHECK(gates.share() < 0.01);
  const double rms_f = std::sqrt(sq_f / n), rms_t = std::sqrt(sq_t / n);
  INFO("RMS EKF-UKF force " << rms_f << " N, torque " << rms_t << " N m; EKF-truth force "
                             << std::sqrt(sq_truth_f / n) << " N");
  CHECK(rms_f < 0.01);
  CHECK(rms_t < 5e-4);
  // The agreement is not trivial: both track a force that changes by 0.7 N.
  CHECK(std::sqrt(sq_truth_f / n) < 0.2);
}

namespace {
struct StepResult {
  double t90_force = -1, t90_torque = -1, sigma_force = 0, sigma_torque = 0;
};

// Hover in closed loop, mocap-grade noise, 100 Hz; at t = 2 s a step of f_ext (a weight of
// 0.1 kg released: +0.981 N up) and of η_ext (its lever arm); t90 of the z force and x torque,
// steady-state σ (RMS error over the last 4 s).
template <class Filter>
StepResult step_response(unsigned seed) {
  auto cfg = config();
  cfg.body.inertia = gust_test::HoverSim::params().inertia;
  Filter f(cfg);
  gust_test::HoverSim sim(seed);
  const Eigen::Vector3d F(0, 0, 0.981), T(0.981 * 0.1, -0.981 * 0.1, 0);
  const double dt = 0.01;
  REQUIRE(f.initialize(sim.measure()) == gust::Status::kOk);
  StepResult r;
  double ef = 0, et = 0;
  int n = 0;
  GateCount gates;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * dt;
    if (t >= 2.0) {
      sim.f_ext_W = F;
      sim.eta_ext_B = T;
    }
    const Input u = sim.input();
    sim.step(dt);
    REQUIRE(gates.accept(f.step(u, dt, sim.measure())));
    const double ts = t + dt - 2.0;
    if (ts > 0 && r.t90_force < 0 && f.force()(2) >= 0.9 * F(2)) r.t90_force = ts;
    if (ts > 0 && r.t90_torque < 0 && f.torque()(0) >= 0.9 * T(0)) r.t90_torque = ts;
    if (t >= 6.0) {
      ef += (f.force() - F).squaredNorm() / 3;
      et += (f.torque() - T).squaredNorm() / 3;
      ++n;
    }
  }
  CHECK(gates.share() < 0.01);
  r.sigma_force = std::sqrt(ef / n);
  r.sigma_torque = std::sqrt(et / n);
  return r;
}
}  // namespace

TEST_CASE("force and torque steps: t90 and steady-state sigma (default tuning)", "[estimation][step]") {
  // The paper (weight drop, EKF at 100 Hz): t90 = 1.1 s (force), 1.0 s (torque). The simulator
  // scenario test of issue 4 will repeat this with gust::sim; this checks the default tuning.
  const StepResult e = step_response<gust::DisturbanceEkf<double>>(11);
  const StepResult u = step_response<gust::DisturbanceUkf<double>>(11);
  INFO("EKF t90 force " << e.t90_force << " s, torque " << e.t90_torque << " s, sigma " << e.sigma_force
                        << " N, " << e.sigma_torque << " N m");
  INFO("UKF t90 force " << u.t90_force << " s, torque " << u.t90_torque << " s, sigma " << u.sigma_force
                        << " N, " << u.sigma_torque << " N m");
  for (const StepResult& r : {e, u}) {
    CHECK(r.t90_force > 0);
    CHECK(r.t90_force <= 1.1);
    CHECK(r.t90_torque > 0);
    CHECK(r.t90_torque <= 1.0);
    CHECK(r.sigma_force <= 0.05);
    CHECK(r.sigma_torque <= 0.005);
  }
  CHECK(std::abs(e.t90_force - u.t90_force) < 0.1);
}

TEST_CASE("WrenchEstimate carries the disturbance blocks of the covariance", "[estimation]") {
  gust::DisturbanceEkf<double> ekf(config());
  gust::DisturbanceUkf<double> ukf(config());
  CHECK_FALSE(ekf.wrench_estimate().valid);
  gust_test::HoverSim sim(8);
  REQUIRE(ekf.initialize(sim.measure()) == gust::Status::kOk);
  REQUIRE(ukf.initialize(sim.measure()) == gust::Status::kOk);
  for (int k = 0; k < 50; ++k) {
    const Input u = sim.input();
    sim.step(0.01);
    const auto z = sim.measure();
    ekf.step(u, 0.01, z);
    ukf.step(u, 0.01, z);
  }
  for (const auto& w : {ekf.wrench_estimate(), ukf.wrench_estimate()}) {
    CHECK(w.valid);
    CHECK(w.force_cov == w.force_cov.transpose());
    CHECK(gust::positive_definite(w.force_cov));
    CHECK(gust::positive_definite(w.torque_cov));
  }
  CHECK(ekf.wrench_estimate().force_W == ekf.state().segment<3>(12));
  CHECK(ekf.wrench_estimate().force_cov == ekf.covariance().block<3, 3>(12, 12));
  CHECK(ukf.wrench_estimate().torque_B == ukf.state().segment<3>(16));
  CHECK(ukf.wrench_estimate().torque_cov == ukf.covariance().block<3, 3>(15, 15));
  ekf.reset();
  CHECK_FALSE(ekf.wrench_estimate().valid);
}

TEST_CASE("initialisation from a partial measurement", "[estimation]") {
  auto cfg = config();
  gust::DisturbanceEkf<double> ekf(cfg);
  auto z = gust::VehicleMeasurement<double>::from_quaternion(
      Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(9, 9, 9), Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d::Zero());
  z.mask = gust::dist_meas::kPositionBits | gust::dist_meas::kAttitudeBits;
  REQUIRE(ekf.initialize(z) == gust::Status::kOk);
  CHECK(ekf.state().segment<3>(3).isZero());  // velocity absent: 0, large variance
  CHECK(ekf.covariance()(3, 3) == Approx(cfg.init_sigma_unmeasured * cfg.init_sigma_unmeasured));
  CHECK(ekf.covariance()(0, 0) == Approx(cfg.meas_sigma_pos(0) * cfg.meas_sigma_pos(0)));
  CHECK(ekf.state()(8) == Approx(0.3));
  CHECK(ekf.covariance()(12, 12) == Approx(std::pow(cfg.init_force_weight * cfg.weight(), 2)));
  z.p_W(0) = std::numeric_limits<double>::infinity();
  CHECK(ekf.initialize(z) == gust::Status::kNanInput);
}
