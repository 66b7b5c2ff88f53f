// Mixer and control allocation for an N-rotor vehicle (paper §II-A/B): forward, ESC commands
// + battery voltage → rotor thrusts f_i and drag torques η_i (rotor maps) → collective thrust
// T = Σ f_i and body torque η_prop = Σ r_i × (f_i e_z) + σ_i η_i e_z (σ_i = −1 for kCcw, +1
// for kCw), the input (T̂, η̂_prop) of the disturbance estimators; and inverse, a desired
// (T, η_B) at voltage V → commands, exact when feasible, prioritized when the rotors saturate.
// The allocation's Newton step is in detail/allocation_newton.hpp, its saturation priority in
// detail/allocation_priority.hpp; docs/models.md derives both.
// Hot path: fixed-size types, no heap allocation, no exceptions; returns a gust::Status.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/detail/allocation_newton.hpp"
#include "gust/model/detail/allocation_priority.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/numerics/small_linalg.hpp"

namespace gust {

template <typename Scalar = double>
struct MixerOptions {
  int max_iterations = 10;  ///< Linearize-and-solve iterations of the allocation.
  /// Convergence: max |Δf_i| below tolerance × (largest rotor thrust at the voltage).
  Scalar tolerance = Scalar(1000) * std::numeric_limits<Scalar>::epsilon();

  Validation validate() const {
    Validation v("mixer");
    v.require(max_iterations >= 1, "max_iterations", "must be >= 1");
    v.in_range("tolerance", static_cast<double>(tolerance),
               static_cast<double>(std::numeric_limits<Scalar>::epsilon()), 1e-2);
    return v;
  }
};

/// Forward mixing result. Wrench layout: [T, η_x, η_y, η_z] (N, N·m; body FLU).
/// Without a drag-torque model (RotorMap::torque_known false) the yaw torque is unknown:
/// `yaw_torque_known` is false, torque_Nm and wrench(3) are NaN, and wrench.head<3>() is exact.
template <typename Scalar, int N>
struct MixResult {
  Vec<Scalar, N> thrust_N = Vec<Scalar, N>::Zero();   ///< f_i.
  Vec<Scalar, N> torque_Nm = Vec<Scalar, N>::Zero();  ///< η_i (drag torque magnitudes).
  Vec4<Scalar> wrench = Vec4<Scalar>::Zero();
  Status status = Status::kOk;  ///< kOk, kSaturated (commands clipped) or kNanInput (all zero).
  bool yaw_torque_known = true;  ///< False: wrench(3) and torque_Nm are NaN (no torque model).
};

/// Allocation result: the commands and what they achieve.
template <typename Scalar, int N>
struct AllocationResult {
  Vec<Scalar, N> command = Vec<Scalar, N>::Zero();   ///< In [command_min, command_max].
  Vec<Scalar, N> thrust_N = Vec<Scalar, N>::Zero();  ///< Rotor thrusts of those commands.
  Vec4<Scalar> wrench = Vec4<Scalar>::Zero();        ///< Achieved [T, η_x, η_y, η_z].
  Status status = Status::kOk;  ///< kOk exact, kSaturated degraded, kNanInput, kMaxIter.
  Scalar roll_pitch_scale = Scalar(1);  ///< β: fraction of the roll/pitch torque kept.
  Scalar yaw_scale = Scalar(1);         ///< α: fraction of the yaw torque kept (linear model).
  bool thrust_adjusted = false;         ///< The collective thrust was moved (priority 2 or 3).
  int iterations = 0;
  /// False without a torque model: the yaw request was not allocated (yaw_scale 0 if it was
  /// non-zero), the spin balance Σ σ_i f_i was held at 0 instead, and wrench(3) is NaN.
  bool yaw_torque_known = true;
};

template <typename Scalar = double, int N = 4>
class Mixer {
 public:
  using Params = VehicleParams<Scalar, N>;
  using VecN = Vec<Scalar, N>;
  using Wrench = Vec4<Scalar>;
  using Mix = MixResult<Scalar, N>;
  using Allocation = AllocationResult<Scalar, N>;

