// The MpcController and the SQP's robustness: fallbacks (NaN input, failed QP, exhausted plan),
// never a NaN output, no allocation in a control call, a closed loop on the prediction model,
// and float instantiation.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "gust/mpc/mpc.hpp"
#include "helpers/alloc_counter.hpp"
#include "mpc_test_support.hpp"

namespace {

using gust::Status;
using gust::mpc::FallbackKind;
using gust::mpc::MpcController;
using gust::mpc::MpcControllerConfig;
using gust::mpc::SoftMpcController;
using gust::mpc::SqpMode;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
  void apply(const gust::AttitudeThrustSetpoint<double>& sp, const MpcControllerConfig<double>& cfg) {
    const Eigen::Vector3d e = gust::euler_from_quaternion(sp.q_W_B);
    const gust::Vec<double, 3> u(sp.thrust / mass, e(0), e(1));
    gust::Vec<double, 3> uu = u;
    (void)cfg;
    x = plant.step(x, uu, f_ext / mass);
    x(8) = e(2);  // the attitude controller tracks the yaw reference
    t += dt;
  }
};

bool finite_setpoint(const gust::AttitudeThrustSetpoint<double>& sp) {
  return std::isfinite(sp.thrust) && sp.q_W_B.coeffs().allFinite() && std::isfinite(sp.yaw_rate);
}

template <typename T>
struct Tag {
  using type = T;
};

// Runs `body(Tag<Controller>{})` for the plain, then the soft-constrained controller.
template <typename Body>
void for_each_variant(Body&& body) {
  body(Tag<MpcController<double>>{});
  body(Tag<SoftMpcController<double>>{});
}

MpcControllerConfig<double> controller_config(bool soft, SqpMode mode) {
  MpcControllerConfig<double> cfg;
  cfg.ocp.soft.enabled = soft;
  cfg.sqp.mode = mode;
  return cfg;
}

}  // namespace

TEST_CASE("mpc controller: a position step converges on the prediction model", "[mpc][controller]") {
  for_each_variant([](auto tag) {
    using Controller = typename decltype(tag)::type;
    for (SqpMode mode : {SqpMode::kRealTimeIteration, SqpMode::kFull}) {
      auto cfg = controller_config(Controller::kSoft, mode);
      // A 1.2 m step against a 5 cm soft corridor: the cold start is far from the solution and
      // Gauss-Newton converges slowly there; the unconverged iterate is better than hover.
      cfg.sqp.accept_unconverged = true;
      Controller mpc(cfg);
      gust_test::LineReference<double> ref;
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
  });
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
  // A NaN force estimate is not used; the call succeeds and the status is reset.
  in = loop.input(&ref);
  in.disturbance.force_W.y() = kNaN;
  CHECK(mpc.compute(in, &sp) == Status::kOk);
  CHECK(finite_setpoint(sp));
  CHECK(mpc.compute(in, nullptr) == Status::kInvalidArgument);
}

TEST_CASE("mpc controller: never a NaN output on garbage inputs", "[mpc][controller]") {
  gust_test::Rng rng(621);
  for_each_variant([&rng](auto tag) {
    using Controller = typename decltype(tag)::type;
    Controller mpc(controller_config(Controller::kSoft, SqpMode::kRealTimeIteration));
    gust_test::LineReference<double> ref;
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
      mpc.compute(in, &sp);
      REQUIRE(finite_setpoint(sp));
      ref.p0 = rng.vec<3>(-1, 1);
      if (rng.uniform() < 0.7) loop.apply(sp, MpcControllerConfig<double>{});
      if (!loop.x.allFinite() || loop.x.norm() > 100) loop.x.setZero();
    }
  });
}

