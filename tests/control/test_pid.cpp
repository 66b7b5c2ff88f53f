// Tests of gust/control/pid.hpp (paper eq. (1)): each term on its own; integrator clamp and
// conditional integration; the disturbance feed-forward exactly cancelling a known constant
// force in a closed loop (RigidBody + ideal attitude tracking, written here — the simulator
// lands later), against the closed-form steady-state error without it; path following with
// the guidance under a constant side force; the default tuning's 1 m steps behind a lagged
// attitude loop; limits under random input; NaN/Inf and dt handling; config validation; float.
#include <catch2/catch.hpp>

#include "helpers/config_check.hpp"

#include <cmath>
#include <limits>

#include "gust/control/guidance.hpp"
#include "gust/control/pid.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/model/rigid_body.hpp"
#include "helpers/random.hpp"

template class gust::PidPositionController<float>;
template class gust::PidPositionController<double>;

namespace {
using V = Eigen::Vector3d;
using Pid = gust::PidPositionController<double>;

struct FixedReference final : gust::ReferenceSource<double> {
  gust::PositionReference<double> r;
  gust::PositionReference<double> reference_at(double) const noexcept override { return r; }
};

gust::ControllerInput<double> input(const V& p, const V& v, const gust::ReferenceSource<double>* ref,
                                    double dt = 0.01) {
  gust::ControllerInput<double> in;
  in.dt = dt;
  in.state.p_W = p;
  in.state.v_W = v;
  in.reference = ref;
  return in;
}

double tilt_of(const Eigen::Quaterniond& q) { return std::acos(std::min(1.0, (q * V::UnitZ()).z())); }

// RigidBody with ideal attitude tracking: the body takes the setpoint attitude at once, the
// thrust is applied as commanded and the external force acts; RK4 over dt (zero-order hold).
struct IdealAttitudePlant {
  gust::RigidBody<double> body;
  gust::RigidBodyState<double> x;
  V f_ext = V::Zero();
  explicit IdealAttitudePlant(double mass) : body(make_params(mass)) {}
  static gust::RigidBody<double>::Params make_params(double mass) {
    gust::RigidBody<double>::Params p;
    p.mass = mass;
    p.inertia = Eigen::Vector3d(0.007, 0.007, 0.012).asDiagonal();
    return p;
  }
  void step(const gust::AttitudeThrustSetpoint<double>& sp, double dt) {
    x.q_W_B = sp.q_W_B;
    x.omega_B.setZero();
    gust::Wrench<double> w;
    w.thrust = sp.thrust;
    w.f_ext_W = f_ext;
    x = body.step_rk4(x, w, dt);
  }
};
}  // namespace

namespace {
// The pure law of eq. (1): no integration band, no approach-speed cap (the defaults' two
// large-error modifications, tested separately below).
Pid::Config eq1_config() {
  Pid::Config c;
  c.integration_band.setConstant(std::numeric_limits<double>::infinity());
  c.max_approach_speed.setConstant(std::numeric_limits<double>::infinity());
  return c;
}
}  // namespace