  /// The vehicle's validation, then the options'.
  static Validation validate(const Params& params, const MixerOptions<Scalar>& options = {}) {
    Validation v = params.validate();
    if (v.ok()) v = options.validate();
    return v;
  }

  /// Never throws: with invalid parameters or options the mixer is not configured(), every call
  /// returns kInvalidConfig with safe outputs, and validation() names the bad field.
  explicit Mixer(const Params& params, const MixerOptions<Scalar>& options = {})
      : params_(params), options_(options), configured_(validate(params, options).ok()) {
    if (!configured_) return;
    for (int i = 0; i < N; ++i) {
      x_(i) = params_.rotor_position_B(0, i);
      y_(i) = params_.rotor_position_B(1, i);
      sigma_(i) = Scalar(reaction_torque_sign(params_.rotor_spin[static_cast<std::size_t>(i)]));
    }
    yaw_torque_known_ = params_.yaw_torque_known();
    A_hover_ = params_.allocation_matrix();
    if constexpr (N > 4) {
      // Orthonormal basis of the null space of the hover allocation matrix: the last N − 4
      // columns of Q in the QR factorization Aᵀ = Q R (A has full row rank).
      null_basis_ = null_space_rows(A_hover_);
    }
    // validate() proved full rank on the row-scaled matrix, so this cannot fail.
    Mat<Scalar, N, N> S;
    detail::square_system<Scalar, N>(A_hover_, null_basis_, S);
    const VecN zero = VecN::Zero();
    VecN o;
    detail::solve_square_system<Scalar, N>(S, null_basis_, zero, Wrench::Zero(), B_hover_, o);
  }

  bool configured() const noexcept { return configured_; }
  Validation validation() const { return validate(params_, options_); }
  const Params& params() const noexcept { return params_; }
  const MixerOptions<Scalar>& options() const noexcept { return options_; }
  /// False when the rotors have no drag-torque model (see MixResult and allocate()).
  bool yaw_torque_known() const noexcept { return yaw_torque_known_; }
  /// Allocation matrix linearized at hover and nominal voltage (VehicleParams::allocation_matrix:
  /// its last row is the spin balance without a torque model), and its pseudo-inverse.
  const Mat<Scalar, 4, N>& allocation_matrix() const noexcept { return A_hover_; }
  const Mat<Scalar, N, 4>& allocation_pseudo_inverse() const noexcept { return B_hover_; }

  /// Forward: commands (normalized) at battery voltage V → rotor thrusts, torques and the
  /// wrench. Commands outside [command_min, command_max] are clipped (kSaturated). Without a
  /// torque model the torques and wrench(3) are NaN and out.yaw_torque_known is false.
  Status mix(const VecN& command, Scalar voltage, Mix& out) const noexcept {
    if (!configured_ || !all_finite(command) || !is_finite(voltage)) {
      out = Mix{};
      out.status = configured_ ? Status::kNanInput : Status::kInvalidConfig;
      out.yaw_torque_known = yaw_torque_known_;
      return out.status;
    }
    out.yaw_torque_known = yaw_torque_known_;
    Status status = Status::kOk;
    for (int i = 0; i < N; ++i) {
      Scalar u = command(i);
      if (u < params_.command_min || u > params_.command_max) {
        u = clamp(u, params_.command_min, params_.command_max);
        status = Status::kSaturated;
      }
      const typename RotorMap<Scalar>::AtVoltage m = params_.rotor_map[static_cast<std::size_t>(i)].at_voltage(voltage);
      out.thrust_N(i) = m.thrust(u);
      out.torque_Nm(i) = m.torque(u);
    }
    wrench_of(out.thrust_N, out.torque_Nm, out.wrench);
    out.status = status;
    return status;
  }

  /// Forward from PWM pulse widths [µs] (params().pwm endpoints).
  Status mix_pwm(const VecN& pwm_us, Scalar voltage, Mix& out) const noexcept {
    VecN u;
    for (int i = 0; i < N; ++i) u(i) = command_from_pwm(pwm_us(i), params_.pwm);
    return mix(u, voltage, out);
  }

