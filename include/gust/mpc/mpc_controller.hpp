// The MPC position controller (paper §IV-D) behind gust's common PositionController interface:
// it samples the guidance references over the horizon (τ = k Ts), takes the disturbance force
// estimate as a constant external acceleration (only when the estimate is valid and the
// feed-forward is on), runs the SQP (real-time iteration or full SQP) and returns the attitude–
// thrust setpoint: thrust m T [N] and the attitude whose thrust axis is the one the plan flies,
// R(φ_ref, θ_ref, ψ̂) e_z with the measured yaw ψ̂ the model holds, and whose heading is the
// guidance's yaw reference (attitude_from_thrust_direction: the thrust direction has priority,
// so a yaw reference that differs from the measured yaw turns the vehicle without tilting the
// thrust away from the plan).
// One solver type per controller type: MpcController<Scalar> is the plain MPC and
// SoftMpcController<Scalar> (NG = 2) the one with the soft cross-track constraint, so a user's
// file instantiates only the variant it flies. No clock inside: the solve time is measured
// only when a clock is injected. Nothing throws: an invalid configuration makes every call
// return Status::kInvalidConfig with a level-hover setpoint.
#pragma once

#include <cmath>

#include "gust/control/acceleration_to_attitude.hpp"
#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/ocp.hpp"
#include "gust/mpc/options.hpp"
#include "gust/mpc/sqp.hpp"

namespace gust::mpc {

template <typename Scalar = double>
struct MpcControllerConfig {
  /// The OCP; `ocp.soft.enabled` must match the controller type (true for SoftMpcController).
  MpcConfig<Scalar> ocp = MpcConfig<Scalar>::hummingbird();
  SqpOptions<Scalar> sqp{};
  /// Use the disturbance force estimate in the prediction model (and the references).
  bool disturbance_feedforward = true;
  /// Longest time between calls [s] (ControllerInput::dt, or the difference of the t's when dt
  /// is 0). A longer, negative or non-finite one returns kInvalidDt, as the PID does; the
  /// warm start and the fallback plan are then dropped (their age is unknown) and the call
  /// solves from a cold start.
  Scalar max_dt = Scalar(0.5);
  /// The OCP sees every stage's reference position at most this far from the measured
  /// position [m] (moved towards it along the line between them). A far set point (a 30 m
  /// step, a reference kilometres away) then asks for what a 2 m step asks for, which the
  /// input bounds can deliver without trading altitude for tilt, and the QP's data stay of the
  /// size the tolerances are made for; references within the radius are unchanged. With the
  /// preset's horizontal weight a larger radius lets a 30 m step trade too much thrust for tilt
  /// (tests/mpc/test_robustness_mpc.cpp checks the altitude it keeps); a 1 m step or a landing
  /// is unaffected.
  Scalar max_position_error = Scalar(1);

  Validation validate() const noexcept {
    Validation v("mpc_controller");
    v.merge(ocp.validate());
    v.merge(sqp.validate());
    v.in_range("max_dt", static_cast<double>(max_dt), 1e-4, 1e3);
    v.in_range("max_position_error", static_cast<double>(max_position_error), 1e-2, 1e4);
    return v;
  }
};

/// The plain MPC (NG = 0) or, with NG = 2, the soft-constrained one (see SoftMpcController).
template <typename Scalar = double, int NG = 0>
class MpcController final : public PositionController<Scalar> {
 public:
  using VecX = Vec<Scalar, kNx>;
  using VecU = Vec<Scalar, kNu>;
  using Solver = SqpSolver<Scalar, NG>;
  using Config = MpcControllerConfig<Scalar>;
  /// True for the soft-constrained variant.
  static constexpr bool kSoft = NG > 0;
  /// Monotonic clock in seconds; `context` is passed through.
  using Clock = double (*)(void* context);

  /// Never throws. When validate(cfg) fails, configured() is false, validation() says why and
  /// every compute() returns kInvalidConfig with a level-hover setpoint.
  explicit MpcController(const Config& cfg = default_config()) noexcept
      : cfg_(cfg),
        own_ok_(cfg.validate().ok()),
        solver_(cfg.ocp, cfg.sqp),
        data_(solver_.horizon()),
        a2att_(own_ok_ ? cfg.ocp.limits() : ActuatorLimits<Scalar>{}) {}

