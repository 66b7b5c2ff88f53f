// The MPC built the way PX4 (NuttX) and ArduPilot (ChibiOS) build it: this file and its Catch2
// main are compiled with -fno-exceptions -fno-rtti. Both controller variants construct and run,
// and an invalid configuration comes back as Status::kInvalidConfig with a finite level hover.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "gust/mpc/mpc_controller.hpp"

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(__GXX_RTTI) || defined(__cpp_rtti)
#error "test_mpc_noexcept.cpp is the MPC's -fno-exceptions -fno-rtti build: compile it with both flags"
#endif

namespace {

using gust::Status;

struct Hold final : gust::ReferenceSource<double> {
  gust::PositionReference<double> reference_at(double) const noexcept override {
    gust::PositionReference<double> r;
    r.p_W = gust::Vec3<double>(0.5, -0.2, 1.0);
    r.tangent_W = gust::Vec3<double>(0, 0, 1);
    return r;
  }
};

gust::ControllerInput<double> input_at(double t, const gust::ReferenceSource<double>* ref) {
  gust::ControllerInput<double> in;
  in.t = t;
  in.dt = 0.01;
  in.reference = ref;
  in.state.p_W = gust::Vec3<double>(0.4, -0.1, 1.0);
  in.disturbance.force_W = gust::Vec3<double>(0.5, 0.0, 0.0);
  in.disturbance.valid = true;
  return in;
}

bool finite_setpoint(const gust::AttitudeThrustSetpoint<double>& sp) {
  return std::isfinite(sp.thrust) && sp.q_W_B.coeffs().allFinite() && std::isfinite(sp.yaw_rate);
}

template <typename Controller>
void runs(const typename Controller::Config& cfg) {
  Controller mpc(cfg);
  REQUIRE(mpc.configured());
  Hold ref;
  gust::AttitudeThrustSetpoint<double> sp;
  for (int k = 0; k < 20; ++k) {
    const Status st = mpc.compute(input_at(0.01 * k, &ref), &sp);
    INFO(mpc.name() << " call " << k << ": " << gust::to_string(st));
    CHECK(gust::is_ok(st));
    CHECK(finite_setpoint(sp));
  }
  CHECK(sp.thrust > 0.0);
}

}  // namespace

TEST_CASE("mpc noexcept: the plain and the soft-constrained controller run", "[mpc][noexcept]") {
  runs<gust::mpc::MpcController<double>>(gust::mpc::MpcController<double>::default_config());
  runs<gust::mpc::SoftMpcController<double>>(gust::mpc::SoftMpcController<double>::default_config());
}

TEST_CASE("mpc noexcept: an invalid configuration is a status, not an exception", "[mpc][noexcept]") {
  auto cfg = gust::mpc::SoftMpcController<double>::default_config();
  cfg.ocp.thrust_max = 4.0;
  gust::mpc::SoftMpcController<double> mpc(cfg);
  CHECK_FALSE(mpc.configured());
  CHECK(std::string(mpc.validation().message()).find("mpc_controller.mpc.thrust_min") != std::string::npos);
  Hold ref;
  gust::AttitudeThrustSetpoint<double> sp;
  CHECK(mpc.compute(input_at(0.0, &ref), &sp) == Status::kInvalidConfig);
  CHECK(finite_setpoint(sp));
  // The plain controller given the soft variant's configuration.
  gust::mpc::MpcController<double> plain(gust::mpc::SoftMpcController<double>::default_config());
  CHECK_FALSE(plain.configured());
  CHECK(std::string(plain.validation().message()).find("mpc.soft.enabled") != std::string::npos);
  CHECK(plain.compute(input_at(0.0, &ref), &sp) == Status::kInvalidConfig);
  CHECK(finite_setpoint(sp));
}
