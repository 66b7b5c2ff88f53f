// The soft-constrained MpcController ("MPC + slack", SoftMpcController): the same checks as
// test_mpc_controller.cpp for the plain one, in a file of its own so that each file
// instantiates one controller type.
#include <catch2/catch.hpp>

#include "controller_checks.hpp"

namespace {

using gust::mpc::MpcControllerConfig;
using gust::mpc::SoftMpcController;
using gust::mpc::SqpMode;

}  // namespace

TEST_CASE("mpc controller + slack: a position step converges on the prediction model",
          "[mpc][controller]") {
  gust_test::check_position_step_converges<SoftMpcController<double>>();
}

TEST_CASE("mpc controller + slack: never a NaN output on garbage inputs", "[mpc][controller]") {
  // The plain controller's run (test_mpc_controller.cpp) draws first from this generator; its
  // draws are replayed, so that this run sees the inputs it saw when both shared one test.
  gust_test::Rng rng(621);
  gust_test::run_garbage_inputs<SoftMpcController<double>>(rng, nullptr);
  SoftMpcController<double> mpc(gust_test::controller_config(true, SqpMode::kRealTimeIteration));
  gust_test::run_garbage_inputs(rng, &mpc);
}

TEST_CASE("mpc controller + slack: no heap allocation in a control call", "[mpc][controller][alloc]") {
  gust_test::check_no_allocation_in_control_calls<SoftMpcController<double>>();
}

TEST_CASE("mpc controller + slack: an invalid configuration runs nothing and says why",
          "[mpc][controller][config]") {
  using Controller = SoftMpcController<double>;
  CHECK(Controller().configured());
  CHECK(Controller().config().ocp.soft.enabled);
  // The configuration's variant disagrees with the controller's type.
  gust_test::check_invalid_controller<Controller>(MpcControllerConfig<double>{},
                                                  "mpc_controller.mpc.soft.enabled");
  auto cfg = Controller::default_config();
  cfg.ocp.soft.e_max = -1.0;
  gust_test::check_invalid_controller<Controller>(cfg, "e_max");
}
