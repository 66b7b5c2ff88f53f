// Regression tests of issue 15's defects in gust/mpc: the SQP's horizon check, a null output,
// the fallback plan after a gap, large steps and far references, a QP stopped at its
// iteration limit, the dt and disturbance contracts shared with the PID, and weights that
// validate but cannot work. Each failed before its fix (the horizon and null-output checks
// predate these tests and are kept as guards).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller_checks.hpp"
#include "gust/mpc/qp/qp.hpp"

namespace {

using gust::Status;
using gust::mpc::FallbackKind;
using gust::mpc::MpcController;
using gust::mpc::MpcControllerConfig;
using gust_test::kNaN;
using gust_test::LineReference;
using gust_test::ModelLoop;

// A step from hover at (0, 0, 1) to `target`, closed on the prediction model for `seconds`:
// the lowest altitude, the lowest thrust (per unit mass) and the final error.
struct StepResult {
  double min_z = 1e9, min_thrust = 1e9, final_error = 0.0;
  int not_ok = 0;
};
StepResult fly_step(const Eigen::Vector3d& target, double seconds) {
  MpcController<double> mpc;
  LineReference<double> ref;
  ref.p0 = target;
  ModelLoop loop;
  loop.x(2) = 1.0;
  StepResult r;
  gust::AttitudeThrustSetpoint<double> sp;
  for (int i = 0; i < static_cast<int>(seconds / loop.dt); ++i) {
    const Status st = mpc.compute(loop.input(&ref), &sp);
    if (!gust::is_ok(st)) ++r.not_ok;
    loop.apply(sp, mpc.config());
    r.min_z = std::min(r.min_z, loop.x(2));
    r.min_thrust = std::min(r.min_thrust, sp.thrust / loop.mass);
  }
  r.final_error = (loop.x.segment<3>(0) - target).norm();
  return r;
}

}  // namespace

TEST_CASE("robustness: SQP step with data of a shorter horizon is rejected before any read",
          "[mpc][sqp][robust]") {
  // Issue 15 item 1: initialize() ran before the horizon check and read past the data's end.
  const auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpSolver<double, 0> sqp(cfg);
  gust::mpc::OcpData<double, 0> short_data(cfg.N - 5);
  const gust::Vec<double, 9> x0 = gust::Vec<double, 9>::Zero();
  CHECK(sqp.step(short_data, x0) == Status::kInvalidArgument);
  CHECK(sqp.first_input().allFinite());
}

TEST_CASE("robustness: MPC compute with a null output returns kInvalidArgument", "[mpc][controller][robust]") {
  MpcController<double> mpc;
  LineReference<double> ref;
  ModelLoop loop;
  CHECK(mpc.compute(loop.input(&ref), nullptr) == Status::kInvalidArgument);
}

TEST_CASE("robustness: after a gap the SQP falls back to hover, not to an outdated plan", "[mpc][sqp][robust]") {
  // Issue 15 item 6: shift() aged the plan by at most one interval per call, so after a 10 s
  // gap a failed solve replayed the 10-second-old command.
  const auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpSolver<double, 0> sqp(cfg);
  gust::mpc::OcpData<double, 0> data(cfg.N);
  gust_test::Rng rng(622);
  const auto in = gust_test::random_instance(rng, 1);
  gust_test::fill_data(in, cfg, data);
  REQUIRE(sqp.step(data, in.x0) == Status::kOk);
  sqp.shift(10.0 / cfg.Ts, data.a_ext);  // 10 s later
  CHECK(sqp.step(data, gust::Vec<double, 9>::Constant(kNaN)) == Status::kNanInput);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  CHECK(sqp.first_input().isApprox(gust::Vec<double, 3>(gust::kGravity, 0, 0)));
  // A huge or infinite age is harmless (the age is bounded before its cast to int).
  REQUIRE(sqp.step(data, in.x0) == Status::kOk);
  sqp.shift(std::numeric_limits<double>::infinity(), data.a_ext);
  CHECK(sqp.step(data, gust::Vec<double, 9>::Constant(kNaN)) == Status::kNanInput);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
}