TEST_CASE("PID: each term of eq. (1) and the feed-forwards", "[control][pid]") {
  Pid::Config c = eq1_config();
  c.kp = V(1.0, 2.0, 3.0);
  c.kd = V(0.5, 0.6, 0.7);
  c.ki = V(0.1, 0.2, 0.3);
  Pid pid(c);
  const double m = c.setpoint.mass;
  FixedReference ref;
  ref.r.p_W = V(0.3, 0.1, 1.0);
  ref.r.v_W = V(0.2, 0.0, 0.0);
  ref.r.a_W = V(0.1, -0.05, 0.0);
  ref.r.yaw = 0.4;
  ref.r.yaw_rate = 0.05;
  const V p(0.1, -0.2, 0.95), v(0.05, 0.0, -0.1);
  const V e_p = ref.r.p_W - p, e_v = ref.r.v_W - v;
  const double dt = 0.01;

  gust::AttitudeThrustSetpoint<double> sp;
  auto in = input(p, v, &ref, dt);
  REQUIRE(pid.compute(in, &sp) == gust::Status::kOk);
  const auto& t = pid.terms();
  CHECK((t.p - c.kp.cwiseProduct(e_p)).norm() < 1e-15);
  CHECK((t.d - c.kd.cwiseProduct(e_v)).norm() < 1e-15);
  CHECK(t.i.norm() == 0.0);  // nothing integrated yet
  CHECK((t.ff_reference - ref.r.a_W).norm() == 0.0);
  CHECK(t.ff_disturbance.norm() == 0.0);
  const V a_expect = c.kp.cwiseProduct(e_p) + c.kd.cwiseProduct(e_v) + ref.r.a_W;
  CHECK((t.a_des - a_expect).norm() < 1e-15);
  CHECK((gust::acceleration_from_setpoint(sp, m) - a_expect).norm() < 1e-12);
  CHECK(gust::euler_from_quaternion(sp.q_W_B)(2) == Approx(0.4));
  CHECK(sp.yaw_rate == 0.05);
  CHECK((pid.integral() - e_p * dt).norm() < 1e-15);

  // Second step: the integral of the first enters.
  REQUIRE(pid.compute(in, &sp) == gust::Status::kOk);
  CHECK((t.i - c.ki.cwiseProduct(e_p * dt)).norm() < 1e-15);
  CHECK((pid.integral() - 2 * e_p * dt).norm() < 1e-15);

  // Disturbance feed-forward −f̂/m: only when valid and switched on.
  const V f(0.2, -0.1, 0.5);
  in.disturbance.force_W = f;
  in.disturbance.valid = false;
  REQUIRE(pid.compute(in, &sp) == gust::Status::kOk);
  CHECK(t.ff_disturbance.norm() == 0.0);
  in.disturbance.valid = true;
  REQUIRE(pid.compute(in, &sp) == gust::Status::kOk);
  CHECK((t.ff_disturbance + f / m).norm() < 1e-15);
  CHECK((t.a_des - (t.p + t.d + t.i + t.ff_reference - f / m)).norm() < 1e-15);
  CHECK((gust::acceleration_from_setpoint(sp, m) - t.a_des).norm() < 1e-12);
  pid.set_disturbance_feedforward(false);
  REQUIRE(pid.compute(in, &sp) == gust::Status::kOk);
  CHECK(t.ff_disturbance.norm() == 0.0);

  // Reference-acceleration feed-forward off.
  c.acceleration_feedforward = false;
  Pid pid2(c);
  REQUIRE(pid2.compute(in, &sp) == gust::Status::kOk);
  CHECK(pid2.terms().ff_reference.norm() == 0.0);

  pid.reset();
  CHECK(pid.integral().norm() == 0.0);
  CHECK(std::string(pid.name()) == "pid");
}

TEST_CASE("PID anti-windup: integrator clamp", "[control][pid]") {
  Pid::Config c = eq1_config();
  c.kp.setZero();
  c.kd.setZero();
  c.ki = V(1.0, 2.0, 4.0);
  c.integral_limit = V(0.5, 0.3, 0.8);
  Pid pid(c);
  FixedReference ref;
  ref.r.p_W = V(0.3, -0.2, 0.4);
  gust::AttitudeThrustSetpoint<double> sp;
  for (int i = 0; i < 1000; ++i) REQUIRE(pid.compute(input(V::Zero(), V::Zero(), &ref), &sp) == gust::Status::kOk);
  CHECK(pid.terms().i.x() == Approx(0.5));
  CHECK(pid.terms().i.y() == Approx(-0.3));
  CHECK(pid.terms().i.z() == Approx(0.8));
  CHECK(pid.integral().cwiseProduct(c.ki).cwiseAbs().maxCoeff() <= 0.8 + 1e-15);
}

