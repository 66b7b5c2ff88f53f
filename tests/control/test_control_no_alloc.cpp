// No heap allocation per control step: guidance update + the MPC-style horizon sampling
// (tau = 0 … 2 s) + PID compute, counted by tests/helpers/alloc_counter.hpp.
#include "helpers/alloc_counter.hpp"

#include <catch2/catch.hpp>

#include <memory>

#include "gust/control.hpp"

namespace {
using V = Eigen::Vector3d;
}

TEST_CASE("guidance, horizon sampling and PID allocate nothing per step", "[control][alloc]") {
  gust::PathGuidance<double, 16>::Config gc;
  gc.corner_radius = 0.3;
  gust::PathGuidance<double, 16> guidance(gc);
  gust::PidPositionController<double> pid;
  const V wps[] = {V(0, 0, 1), V(2, 0, 1), V(2, 2, 1.5), V(0, 2, 1)};

  gust_test::AllocationGuard guard;
  const gust::Status s_path = guidance.set_path(wps, 4);  // not a hot path, but free of allocation too
  V p(0, 0.05, 1);
  gust::ControllerInput<double> in;
  in.dt = 0.01;
  in.reference = &guidance;
  in.disturbance.valid = true;
  in.disturbance.force_W = V(0.1, -0.2, 0.3);
  gust::AttitudeThrustSetpoint<double> sp;
  gust::PositionReference<double> horizon[21];
  bool all_ok = true;
  for (int k = 0; k < 2000; ++k) {
    all_ok = all_ok && guidance.update(p) == gust::Status::kOk;
    for (int j = 0; j <= 20; ++j) horizon[j] = guidance.reference_at(0.1 * j);
    in.state.p_W = p;
    all_ok = all_ok && gust::is_ok(pid.compute(in, &sp));
    p = horizon[1].p_W + V(0, 0.02, 0);  // move along the path
  }
  const std::size_t n = guard.count();
  CHECK(s_path == gust::Status::kOk);
  CHECK(all_ok);
  CHECK(guidance.phase() == gust::GuidancePhase::kHolding);
  CHECK(n == 0);
}

TEST_CASE("float types of the control stage compile and run without allocation", "[control][alloc][float]") {
  using VF = Eigen::Vector3f;
  gust::PathGuidance<float, 4> guidance;
  gust::PidPositionController<float> pid;
  gust::AccelerationToAttitude<float> conv;
  gust_test::AllocationGuard guard;
  const gust::Status s = guidance.set_path({VF(0, 0, 1), VF(1, 0, 1)});
  gust::ControllerInput<float> in;
  in.dt = 0.01f;
  in.reference = &guidance;
  gust::AttitudeThrustSetpoint<float> sp;
  bool ok = guidance.update(VF(0, 0, 1)) == gust::Status::kOk && gust::is_ok(pid.compute(in, &sp)) &&
            gust::is_ok(conv.compute(VF(1, 0, 0), 0.3f, &sp));
  const std::size_t n = guard.count();
  CHECK(s == gust::Status::kOk);
  CHECK(ok);
  CHECK(n == 0);
}