  /// ∂wrench/∂command (4 × N) at `command`, V; columns of clipped commands are zero; the yaw
  /// row is NaN without a torque model.
  Status wrench_jacobian(const VecN& command, Scalar voltage,
                         Mat<Scalar, 4, N>& J_w_u) const noexcept {
    if (!configured_ || !all_finite(command) || !is_finite(voltage)) {
      J_w_u.setZero();
      return configured_ ? Status::kNanInput : Status::kInvalidConfig;
    }
    Status status = Status::kOk;
    for (int i = 0; i < N; ++i) {
      const Scalar u = command(i);
      if (u < params_.command_min || u > params_.command_max) {
        J_w_u.col(i).setZero();
        status = Status::kSaturated;
        continue;
      }
      const RotorMap<Scalar>& m = params_.rotor_map[static_cast<std::size_t>(i)];
      const Scalar df = m.dthrust_du(u, voltage);
      J_w_u(0, i) = df;
      J_w_u(1, i) = y_(i) * df;
      J_w_u(2, i) = -x_(i) * df;
      J_w_u(3, i) = sigma_(i) * m.dtorque_du(u, voltage);
    }
    if (!yaw_torque_known_) J_w_u.row(3).setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return status;
  }

  /// Inverse: desired [T, η_x, η_y, η_z] at voltage V → commands, by Newton's method on the
  /// exact equations (the yaw row is re-linearized at every iterate: η is nonlinear in f), with
  /// the saturation priority of detail/allocation_priority.hpp. On kNanInput the commands are
  /// command_min and the rest zero.
  ///
  /// Without a torque model (yaw_torque_known() false) the yaw torque cannot be allocated: the
  /// last row is the spin balance Σ σ_i f_i, held at 0 (no yaw torque if the drag torque is
  /// proportional to thrust with one constant for all rotors); T, η_x, η_y are allocated as
  /// usual. A non-zero desired yaw is dropped: yaw_scale 0 and status kSaturated.
  Status allocate(const Wrench& desired, Scalar voltage, Allocation& out) const noexcept {
    out = Allocation{};
    out.yaw_torque_known = yaw_torque_known_;
    if (!configured_ || !all_finite(desired) || !is_finite(voltage)) {
      out.command.setConstant(configured_ ? params_.command_min : Scalar(0));
      out.status = configured_ ? Status::kNanInput : Status::kInvalidConfig;
      return out.status;
    }
    // The maps at this voltage, evaluated once per call instead of once per use.
    typename RotorMap<Scalar>::AtVoltage maps[N];
    VecN lo, hi;
    for (int i = 0; i < N; ++i) {
      maps[i] = params_.rotor_map[static_cast<std::size_t>(i)].at_voltage(voltage);
      lo(i) = maps[i].thrust(params_.command_min);
      hi(i) = maps[i].thrust(params_.command_max);
    }
    const Scalar f_scale = std::max(hi.cwiseAbs().maxCoeff(), lo.cwiseAbs().maxCoeff());
    const Scalar tol_f = options_.tolerance * f_scale;
    const Scalar T = desired(0);
    const Scalar yaw_request = yaw_torque_known_ ? desired(3) : Scalar(0);
    const Scalar u_lo = params_.command_min, u_hi = params_.command_max;

    VecN f = VecN::Constant(T / Scalar(N)).cwiseMax(lo).cwiseMin(hi);
    Mat<Scalar, 4, N> A;
    A.row(0).setOnes();
    A.row(1) = y_.transpose();
    A.row(2) = -x_.transpose();
    Mat<Scalar, N, 4> B;
    detail::AllocationStep<Scalar> step;
    bool converged = false;
    for (int it = 0; it < options_.max_iterations; ++it) {
      out.iterations = it + 1;
      // Linearize the yaw row at the current thrusts; F = the exact wrench there.
      Wrench F;
      F(3) = Scalar(0);
      if (yaw_torque_known_) {
        for (int i = 0; i < N; ++i) {
          const Scalar u = maps[i].command_for_thrust(f(i), u_lo, u_hi).command;
          const Scalar df = maps[i].dthrust_du(u);
          const Scalar kappa = df > Scalar(0) ? maps[i].dtorque_du(u) / df : Scalar(0);
          A(3, i) = sigma_(i) * kappa;
          F(3) += sigma_(i) * maps[i].torque(u);
        }
      } else {
        A.row(3) = sigma_.transpose();
        F(3) = sigma_.dot(f);
      }
      F.template head<3>().noalias() = A.template topRows<3>() * f;
      // Newton step on [F(f) = w; Z f = 0] (Z: null-space basis of the hover allocation, for
      // N > 4): f + S⁻¹ ([w; 0] − [F(f); Z f]), affine in w = [T', β η_x, β η_y, α η_z] with
      // offset o = f − S⁻¹ [F(f); Z f]. For N = 4, S = A and this is A⁻¹ w minus the yaw
      // linearization offset.
      Mat<Scalar, N, N> S;
      detail::square_system<Scalar, N>(A, null_basis_, S);
      VecN o;
      // A singular linearization falls back on the hover one.
      if (!detail::solve_square_system<Scalar, N>(S, null_basis_, f, F, B, o)) {
        B = B_hover_;
        o = f;
        o.noalias() -= B * F;
      }
      const VecN c = B.col(0);
      const VecN r = B.col(1) * desired(1) + B.col(2) * desired(2);
      const VecN yaw = B.col(3) * yaw_request;
      step = detail::prioritize<Scalar, N>(c, r, yaw, o, lo, hi, T, tol_f);
      const VecN f_new = (c * step.thrust + step.beta * r + step.alpha * yaw + o).cwiseMax(lo).cwiseMin(hi);
      const Scalar delta = (f_new - f).cwiseAbs().maxCoeff();
      f = f_new;
      if (delta <= tol_f) {
        converged = true;
        break;
      }
    }
    for (int i = 0; i < N; ++i) out.command(i) = maps[i].command_for_thrust(f(i), u_lo, u_hi).command;
    out.command = out.command.cwiseMax(params_.command_min).cwiseMin(params_.command_max);
    Mix mixed;
    mix(out.command, voltage, mixed);
    out.thrust_N = mixed.thrust_N;
    out.wrench = mixed.wrench;
    out.roll_pitch_scale = step.beta;
    out.yaw_scale = yaw_torque_known_ || desired(3) == Scalar(0) ? step.alpha : Scalar(0);
    out.thrust_adjusted = std::abs(step.thrust - T) > tol_f;
    const bool degraded = step.beta < Scalar(1) || out.yaw_scale < Scalar(1) || out.thrust_adjusted;
    out.status = degraded ? Status::kSaturated : Status::kOk;
    if (!converged) out.status = worst(out.status, Status::kMaxIter);
    return out.status;
  }

  Status allocate(Scalar thrust, const Vec3<Scalar>& eta_B, Scalar voltage,
                  Allocation& out) const noexcept {
    Wrench w;
    w << thrust, eta_B;
    return allocate(w, voltage, out);
  }

 private:
  void wrench_of(const VecN& f, const VecN& eta, Wrench& w) const noexcept {
    w(0) = f.sum();
    w(1) = y_.dot(f);
    w(2) = -x_.dot(f);
    w(3) = sigma_.dot(eta);
  }

  Params params_;
  MixerOptions<Scalar> options_;
  bool configured_ = false;
  bool yaw_torque_known_ = true;
  VecN x_ = VecN::Zero();
  VecN y_ = VecN::Zero();
  VecN sigma_ = VecN::Zero();
  Mat<Scalar, 4, N> A_hover_ = Mat<Scalar, 4, N>::Zero();
  Mat<Scalar, N, 4> B_hover_ = Mat<Scalar, N, 4>::Zero();
  Mat<Scalar, detail::kNullRows<N>, N> null_basis_ = Mat<Scalar, detail::kNullRows<N>, N>::Zero();
};

}  // namespace gust
