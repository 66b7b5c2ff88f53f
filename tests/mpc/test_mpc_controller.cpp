// The plain MpcController (the soft-constrained one is tested in test_mpc_controller_soft.cpp,
// the SQP's fallbacks in test_mpc_sqp.cpp, float in test_mpc_float.cpp): a position step
// closed on the prediction model, bad and garbage inputs give a finite level hover, no
// allocation in a control call, and invalid configurations run nothing and say why.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstddef>
#include <vector>

#include "controller_checks.hpp"

namespace {

using gust::Status;
using gust::mpc::MpcController;
using gust::mpc::MpcControllerConfig;
using gust::mpc::SqpMode;
using gust_test::finite_setpoint;
using gust_test::kNaN;
using gust_test::ModelLoop;

}  // namespace

TEST_CASE("mpc controller: a position step converges on the prediction model", "[mpc][controller]") {
  gust_test::check_position_step_converges<MpcController<double>>();
}

TEST_CASE("mpc controller: bad inputs give a finite level hover and say why", "[mpc][controller]") {
  MpcController<double> mpc;
  gust_test::LineReference<double> ref;
  ref.yaw = 0.3;
  ModelLoop loop;
  gust::AttitudeThrustSetpoint<double> sp;
  auto in = loop.input(&ref);
  in.state.p_W.x() = kNaN;
  CHECK(mpc.compute(in, &sp) == Status::kNanInput);
  CHECK(finite_setpoint(sp));
  CHECK(sp.thrust == Approx(0.7 * 9.81));
  CHECK(std::abs(gust::euler_from_quaternion(sp.q_W_B)(2) - 0.3) < 1e-12);
  in = loop.input(nullptr);
  CHECK(mpc.compute(in, &sp) == Status::kInvalidArgument);
  CHECK(finite_setpoint(sp));
  in = loop.input(&ref);
  in.state.q_W_B.coeffs().setZero();
  CHECK(mpc.compute(in, &sp) == Status::kNanInput);
  // A NaN force estimate marked valid is reported as the PID reports it (issue 15: it used to
  // be ignored silently); the next good call resets the status.
  in = loop.input(&ref);
  in.disturbance.force_W.y() = kNaN;
  CHECK(mpc.compute(in, &sp) == Status::kNanInput);
  CHECK(finite_setpoint(sp));
  CHECK(mpc.compute(loop.input(&ref), &sp) == Status::kOk);
  CHECK(mpc.compute(in, nullptr) == Status::kInvalidArgument);
}

TEST_CASE("mpc controller: never a NaN output on garbage inputs", "[mpc][controller]") {
  gust_test::Rng rng(621);  // test_mpc_controller_soft.cpp continues this sequence
  MpcController<double> mpc(gust_test::controller_config(false, SqpMode::kRealTimeIteration));
  gust_test::run_garbage_inputs(rng, &mpc);
}

TEST_CASE("mpc controller: no heap allocation in a control call", "[mpc][controller][alloc]") {
  gust_test::check_no_allocation_in_control_calls<MpcController<double>>();
}

TEST_CASE("mpc controller: an invalid configuration runs nothing and says why",
          "[mpc][controller][config]") {
  using Controller = MpcController<double>;
  CHECK(Controller().configured());
  CHECK(Controller().validation().ok());
  // The configuration's variant disagrees with the controller's type.
  MpcControllerConfig<double> cfg;
  cfg.ocp.soft.enabled = true;
  gust_test::check_invalid_controller<Controller>(cfg, "mpc_controller.mpc.soft.enabled");
  // Bad fields of the OCP and of the SQP options.
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.thrust_max = 4.0;
  gust_test::check_invalid_controller<Controller>(cfg, "mpc_controller.mpc.thrust_min");
  cfg = MpcControllerConfig<double>{};
  cfg.sqp.backtrack = 2.0;
  gust_test::check_invalid_controller<Controller>(cfg, "mpc_controller.sqp_options.backtrack");
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.mass = kNaN;  // the hover setpoint stays finite
  gust_test::check_invalid_controller<Controller>(cfg, "mpc_controller.mpc.mass");
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.N = -3;
  gust_test::check_invalid_controller<Controller>(cfg, "mpc_controller.mpc.N");
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.dare_max_iter = 2;
  gust_test::check_invalid_controller<Controller>(cfg, "mpc_controller.mpc.dare_max_iter");
}

TEST_CASE("mpc controller: the setpoint flies the plan's thrust axis at the reference heading", "[mpc][controller]") {
  // The model holds the measured yaw (0 here); a yaw reference of 0.8 rad must turn the heading
  // without rotating the thrust axis the plan was made for (issue 12: the angles used to be
  // sent with the reference yaw, which rotated the thrust direction by 0.8 rad about z).
  gust_test::LineReference<double> ref;
  ref.p0 = Eigen::Vector3d(0.5, 0.2, 0.0);  // an offset: the plan tilts
  ModelLoop loop;
  MpcController<double> level_heading, turned;
  gust::AttitudeThrustSetpoint<double> sp0, sp1;
  REQUIRE(level_heading.compute(loop.input(&ref), &sp0) == Status::kOk);
  ref.yaw = 0.8;
  REQUIRE(turned.compute(loop.input(&ref), &sp1) == Status::kOk);
  const Eigen::Vector3d z0 = sp0.q_W_B * Eigen::Vector3d::UnitZ(), z1 = sp1.q_W_B * Eigen::Vector3d::UnitZ();
  CHECK(z0.head<2>().norm() > 0.05);  // tilted at all
  CHECK((z1 - z0).norm() < 1e-9);
  CHECK(sp1.thrust == Approx(sp0.thrust));
  CHECK(gust::euler_from_quaternion(sp1.q_W_B)(2) == Approx(0.8));
}
