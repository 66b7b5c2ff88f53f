// The MPC position controller (paper §IV-D) behind gust's common PositionController interface:
// it samples the guidance references over the horizon (τ = k Ts), takes the disturbance force
// estimate as a constant external acceleration (only when the estimate is valid and the
// feed-forward is on), runs the SQP (real-time iteration or full SQP) and returns the attitude–
// thrust setpoint: thrust m T [N] and q_W_B from (φ_ref, θ_ref) and the guidance's yaw
// reference (the model holds the measured yaw; the yaw reference is passed through).
// No clock inside: the solve time is measured only when a clock is injected.
#pragma once

#include <cmath>
#include <optional>

#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/mpc/config.hpp"
#include "gust/mpc/ocp.hpp"
#include "gust/mpc/options.hpp"
#include "gust/mpc/sqp.hpp"

namespace gust::mpc {

template <typename Scalar = double>
struct MpcControllerConfig {
  /// The OCP; `ocp.soft.enabled` selects the soft-constrained variant (NG = 2).
  MpcConfig<Scalar> ocp = MpcConfig<Scalar>::hummingbird();
  SqpOptions<Scalar> sqp{};
  /// Use the disturbance force estimate in the prediction model (and the references).
  bool disturbance_feedforward = true;

  Validation validate() const noexcept {
    Validation v("mpc_controller");
    v.merge(ocp.validate());
    v.merge(sqp.validate());
    return v;
  }
};

template <typename Scalar = double>
class MpcController final : public PositionController<Scalar> {
 public:
  using VecX = Vec<Scalar, kNx>;
  using VecU = Vec<Scalar, kNu>;
  /// Monotonic clock in seconds; `context` is passed through.
  using Clock = double (*)(void* context);

  /// Throws std::invalid_argument naming the bad field.
  explicit MpcController(const MpcControllerConfig<Scalar>& cfg = MpcControllerConfig<Scalar>{})
      : cfg_(validated(cfg)), data0_(cfg_.ocp.N), data2_(cfg_.ocp.soft.enabled ? cfg_.ocp.N : 1) {
    if (cfg_.ocp.soft.enabled)
      soft_.emplace(cfg_.ocp, cfg_.sqp);
    else
      plain_.emplace(cfg_.ocp, cfg_.sqp);
  }

  void set_clock(Clock clock, void* context = nullptr) noexcept {
    clock_ = clock;
    clock_context_ = context;
  }

  Status compute(const ControllerInput<Scalar>& in, AttitudeThrustSetpoint<Scalar>* out) noexcept override {
    const double t_start = clock_ != nullptr ? clock_(clock_context_) : 0.0;
    stats_ = ControllerStats{};
    Status status = Status::kOk;
    if (out == nullptr) return status_ = Status::kInvalidArgument;
    if (soft_)
      status = run(*soft_, data2_, in, out);
    else
      status = run(*plain_, data0_, in, out);
    if (clock_ != nullptr) stats_.solve_time_s = clock_(clock_context_) - t_start;
    return status_ = status;
  }

  void reset() noexcept override {
    if (soft_) soft_->reset();
    if (plain_) plain_->reset();
    has_t_ = false;
    status_ = Status::kOk;
  }

  const char* name() const noexcept override { return soft_ ? "mpc+slack" : "mpc"; }
  ControllerStats stats() const noexcept override { return stats_; }
  Status status() const noexcept { return status_; }
  /// The SQP's statistics of the last call (KKT residual parts, QP status, fallback kind).
  const SqpStats<Scalar>& sqp_stats() const noexcept {
    return soft_ ? soft_->stats() : plain_->stats();
  }
  const MpcControllerConfig<Scalar>& config() const noexcept { return cfg_; }

  /// The solver of the plain (NG = 0) or soft-constrained (NG = 2) variant; null if not this one.
  const SqpSolver<Scalar, 0>* plain_solver() const noexcept { return plain_ ? &*plain_ : nullptr; }
  const SqpSolver<Scalar, 2>* soft_solver() const noexcept { return soft_ ? &*soft_ : nullptr; }

