// Closed-loop checks of the PID baseline (issue 5) in the simulator: the 1 m step responses the
// default tuning was chosen on, the ground-effect crossing and the 3 m/s gust landing with and
// without disturbance feed-forward, and the landings' land-mode reference. Compensation here is
// fed by the simulator's oracle (the true disturbance), the upper bound of what an estimator can
// deliver; the estimator-fed variants live with the estimators.
#include <catch2/catch.hpp>

#include <memory>
#include <vector>

#include "gust/control/pid.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenarios.hpp"

namespace {

using gust::sim::RunResult;

RunResult<4> fly(const gust::sim::Scenario<4>& s, bool compensate, std::uint64_t seed = 1) {
  gust::PidPositionController<double>::Config c;
  c.disturbance_feedforward = compensate;
  gust::PidPositionController<double> pid(c);
  gust::sim::OracleEstimator<4> oracle;
  gust::sim::RunOptions opt;
  opt.seed = seed;
  return gust::sim::run_scenario(s, pid, compensate ? &oracle : nullptr, opt);
}

/// Largest tilt and thrust of any setpoint in the run.
std::pair<double, double> max_tilt_thrust(const RunResult<4>& r) {
  double tilt = 0, thrust = 0;
  for (const auto& row : r.trace) {
    const Eigen::Vector3d z = row.setpoint.q_W_B * Eigen::Vector3d::UnitZ();
    tilt = std::max(tilt, std::acos(std::min(1.0, z.z())));
    thrust = std::max(thrust, row.setpoint.thrust);
  }
  return {tilt, thrust};
}

}  // namespace

TEST_CASE("PID 1 m steps in the simulator are overdamped (the baseline tuning)", "[sim][pid][closed_loop]") {
  const gust::PidPositionController<double>::Config c;
  for (char axis : {'x', 'z'}) {
    const auto r = fly(gust::sim::position_step_scenario(axis), false);
    const int i = axis == 'x' ? 0 : 2;
    const auto f = gust::sim::step_figures(r.trace, i, 1.0, 1.0);
    INFO(axis << ": rise " << f.rise_time << " s, t90 " << f.t90 << " s, overshoot " << 100 * f.overshoot
              << " %, dip " << 100 * f.dip << " %, settling(2 %) " << f.settling_2pct << " s");
    CHECK(r.controller_errors == 0);
    CHECK(f.overshoot <= 0.02);
    CHECK(f.dip <= 0.02);
    // The rise times the tuning reaches (docs/control.md, "Tunings"): x 0.60 s, z 0.48 s; a
    // regression of more than 10 % fails.
    CHECK(f.rise_time < (axis == 'x' ? 0.66 : 0.53));
    const auto [tilt, thrust] = max_tilt_thrust(r);
    CHECK(tilt <= c.setpoint.max_tilt + 1e-9);
    CHECK(thrust <= c.setpoint.max_thrust + 1e-9);
  }
}

TEST_CASE("PID over the table: ground effect deviates without compensation, far less with it",
          "[sim][pid][closed_loop]") {
  const auto s = gust::sim::ground_effect_scenario();
  const auto none = fly(s, false), comp = fly(s, true);
  const gust::sim::TimeWindow after_start{2.0, s.duration_s};
  const auto [lo0, hi0] = gust::sim::vertical_error_range(none.trace, after_start);
  const auto [lo1, hi1] = gust::sim::vertical_error_range(comp.trace, after_start);
  INFO("no compensation: e_z in [" << 100 * lo0 << ", " << 100 * hi0 << "] cm; oracle compensation: ["
                                   << 100 * lo1 << ", " << 100 * hi1 << "] cm");
  // Without compensation the table pushes the vehicle up at the near edge and the charged
  // integrator pulls it down after the far edge: both signs appear (the paper's bands are
  // checked with the EKF in test_disturbance_estimation.cpp).
  CHECK(hi0 > 0.015);
  CHECK(lo0 < -0.005);
  CHECK(std::max(-lo1, hi1) <= 0.025);
  CHECK(std::max(-lo1, hi1) < 0.5 * std::max(-lo0, hi0));
  CHECK(none.controller_errors == 0);
  CHECK(comp.controller_errors == 0);
}

