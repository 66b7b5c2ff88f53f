// Tests of the autopilot front end (gust/estimation/disturbance_estimator.hpp) on gust's rotor
// maps and mixer (the 700 g preset): ESC commands or PWM + battery voltage in, WrenchEstimate +
// health out; the filter input is the mixer's forward map of the commands; jittered timestamps, dropped frames (sub-stepped), a
// repeated and a backwards timestamp, a NaN voltage (input held), an outage (re-initialised),
// and a fault that clears when good data return. Both filters.
#include <catch2/catch.hpp>

#include "helpers/config_check.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "helpers/alloc_counter.hpp"
#include "helpers/hover_sim.hpp"
#include "helpers/random.hpp"

namespace {

// The paper's vehicle (gust's preset): its mixer closes the test's loop — the controller's
// (T, η) is allocated to ESC commands at the present battery voltage, which the front end
// maps back through the rotor maps.
Eigen::Vector4d commands_for(const gust::Mixer<double, 4>& mixer, double thrust, const Eigen::Vector3d& eta,
                             double voltage) {
  Eigen::Vector4d w;
  w << thrust, eta;
  gust::Mixer<double, 4>::Allocation a;
  mixer.allocate(w, voltage, a);
  return a.command;
}

gust::DisturbanceFilterConfig<double> filter_config() {
  gust::DisturbanceFilterConfig<double> c;
  c.gate_pos = c.gate_vel = c.gate_att = c.gate_rate = 16.27;  // χ²₃ 99.9 %
  return c;
}

template <class Filter>
void closed_loop() {
  using Estimator = gust::DisturbanceEstimator<Filter, 4>;
  Estimator est(gust_test::preset_vehicle(), filter_config());
  gust_test::HoverSim sim = gust_test::preset_hover_sim(21);
  gust_test::Rng rng(22);
  const gust::Mixer<double, 4>& mixer = est.mixer();
  CHECK(est.filter().config().body.mass == gust_test::preset_vehicle().mass);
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
    const auto cmd_next = commands_for(mixer, sim.thrust, sim.eta_prop, voltage);
    double v_in = voltage;
    if (k == 1200) v_in = std::numeric_limits<double>::quiet_NaN();  // a bad ADC reading
    gust::Status s;
    if (k == 1500) {
      // An outage of 0.8 s: the truth keeps flying, the estimator restarts from the data.
      for (int i = 0; i < 80; ++i) {
        sim.step(0.01);
        t += 0.01;
      }
      s = est.step(t, commands_for(mixer, sim.thrust, sim.eta_prop, voltage), voltage, sim.measure());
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
      // The default tuning follows a torque step within 0.3 s (issue 11); this bound is about
      // three times its steady-state RMS error here.
      CHECK((est.estimate().torque_B - sim.eta_ext_B).norm() < 0.015);
    }
  }
  CHECK(saw_converging);
  CHECK(saw_held);
  CHECK(saw_reinit);
  CHECK(est.health() == gust::EstimatorHealth::kHealthy);
  CHECK((est.estimate().force_W - sim.f_ext_W).norm() < 0.15);
  CHECK((est.estimate().torque_B - sim.eta_ext_B).norm() < 0.015);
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
  // No gates here: a rare gated outlier would be a (correctly reported) non-ok step.
  gust::DisturbanceFilterConfig<double> fc = gust::filter_config_for(gust_test::preset_vehicle());
  fc.gate_pos = fc.gate_vel = fc.gate_att = fc.gate_rate = 0;
  gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, 4> est(
      gust::DisturbanceEkf<double>(fc), gust::Mixer<double, 4>(gust_test::preset_vehicle()), ec);
  gust_test::HoverSim sim = gust_test::preset_hover_sim(23);
  const gust::Mixer<double, 4>& mixer = est.mixer();
  // PWM pulse widths, as an autopilot's actuator outputs.
  const auto pwm_for = [&](double thrust, const Eigen::Vector3d& eta, double voltage) {
    Eigen::Vector4d c = commands_for(mixer, thrust, eta, voltage);
    for (int i = 0; i < 4; ++i) c(i) = gust::pwm_from_command(c(i), gust_test::preset_vehicle().pwm);
    return c;
  };
  double t = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 400; ++k) {
    sim.step(0.01);
    t += 0.01;
    REQUIRE(is_ok(est.step_pwm(t, pwm_for(sim.thrust, sim.eta_prop, 12.0), 12.0, sim.measure())));
  }
  REQUIRE(est.health() == gust::EstimatorHealth::kHealthy);
  // The state estimator sends NaN and the voltage sensor fails: after fault_after steps, kFault.
  auto bad = sim.measure();
  bad.p_W(0) = nan;
  for (int k = 0; k < 15; ++k) {
    sim.step(0.01);
    t += 0.01;
    CHECK_FALSE(is_ok(est.step_pwm(t, pwm_for(sim.thrust, sim.eta_prop, 12.0), nan, bad)));
  }
  CHECK(est.health() == gust::EstimatorHealth::kFault);
  CHECK_FALSE(est.estimate().valid);
  for (int k = 0; k < 300; ++k) {
    sim.step(0.01);
    t += 0.01;
    est.step_pwm(t, pwm_for(sim.thrust, sim.eta_prop, 12.0), 12.0, sim.measure());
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
  const gust::DisturbanceEstimator<gust::DisturbanceUkf<double>, 4> est(gust_test::preset_vehicle(), filter_config(), ec);
  gust_test::check_unconfigured(est, "max_step");
  {
    auto e = est;
    gust::Vec<double, 4> u = gust::Vec<double, 4>::Constant(0.5);
    const auto z = gust::VehicleMeasurement<double>::from_euler(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                                Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    CHECK(e.step(0.0, u, 11.1, z) == gust::Status::kInvalidConfig);
    CHECK_FALSE(e.estimate().valid);
  }
  ec = {};
  ec.fault_after = 0;
  CHECK(ec.validate().message().find("fault_after") != std::string::npos);
  ec = {};
  ec.voltage_margin = 2.0;
  CHECK(ec.validate().message().find("voltage_margin") != std::string::npos);
}

TEST_CASE("front end input is the mixer's forward map of the ESC commands", "[estimation][frontend]") {
  gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, 4> est(gust_test::preset_vehicle(), filter_config());
  gust_test::HoverSim sim = gust_test::preset_hover_sim(5);
  const Eigen::Vector4d cmd(0.52, 0.55, 0.50, 0.53);
  const double voltage = 11.4;
  REQUIRE(est.step(0.0, cmd, voltage, sim.measure()) == gust::Status::kOk);
  gust::Mixer<double, 4>::Mix m;
  REQUIRE(est.mixer().mix(cmd, voltage, m) == gust::Status::kOk);
  CHECK(est.held_input() == m.wrench);
  // At the same commands a lower voltage gives less thrust (paper §II-B, Fig. 4).
  REQUIRE(est.step(0.01, cmd, 10.8, sim.measure()) == gust::Status::kOk);
  CHECK(est.held_input()(0) < m.wrench(0));
  const Eigen::Vector4d held = est.held_input();
  // A voltage reading outside the accepted band (a sensor fault) is not used: the input is held.
  est.step(0.02, cmd, 3.0, sim.measure());
  CHECK(est.last_mix_status() == gust::Status::kInvalidArgument);
  CHECK(est.held_input() == held);
  CHECK(est.step(0.03, cmd, 11.0, sim.measure()) == gust::Status::kFallback);  // predicted on the held input
  CHECK(est.last_mix_status() == gust::Status::kOk);
  // Commands beyond the ESC range are clipped by the mixer (reported, and used clipped).
  est.step(0.04, Eigen::Vector4d(1.3, 0.5, 0.5, 0.5), 11.0, sim.measure());
  CHECK(est.last_mix_status() == gust::Status::kSaturated);
  REQUIRE(est.mixer().mix(Eigen::Vector4d(1.0, 0.5, 0.5, 0.5), 11.0, m) == gust::Status::kOk);
  CHECK(est.held_input().isApprox(m.wrench));
}

TEST_CASE("front end steps allocate nothing", "[estimation][frontend][alloc]") {
  REQUIRE(gust_test::counting_operators_installed());
  gust::DisturbanceEstimator<gust::DisturbanceEkf<double>, 4> ekf(gust_test::preset_vehicle(), filter_config());
  gust::DisturbanceEstimator<gust::DisturbanceUkf<double>, 4> ukf(gust_test::preset_vehicle(), filter_config());
  gust_test::HoverSim sim = gust_test::preset_hover_sim(9);
  const Eigen::Vector4d cmd = commands_for(ekf.mixer(), sim.thrust, sim.eta_prop, 11.5);
  std::vector<gust::VehicleMeasurement<double>> z;
  for (int k = 0; k < 200; ++k) {
    sim.step(0.01);
    z.push_back(sim.measure());
  }
  std::size_t n = 0;
  {
    gust_test::AllocationGuard guard;
    for (int k = 0; k < 200; ++k) {
      ekf.step(0.01 * k, cmd, 11.5, z[static_cast<std::size_t>(k)]);
      ukf.step_pwm(0.01 * k, Eigen::Vector4d::Constant(1500.0), 11.5, z[static_cast<std::size_t>(k)]);
    }
    ekf.step(5.0, cmd, 11.5, z[0]);  // an outage: re-initialisation
    n = guard.count();
  }
  CHECK(n == 0);
  CHECK(ekf.filter().initialized());
}
