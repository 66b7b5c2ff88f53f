// Tests of the autopilot front end (gust/estimation/disturbance_estimator.hpp) with a small
// fake quad-X mixer standing in for gust's rotor maps and mixer: ESC commands + battery voltage
// in, WrenchEstimate + health out; jittered timestamps, dropped frames (sub-stepped), a
// repeated and a backwards timestamp, a NaN voltage (input held), an outage (re-initialised),
// and a fault that clears when good data return. Both filters.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "helpers/hover_sim.hpp"
#include "helpers/random.hpp"

namespace {

// Quad X, rotor i at (±a/√2, ±a/√2), thrust f_i = k_f c_i² V / V0 along +z_B, drag reaction
// torque ∓k_d f_i about z_B (counter-clockwise rotors push the airframe clockwise).
struct FakeQuadMixer {
  using Commands = Eigen::Vector4d;  // normalised ESC commands
  struct Output {
    double thrust;
    Eigen::Vector3d torque_B;
  };
  double k_f = 6.0, k_d = 0.016, arm = 0.17, v0 = 11.1;

  Eigen::Matrix4d allocation() const {
    const double a = arm / std::sqrt(2.0);
    const double x[4] = {a, -a, -a, a}, y[4] = {a, a, -a, -a};
    const double spin[4] = {1, -1, 1, -1};  // +1: counter-clockwise
    Eigen::Matrix4d M;
    for (int i = 0; i < 4; ++i) M.col(i) << 1.0, y[i], -x[i], -spin[i] * k_d;
    return M;
  }
  Output mix(const Commands& c, double voltage) const {
    Eigen::Vector4d f;
    for (int i = 0; i < 4; ++i) f(i) = k_f * c(i) * c(i) * voltage / v0;
    const Eigen::Vector4d w = allocation() * f;
    return {w(0), w.tail<3>()};
  }
  // The inverse, for the test's closed loop: commands that produce (T, η) at this voltage.
  Commands commands_for(double thrust, const Eigen::Vector3d& eta, double voltage) const {
    Eigen::Vector4d w;
    w << thrust, eta;
    const Eigen::Vector4d f = allocation().partialPivLu().solve(w);
    Commands c;
    for (int i = 0; i < 4; ++i) c(i) = std::sqrt(std::max(f(i), 0.0) * v0 / (k_f * voltage));
    return c;
  }
};

// The same mixer returning the filter input directly (the other accepted return type).
struct VectorMixer : FakeQuadMixer {
  gust::DisturbanceInput<double> mix(const Commands& c, double voltage) const {
    const Output o = FakeQuadMixer::mix(c, voltage);
    return gust::make_disturbance_input(o.thrust, o.torque_B);
  }
};

gust::DisturbanceFilterConfig<double> filter_config() {
  gust::DisturbanceFilterConfig<double> c;
  c.body = gust_test::HoverSim::params();
  c.gate_pos = c.gate_vel = c.gate_att = c.gate_rate = 16.27;  // χ²₃ 99.9 %
  return c;
}

template <class Filter>
void closed_loop() {
  using Estimator = gust::DisturbanceEstimator<Filter, FakeQuadMixer>;
  Estimator est(Filter(filter_config()), FakeQuadMixer{});
  gust_test::HoverSim sim(21);
  gust_test::Rng rng(22);
  const FakeQuadMixer mixer;
  double t = 0, voltage = 12.4;
  CHECK(est.health() == gust::EstimatorHealth::kUninitialized);
  CHECK_FALSE(est.estimate().valid);
  bool saw_converging = false, saw_held = false, saw_reinit = false;
  for (int k = 0; k < 2500; ++k) {
    if (k == 300) {
      sim.f_ext_W = Eigen::Vector3d(0.4, -0.3, 0.9);
      sim.eta_ext_B = Eigen::Vector3d(0.03, -0.02, 0.005);
    }
    // Jittered period, some dropped frames (the filter sub-steps the long intervals).
    double dt = rng.uniform(0.007, 0.013);
    if (k % 97 == 50) dt = 0.045;
    sim.step(dt);
    t += dt;
    voltage -= 2e-4;  // the battery drains; the mixer's voltage term follows
    // The sim's controller has just computed the (T, η) it applies during the next interval;
    // the autopilot sends the ESC commands for them now.
    const auto cmd_next = mixer.commands_for(sim.thrust, sim.eta_prop, voltage);
    double v_in = voltage;
    if (k == 1200) v_in = std::numeric_limits<double>::quiet_NaN();  // a bad ADC reading
    gust::Status s;
    if (k == 1500) {
      // An outage of 0.8 s: the truth keeps flying, the estimator restarts from the data.
      for (int i = 0; i < 80; ++i) {
        sim.step(0.01);
        t += 0.01;
      }
      s = est.step(t, mixer.commands_for(sim.thrust, sim.eta_prop, voltage), voltage, sim.measure());
      CHECK(s == gust::Status::kFallback);
      saw_reinit = true;
      continue;
    }
    s = est.step(t, cmd_next, v_in, sim.measure());
    if (k == 0) CHECK(s == gust::Status::kOk);
    if (est.health() == gust::EstimatorHealth::kConverging) saw_converging = true;
    if (k == 1201) {
      // The prediction over the last interval used the held input of k = 1199.
      CHECK(s == gust::Status::kFallback);
      CHECK(est.health() == gust::EstimatorHealth::kDegraded);
      CHECK(est.estimate().valid);
      saw_held = true;
    }
    if (k == 800) {
      const Eigen::Vector4d x_before = est.filter().state().template head<4>();
      CHECK(est.step(t, cmd_next, voltage, sim.measure()) == gust::Status::kInvalidDt);  // repeated
      CHECK(est.step(t - 0.5, cmd_next, voltage, sim.measure()) == gust::Status::kInvalidDt);  // backwards
      CHECK(est.step(std::numeric_limits<double>::quiet_NaN(), cmd_next, voltage, sim.measure()) ==
            gust::Status::kInvalidDt);
      CHECK(est.filter().state().template head<4>() == x_before);
      CHECK(est.time() == t);
    }
    if (k > 700 && k < 1190) {
      REQUIRE(est.estimate().valid);
      CHECK((est.estimate().force_W - sim.f_ext_W).norm() < 0.2);
      CHECK((est.estimate().torque_B - sim.eta_ext_B).norm() < 0.01);
    }
  }
  CHECK(saw_converging);
  CHECK(saw_held);
  CHECK(saw_reinit);
  CHECK(est.health() == gust::EstimatorHealth::kHealthy);
  CHECK((est.estimate().force_W - sim.f_ext_W).norm() < 0.15);
  CHECK((est.estimate().torque_B - sim.eta_ext_B).norm() < 0.01);
  CHECK(est.estimate().force_cov.trace() < 3 * 0.5 * 0.5);
}

}  // namespace