 private:
  static Scalar wrap_pi(Scalar a) noexcept {
    const Scalar two_pi = Scalar(2 * 3.14159265358979323846);
    a = std::fmod(a + Scalar(3.14159265358979323846), two_pi);
    if (a < Scalar(0)) a += two_pi;
    return a - Scalar(3.14159265358979323846);
  }

  void hover(Scalar yaw, AttitudeThrustSetpoint<Scalar>* out) const noexcept {
    out->thrust = cfg_.ocp.mass * clamp(Scalar(kGravity), cfg_.ocp.thrust_min, cfg_.ocp.thrust_max);
    out->q_W_B = quaternion_from_euler(Vec3<Scalar>(Scalar(0), Scalar(0), std::isfinite(yaw) ? yaw : Scalar(0)));
    out->yaw_rate = Scalar(0);
  }

  template <typename Solver, typename Data>
  Status run(Solver& solver, Data& data, const ControllerInput<Scalar>& in,
             AttitudeThrustSetpoint<Scalar>* out) noexcept {
    const auto& s = in.state;
    if (in.reference == nullptr) {
      hover(Scalar(0), out);
      return Status::kInvalidArgument;
    }
    const PositionReference<Scalar> ref0 = in.reference->reference_at(Scalar(0));
    const Scalar qn = s.q_W_B.coeffs().norm();
    if (!s.p_W.allFinite() || !s.v_W.allFinite() || !s.q_W_B.coeffs().allFinite() ||
        !(qn > Scalar(0.5) && qn < Scalar(1.5))) {
      hover(ref0.yaw, out);
      return Status::kNanInput;
    }
    VecX x0;
    seg(x0, state_idx::pos) = s.p_W;
    seg(x0, state_idx::vel) = s.v_W;
    seg(x0, state_idx::att) = euler_from_quaternion(s.q_W_B);
    const auto& ocp = cfg_.ocp;
    // Warm start: advance by the time since the last call; unwrap the yaw onto the iterate's.
    if (solver.initialized()) {
      Scalar dt = in.dt;
      if (!(dt > Scalar(0)) && has_t_) dt = in.t - last_t_;
      if (std::isfinite(dt) && dt > Scalar(0)) solver.shift(dt / ocp.Ts, data.a_ext);
      const Scalar psi_prev = solver.solution().x[0](state_idx::kYaw);
      x0(state_idx::kYaw) = psi_prev + wrap_pi(x0(state_idx::kYaw) - psi_prev);
    }
    last_t_ = in.t;
    has_t_ = true;
    const auto& d = in.disturbance;
    const bool use_force = cfg_.disturbance_feedforward && d.valid && d.force_W.allFinite();
    data.a_ext = use_force ? Vec3<Scalar>(d.force_W / ocp.mass) : Vec3<Scalar>::Zero();
    const Scalar psi = x0(state_idx::kYaw);
    for (int k = 0; k <= ocp.N; ++k)
      data.set_stage(k, k == 0 ? ref0 : in.reference->reference_at(Scalar(k) * ocp.Ts), psi, ocp);
    const Status status = solver.step(data, x0);
    const auto& st = solver.stats();
    stats_.iterations = static_cast<std::uint32_t>(st.iterations);
    stats_.kkt_residual = static_cast<double>(st.kkt());
    const VecU& u = solver.first_input();
    out->thrust = ocp.mass * u(input_idx::kThrust);
    out->q_W_B = quaternion_from_euler(Vec3<Scalar>(u(input_idx::kRollRef), u(input_idx::kPitchRef), ref0.yaw));
    out->yaw_rate = ref0.yaw_rate;
    if (!std::isfinite(out->thrust) || !out->q_W_B.coeffs().allFinite() || !std::isfinite(out->yaw_rate)) {
      hover(ref0.yaw, out);
      return Status::kNanDetected;
    }
    return status;
  }

  MpcControllerConfig<Scalar> cfg_;
  OcpData<Scalar, 0> data0_;
  OcpData<Scalar, 2> data2_;
  std::optional<SqpSolver<Scalar, 0>> plain_;
  std::optional<SqpSolver<Scalar, 2>> soft_;
  ControllerStats stats_{};
  Status status_ = Status::kOk;
  Clock clock_ = nullptr;
  void* clock_context_ = nullptr;
  Scalar last_t_ = Scalar(0);
  bool has_t_ = false;
};

}  // namespace gust::mpc
