// The front end's other inputs and its robustness features (issue 11, items 3 and 5), on a
// vehicle that is not gust's preset (a 2.5 kg hexa with PX4's motor order): (b) collective
// thrust + body torque, (c) normalised thrust with a hover-thrust scale, with the propeller
// torque known or unknown; the position-inconsistency health flag; gyro-bias states.
#include <catch2/catch.hpp>

#include <cmath>

#include <Eigen/Core>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/estimation/tuning.hpp"
#include "gust/model/autopilot_frames.hpp"
#include "helpers/hover_sim.hpp"

namespace {

constexpr double kMass = 2.5;

// A 2.5 kg hexa-X: the 700 g preset's rotor map scaled to the weight, a heavier and flatter
// inertia than the preset's.
gust::VehicleParams<double, 6> hexa() {
  gust::RotorMap<double> m = gust::hummingbird_rotor_map<double>();
  const double s = kMass / 0.7 * 4.0 / 6.0;
  m.a *= s;
  m.b *= s;
  m.c *= s * 1.5;
  m.d *= s * 1.5;
  const Eigen::Matrix3d J = Eigen::Vector3d(0.045, 0.052, 0.085).asDiagonal();
  return gust::px4_hexa_x<double>(kMass, 0.32, J, m, 11.1);
}

gust_test::HoverSim make_sim(const gust::VehicleParams<double, 6>& v, unsigned seed) {
  gust_test::HoverSim sim(seed);
  gust::RigidBody<double>::Params p;
  p.mass = v.mass;
  p.inertia = v.inertia;
  sim.body = gust::RigidBody<double>(p);
  sim.control();
  return sim;
}

enum class FrontEndInput { kWrench, kNormalized, kNormalizedTorqueUnknown };

struct Flight {
  Eigen::Vector3d rms_force = Eigen::Vector3d::Zero();  // per world axis, over the steady window
  Eigen::Vector3d rms_torque_accel = Eigen::Vector3d::Zero();  // RMS of J⁻¹(η̂ − η_ext) [rad/s²] (torque known)
  bool always_valid = true;                             // estimate valid throughout the window
  bool flagged_torque_unknown = false;
};

// 12 s hover at 100 Hz; at t = 3 s a force of 10 % of the weight (mostly horizontal) and a torque
// worth 2 rad/s² about x. The window is t ∈ [5, 12] s.
template <class Filter>
Flight fly(FrontEndInput input, unsigned seed) {
  const auto veh = hexa();
  gust::DisturbanceEstimator<Filter, 6> est(veh);
  REQUIRE(est.configured());
  gust_test::HoverSim sim = make_sim(veh, seed);
  const double W = veh.weight();
  const Eigen::Vector3d F(0.08 * W, -0.05 * W, 0.03 * W);
  const Eigen::Vector3d T = veh.inertia * Eigen::Vector3d(2.0, -1.0, 0.3);
  const double hover_u = 0.42;  // the autopilot's normalised hover thrust (any value: it scales)
  Flight out;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), sq_t = Eigen::Vector3d::Zero();
  int n = 0;
  double t = 0;
  for (int k = 0; k < 1200; ++k) {
    if (k == 300) {
      sim.f_ext_W = F;
      sim.eta_ext_B = T;
    }
    // (T, η) the sim's controller applies during the next interval, sent now.
    sim.step(0.01);
    t += 0.01;
    gust::Status s;
    if (input == FrontEndInput::kWrench) {
      gust::WrenchInput<double> u;
      u.thrust = sim.thrust;
      u.torque_B = sim.eta_prop;
      s = est.step_wrench(t, u, sim.measure());
    } else {
      const double u = hover_u * sim.thrust / W;
      const Eigen::Vector3d eta = sim.eta_prop;
      s = est.step_normalized(t, u, hover_u, sim.measure(), input == FrontEndInput::kNormalized ? &eta : nullptr);
    }
    REQUIRE((gust::is_ok(s) || s == gust::Status::kGated));
    if (k >= 500) {
      const auto e = est.estimate();
      out.always_valid = out.always_valid && e.valid;
      sq += (e.force_W - F).cwiseAbs2();
      sq_t += (veh.inertia.diagonal().cwiseInverse().cwiseProduct(e.torque_B - T)).cwiseAbs2();
      if ((est.health_reasons() & gust::kHealthTorqueUnknown) != 0u) out.flagged_torque_unknown = true;
      ++n;
    }
  }
  out.rms_force = (sq / n).cwiseSqrt();
  out.rms_torque_accel = (sq_t / n).cwiseSqrt();
  return out;
}