TEST_CASE("PID landing through the 3 m/s gust: compensation reduces the horizontal deviation",
          "[sim][pid][closed_loop]") {
  const auto s = gust::sim::gust_landing_scenario(3.0);
  const auto none = fly(s, false), comp = fly(s, true);
  const double d0 = gust::sim::max_horizontal_deviation(none.trace);
  const double d1 = gust::sim::max_horizontal_deviation(comp.trace);
  INFO("max horizontal deviation: no compensation " << 100 * d0 << " cm, oracle compensation " << 100 * d1 << " cm");
  CHECK(d1 < 0.5 * d0);
  CHECK(d0 > 0.03);  // the gust is felt at all
  // Landed (the runner stops the motion at touchdown) at a moderate speed.
  CHECK(none.trace.back().on_ground);
  CHECK(comp.trace.back().on_ground);
  CHECK(comp.touchdown_speed < 0.6);
  for (const auto* r : {&none, &comp}) {
    const auto [tilt, thrust] = max_tilt_thrust(*r);
    CHECK(tilt <= gust::AccelerationToAttitude<double>::Config{}.max_tilt + 1e-9);
    CHECK(std::isfinite(thrust));
  }
}

TEST_CASE("landing reference: the path's guidance, then a timed land-mode descent to the path's end",
          "[sim][guidance]") {
  using gust::sim::LandingReference;
  using gust::sim::PathReference;
  const Eigen::Vector3d start(0.3, -0.2, 2.0), end(0.3, -0.2, -0.5);
  const double speed = 0.4, z_handover = 0.5;
  LandingReference land(std::make_unique<PathReference>(std::vector<Eigen::Vector3d>{start, end}, speed, 0.0),
                        z_handover, speed, end.z());
  PathReference path(std::vector<Eigen::Vector3d>{start, end}, speed, 0.0);
  land.reset();
  path.reset();
  gust::RigidBodyState<double> m;
  m.p_W = Eigen::Vector3d(0.35, -0.2, 1.2);  // 5 cm off the path, above the handover
  REQUIRE(gust::is_ok(land.update(1.0, m)));
  REQUIRE(gust::is_ok(path.update(1.0, m)));
  CHECK_FALSE(land.landing());
  for (double tau : {0.0, 0.5, 2.0}) {
    const auto a = land.source().reference_at(tau), b = path.source().reference_at(tau);
    CHECK((a.p_W - b.p_W).norm() == 0.0);
    CHECK((a.v_W - b.v_W).norm() == 0.0);
  }
  // Below the handover height: from the path's reference there, down in time at the speed,
  // whatever the vehicle does (here it stays put, as on a ground-effect cushion).
  m.p_W.z() = 0.49;
  REQUIRE(gust::is_ok(land.update(2.0, m)));
  REQUIRE(gust::is_ok(path.update(2.0, m)));
  REQUIRE(land.landing());
  const double z0 = land.source().reference_at(0.0).p_W.z();
  CHECK(z0 == path.source().reference_at(0.0).p_W.z());  // the path's point then
  for (double t : {2.5, 3.0, 4.0}) {
    REQUIRE(gust::is_ok(land.update(t, m)));
    const auto r = land.source().reference_at(0.25);
    CHECK(r.p_W.z() == Approx(z0 - speed * (t - 2.0 + 0.25)).margin(1e-12));
    CHECK(r.v_W.z() == Approx(-speed));
    CHECK(r.p_W.head<2>().isApprox(start.head<2>()));  // horizontally still the path's point
    CHECK(r.v_W.head<2>().norm() == 0.0);
    CHECK(r.tangent_W.isApprox(-Eigen::Vector3d::UnitZ()));
  }
  // It bottoms out at the path's end and holds there.
  REQUIRE(gust::is_ok(land.update(20.0, m)));
  const auto r = land.source().reference_at(1.0);
  CHECK(r.p_W.z() == end.z());
  CHECK(r.v_W.norm() == 0.0);
  // reset() starts over on the path.
  land.reset();
  m.p_W.z() = 1.5;
  REQUIRE(gust::is_ok(land.update(0.5, m)));
  CHECK_FALSE(land.landing());
}

TEST_CASE("PID landings with the floor's ground effect reach the floor, without and with compensation",
          "[sim][pid][closed_loop]") {
  for (double speed : {0.0, 10.0}) {
    const auto s = gust::sim::gust_landing_scenario(speed);
    for (bool comp : {false, true}) {
      const auto r = fly(s, comp);
      INFO(speed << " m/s, compensation " << comp << ": touchdown at " << r.touchdown_speed << " m/s");
      CHECK(r.trace.back().on_ground);
      CHECK(r.touchdown_speed < 0.6);
    }
  }
}