TEST_CASE("PID anti-windup: no integration into a saturated direction, unwinding allowed", "[control][pid]") {
  Pid::Config c = eq1_config();
  c.kp = V(20, 20, 20);
  c.kd.setZero();
  Pid pid(c);
  FixedReference ref;
  ref.r.p_W = V(1.0, 0.0, 0.01);  // 20 m/s² sideways: tilt-saturated; z small and not saturated
  gust::AttitudeThrustSetpoint<double> sp;
  REQUIRE(pid.compute(input(V::Zero(), V::Zero(), &ref), &sp) == gust::Status::kSaturated);
  CHECK_FALSE(pid.terms().integrated[0]);
  CHECK(pid.terms().integrated[2]);
  CHECK(pid.integral().x() == 0.0);
  CHECK(pid.integral().z() == Approx(0.01 * 0.01));

  // Integral-only controller driven into tilt saturation by a persistent error...
  Pid::Config ci = eq1_config();
  ci.kp.setZero();
  ci.kd.setZero();
  ci.ki = V(10, 10, 10);
  ci.integral_limit = V(100, 100, 100);
  Pid pi(ci);
  ref.r.p_W = V(1.0, 0.0, 0.0);
  gust::Status s = gust::Status::kOk;
  for (int i = 0; i < 200; ++i) s = pi.compute(input(V::Zero(), V::Zero(), &ref), &sp);
  REQUIRE(s == gust::Status::kSaturated);
  const double tilt_limited = gust::kGravity * std::tan(ci.setpoint.max_tilt);  // [m/s²]
  // ...stops integrating one step after crossing the limit instead of winding up further.
  CHECK(pi.terms().i.x() < tilt_limited + 10 * 1.0 * 0.01 + 1e-12);
  CHECK(pi.terms().i.x() >= tilt_limited);
  const double held = pi.integral().x();
  // An error in the opposite direction unwinds at once, although still saturated.
  ref.r.p_W = V(-0.1, 0, 0);
  REQUIRE(pi.compute(input(V::Zero(), V::Zero(), &ref), &sp) == gust::Status::kSaturated);
  CHECK(pi.terms().integrated[0]);
  CHECK(pi.integral().x() == Approx(held - 0.1 * 0.01));
}

TEST_CASE("PID disturbance feed-forward cancels a known constant force exactly", "[control][pid][closed_loop]") {
  const V F(0.3, -0.2, -0.5);  // [N]
  FixedReference ref;
  ref.r.p_W = V(0, 0, 1);
  const double dt = 0.01;
  const auto run = [&](Pid& pid, bool oracle, double seconds) {
    IdealAttitudePlant plant(pid.mass());
    plant.f_ext = F;
    plant.x.p_W = V(0.2, -0.1, 0.8);
    for (int k = 0; k < static_cast<int>(seconds / dt); ++k) {
      auto in = input(plant.x.p_W, plant.x.v_W, &ref, dt);
      in.state = plant.x;
      in.disturbance.valid = oracle;
      in.disturbance.force_W = F;
      gust::AttitudeThrustSetpoint<double> sp;
      REQUIRE(gust::is_ok(pid.compute(in, &sp)));
      plant.step(sp, dt);
    }
    return V(plant.x.p_W - ref.r.p_W);
  };
  Pid::Config c = eq1_config();
  c.ki.setZero();  // isolate the feed-forward
  {
    Pid pid(c);
    const V e = run(pid, true, 15.0);
    CHECK(e.norm() < 1e-9);
  }
  {
    // Without it a PD settles where k_p e balances f/m: p − p_ref = F / (m k_p).
    Pid pid(c);
    const V e = run(pid, false, 15.0);
    const V expect = (F / pid.mass()).cwiseQuotient(c.kp);
    CHECK((e - expect).norm() < 1e-9);
    CHECK(e.norm() > 0.05);
  }
  {
    // The integrator removes it too, but only slowly, and ends up holding −F/(m k_i).
    Pid::Config ci = c;
    ci.ki = V(2, 2, 2);
    Pid pid(ci);
    const V e = run(pid, false, 240.0);  // the slowest integrator pole is k_i/k_p,z = 1/12 s⁻¹
    CHECK(e.norm() < 1e-6);
    CHECK((pid.integral() + (F / pid.mass()).cwiseQuotient(ci.ki)).norm() < 1e-6);
  }
}