TEST_CASE("mpc sqp: fallbacks to the shifted previous solution, then to hover", "[mpc][sqp][fallback]") {
  auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpSolver<double, 0> sqp(cfg);
  gust::mpc::OcpData<double, 0> data(cfg.N);
  gust_test::Rng rng(622);
  const auto in = gust_test::random_instance(rng, 1);
  gust_test::fill_data(in, cfg, data);
  // No previous solution: hover.
  data.a_ext.x() = kNaN;
  CHECK(sqp.step(data, in.x0) == Status::kNanInput);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  CHECK(sqp.first_input().isApprox(gust::Vec<double, 3>(9.81, 0, 0)));
  // A good call, then NaN: the plan advanced by its age.
  gust_test::fill_data(in, cfg, data);
  REQUIRE(sqp.step(data, in.x0) == Status::kOk);
  const auto plan = sqp.solution().u;
  for (int age = 1; age <= 3; ++age) {
    sqp.shift(1.0, data.a_ext);
    CHECK(sqp.step(data, gust::Vec<double, 9>::Constant(kNaN)) == Status::kNanInput);
    CHECK(sqp.stats().fallback == FallbackKind::kShiftedPrevious);
    CHECK(sqp.first_input() == plan[static_cast<size_t>(age)]);
  }
  // A failing QP (iteration limit 1, no IPM fallback) from a cold start far away.
  auto opt = sqp.options();
  opt.qp.max_iter_active_set = 1;
  opt.qp.fallback_to_ipm = false;
  REQUIRE(sqp.set_options(opt) == Status::kOk);
  sqp.reset();
  gust::Vec<double, 9> far = in.x0;
  far.segment<3>(0) += Eigen::Vector3d(8, -8, 5);
  CHECK(sqp.step(data, far) == Status::kQpFailure);
  CHECK(sqp.stats().qp_status == Status::kMaxIter);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  CHECK(sqp.first_input().allFinite());
  // The plan runs out after N intervals.
  opt = gust::mpc::SqpOptions<double>{};
  REQUIRE(sqp.set_options(opt) == Status::kOk);
  sqp.reset();
  REQUIRE(sqp.step(data, in.x0) == Status::kOk);
  for (int age = 1; age <= cfg.N; ++age) {
    sqp.shift(1.0, data.a_ext);
    sqp.step(data, gust::Vec<double, 9>::Constant(kNaN));
  }
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  // ... and a good call recovers.
  CHECK(sqp.step(data, in.x0) == Status::kOk);
  CHECK(sqp.stats().fallback == FallbackKind::kNone);
}

TEST_CASE("mpc sqp: full SQP that hits its iteration limit reports it and falls back",
          "[mpc][sqp][fallback]") {
  auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  gust::mpc::SqpOptions<double> opt;
  opt.mode = SqpMode::kFull;
  opt.max_iter = 1;
  gust::mpc::SqpSolver<double, 0> sqp(cfg, opt);
  gust::mpc::OcpData<double, 0> data(cfg.N);
  gust_test::Rng rng(623);
  const auto in = gust_test::random_instance(rng, 1);
  gust_test::fill_data(in, cfg, data);
  CHECK(sqp.step(data, in.x0) == Status::kMaxIter);
  CHECK(sqp.stats().fallback == FallbackKind::kHover);
  opt.accept_unconverged = true;
  REQUIRE(sqp.set_options(opt) == Status::kOk);
  sqp.reset();
  CHECK(sqp.step(data, in.x0) == Status::kMaxIter);
  CHECK(sqp.stats().fallback == FallbackKind::kNone);
  CHECK(sqp.stats().iterations == 1);
}