TEST_CASE("robustness: MPC controller after a 10 s gap does not replay its old plan", "[mpc][controller][robust]") {
  // Issue 15 items 6 and 16: the controller passes a 10 s dt; a failing call after it used to
  // return the old plan's command (with kOk for the dt).
  MpcController<double> mpc;
  LineReference<double> ref;
  ref.p0 = Eigen::Vector3d(5, 0, 1);
  ModelLoop loop;
  loop.x(2) = 1.0;
  gust::AttitudeThrustSetpoint<double> sp;
  for (int i = 0; i < 20; ++i) {
    REQUIRE(gust::is_ok(mpc.compute(loop.input(&ref), &sp)));
    loop.apply(sp, mpc.config());
  }
  auto in = loop.input(&ref);
  in.dt = 10.0;
  in.t += 10.0;
  in.state.p_W.x() = kNaN;  // and the call fails
  CHECK(mpc.compute(in, &sp) == Status::kNanInput);
  CHECK(sp.thrust == Approx(loop.mass * gust::kGravity));
  CHECK((sp.q_W_B * Eigen::Vector3d::UnitZ()).z() > 1.0 - 1e-12);
}

TEST_CASE("robustness: MPC returns kInvalidDt for a NaN, negative or too long dt, as the PID",
          "[mpc][controller][robust]") {
  // Issue 15 item 16.
  for (double dt : {kNaN, -1.0, 1e6}) {
    MpcController<double> mpc;
    LineReference<double> ref;
    ref.p0 = Eigen::Vector3d(0, 0, 1);
    ModelLoop loop;
    loop.x(2) = 1.0;
    gust::AttitudeThrustSetpoint<double> sp;
    REQUIRE(mpc.compute(loop.input(&ref), &sp) == Status::kOk);
    auto in = loop.input(&ref);
    in.dt = dt;
    INFO("dt " << dt);
    CHECK(mpc.compute(in, &sp) == Status::kInvalidDt);
    CHECK(gust_test::finite_setpoint(sp));
    CHECK(sp.thrust == Approx(loop.mass * gust::kGravity).epsilon(0.05));  // still controls
    // A good dt afterwards is fine again.
    CHECK(mpc.compute(loop.input(&ref), &sp) == Status::kOk);
  }
}

TEST_CASE("robustness: MPC reports a valid but NaN disturbance as kNanInput, as the PID",
          "[mpc][controller][robust]") {
  // Issue 15 item 16: the estimate was silently ignored.
  MpcController<double> mpc;
  LineReference<double> ref;
  ModelLoop loop;
  auto in = loop.input(&ref);
  in.disturbance.valid = true;
  in.disturbance.force_W = Eigen::Vector3d(kNaN, 0, 0);
  gust::AttitudeThrustSetpoint<double> sp;
  CHECK(mpc.compute(in, &sp) == Status::kNanInput);
  CHECK(gust_test::finite_setpoint(sp));
  // Not valid: not used, not an error.
  in.disturbance.valid = false;
  CHECK(mpc.compute(in, &sp) == Status::kOk);
}

TEST_CASE("robustness: a 30 m MPC step does not dive", "[mpc][controller][robust]") {
  // Issue 15 item 11: the full position error in the cost traded altitude for tilt.
  const StepResult r = fly_step(Eigen::Vector3d(30, 0, 1), 30.0);
  INFO("min altitude " << r.min_z << " m, min thrust " << r.min_thrust << " m/s^2, final error "
                       << r.final_error << " m, calls not ok " << r.not_ok);
  CHECK(r.not_ok == 0);
  CHECK(r.min_z > 0.9);
  CHECK(r.min_thrust > 0.8 * gust::kGravity);
  CHECK(r.final_error < 0.05);
}

TEST_CASE("robustness: MPC flies towards references kilometres away", "[mpc][controller][robust]") {
  // Issue 15 item 11: references from about 3 km failed; at 1e8 m the QP reported infeasible.
  for (double d : {3e3, 1e5, 1e8}) {
    const StepResult r = fly_step(Eigen::Vector3d(d, 0, 1), 5.0);
    INFO("distance " << d << " m: min altitude " << r.min_z << ", calls not ok " << r.not_ok
                     << ", final error " << r.final_error);
    CHECK(r.not_ok == 0);
    CHECK(r.min_z > 0.9);
    CHECK(r.final_error < d - 2.0);  // it moved towards the reference
  }
}

TEST_CASE("robustness: the SQP's input-bounds-only QP never reports infeasible", "[mpc][sqp][robust]") {
  // Issue 15 item 11: with the data of a reference 1e8 m away (no controller to limit it) the
  // interior point method took its rounding for primal infeasibility. Such a QP is feasible
  // whatever its data; the solver now reports the iteration limit and the SQP its fallback.
  const auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  for (double d : {1e5, 1e8}) {
    gust::mpc::SqpSolver<double, 0> sqp(cfg);
    gust::mpc::OcpData<double, 0> data(cfg.N);
    LineReference<double> ref;
    ref.p0 = Eigen::Vector3d(d, 0, 1);
    for (int k = 0; k <= cfg.N; ++k) data.set_stage(k, ref.reference_at(k * cfg.Ts), 0.0, cfg);
    gust::Vec<double, 9> x0 = gust::Vec<double, 9>::Zero();
    x0(2) = 1.0;
    sqp.step(data, x0);
    INFO("distance " << d << ": qp " << gust::to_string(sqp.stats().qp_status));
    CHECK(sqp.stats().qp_status != Status::kInfeasible);
    CHECK(sqp.first_input().allFinite());
  }
}