TEST_CASE("PID + guidance follow a path under a side force and hold the end", "[control][pid][closed_loop]") {
  gust::PathGuidance<double, 8>::Config gc;
  gc.speed = 0.5;
  gc.corner_radius = 0.3;
  const V F(0.0, 0.45, 0.0);  // side force on the first leg, tailwind on the second [N]
  double max_cross[2] = {0, 0};
  for (int oracle = 0; oracle < 2; ++oracle) {
    gust::PathGuidance<double, 8> guidance(gc);
    REQUIRE(guidance.set_path({V(0, 0, 1), V(3, 0, 1), V(3, 2, 1)}) == gust::Status::kOk);
    Pid pid;
    const auto& lim = pid.config().setpoint;
    IdealAttitudePlant plant(pid.mass());
    plant.f_ext = F;
    plant.x.p_W = V(0, 0, 1);
    const double dt = 0.01;
    for (int k = 0; k < 3000; ++k) {
      REQUIRE(guidance.update(plant.x.p_W) == gust::Status::kOk);
      max_cross[oracle] = std::max(max_cross[oracle], guidance.cross_track_error().norm());
      auto in = input(plant.x.p_W, plant.x.v_W, &guidance, dt);
      in.state = plant.x;
      in.disturbance.valid = oracle == 1;
      in.disturbance.force_W = F;
      gust::AttitudeThrustSetpoint<double> sp;
      REQUIRE(gust::is_ok(pid.compute(in, &sp)));
      CHECK(tilt_of(sp.q_W_B) <= lim.max_tilt + 1e-9);
      CHECK(sp.thrust <= lim.max_thrust);
      CHECK(sp.thrust >= lim.min_thrust);
      plant.step(sp, dt);
    }
    CHECK(guidance.phase() == gust::GuidancePhase::kHolding);
    const double final_error = (plant.x.p_W - V(3, 2, 1)).norm();
    if (oracle == 1) {
      CHECK(final_error < 1e-3);
    } else {
      CHECK(final_error < 0.08);  // the weak integrator is still removing F/(m k_p) ≈ 7 cm
    }
  }
  // Without compensation the side force pushes the vehicle up to F/(m k_p) ≈ 7 cm off the path;
  // with it only the corner transients remain.
  CHECK(max_cross[0] > 0.05);
  CHECK(max_cross[1] < 0.02);
}

TEST_CASE("PID default tuning: 1 m steps are overdamped behind a lagged attitude loop",
          "[control][pid][closed_loop]") {
  // Point mass whose specific force follows the setpoint's through a first-order lag, a stand-in
  // for what lies between the setpoint and the acceleration: horizontally the attitude
  // controller + motors (≈ 0.15 s, what the simulator's attitude loop measures), vertically the
  // motors alone (30 ms, the simulator's rotor time constant). The step target is a one-waypoint
  // path. tests/sim/test_closed_loop_pid.cpp checks the same tuning on the full simulator.
  for (int axis : {0, 2}) {
    gust::PathGuidance<double, 4> guidance;
    V target(0, 0, 1);
    target(axis) += 1.0;
    REQUIRE(guidance.set_path({target}) == gust::Status::kOk);
    Pid pid;
    const double m = pid.mass(), tau = axis == 2 ? 0.03 : 0.15, dt = 0.01;
    V p(0, 0, 1), v = V::Zero(), f = V(0, 0, gust::kGravity);
    double peak = 0.0, t10 = -1, t90 = -1;
    for (int k = 0; k < 1000; ++k) {
      REQUIRE(guidance.update(p) == gust::Status::kOk);
      gust::AttitudeThrustSetpoint<double> sp;
      REQUIRE(gust::is_ok(pid.compute(input(p, v, &guidance, dt), &sp)));
      const V f_cmd = gust::acceleration_from_setpoint(sp, m) - gust::gravity_W<double>();
      for (int j = 0; j < 10; ++j) {  // 1 ms substeps
        const double h = dt / 10;
        f += (f_cmd - f) * (h / tau);
        const V a = f + gust::gravity_W<double>();
        p += v * h + 0.5 * a * h * h;
        v += a * h;
      }
      const double y = p(axis) - (axis == 2 ? 1.0 : 0.0);
      peak = std::max(peak, y);
      if (t10 < 0 && y >= 0.1) t10 = (k + 1) * dt;
      if (t90 < 0 && y >= 0.9) t90 = (k + 1) * dt;
    }
    INFO("axis " << axis << ": overshoot " << (peak - 1) * 100 << " %, rise " << (t90 - t10) << " s");
    CHECK(peak - 1.0 <= 0.02);
    CHECK(t90 > 0);
    CHECK(t90 - t10 < 1.3);
    CHECK((p - target).norm() < 0.02);
  }
}

