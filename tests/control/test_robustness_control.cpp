// Regression tests of issue 15's defects in gust/control (PID and guidance): a null output,
// the integrator locked in beyond its band (a steady wind, a release after being held off),
// k_d = 0, and guidance paths with merged or overflowing waypoints. Each failed before its fix.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "gust/control/guidance.hpp"
#include "gust/control/pid.hpp"

namespace {
using V = Eigen::Vector3d;
using Pid = gust::PidPositionController<double>;

struct FixedReference final : gust::ReferenceSource<double> {
  gust::PositionReference<double> r;
  gust::PositionReference<double> reference_at(double) const noexcept override { return r; }
};

gust::ControllerInput<double> input(const V& p, const V& v, const gust::ReferenceSource<double>* ref, double dt) {
  gust::ControllerInput<double> in;
  in.dt = dt;
  in.state.p_W = p;
  in.state.v_W = v;
  in.reference = ref;
  return in;
}

// Point mass with ideal attitude tracking under a constant external force; returns the
// position error after `seconds` (semi-implicit Euler at dt).
V fly(Pid& pid, const FixedReference& ref, V p, V v, const V& f_ext, double seconds, double dt = 0.01) {
  const double m = pid.mass();
  for (int k = 0; k < static_cast<int>(seconds / dt); ++k) {
    gust::AttitudeThrustSetpoint<double> sp;
    const gust::Status s = pid.compute(input(p, v, &ref, dt), &sp);
    REQUIRE(gust::is_ok(s));
    const V a = gust::acceleration_from_setpoint(sp, m) + f_ext / m;
    v += a * dt;
    p += v * dt;
  }
  return p - ref.r.p_W;
}
}  // namespace

TEST_CASE("robustness: PID compute with a null output returns kInvalidArgument", "[control][pid][robust]") {
  // Issue 15 item 2 (the null check predates this test; it guards the contract MpcController has).
  FixedReference ref;
  ref.r.p_W = V(0, 0, 1);
  Pid pid;
  CHECK(pid.compute(input(V::Zero(), V::Zero(), &ref, 0.01), nullptr) == gust::Status::kInvalidArgument);
}

TEST_CASE("robustness: PID removes a steady offset beyond its integration band", "[control][pid][robust]") {
  // Issue 15 item 7: a side force above k_p·band·m holds a P-only offset beyond the band, where
  // integration used to be skipped: the offset stayed F/(m k_p) = 0.18 m for good.
  FixedReference ref;
  ref.r.p_W = V(0, 0, 1);
  Pid pid;  // defaults: k_p,x = 8, band 0.1 m, m = 0.7 kg → k_p·band·m = 0.56 N
  const V e = fly(pid, ref, ref.r.p_W, V::Zero(), V(1.0, 0, 0), 60.0);
  INFO("error after 60 s under 1 N: " << e.transpose());
  CHECK(e.norm() < 0.02);
}

TEST_CASE("robustness: PID integrator charged while held off does not lock in after release",
          "[control][pid][robust]") {
  // Issue 15 item 7: held 8 cm off (inside the band) for 60 s the integrator charges to its
  // limit; released, the vehicle used to settle k_i∫e / k_p = 0.25 m off, beyond the band,
  // where nothing unwound the integral.
  FixedReference ref;
  ref.r.p_W = V(0, 0, 1);
  Pid pid;
  const double dt = 0.01;
  for (int k = 0; k < 6000; ++k) {
    gust::AttitudeThrustSetpoint<double> sp;
    REQUIRE(gust::is_ok(pid.compute(input(ref.r.p_W - V(0.08, 0, 0), V::Zero(), &ref, dt), &sp)));
  }
  REQUIRE(pid.integral().x() * pid.config().ki.x() == Approx(pid.config().integral_limit.x()));
  const V e = fly(pid, ref, ref.r.p_W - V(0.08, 0, 0), V::Zero(), V::Zero(), 60.0);
  INFO("error 60 s after the release: " << e.transpose());
  CHECK(e.norm() < 0.02);
}

TEST_CASE("robustness: PID beyond its band integrates the clamped error, not while closing in fast",
          "[control][pid][robust]") {
  FixedReference ref;
  ref.r.p_W = V(0.5, 0, 1);
  Pid pid;
  gust::AttitudeThrustSetpoint<double> sp;
  const double dt = 0.01;
  // At rest 0.5 m off (unsaturated): the integrand is the error clamped to the band (0.1 m).
  pid.compute(input(V(0, 0, 1), V::Zero(), &ref, dt), &sp);
  CHECK(pid.terms().integrated[0]);
  CHECK(pid.integral().x() == Approx(0.1 * dt));
  // Closing in at 1.5 m/s, faster than k_p/k_d·band = 0.16 m/s: a step does not charge it.
  Pid pid2;
  pid2.compute(input(V(0, 0, 1), V(1.5, 0, 0), &ref, dt), &sp);
  CHECK_FALSE(pid2.terms().integrated[0]);
  CHECK(pid2.integral().x() == 0.0);
}

