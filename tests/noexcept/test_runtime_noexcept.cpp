// The run-time API as a flight stack builds it: this file is compiled with -fno-exceptions
// -fno-rtti (tests/CMakeLists.txt) and includes only gust/gust.hpp. It runs each run-time stage
// once, nominally and with an invalid configuration, which must come back as a status and a
// Validation message, never as an exception.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "gust/gust.hpp"
#include "helpers/hover_sim.hpp"

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(__GXX_RTTI)
#error "tests/noexcept must be compiled with -fno-exceptions -fno-rtti"
#endif

namespace {

std::string message(const gust::Validation& v) { return std::string(v.message()); }

template <class Filter>
void front_end_runs() {
  const auto vehicle = gust::hummingbird_700g<double>();
  gust::DisturbanceEstimator<Filter, 4> est(vehicle);
  REQUIRE(est.configured());
  gust_test::HoverSim sim(5);
  gust::RigidBody<double>::Params p;
  p.mass = vehicle.mass;
  p.inertia = vehicle.inertia;
  sim.body = gust::RigidBody<double>(p);
  sim.f_ext_W = Eigen::Vector3d(0.4, 0.0, 0.0);
  gust::Status worst = gust::Status::kOk;
  for (int k = 0; k < 400; ++k) {
    sim.control();
    Eigen::Vector4d w;
    w << sim.thrust, sim.eta_prop;
    gust::Mixer<double, 4>::Allocation a;
    est.mixer().allocate(w, 11.1, a);
    worst = gust::worst(worst, est.step(0.01 * k, a.command, 11.1, sim.measure()));
    sim.step(0.01);
  }
  CHECK(gust::severity(worst) <= gust::severity(gust::Status::kSaturated));
  CHECK(est.health() == gust::EstimatorHealth::kHealthy);
  CHECK(est.estimate().force_W.x() == Approx(0.4).margin(0.1));

  auto bad = vehicle;
  bad.mass = -1.0;
  gust::DisturbanceEstimator<Filter, 4> unconfigured(bad);
  CHECK_FALSE(unconfigured.configured());
  CHECK(message(unconfigured.validation()).find("vehicle.mass must be > 0") != std::string::npos);
  CHECK(unconfigured.step(0.0, Eigen::Vector4d::Constant(0.5), 11.1, sim.measure()) == gust::Status::kInvalidConfig);
}

}  // namespace

TEST_CASE("noexcept: the disturbance front ends run and report a bad vehicle", "[noexcept][estimation]") {
  front_end_runs<gust::DisturbanceEkf<double>>();
  front_end_runs<gust::DisturbanceUkf<double>>();
}

TEST_CASE("noexcept: guidance and PID run and report a bad config", "[noexcept][control]") {
  gust::PathGuidance<double> guidance;
  REQUIRE(guidance.set_path({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 1)}) == gust::Status::kOk);
  gust::PidPositionController<double> pid;
  gust::ControllerInput<double> in;
  in.reference = &guidance;
  in.dt = 0.01;
  gust::AttitudeThrustSetpoint<double> sp;
  CHECK(gust::is_ok(pid.compute(in, &sp)));
  CHECK(std::isfinite(sp.thrust));
  CHECK(pid.compute(in, nullptr) == gust::Status::kInvalidArgument);

  gust::PidPositionController<double>::Config bad;
  bad.max_dt = -1.0;
  gust::PidPositionController<double> unconfigured(bad);
  CHECK_FALSE(unconfigured.configured());
  CHECK(message(unconfigured.validation()).find("pid.max_dt") != std::string::npos);
  CHECK(unconfigured.compute(in, &sp) == gust::Status::kInvalidConfig);
  CHECK(sp.thrust == 0.0);
}

TEST_CASE("noexcept: the mixer allocates and reports bad options", "[noexcept][model]") {
  const gust::Mixer<double, 4> mixer(gust::hummingbird_700g<double>());
  gust::Mixer<double, 4>::Allocation a;
  CHECK(mixer.allocate(Eigen::Vector4d(7.0, 0.01, 0.0, 0.0), 11.1, a) == gust::Status::kOk);
  gust::MixerOptions<double> o;
  o.tolerance = 1.0;
  const gust::Mixer<double, 4> unconfigured(gust::hummingbird_700g<double>(), o);
  CHECK(message(unconfigured.validation()).find("mixer.tolerance") != std::string::npos);
  CHECK(unconfigured.allocate(Eigen::Vector4d(7.0, 0.0, 0.0, 0.0), 11.1, a) == gust::Status::kInvalidConfig);
}
