// Issue 4's simulator checks of gust's disturbance filters, fed exactly as on the vehicle through
// the autopilot front end (ESC commands, measured battery voltage, the state estimator's output)
// by gust::sim::FilterEstimator:
//  - weight drop (paper §V-C, Fig. 6), mocap-grade, EKF at 100 Hz: force and torque estimates
//    converge to the truth; t90 ≤ 1.1 s (force) and ≤ 1.0 s (torque); steady-state force σ ≤ 0.05 N;
//  - the UKF at 100 Hz with the same noise settings matches the EKF (RMS difference bounded);
//  - GPS-grade: the force estimate still converges; t90 and σ reported and bounded;
// and the EKF-compensated PID: the ground-effect flight over the table (§V-E: the uncompensated
// overshoot and the integrator's undershoot, |e_z| ≤ 2.5 cm with compensation) and the 3 m/s gust
// landing (smaller maximum horizontal deviation than without compensation).
// The controller does not use the estimate in the weight-drop runs (the estimator is judged
// alone, as in Fig. 6); it does in the issue 5 runs.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "gust/control/pid.hpp"
#include "gust/sim/filter_estimator.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenarios.hpp"

namespace {

using gust::sim::StateSensorParams;

constexpr double kCut = 10.0;      // payload cut [s] (weight_drop_scenario's default)
constexpr double kSteady = 3.0;    // steady-state window starts this long after the cut [s]

template <class Estimator>
gust::sim::RunResult<4> weight_drop(const StateSensorParams& sensor, std::uint64_t seed, Estimator* est = nullptr) {
  const auto scenario = gust::sim::weight_drop_scenario(sensor, kCut, 16.0);
  gust::PidPositionController<double>::Config pc;
  pc.disturbance_feedforward = false;
  gust::PidPositionController<double> pid(pc);
  Estimator local("est", scenario.sim.vehicle, gust::sim::tuning_for(sensor));
  gust::sim::RunOptions opt;
  opt.seed = seed;
  return gust::sim::run_scenario<4>(scenario, pid, est != nullptr ? est : &local, opt);
}

void report(const char* what, std::uint64_t seed, const gust::sim::DisturbanceStepFigures& f) {
  std::printf("%s seed %llu: force t90 %.2f s (z), torque t90 %.2f / %.2f s (x / y); steady force sigma %.4f %.4f %.4f N, "
              "mean error %.4f %.4f %.4f N; torque sigma %.5f %.5f %.5f N m\n",
              what, static_cast<unsigned long long>(seed), f.force_t90(2), f.torque_t90(0), f.torque_t90(1),
              f.force_sigma(0), f.force_sigma(1), f.force_sigma(2), f.force_error(0), f.force_error(1),
              f.force_error(2), f.torque_sigma(0), f.torque_sigma(1), f.torque_sigma(2));
}

}  // namespace

TEST_CASE("weight drop, mocap grade, EKF at 100 Hz: t90 and steady-state sigma", "[sim][estimation][weight_drop]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto r = weight_drop<gust::sim::EkfEstimator>(StateSensorParams::mocap(), seed);
    CHECK(r.estimator_errors == 0);
    const auto f = gust::sim::disturbance_step_figures(r.trace, kCut, kSteady);
    report("weight drop EKF mocap", seed, f);
    // The payload hangs below the front-right foot: its weight steps f_z and η_x, η_y.
    REQUIRE(std::isfinite(f.force_t90(2)));
    REQUIRE(std::isfinite(f.torque_t90(0)));
    REQUIRE(std::isfinite(f.torque_t90(1)));
    CHECK(std::isnan(f.force_t90(0)));  // no step along x, y: not counted
    CHECK(f.force_t90_max() <= 1.1);
    CHECK(f.torque_t90_max() <= 1.0);
    CHECK(f.force_sigma.maxCoeff() <= 0.05);
    // Converged to the truth (not merely settled): the mean error after the cut is small.
    CHECK(f.force_error.cwiseAbs().maxCoeff() < 0.03);
    CHECK(f.torque_error.cwiseAbs().maxCoeff() < 0.003);
    // And before the cut, with the payload on, too.
    double max_err_on = 0.0;
    for (const auto& row : r.trace)
      if (row.t > 5.0 && row.t < kCut) {
        REQUIRE(row.estimate.valid);
        max_err_on = std::max(max_err_on, (row.estimate.force_W - row.f_ext_true).norm());
      }
    CHECK(max_err_on < 0.1);
  }
}

TEST_CASE("weight drop: the UKF at 100 Hz with the same noise settings matches the EKF", "[sim][estimation][weight_drop]") {
  gust::sim::EkfEstimator* no_ekf = nullptr;
  gust::sim::UkfEstimator* no_ukf = nullptr;
  const auto e = weight_drop(StateSensorParams::mocap(), 1, no_ekf);
  const auto u = weight_drop(StateSensorParams::mocap(), 1, no_ukf);
  REQUIRE(e.trace.size() == u.trace.size());
  CHECK(u.estimator_errors == 0);
  double sf = 0, st = 0, max_f = 0;
  int n = 0;
  for (std::size_t k = 0; k < e.trace.size(); ++k) {
    const auto& a = e.trace[k].estimate;
    const auto& b = u.trace[k].estimate;
    if (!a.valid || !b.valid) continue;
    sf += (a.force_W - b.force_W).squaredNorm();
    st += (a.torque_B - b.torque_B).squaredNorm();
    max_f = std::max(max_f, (a.force_W - b.force_W).norm());
    ++n;
  }
  REQUIRE(n > 1400);  // valid for nearly all of the 16 s at 100 Hz
  const double rms_f = std::sqrt(sf / n), rms_t = std::sqrt(st / n);
  std::printf("weight drop UKF vs EKF (100 Hz, same settings): RMS difference force %.2e N, torque %.2e N m, "
              "max force difference %.2e N over %d samples\n",
              rms_f, rms_t, max_f, n);
  CHECK(rms_f < 0.01);   // ≪ the estimates' own steady-state σ (≈ 0.02 N)
  CHECK(rms_t < 0.001);  // ≪ their torque σ (≈ 0.002 N m)
  const auto fu = gust::sim::disturbance_step_figures(u.trace, kCut, kSteady);
  report("weight drop UKF mocap", 1, fu);
  CHECK(fu.force_t90_max() <= 1.1);
  CHECK(fu.torque_t90_max() <= 1.0);
}