TEST_CASE("front end with the EKF: ESC commands + voltage in, wrench + health out", "[estimation][frontend]") {
  closed_loop<gust::DisturbanceEkf<double>>();
}

TEST_CASE("front end with the UKF", "[estimation][frontend]") { closed_loop<gust::DisturbanceUkf<double>>(); }

TEST_CASE("front end reports a fault and recovers when good data return", "[estimation][frontend]") {
  gust::DisturbanceEstimatorConfig<double> ec;
  ec.fault_after = 10;
  gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, VectorMixer> est(
      gust::DisturbanceEkf<double>(filter_config()), VectorMixer{}, ec);
  gust_test::HoverSim sim(23);
  const VectorMixer mixer;
  double t = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 400; ++k) {
    sim.step(0.01);
    t += 0.01;
    REQUIRE(is_ok(est.step(t, mixer.commands_for(sim.thrust, sim.eta_prop, 12.0), 12.0, sim.measure())));
  }
  REQUIRE(est.health() == gust::EstimatorHealth::kHealthy);
  // The state estimator sends NaN and the voltage sensor fails: after fault_after steps, kFault.
  auto bad = sim.measure();
  bad.p_W(0) = nan;
  for (int k = 0; k < 15; ++k) {
    sim.step(0.01);
    t += 0.01;
    CHECK_FALSE(is_ok(est.step(t, mixer.commands_for(sim.thrust, sim.eta_prop, 12.0), nan, bad)));
  }
  CHECK(est.health() == gust::EstimatorHealth::kFault);
  CHECK_FALSE(est.estimate().valid);
  for (int k = 0; k < 300; ++k) {
    sim.step(0.01);
    t += 0.01;
    est.step(t, mixer.commands_for(sim.thrust, sim.eta_prop, 12.0), 12.0, sim.measure());
  }
  CHECK(est.health() == gust::EstimatorHealth::kHealthy);
  CHECK(est.estimate().valid);
  est.reset();
  CHECK(est.health() == gust::EstimatorHealth::kUninitialized);
  CHECK_FALSE(est.estimate().valid);
}

TEST_CASE("front end configuration is validated", "[estimation][frontend][config]") {
  gust::DisturbanceEstimatorConfig<double> ec;
  ec.max_step = 1.0;  // above the filter's max_dt (0.5 s)
  CHECK_THROWS_WITH((gust::DisturbanceEstimator<gust::DisturbanceUkf<double>, FakeQuadMixer>(
                        gust::DisturbanceUkf<double>(filter_config()), FakeQuadMixer{}, ec)),
                    Catch::Contains("max_step"));
  ec = {};
  ec.fault_after = 0;
  CHECK(ec.validate().message().find("fault_after") != std::string::npos);
}