TEST_CASE("PID output respects tilt and thrust limits under random input", "[control][pid]") {
  gust_test::Rng rng(9);
  Pid pid;
  const auto& lim = pid.config().setpoint;
  FixedReference ref;
  for (int i = 0; i < 3000; ++i) {
    ref.r.p_W = rng.vec<3>(-50, 50);
    ref.r.v_W = rng.vec<3>(-10, 10);
    ref.r.a_W = rng.vec<3>(-30, 30);
    ref.r.yaw = rng.uniform(-4, 4);
    auto in = input(rng.vec<3>(-50, 50), rng.vec<3>(-10, 10), &ref, rng.uniform(0.0, 0.05));
    in.state.q_W_B = rng.quaternion();
    in.disturbance.valid = rng.uniform() > 0;
    in.disturbance.force_W = rng.vec<3>(-20, 20);
    gust::AttitudeThrustSetpoint<double> sp;
    REQUIRE(gust::is_ok(pid.compute(in, &sp)));
    REQUIRE(gust::all_finite(sp.q_W_B.coeffs()));
    CHECK(tilt_of(sp.q_W_B) <= lim.max_tilt + 1e-9);
    CHECK(sp.thrust <= lim.max_thrust);
    CHECK(sp.thrust >= lim.min_thrust);
    CHECK((pid.integral().cwiseProduct(pid.config().ki).cwiseAbs() - pid.config().integral_limit).maxCoeff() <=
          1e-12);
  }
}

