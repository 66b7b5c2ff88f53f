// libFuzzer target: the MPC position controllers, gust::mpc::MpcController<double> and
// SoftMpcController<double> (default configurations, built once and reset() before every
// input). The bytes are a sequence of compute() calls with arbitrary states (p, v, q, ω),
// references over the horizon (position, velocity, acceleration, tangent, yaw, yaw rate, and
// how they move with τ), disturbance estimates (valid or not, any force), t and dt.
// Invariants after every call: a valid status; a finite setpoint; thrust within
// [m·thrust_min, m·thrust_max]; the thrust axis tilted no more than the roll/pitch box allows
// (the heading is the reference yaw, so the sent Euler angles themselves may differ); a unit
// attitude quaternion. Run: tests/fuzz/run.sh mpc_controller.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/mpc/mpc_controller.hpp"

namespace {

// A reference that the bytes shape: r(τ) = r0 + τ·(rate), with every field arbitrary.
class FuzzReference final : public gust::ReferenceSource<double> {
 public:
  gust::PositionReference<double> r0;
  gust::Vec3<double> p_rate = gust::Vec3<double>::Zero();
  double yaw_rate_of_tau = 0.0;
  gust::PositionReference<double> reference_at(double tau) const noexcept override {
    gust::PositionReference<double> r = r0;
    r.p_W += tau * p_rate;
    r.yaw += tau * yaw_rate_of_tau;
    return r;
  }
};

template <class Controller>
void check(const Controller& c, gust::Status s, const gust::AttitudeThrustSetpoint<double>& out) {
  const auto& ocp = c.config().ocp;
  GUST_FUZZ_CHECK(gust_fuzz::valid_status(s));
  GUST_FUZZ_CHECK(std::isfinite(out.thrust));
  GUST_FUZZ_CHECK(out.q_W_B.coeffs().allFinite());
  GUST_FUZZ_CHECK(std::isfinite(out.yaw_rate));
  const double tol = 1e-9;
  GUST_FUZZ_CHECK(out.thrust >= ocp.mass * ocp.thrust_min * (1 - tol));
  GUST_FUZZ_CHECK(out.thrust <= ocp.mass * ocp.thrust_max * (1 + tol));
  GUST_FUZZ_CHECK(std::abs(out.q_W_B.norm() - 1.0) <= 1e-9);
  // The thrust axis is the plan's, R(φ, θ, ψ̂) e_z with |φ|, |θ| within their bounds, flown at
  // the reference heading (mpc_controller.hpp): its tilt, not each sent Euler angle, is bounded,
  // cos(tilt) = cos φ cos θ ≥ cos(roll_max) cos(pitch_max).
  const double up = (out.q_W_B * gust::Vec3<double>::UnitZ()).z();
  GUST_FUZZ_CHECK(up >= std::cos(ocp.roll_max) * std::cos(ocp.pitch_max) - 1e-9);
}

template <class Controller>
void run(Controller& c, gust_fuzz::Input& in) {
  c.reset();
  FuzzReference ref;
  double t = 0.0;
  int calls = 0;
  while (!in.empty() && calls++ < 4) {
    gust::ControllerInput<double> ci;
    const std::uint8_t kind = in.byte();
    // State.
    for (int i = 0; i < 3; ++i) ci.state.p_W(i) = in.real(0.0, 3.0);
    for (int i = 0; i < 3; ++i) ci.state.v_W(i) = in.real(0.0, 2.0);
    gust::Vec3<double> rpy;
    for (int i = 0; i < 3; ++i) rpy(i) = in.real(0.0, 0.6);
    if (kind & 1u)
      ci.state.q_W_B.coeffs() << in.real(0.0, 1.0), in.real(0.0, 1.0), in.real(0.0, 1.0), in.real(1.0, 1.0);
    else
      ci.state.q_W_B = gust::quaternion_from_euler(rpy);
    for (int i = 0; i < 3; ++i) ci.state.omega_B(i) = in.real(0.0, 1.0);
    // Reference (kept between calls unless the bytes change it).
    if (!(kind & 2u)) {
      for (int i = 0; i < 3; ++i) ref.r0.p_W(i) = in.real(0.0, 3.0);
      for (int i = 0; i < 3; ++i) ref.r0.v_W(i) = in.real(0.0, 1.0);
      for (int i = 0; i < 3; ++i) ref.r0.a_W(i) = in.real(0.0, 1.0);
      gust::Vec3<double> tg;
      for (int i = 0; i < 3; ++i) tg(i) = in.real(0.0, 1.0);
      ref.r0.tangent_W = (kind & 4u) ? tg : (tg.norm() > 1e-3 ? gust::Vec3<double>(tg.normalized()) : gust::Vec3<double>::UnitX());
      ref.r0.yaw = in.real(0.0, 3.0);
      ref.r0.yaw_rate = in.real(0.0, 1.0);
      for (int i = 0; i < 3; ++i) ref.p_rate(i) = in.real(0.0, 1.0);
      ref.yaw_rate_of_tau = in.real(0.0, 0.5);
    }
    ci.reference = (kind & 8u) && (kind & 16u) ? nullptr : &ref;
    // Disturbance estimate.
    ci.disturbance.valid = in.flag();
    for (int i = 0; i < 3; ++i) ci.disturbance.force_W(i) = in.real(0.0, 2.0);
    for (int i = 0; i < 3; ++i) ci.disturbance.torque_B(i) = in.real(0.0, 0.1);
    // Time.
    const std::uint8_t ts = in.byte();
    if (ts % 4 == 0) {
      ci.t = in.real(t, 1.0);
      ci.dt = 0.0;  // from the timestamps
    } else {
      t += 0.01;
      ci.t = t;
      ci.dt = ts % 4 == 1 ? in.real(0.01, 0.05) : 0.01;
    }
    if (std::isfinite(ci.t)) t = ci.t;
    gust::AttitudeThrustSetpoint<double> out;
    const gust::Status s = c.compute(ci, &out);
    check(c, s, out);
    GUST_FUZZ_CHECK(gust_fuzz::valid_status(c.status()));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static gust::mpc::MpcController<double> plain;
  static gust::mpc::SoftMpcController<double> soft;
  if (!plain.configured() || !soft.configured()) __builtin_trap();
  gust_fuzz::Input in(data, size);
  if (in.flag())
    run(soft, in);
  else
    run(plain, in);
  return 0;
}