  /// The default configuration of this variant (`ocp.soft.enabled` set for NG = 2).
  static Config default_config() noexcept {
    Config c;
    c.ocp.soft.enabled = NG > 0;
    return c;
  }
  /// The constructor's checks: the OCP (whose `soft.enabled` must match NG), the SQP options
  /// and the convergence of the terminal-weight DARE.
  static Validation validate(const Config& cfg) noexcept {
    Validation v("mpc_controller");
    v.merge(Solver::validate(cfg.ocp, cfg.sqp));
    if (v.ok()) v = cfg.validate();
    return v;
  }
  bool configured() const noexcept { return solver_.configured() && own_ok_; }
  /// Why the controller is not configured (recomputed; ok() when it is).
  Validation validation() const noexcept {
    Validation v("mpc_controller");
    v.merge(solver_.validation());
    if (v.ok()) v = cfg_.validate();
    return v;
  }

  /// Replaces the SQP options (and with them the QP's) between calls, keeping the warm start
  /// and the fallback plan: a retune in flight, or a test that makes the QP fail on purpose.
  /// kInvalidArgument (nothing changed) when they do not validate; kInvalidConfig on a
  /// controller that is not configured.
  Status set_sqp_options(const SqpOptions<Scalar>& opt) noexcept {
    if (!configured()) return Status::kInvalidConfig;
    const Status s = solver_.set_options(opt);
    if (s == Status::kOk) cfg_.sqp = opt;
    return s;
  }

  void set_clock(Clock clock, void* context = nullptr) noexcept {
    clock_ = clock;
    clock_context_ = context;
  }

  Status compute(const ControllerInput<Scalar>& in, AttitudeThrustSetpoint<Scalar>* out) noexcept override {
    const double t_start = clock_ != nullptr ? clock_(clock_context_) : 0.0;
    stats_ = ControllerStats{};
    if (!configured()) {
      if (out != nullptr) hover(measured_yaw(in), out);
      return status_ = Status::kInvalidConfig;
    }
    if (out == nullptr) return status_ = Status::kInvalidArgument;
    const Status status = run(in, out);
    if (clock_ != nullptr) stats_.solve_time_s = clock_(clock_context_) - t_start;
    return status_ = status;
  }

  void reset() noexcept override {
    solver_.reset();
    has_t_ = false;
    status_ = Status::kOk;
  }

  const char* name() const noexcept override { return NG > 0 ? "mpc+slack" : "mpc"; }
  ControllerStats stats() const noexcept override { return stats_; }
  Status status() const noexcept { return status_; }
  /// The SQP's statistics of the last call (KKT residual parts, QP status, fallback kind).
  const SqpStats<Scalar>& sqp_stats() const noexcept { return solver_.stats(); }
  const Config& config() const noexcept { return cfg_; }
  const Solver& solver() const noexcept { return solver_; }

 private:
  static Scalar measured_yaw(const ControllerInput<Scalar>& in) noexcept {
    const Quat<Scalar>& q = in.state.q_W_B;
    if (!gust::all_finite(q.coeffs()) || !(q.coeffs().norm() > Scalar(0.5))) return Scalar(0);
    return euler_from_quaternion(q)(2);
  }

  // Level hover at `yaw` (AccelerationToAttitude::hover_setpoint: m g, level, 0 for a
  // non-finite yaw); from an invalid configuration the default vehicle's, so that the setpoint
  // is finite whatever the configuration holds.
  void hover(Scalar yaw, AttitudeThrustSetpoint<Scalar>* out) const noexcept { *out = a2att_.hover_setpoint(yaw); }

  // Moves p_ref towards p to within max_position_error (Config::max_position_error).
  void limit_distance(const Vec3<Scalar>& p, Vec3<Scalar>* p_ref) const noexcept {
    const Vec3<Scalar> e = *p_ref - p;
    const Scalar r = cfg_.max_position_error;
    const Scalar n2 = e.squaredNorm();
    if (!(n2 > r * r)) return;  // within the radius (or NaN, which the data check reports)
    // The norm without overflow: e's largest entry factored out.
    const Scalar m = e.cwiseAbs().maxCoeff();
    const Scalar n = m * divided(e, m).norm();
    *p_ref = p + e * (r / n);
  }