TEST_CASE("mpc controller: no heap allocation in a control call", "[mpc][controller][alloc]") {
  for_each_variant([](auto tag) {
    using Controller = typename decltype(tag)::type;
    for (SqpMode mode : {SqpMode::kRealTimeIteration, SqpMode::kFull}) {
      const auto cfg = controller_config(Controller::kSoft, mode);
      Controller mpc(cfg);
      gust_test::LineReference<double> ref;
      ref.p0 = Eigen::Vector3d(0.5, 0.2, 0.0);
      ref.v = Eigen::Vector3d(0, 0, -0.5);
      ModelLoop loop;
      loop.f_ext = Eigen::Vector3d(2.0, 0, 0);
      gust::AttitudeThrustSetpoint<double> sp;
      for (int i = 0; i < 5; ++i) {  // warm-up (first call initialises)
        mpc.compute(loop.input(&ref), &sp);
        loop.apply(sp, cfg);
      }
      gust_test::AllocationGuard guard;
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
  });
}

TEST_CASE("mpc: the allocation counter sees allocations", "[mpc][alloc]") {
  gust_test::AllocationGuard guard;
  std::vector<int> v(100);
  const std::size_t n = guard.count();
  CHECK(n >= 1u);
  CHECK(v.size() == 100u);
  CHECK(gust_test::counting_operators_installed());
}

namespace {

// An SqpSolver built from an invalid configuration: not configured, says why (the same message
// as the static check), runs nothing and outputs level hover.
template <typename Solver>
void check_invalid_solver(const Solver& built, const gust::Validation& expected, const char* field) {
  Solver sqp = built;
  INFO("expected a message naming " << field << ", got: " << sqp.validation().c_str());
  CHECK_FALSE(sqp.configured());
  CHECK_FALSE(expected.ok());
  CHECK(sqp.validation().message() == expected.message());
  CHECK_THAT(std::string(sqp.validation().message()), Catch::Contains(field));
  typename Solver::Data data(20);
  const gust::Vec<double, 9> x0 = gust::Vec<double, 9>::Zero();
  CHECK(sqp.step(data, x0) == Status::kInvalidConfig);
  CHECK(sqp.prepare(data) == Status::kInvalidConfig);
  CHECK(sqp.feedback(x0) == Status::kInvalidConfig);
  CHECK(sqp.solve(data, x0) == Status::kInvalidConfig);
  CHECK(sqp.stats().status == Status::kInvalidConfig);
  CHECK(sqp.first_input().allFinite());
  CHECK(sqp.first_input()(1) == 0.0);
  CHECK(sqp.first_input()(2) == 0.0);
  CHECK(sqp.set_options(gust::mpc::SqpOptions<double>{}) == Status::kInvalidConfig);
}

}  // namespace

TEST_CASE("mpc config: validation names the bad field", "[mpc][config]") {
  using Solver = gust::mpc::SqpSolver<double>;
  using SoftSolver = gust::mpc::SqpSolver<double, 2>;
  auto cfg = gust::mpc::MpcConfig<double>::hummingbird();
  CHECK(cfg.validate().ok());
  CHECK(Solver(cfg).configured());
  CHECK(Solver(cfg).validation().ok());
  cfg.thrust_max = 4.0;
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "thrust_min");
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.model.tau_roll = -1;
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "tau_roll");
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.N = 0;  // never sizes a buffer from it
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "mpc.N");
  CHECK(Solver(cfg).horizon() == 1);
  gust::mpc::SqpOptions<double> opt;
  opt.backtrack = 2.0;
  check_invalid_solver(Solver(gust::mpc::MpcConfig<double>{}, opt),
                       Solver::validate(gust::mpc::MpcConfig<double>{}, opt), "backtrack");
  // Soft rows without soft.enabled, and soft.enabled without soft rows.
  check_invalid_solver(SoftSolver(gust::mpc::MpcConfig<double>{}),
                       SoftSolver::validate(gust::mpc::MpcConfig<double>{}), "mpc.soft.enabled");
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.soft.enabled = true;
  CHECK(SoftSolver(cfg).configured());
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "mpc.soft.enabled");
  // Data from an invalid horizon: sized for N = 1, rejected by the solver.
  const gust::mpc::OcpData<double, 0> bad_data(0);
  CHECK_FALSE(bad_data.configured());
  CHECK_THAT(std::string(bad_data.validation().message()), Catch::Contains("ocp_dims.N"));
  CHECK(bad_data.horizon() == 1);
  {
    cfg = gust::mpc::MpcConfig<double>::hummingbird();
    cfg.N = 1;
    Solver one(cfg);
    REQUIRE(one.configured());
    CHECK(one.prepare(bad_data) == Status::kInvalidConfig);
    CHECK(one.feedback(gust::Vec<double, 9>::Zero()) == Status::kInvalidConfig);
    CHECK(one.first_input().allFinite());
  }
  // A terminal-weight DARE that does not converge.
  cfg = gust::mpc::MpcConfig<double>::hummingbird();
  cfg.dare_max_iter = 1;
  check_invalid_solver(Solver(cfg), Solver::validate(cfg), "dare_max_iter");
}