TEST_CASE("robustness: PID with k_d = 0 keeps its proportional action", "[control][pid][robust]") {
  // Issue 15 item 9: the approach-speed clamp ±v_max·k_d/k_p was 0 with k_d = 0.
  FixedReference ref;
  ref.r.p_W = V(0.5, 0, 1);
  Pid::Config c;
  c.kd.setZero();
  Pid pid(c);
  REQUIRE(pid.configured());
  gust::AttitudeThrustSetpoint<double> sp;
  pid.compute(input(V(0, 0, 1), V::Zero(), &ref, 0.01), &sp);
  CHECK(pid.terms().p.x() == Approx(c.kp.x() * 0.5));
}

TEST_CASE("robustness: guidance merges waypoints closer than its minimum length", "[control][guidance][robust]") {
  // Issue 15 item 8: two points 3e-14 m apart passed the duplicate test but made no primitive;
  // the path then returned the previous path's point (or the origin) with kOk.
  gust::PathGuidance<double, 8> g;
  REQUIRE(g.set_path({V(5, 5, 5)}) == gust::Status::kOk);
  REQUIRE(g.set_path({V(0, 0, 0), V(3e-14, 0, 0)}) == gust::Status::kOk);
  CHECK(g.waypoint_count() == 1);
  REQUIRE(g.update(V(1, 0, 0)) == gust::Status::kOk);
  CHECK(g.reference_at(0.0).p_W.norm() < 1e-12);
  CHECK(g.reference_at(1.0).p_W.norm() < 1e-12);
  // A close point between two far ones merges too, and the path stays the polyline.
  REQUIRE(g.set_path({V(0, 0, 1), V(1, 0, 1), V(1 + 3e-14, 0, 1), V(1, 1, 1)}) == gust::Status::kOk);
  CHECK(g.waypoint_count() == 3);
  CHECK(g.length() == Approx(2.0));
  CHECK((g.reference_at(0.0).p_W - V(0, 0, 1)).norm() < 1e-12);
}

TEST_CASE("robustness: guidance rejects a path whose lengths overflow", "[control][guidance][robust]") {
  // Issue 15 item 8: finite waypoints whose difference (or its square) overflows gave an
  // infinite length and a NaN direction, reported kOk.
  gust::PathGuidance<double, 8> g;
  REQUIRE(g.set_path({V(1, 2, 3), V(4, 2, 3)}) == gust::Status::kOk);
  CHECK(g.set_path({V(-1e308, 0, 0), V(1e308, 0, 0)}) == gust::Status::kInvalidArgument);
  CHECK(g.set_path({V(0, 0, 0), V(1e200, 0, 0)}) == gust::Status::kInvalidArgument);
  // The previous path is untouched.
  CHECK(g.length() == Approx(3.0));
  REQUIRE(g.update(V(1, 2, 3)) == gust::Status::kOk);
  CHECK((g.reference_at(0.0).p_W - V(1, 2, 3)).norm() < 1e-12);
  // A long but representable path is fine.
  CHECK(g.set_path({V(0, 0, 0), V(1e8, 0, 0)}) == gust::Status::kOk);
}

TEST_CASE("robustness: control configs are bounded to their physical range", "[control][config][robust]") {
  // Issue 15 item 18: values that validated but could never work (gains of 1e300, a 1e30 m/s
  // path speed, a 1e300 kg vehicle) are rejected, naming the field and its range.
  auto has = [](const gust::Validation& v, const char* text) {
    INFO(v.message());
    return !v.ok() && std::string(v.message()).find(text) != std::string::npos;
  };
  Pid::Config p;
  p.kp.x() = 1e300;
  CHECK(has(p.validate(), "pid.kp[0] must be in [0, 1e+06]"));
  p = Pid::Config{};
  p.ki.z() = 1e300;
  CHECK(has(p.validate(), "pid.ki[2] must be in ["));
  p = Pid::Config{};
  p.setpoint.mass = 1e300;
  CHECK(has(p.validate(), "setpoint.mass must be in ["));
  p = Pid::Config{};
  p.setpoint.max_thrust = 1e300;
  CHECK(has(p.validate(), "setpoint.max_thrust must be in ["));
  gust::PathGuidance<double, 4>::Config g;
  g.speed = 1e30;
  CHECK(has(g.validate(), "guidance.speed must be in ["));
  g = {};
  g.corner_radius = 1e300;
  CHECK(has(g.validate(), "guidance.corner_radius must be in ["));
}