TEST_CASE("weight drop, GPS grade: the force estimate still converges", "[sim][estimation][weight_drop]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    gust::sim::EkfEstimator* none = nullptr;
    const auto r = weight_drop(StateSensorParams::gps(), seed, none);
    CHECK(r.estimator_errors == 0);
    const auto f = gust::sim::disturbance_step_figures(r.trace, kCut, kSteady);
    report("weight drop EKF gps", seed, f);
    REQUIRE(std::isfinite(f.force_t90(2)));
    CHECK(f.force_t90(2) <= 1.5);
    CHECK(f.force_sigma.maxCoeff() <= 0.1);
    // Vertically unbiased; horizontally the IMU-only attitude error (≈ 1°, slowly wandering)
    // tilts the thrust the filter believes: m g sin(1°) ≈ 0.12 N shows up as horizontal force.
    CHECK(std::abs(f.force_error(2)) < 0.05);
    CHECK(f.force_error.head<2>().cwiseAbs().maxCoeff() < 0.35);
  }
}

namespace {
gust::sim::RunResult<4> flown(const gust::sim::Scenario<4>& scenario, bool with_ekf, std::uint64_t seed = 1,
                              gust::PidPositionController<double>::Config pc = {}) {
  pc.disturbance_feedforward = with_ekf;
  gust::PidPositionController<double> pid(pc);
  gust::sim::EkfEstimator ekf("ekf", scenario.sim.vehicle, gust::sim::tuning_for(scenario.sensor));
  gust::sim::RunOptions opt;
  opt.seed = seed;
  return gust::sim::run_scenario<4>(scenario, pid, with_ekf ? &ekf : nullptr, opt);
}
}  // namespace

TEST_CASE("ground effect over the table (paper §V-E): PID overshoot, integrator undershoot, EKF within 2.5 cm",
          "[sim][estimation][ground_effect]") {
  const auto scenario = gust::sim::ground_effect_scenario();
  const gust::PidPositionController<double>::Config pid_default;
  auto no_integral = pid_default;
  no_integral.ki.setZero();
  const auto none = flown(scenario, false);
  const auto comp = flown(scenario, true);
  const auto pd_only = flown(scenario, false, 1, no_integral);
  const gust::sim::TimeWindow flight{2.0, scenario.duration_s};
  // The far edge is behind the vehicle once its rear rotor disk has left the table.
  const auto& veh = scenario.sim.vehicle;
  const double footprint = veh.rotor_position_B.row(0).maxCoeff() + scenario.sim.motors.rotor_radius;
  const double t_exit = 2.0 + (gust::sim::scenario_geometry::kTableX1 + footprint + 1.0) /
                                  gust::sim::scenario_geometry::kGroundEffectSpeed;
  const gust::sim::TimeWindow after_exit{t_exit, scenario.duration_s};
  const auto z0 = gust::sim::vertical_error_range(none.trace, flight);
  const auto z0_after = gust::sim::vertical_error_range(none.trace, after_exit);
  const auto z1 = gust::sim::vertical_error_range(comp.trace, flight);
  const auto zp = gust::sim::vertical_error_range(pd_only.trace, after_exit);
  std::printf("ground effect, PID: e_z %.2f .. %.2f cm without compensation (after the far edge %.2f cm), "
              "%.2f .. %.2f cm with the EKF; k_i = 0: %.2f cm after the far edge\n",
              100 * z0.first, 100 * z0.second, 100 * z0_after.first, 100 * z1.first, 100 * z1.second,
              100 * zp.first);
  CHECK(none.controller_errors == 0);
  CHECK(comp.controller_errors == 0);
  CHECK(comp.estimator_errors == 0);
  // The paper: "overshoots the position reference by 5 cm to 10 cm" entering the table.
  CHECK(z0.second >= 0.05);
  CHECK(z0.second <= 0.10);
  // "within 2.5 cm of the position reference at all times" with compensation.
  CHECK(std::max(-z1.first, z1.second) <= 0.025);
  // After the far edge the integral charged over the table pulls the vehicle below the
  // reference: the paper's "around 10 cm", read as [7.5, 12.5] cm.
  CHECK(-z0_after.first >= 0.075);
  CHECK(-z0_after.first <= 0.125);
  // ... and it is the integrator's: without it the vehicle does not go below the reference
  // after the edge.
  CHECK(-zp.first < 0.3 * -z0_after.first);
}

TEST_CASE("issue 5: 3 m/s gust landing, EKF compensation reduces the horizontal deviation", "[sim][estimation][gust_landing]") {
  const auto scenario = gust::sim::gust_landing_scenario(3.0);
  const auto none = flown(scenario, false);
  const auto comp = flown(scenario, true);
  const double d0 = gust::sim::max_horizontal_deviation(none.trace);
  const double d1 = gust::sim::max_horizontal_deviation(comp.trace);
  std::printf("gust landing 3 m/s, PID: max horizontal deviation %.2f cm without, %.2f cm with EKF compensation "
              "(%+.0f %%)\n",
              100 * d0, 100 * d1, 100 * (1 - d1 / d0));
  CHECK(d1 < d0);
}