namespace {

// A controller built from an invalid configuration: not configured, says why (the same message
// as the static check), and every call returns kInvalidConfig with a finite level hover.
template <typename Controller>
void check_invalid_controller(const MpcControllerConfig<double>& cfg, const char* field) {
  Controller mpc(cfg);
  const gust::Validation v = mpc.validation();
  INFO(mpc.name() << ": expected a message naming " << field << ", got: " << v.c_str());
  CHECK_FALSE(mpc.configured());
  CHECK(v.message() == Controller::validate(cfg).message());
  CHECK_THAT(std::string(v.message()), Catch::Contains(field));
  gust_test::LineReference<double> ref;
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

}  // namespace

TEST_CASE("mpc controller: an invalid configuration runs nothing and says why",
          "[mpc][controller][config]") {
  CHECK(MpcController<double>().configured());
  CHECK(SoftMpcController<double>().configured());
  CHECK(SoftMpcController<double>().config().ocp.soft.enabled);
  CHECK(MpcController<double>().validation().ok());
  // The configuration's variant disagrees with the controller's type.
  MpcControllerConfig<double> cfg;
  cfg.ocp.soft.enabled = true;
  check_invalid_controller<MpcController<double>>(cfg, "mpc_controller.mpc.soft.enabled");
  check_invalid_controller<SoftMpcController<double>>(MpcControllerConfig<double>{},
                                                      "mpc_controller.mpc.soft.enabled");
  // Bad fields of the OCP and of the SQP options.
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.thrust_max = 4.0;
  check_invalid_controller<MpcController<double>>(cfg, "mpc_controller.mpc.thrust_min");
  cfg = SoftMpcController<double>::default_config();
  cfg.ocp.soft.e_max = -1.0;
  check_invalid_controller<SoftMpcController<double>>(cfg, "e_max");
  cfg = MpcControllerConfig<double>{};
  cfg.sqp.backtrack = 2.0;
  check_invalid_controller<MpcController<double>>(cfg, "mpc_controller.sqp_options.backtrack");
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.mass = kNaN;  // the hover setpoint stays finite
  check_invalid_controller<MpcController<double>>(cfg, "mpc_controller.mpc.mass");
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.N = -3;
  check_invalid_controller<MpcController<double>>(cfg, "mpc_controller.mpc.N");
  cfg = MpcControllerConfig<double>{};
  cfg.ocp.dare_max_iter = 2;
  check_invalid_controller<MpcController<double>>(cfg, "mpc_controller.mpc.dare_max_iter");
}

// Every member must compile for float (microcontrollers).
template class gust::mpc::SqpSolver<float, 0>;
template class gust::mpc::SqpSolver<float, 2>;
template class gust::mpc::MpcController<float>;
template class gust::mpc::MpcController<float, 2>;
template struct gust::mpc::OcpData<float, 2>;

TEST_CASE("mpc: float controller runs and holds hover", "[mpc][float]") {
  MpcController<float> mpc;
  gust_test::LineReference<float> ref;
  gust::ControllerInput<float> in;
  in.reference = &ref;
  in.dt = 0.01f;
  gust::AttitudeThrustSetpoint<float> sp;
  const Status st = mpc.compute(in, &sp);
  CHECK(gust::is_ok(st));
  CHECK(sp.thrust == Approx(0.7f * 9.81f).epsilon(1e-3));
}
