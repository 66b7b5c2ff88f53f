// Test bodies shared by the plain and the soft-constrained controller's test files, so that
// each file instantiates one controller type: a position step closed on the prediction model,
// garbage inputs, no allocation in a control call, and invalid configurations.
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

#include "gust/mpc/mpc_controller.hpp"
#include "helpers/alloc_counter.hpp"
#include "mpc_test_support.hpp"

namespace gust_test {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Closed loop on the MPC's own prediction model (RK4 at the control rate): the controller's
// setpoint is turned back into (T, φ_ref, θ_ref) and integrated.
struct ModelLoop {
  gust::mpc::ShootingModel<double> plant;
  gust::Vec<double, 9> x = gust::Vec<double, 9>::Zero();
  double t = 0.0, dt = 0.01, mass = 0.7;
  Eigen::Vector3d f_ext = Eigen::Vector3d::Zero();
  ModelLoop() : plant(gust::mpc::ModelParams<double>{}, 0.01) {}

  gust::ControllerInput<double> input(const gust::ReferenceSource<double>* ref) const {
    gust::ControllerInput<double> in;
    in.t = t;
    in.dt = dt;
    in.reference = ref;
    in.state.p_W = x.segment<3>(0);
    in.state.v_W = x.segment<3>(3);
    in.state.q_W_B = gust::quaternion_from_euler(Eigen::Vector3d(x.segment<3>(6)));
    in.disturbance.force_W = f_ext;
    in.disturbance.valid = true;
    return in;
  }
  void apply(const gust::AttitudeThrustSetpoint<double>& sp, const gust::mpc::MpcControllerConfig<double>& cfg) {
    const Eigen::Vector3d e = gust::euler_from_quaternion(sp.q_W_B);
    const gust::Vec<double, 3> u(sp.thrust / mass, e(0), e(1));
    gust::Vec<double, 3> uu = u;
    (void)cfg;
    x = plant.step(x, uu, f_ext / mass);
    x(8) = e(2);  // the attitude controller tracks the yaw reference
    t += dt;
  }
};

inline bool finite_setpoint(const gust::AttitudeThrustSetpoint<double>& sp) {
  return std::isfinite(sp.thrust) && sp.q_W_B.coeffs().allFinite() && std::isfinite(sp.yaw_rate);
}

inline gust::mpc::MpcControllerConfig<double> controller_config(bool soft, gust::mpc::SqpMode mode) {
  gust::mpc::MpcControllerConfig<double> cfg;
  cfg.ocp.soft.enabled = soft;
  cfg.sqp.mode = mode;
  return cfg;
}

template <typename Controller>
void check_position_step_converges() {
  using gust::Status;
  using gust::mpc::FallbackKind;
  using gust::mpc::SqpMode;
  for (SqpMode mode : {SqpMode::kRealTimeIteration, SqpMode::kFull}) {
    auto cfg = controller_config(Controller::kSoft, mode);
    // A 1.2 m step against a 5 cm soft corridor: the cold start is far from the solution and
    // Gauss-Newton converges slowly there; the unconverged iterate is better than hover.
    cfg.sqp.accept_unconverged = true;
    Controller mpc(cfg);
    LineReference<double> ref;
    ref.p0 = Eigen::Vector3d(1.0, -0.5, 0.3);
    ModelLoop loop;
    loop.f_ext = Eigen::Vector3d(1.0, 0.0, 0.0);  // known force, fed forward
    gust::AttitudeThrustSetpoint<double> sp;
    double max_err_late = 0.0, final_err = 0.0;
    for (int i = 0; i < 600; ++i) {
      const Status st = mpc.compute(loop.input(&ref), &sp);
      INFO(mpc.name() << (mode == SqpMode::kFull ? " full" : " rti") << " call " << i << ": "
                      << gust::to_string(st) << ", qp " << gust::to_string(mpc.sqp_stats().qp_status)
                      << ", kkt " << mpc.sqp_stats().kkt() << ", sqp iterations " << mpc.sqp_stats().iterations);
      REQUIRE((gust::is_ok(st) || (mode == SqpMode::kFull && st == Status::kMaxIter)));
      REQUIRE(mpc.sqp_stats().fallback == FallbackKind::kNone);
      REQUIRE(finite_setpoint(sp));
      loop.apply(sp, cfg);
      if (loop.t > 4.0) max_err_late = std::max(max_err_late, (loop.x.segment<3>(0) - ref.p0).norm());
      final_err = (loop.x.segment<3>(0) - ref.p0).norm();
    }
    INFO(mpc.name() << (mode == SqpMode::kFull ? " full" : " rti"));
    CHECK(max_err_late < 0.05);
    CHECK(final_err < 0.01);
    CHECK(mpc.stats().iterations >= 1);
  }
}

// 200 calls with one input made garbage (NaN or huge) at random; with `mpc` null only the
// random draws are made (they do not depend on the controller), which replays the generator.
template <typename Controller>
void run_garbage_inputs(Rng& rng, Controller* mpc) {
  LineReference<double> ref;
  ModelLoop loop;
  gust::AttitudeThrustSetpoint<double> sp;
  for (int i = 0; i < 200; ++i) {
    auto in = loop.input(&ref);
    const int which = rng.integer(0, 7);
    const double bad = rng.uniform() < 0.5 ? kNaN : rng.uniform(-1e6, 1e6);
    if (which == 0) in.state.p_W(rng.integer(0, 2)) = bad;
    if (which == 1) in.state.v_W(rng.integer(0, 2)) = bad;
    if (which == 2) in.state.q_W_B.coeffs()(rng.integer(0, 3)) = bad;
    if (which == 3) in.disturbance.force_W(rng.integer(0, 2)) = bad;
    if (which == 4) in.dt = bad;
    if (which == 5) ref.p0(rng.integer(0, 2)) = bad;
    if (mpc != nullptr) {
      mpc->compute(in, &sp);
      REQUIRE(finite_setpoint(sp));
    }
    ref.p0 = rng.vec<3>(-1, 1);
    if (rng.uniform() < 0.7 && mpc != nullptr) loop.apply(sp, gust::mpc::MpcControllerConfig<double>{});
    if (!loop.x.allFinite() || loop.x.norm() > 100) loop.x.setZero();
  }
}

template <typename Controller>
void check_no_allocation_in_control_calls() {
  using gust::mpc::SqpMode;
  for (SqpMode mode : {SqpMode::kRealTimeIteration, SqpMode::kFull}) {
    const auto cfg = controller_config(Controller::kSoft, mode);
    Controller mpc(cfg);
    LineReference<double> ref;
    ref.p0 = Eigen::Vector3d(0.5, 0.2, 0.0);
    ref.v = Eigen::Vector3d(0, 0, -0.5);
    ModelLoop loop;
    loop.f_ext = Eigen::Vector3d(2.0, 0, 0);
    gust::AttitudeThrustSetpoint<double> sp;
    for (int i = 0; i < 5; ++i) {  // warm-up (first call initialises)
      mpc.compute(loop.input(&ref), &sp);
      loop.apply(sp, cfg);
    }
    AllocationGuard guard;
    for (int i = 0; i < 100; ++i) {
      auto in = loop.input(&ref);
      if (i == 50) in.state.v_W.x() = kNaN;  // a fallback call too
      mpc.compute(in, &sp);
      loop.apply(sp, cfg);
    }
    const std::size_t allocations = guard.count();  // before Catch2 allocates messages
    INFO(mpc.name() << (mode == SqpMode::kFull ? " full" : " rti"));
    CHECK(allocations == 0u);
  }
}

// A controller built from an invalid configuration: not configured, says why (the same message
// as the static check), and every call returns kInvalidConfig with a finite level hover.
template <typename Controller>
void check_invalid_controller(const gust::mpc::MpcControllerConfig<double>& cfg, const char* field) {
  using gust::Status;
  Controller mpc(cfg);
  const gust::Validation v = mpc.validation();
  INFO(mpc.name() << ": expected a message naming " << field << ", got: " << v.c_str());
  CHECK_FALSE(mpc.configured());
  CHECK(v.message() == Controller::validate(cfg).message());
  CHECK_THAT(std::string(v.message()), Catch::Contains(field));
  LineReference<double> ref;
  ref.p0 = Eigen::Vector3d(1, 0, 1);
  ModelLoop loop;
  loop.x(8) = 0.4;
  for (int i = 0; i < 3; ++i) {
    gust::AttitudeThrustSetpoint<double> sp;
    sp.thrust = kNaN;
    CHECK(mpc.compute(loop.input(&ref), &sp) == Status::kInvalidConfig);
    CHECK(mpc.status() == Status::kInvalidConfig);
    CHECK(finite_setpoint(sp));
    CHECK(sp.thrust > 0.0);
    const Eigen::Vector3d e = gust::euler_from_quaternion(sp.q_W_B);
    CHECK(e(0) == Approx(0.0).margin(1e-12));
    CHECK(e(1) == Approx(0.0).margin(1e-12));
    CHECK(e(2) == Approx(0.4));  // holds the measured yaw
    mpc.reset();
  }
  CHECK(mpc.compute(loop.input(&ref), nullptr) == Status::kInvalidConfig);
}

}  // namespace gust_test