  Status run(const ControllerInput<Scalar>& in, AttitudeThrustSetpoint<Scalar>* out) noexcept {
    Solver& solver = solver_;
    auto& data = data_;
    const auto& s = in.state;
    if (in.reference == nullptr) {
      hover(Scalar(0), out);
      return Status::kInvalidArgument;
    }
    const PositionReference<Scalar> ref0 = in.reference->reference_at(Scalar(0));
    const Scalar qn = s.q_W_B.coeffs().norm();
    if (!gust::all_finite(s.p_W) || !gust::all_finite(s.v_W) || !gust::all_finite(s.q_W_B.coeffs()) ||
        !(qn > Scalar(0.5) && qn < Scalar(1.5))) {
      hover(ref0.yaw, out);
      return Status::kNanInput;
    }
    VecX x0;
    seg(x0, state_idx::pos) = s.p_W;
    seg(x0, state_idx::vel) = s.v_W;
    seg(x0, state_idx::att) = euler_from_quaternion(s.q_W_B);
    const auto& ocp = cfg_.ocp;
    const auto& d = in.disturbance;
    const bool use_force = cfg_.disturbance_feedforward && d.valid;
    if (use_force && !gust::all_finite(d.force_W)) {  // a valid estimate that is not one (as the PID)
      hover(ref0.yaw, out);
      return Status::kNanInput;
    }
    // The time since the last call: dt, or the difference of the timestamps when dt is 0.
    Scalar dt = in.dt;
    if (dt == Scalar(0) && has_t_) dt = in.t - last_t_;
    const bool dt_ok = std::isfinite(dt) && dt >= Scalar(0) && dt <= cfg_.max_dt;
    if (!dt_ok) solver.reset();  // a plan of unknown age is neither a warm start nor a fallback
    // Warm start: advance by the time since the last call; unwrap the yaw onto the iterate's.
    if (solver.initialized()) {
      if (dt > Scalar(0)) solver.shift(dt / ocp.Ts, data.a_ext);
      const Scalar psi_prev = solver.solution().x[0](state_idx::kYaw);
      x0(state_idx::kYaw) = psi_prev + wrap_pi(Scalar(x0(state_idx::kYaw) - psi_prev));
    }
    last_t_ = in.t;
    has_t_ = std::isfinite(in.t);
    data.a_ext = use_force ? Vec3<Scalar>(divided(d.force_W, ocp.mass)) : Vec3<Scalar>::Zero();
    const Scalar psi = x0(state_idx::kYaw);
    for (int k = 0; k <= ocp.N; ++k) {
      PositionReference<Scalar> r = k == 0 ? ref0 : in.reference->reference_at(Scalar(k) * ocp.Ts);
      limit_distance(s.p_W, &r.p_W);
      data.set_stage(k, r, psi, ocp);
    }
    const Status status = worst(solver.step(data, x0), dt_ok ? Status::kOk : Status::kInvalidDt);
    const auto& st = solver.stats();
    stats_.iterations = static_cast<std::uint32_t>(st.iterations);
    stats_.kkt_residual = static_cast<double>(st.kkt());
    const VecU& u = solver.first_input();
    out->thrust = ocp.mass * u(input_idx::kThrust);
    // The plan's thrust axis (at the model's yaw ψ̂), flown at the reference heading.
    const Vec3<Scalar> z_B = quaternion_from_euler(Vec3<Scalar>(u(input_idx::kRollRef), u(input_idx::kPitchRef), psi)) *
                             Vec3<Scalar>::UnitZ();
    out->q_W_B = attitude_from_thrust_direction<Scalar>(z_B, ref0.yaw);
    out->yaw_rate = ref0.yaw_rate;
    if (!std::isfinite(out->thrust) || !gust::all_finite(out->q_W_B.coeffs()) || !std::isfinite(out->yaw_rate)) {
      hover(ref0.yaw, out);
      return Status::kNanDetected;
    }
    return status;
  }

  Config cfg_;
  bool own_ok_;  // the controller's own fields (the solver checks the OCP and the options)
  Solver solver_;
  OcpData<Scalar, NG> data_;
  AccelerationToAttitude<Scalar> a2att_;  // its hover setpoint (the controllers share one)
  ControllerStats stats_{};
  Status status_ = Status::kOk;
  Clock clock_ = nullptr;
  void* clock_context_ = nullptr;
  Scalar last_t_ = Scalar(0);
  bool has_t_ = false;
};

/// The MPC with the soft cross-track constraint ("MPC + slack", NG = 2): its configuration
/// needs `ocp.soft.enabled = true` (the default_config() of this type has it).
template <typename Scalar = double>
using SoftMpcController = MpcController<Scalar, 2>;

}  // namespace gust::mpc