template <class Filter>
void inputs_b_and_c(const char* name) {
  const double W = hexa().weight();
  const Flight b = fly<Filter>(FrontEndInput::kWrench, 41);
  const Flight c = fly<Filter>(FrontEndInput::kNormalized, 41);
  const Flight cu = fly<Filter>(FrontEndInput::kNormalizedTorqueUnknown, 41);
  INFO(name << ": RMS force error [% of W] (b) " << (100 * b.rms_force / W).transpose() << "; (c) "
            << (100 * c.rms_force / W).transpose() << "; (c) torque unknown " << (100 * cu.rms_force / W).transpose()
            << "; RMS torque error [rad/s^2] (b) " << b.rms_torque_accel.transpose() << ", (c) "
            << c.rms_torque_accel.transpose());
  for (const Flight* f : {&b, &c, &cu}) {
    CHECK(f->always_valid);
    CHECK(f->rms_force.maxCoeff() < 0.01 * W);
  }
  // Torque known: the 2 rad/s² torque step is tracked to a fraction of its size.
  CHECK(b.rms_torque_accel.maxCoeff() < 0.5);
  CHECK(c.rms_torque_accel.maxCoeff() < 0.5);
  // (b) and (c) with the torque are the same wrench, only scaled differently.
  CHECK((b.rms_force - c.rms_force).norm() < 1e-3 * W);
  // Torque unknown: flagged, and the force estimate does not suffer (the rate measurements carry
  // the attitude dynamics): within 20 % of the torque-known RMS error on every axis.
  CHECK(cu.flagged_torque_unknown);
  CHECK_FALSE(c.flagged_torque_unknown);
  for (int i = 0; i < 3; ++i) CHECK(cu.rms_force(i) <= 1.2 * c.rms_force(i) + 1e-3 * W);
}

}  // namespace

TEST_CASE("front end input (b) thrust + torque and (c) normalised thrust, torque known or not: EKF",
          "[estimation][frontend][inputs]") {
  inputs_b_and_c<gust::DisturbanceEkf<double>>("EKF");
}

TEST_CASE("front end input (b) thrust + torque and (c) normalised thrust, torque known or not: UKF",
          "[estimation][frontend][inputs]") {
  inputs_b_and_c<gust::DisturbanceUkf<double>>("UKF");
}

TEST_CASE("front end rejects a non-finite or non-positive hover thrust and a NaN thrust", "[estimation][frontend][inputs]") {
  const auto veh = hexa();
  gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, 6> est(veh);
  gust_test::HoverSim sim = make_sim(veh, 3);
  REQUIRE(est.step_normalized(0.01, 0.4, 0.4, sim.measure()) == gust::Status::kOk);
  sim.step(0.01);
  // The previous input is held; the health says why.
  CHECK(est.step_normalized(0.02, 0.4, 0.0, sim.measure()) == gust::Status::kOk);
  CHECK((est.health_reasons() & gust::kHealthInputRejected) != 0u);
  sim.step(0.01);
  gust::WrenchInput<double> u;
  u.thrust = std::nan("");
  CHECK(est.step_wrench(0.03, u, sim.measure()) == gust::Status::kFallback);
  CHECK((est.health_reasons() & gust::kHealthInputRejected) != 0u);
  CHECK(est.estimate().force_W.allFinite());
}