TEST_CASE("robustness: a QP stopped at its iteration limit returns inputs within their bounds", "[qp][robust]") {
  // Issue 15 item 15: the last Newton point of the active-set method was returned as it was
  // (u0 = -266 for bounds [-1, 1]).
  using Qp = gust::mpc::OcpQp<double, 2, 1, 0>;
  using Solver = gust::mpc::OcpQpSolver<double, 2, 1, 0>;
  const int N = 10;
  Qp qp(N);
  for (int k = 0; k <= N; ++k) {
    auto& st = qp[k];
    st.A << 1, 0.1, 0, 1;
    st.B << 0.005, 0.1;
    st.Q = Eigen::Matrix2d::Identity() * (k == N ? 100.0 : 1.0);
    st.R.setConstant(1e-3);
    st.u_lb.setConstant(-1.0);
    st.u_ub.setConstant(1.0);
  }
  gust::mpc::QpOptions<double> opt;
  opt.max_iter_active_set = 1;
  opt.fallback_to_ipm = false;
  Solver solver(typename Solver::Dims{N}, opt);
  typename Solver::Solution sol(N);
  const Status s = solver.solve(qp, Eigen::Vector2d(100.0, 0.0), sol);
  REQUIRE(s != Status::kOk);
  for (int k = 0; k < N; ++k) {
    INFO("k " << k << ": u " << sol.u[static_cast<size_t>(k)](0));
    CHECK(std::abs(sol.u[static_cast<size_t>(k)](0)) <= 1.0);
  }
  // The interior point method at its iteration limit too.
  opt.algorithm = gust::mpc::QpAlgorithm::kInteriorPoint;
  opt.max_iter_ipm = 2;
  opt.polish = false;
  Solver ipm(typename Solver::Dims{N}, opt);
  REQUIRE(ipm.solve(qp, Eigen::Vector2d(100.0, 0.0), sol) != Status::kOk);
  for (int k = 0; k < N; ++k) CHECK(std::abs(sol.u[static_cast<size_t>(k)](0)) <= 1.0);
}

TEST_CASE("robustness: MPC weights and limits are validated to a usable range", "[mpc][config][robust]") {
  // Issue 15 item 18: weights of 1e300 validated and then failed every call with no message.
  auto bad = [](auto edit, const char* field) {
    MpcControllerConfig<double> c;
    edit(c);
    const gust::Validation v = MpcController<double>::validate(c);
    INFO(field << ": " << v.message());
    CHECK_FALSE(v.ok());
    CHECK(std::string(v.message()).find(field) != std::string::npos);
    CHECK(std::string(v.message()).find("must be in [") != std::string::npos);
    MpcController<double> mpc(c);
    CHECK_FALSE(mpc.configured());
  };
  bad([](auto& c) { c.ocp.q_pos.x() = 1e300; }, "q_pos");
  bad([](auto& c) { c.ocp.q_vel.z() = 1e300; }, "q_vel");
  bad([](auto& c) { c.ocp.q_att.x() = 1e300; }, "q_att");
  bad([](auto& c) { c.ocp.r_u.y() = 1e300; }, "r_u");
  bad([](auto& c) { c.ocp.mass = 1e300; }, "mass");
  bad([](auto& c) { c.ocp.Ts = 1e300; }, "Ts");
  bad([](auto& c) { c.ocp.thrust_max = 1e300; }, "thrust_max");
  bad([](auto& c) { c.ocp.soft.w_quad = 1e300; }, "w_quad");
  bad([](auto& c) { c.max_dt = 0.0; }, "max_dt");
  bad([](auto& c) { c.max_position_error = 1e30; }, "max_position_error");
  bad([](auto& c) { c.ocp.model.tau_roll = 1e300; }, "tau_roll");
  bad([](auto& c) { c.sqp.tol_stat = 1e300; }, "tol_stat");
  bad([](auto& c) { c.sqp.qp.alm_rho = 1e300; }, "alm_rho");
  bad([](auto& c) { c.sqp.qp.max_iter_ipm = 1000000000; }, "max_iter_ipm");
}