TEST_CASE("PID: NaN/Inf input gives kNanInput, a level hover at the last good yaw, and leaves the integrator",
          "[control][pid]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  FixedReference good;
  good.r.p_W = V(0.2, 0.1, 1.0);
  good.r.yaw = 0.7;
  const double hover = Pid().mass() * gust::kGravity;

  const auto check_safe = [&](Pid& pid, const gust::ControllerInput<double>& in, gust::Status expect,
                              double yaw) {
    const V integral_before = pid.integral();
    gust::AttitudeThrustSetpoint<double> sp;
    sp.thrust = nan;
    CHECK(pid.compute(in, &sp) == expect);
    CHECK(sp.thrust == Approx(hover));
    CHECK(gust::all_finite(sp.q_W_B.coeffs()));
    CHECK(tilt_of(sp.q_W_B) < 1e-12);
    CHECK(gust::euler_from_quaternion(sp.q_W_B)(2) == Approx(yaw));
    CHECK(sp.yaw_rate == 0.0);
    CHECK((pid.integral() - integral_before).norm() == 0.0);
  };

  Pid pid;
  gust::AttitudeThrustSetpoint<double> sp;
  for (int i = 0; i < 10; ++i) REQUIRE(pid.compute(input(V(0, 0, 1), V::Zero(), &good), &sp) == gust::Status::kOk);
  REQUIRE(pid.integral().norm() > 0);

  auto in = input(V(0, 0, 1), V::Zero(), &good);
  in.state.p_W.x() = nan;
  check_safe(pid, in, gust::Status::kNanInput, 0.7);
  in = input(V(0, 0, 1), V(0, inf, 0), &good);
  check_safe(pid, in, gust::Status::kNanInput, 0.7);
  in = input(V(0, 0, 1), V::Zero(), &good);
  in.state.q_W_B.coeffs()(3) = nan;
  check_safe(pid, in, gust::Status::kNanInput, 0.7);
  in = input(V(0, 0, 1), V::Zero(), &good);
  in.state.omega_B.y() = -inf;
  check_safe(pid, in, gust::Status::kNanInput, 0.7);
  in = input(V(0, 0, 1), V::Zero(), &good);
  in.disturbance.valid = true;
  in.disturbance.force_W = V(nan, 0, 0);
  check_safe(pid, in, gust::Status::kNanInput, 0.7);
  // An invalid estimate is not read at all.
  in.disturbance.valid = false;
  REQUIRE(pid.compute(in, &sp) == gust::Status::kOk);

  FixedReference bad = good;
  bad.r.p_W.z() = nan;
  check_safe(pid, input(V(0, 0, 1), V::Zero(), &bad), gust::Status::kNanInput, 0.7);
  bad = good;
  bad.r.a_W.x() = inf;
  check_safe(pid, input(V(0, 0, 1), V::Zero(), &bad), gust::Status::kNanInput, 0.7);
  bad = good;
  bad.r.yaw = nan;
  check_safe(pid, input(V(0, 0, 1), V::Zero(), &bad), gust::Status::kNanInput, 0.7);
  check_safe(pid, input(V(0, 0, 1), V::Zero(), nullptr), gust::Status::kInvalidArgument, 0.7);
  // A guidance without a path hands out NaN: rejected the same way.
  gust::PathGuidance<double, 4> no_path;
  check_safe(pid, input(V(0, 0, 1), V::Zero(), &no_path), gust::Status::kNanInput, 0.7);

  // Finite but overflowing: e_p = p_ref − p is +Inf.
  FixedReference huge = good;
  huge.r.p_W.x() = std::numeric_limits<double>::max();
  check_safe(pid, input(V(-std::numeric_limits<double>::max(), 0, 1), V::Zero(), &huge), gust::Status::kNanInput,
             0.7);

  // A fresh controller that never saw a good reference holds the vehicle's current heading.
  Pid fresh;
  in = input(V(0, 0, 1), V::Zero(), &bad);
  in.state.q_W_B = gust::level_attitude(1.1);
  check_safe(fresh, in, gust::Status::kNanInput, 1.1);
}

TEST_CASE("PID: invalid dt skips integration but still controls", "[control][pid]") {
  FixedReference ref;
  ref.r.p_W = V(0.2, 0.1, 1.0);
  Pid pid;
  gust::AttitudeThrustSetpoint<double> sp0, sp;
  REQUIRE(pid.compute(input(V(0, 0, 1), V::Zero(), &ref, 0.0), &sp0) == gust::Status::kOk);
  CHECK(pid.integral().norm() == 0.0);
  for (double dt : {-0.01, std::numeric_limits<double>::quiet_NaN(), 0.5}) {
    REQUIRE(pid.compute(input(V(0, 0, 1), V::Zero(), &ref, dt), &sp) == gust::Status::kInvalidDt);
    CHECK(pid.integral().norm() == 0.0);
    CHECK(sp.thrust == sp0.thrust);
    CHECK(sp.q_W_B.coeffs() == sp0.q_W_B.coeffs());
  }
}

TEST_CASE("PID config validation names the bad field", "[control][pid]") {
  Pid::Config c = eq1_config();
  CHECK(c.validate().ok());
  c.kd.y() = -1;
  CHECK(c.validate().message().find("pid.kd[1]") != std::string::npos);
  c = {};
  c.setpoint.max_tilt = 0;
  CHECK(c.validate().message().find("pid.setpoint.max_tilt") != std::string::npos);
  c = {};
  c.max_dt = 0;
  CHECK(c.validate().message().find("pid.max_dt") != std::string::npos);
  gust_test::check_unconfigured(Pid(c), "pid.max_dt");
  Pid unconfigured(c);
  gust::AttitudeThrustSetpoint<double> sp;
  gust::ControllerInput<double> in;
  CHECK(unconfigured.compute(in, &sp) == gust::Status::kInvalidConfig);
  CHECK(sp.thrust == 0.0);
}