TEST_CASE("position drifting away from the integrated velocity raises the health flag", "[estimation][frontend][health]") {
  // Issue 11: a real log's position drifted 1.3 m from the integrated velocity over 50 s. Here
  // the position reading drifts at that rate from t = 10 s; the velocity stays true.
  const auto veh = hexa();
  gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, 6> est(veh);
  gust_test::HoverSim sim = make_sim(veh, 17);
  const Eigen::Vector3d drift_rate(0.026, 0, 0);  // [m/s]
  double t = 0;
  bool flagged_before = false;
  double flagged_at = -1;
  for (int k = 0; k < 3000; ++k) {
    sim.step(0.01);
    t += 0.01;
    auto z = sim.measure();
    if (t > 10.0) z.p_W += drift_rate * (t - 10.0);
    gust::WrenchInput<double> u;
    u.thrust = sim.thrust;
    u.torque_B = sim.eta_prop;
    est.step_wrench(t, u, z);
    const bool flag = (est.health_reasons() & gust::kHealthPositionInconsistent) != 0u;
    if (t > 3.0 && t <= 10.0 && flag) flagged_before = true;
    if (t > 10.0 && flag && flagged_at < 0) flagged_at = t - 10.0;
  }
  INFO("flag raised " << flagged_at << " s after the drift began");
  CHECK_FALSE(flagged_before);
  CHECK(flagged_at > 0);
  CHECK(flagged_at < 10.0);
  CHECK(est.health() == gust::EstimatorHealth::kDegraded);
}

namespace {
// Hover for 40 s at GPS/INS grade (the library's preset, and white noise of its size on the
// measurements) with the rate measurements biased by b; the mean force error over the last 10 s.
template <class Filter>
Eigen::Vector3d force_bias_with_gyro_bias(const Eigen::Vector3d& b) {
  const auto veh = hexa();
  gust::DisturbanceEstimator<Filter, 6> est(veh, gust::disturbance_tuning<double>(gust::SensorGrade::kGpsIns));
  REQUIRE(est.configured());
  gust_test::HoverSim sim = make_sim(veh, 29);
  sim.noise.pos = 0.1;
  sim.noise.vel = 0.08;
  sim.noise.att = 1.0 * M_PI / 180;
  sim.noise.rate = 0.012;
  sim.f_ext_W = Eigen::Vector3d(0.5, -0.3, 0.2);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  double t = 0;
  for (int k = 0; k < 4000; ++k) {
    sim.step(0.01);
    t += 0.01;
    auto z = sim.measure();
    z.omega_B += b;
    gust::WrenchInput<double> u;
    u.thrust = sim.thrust;
    u.torque_B = sim.eta_prop;
    const gust::Status s = est.step_wrench(t, u, z);
    REQUIRE((gust::is_ok(s) || s == gust::Status::kGated));
    if (k >= 3000) {
      sum += est.estimate().force_W - sim.f_ext_W;
      ++n;
    }
  }
  return sum / n;
}
}  // namespace

TEST_CASE("gyro-bias states: a constant 0.005 rad/s gyro bias leaves < 0.02 N of force bias",
          "[estimation][frontend][gyro_bias]") {
  // The same flight (seed, noise sequence) with and without the gyro bias: the difference of the
  // mean force errors is what the bias causes, free of the noise's own average.
  const Eigen::Vector3d b(0.005, -0.005, 0.005), none = Eigen::Vector3d::Zero();
  using EkfB = gust::DisturbanceEkf<double, true>;
  using UkfB = gust::DisturbanceUkf<double, true>;
  using Ekf = gust::DisturbanceEkf<double>;
  const Eigen::Vector3d ekf_b = force_bias_with_gyro_bias<EkfB>(b) - force_bias_with_gyro_bias<EkfB>(none);
  const Eigen::Vector3d ukf_b = force_bias_with_gyro_bias<UkfB>(b) - force_bias_with_gyro_bias<UkfB>(none);
  const Eigen::Vector3d plain = force_bias_with_gyro_bias<Ekf>(b) - force_bias_with_gyro_bias<Ekf>(none);
  INFO("force bias caused by the gyro bias [N]: EKF+bias " << ekf_b.transpose() << "; UKF+bias " << ukf_b.transpose()
                                                           << "; EKF without bias states " << plain.transpose());
  CHECK(ekf_b.norm() < 0.02);
  CHECK(ukf_b.norm() < 0.02);
  // Without bias states the bias does show up in the force (the test would be void if not); how
  // much depends on how tightly the attitude is measured, and here the bias states remove it.
  CHECK(plain.norm() > 20 * ekf_b.norm());
  CHECK(plain.norm() > 20 * ukf_b.norm());
}