TEST_CASE("float PID holds a hover under a constant force with feed-forward", "[control][pid][float]") {
  using PidF = gust::PidPositionController<float>;
  using VF = Eigen::Vector3f;
  struct RefF final : gust::ReferenceSource<float> {
    gust::PositionReference<float> reference_at(float) const noexcept override {
      gust::PositionReference<float> r;
      r.p_W = VF(0, 0, 1);
      return r;
    }
  } ref;
  PidF::Config c;
  c.ki.setZero();  // the integrator would keep the initial transient for 1/(slow pole) ≈ 36 s
  PidF pid(c);
  const VF F(0.2f, 0.1f, -0.3f);
  VF p(0.1f, 0, 1), v = VF::Zero();
  const float dt = 0.01f, m = pid.mass();
  for (int k = 0; k < 1000; ++k) {
    gust::ControllerInput<float> in;
    in.dt = dt;
    in.state.p_W = p;
    in.state.v_W = v;
    in.reference = &ref;
    in.disturbance.valid = true;
    in.disturbance.force_W = F;
    gust::AttitudeThrustSetpoint<float> sp;
    REQUIRE(gust::is_ok(pid.compute(in, &sp)));
    const VF a = gust::acceleration_from_setpoint(sp, m) + F / m;
    p += v * dt + 0.5f * a * dt * dt;
    v += a * dt;
  }
  CHECK((p - VF(0, 0, 1)).norm() < 1e-4f);
}

TEST_CASE("PID large-error modifications: integration band and approach-speed cap", "[control][pid]") {
  FixedReference ref;
  ref.r.p_W = V(3.0, -0.05, 1.5);  // far in x and z, within the band in y
  gust::AttitudeThrustSetpoint<double> sp;
  Pid::Config c;  // default bands: 0.1 m on every axis
  c.ki = V(1.0, 1.0, 1.0);
  c.max_approach_speed = V(0.5, 0.5, 0.5);  // keeps this demand inside the tilt/thrust limits
  Pid pid(c);
  const double dt = 0.01;
  pid.compute(input(V::Zero(), V::Zero(), &ref, dt), &sp);
  const auto& t = pid.terms();
  // At rest, the axes beyond their band integrate the error clamped to it (issue 15: skipping
  // them locked in a steady offset); the axis within its band integrates its error.
  CHECK(t.integrated[0]);
  CHECK(t.integrated[1]);
  CHECK(t.integrated[2]);
  CHECK(pid.integral().x() == Approx(c.integration_band.x() * dt));
  CHECK(pid.integral().y() == Approx(-0.05 * dt));
  CHECK(pid.integral().z() == Approx(c.integration_band.z() * dt));
  // Closing in faster than k_p/k_d·band (a set-point step), the far axes do not integrate.
  Pid closing(c);
  closing.compute(input(V::Zero(), V(1.0, 0.0, 1.0), &ref, dt), &sp);
  CHECK_FALSE(closing.terms().integrated[0]);
  CHECK(closing.terms().integrated[1]);
  CHECK_FALSE(closing.terms().integrated[2]);
  // The P term asks for at most the approach speed: k_p e_clamped = k_d v_max on x (and on z).
  CHECK(t.p.x() == Approx(c.kd.x() * c.max_approach_speed.x()));
  CHECK(t.p.z() == Approx(c.kd.z() * c.max_approach_speed.z()));
  // Small errors see eq. (1) unchanged.
  CHECK(t.p.y() == Approx(c.kp.y() * -0.05));
  Pid::Config bad;
  bad.integration_band.y() = 0.0;
  gust_test::check_unconfigured(Pid(bad), "integration_band");
  bad = Pid::Config{};
  bad.max_approach_speed.z() = -1.0;
  gust_test::check_unconfigured(Pid(bad), "max_approach_speed");
}
