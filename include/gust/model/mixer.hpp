// Mixer and control allocation for an N-rotor vehicle (paper §II-A/B, Fig. 4 "thrust and
// drag torque calibration"): forward, ESC commands + battery voltage → rotor thrusts f_i and
// drag torques η_i (rotor maps) → collective thrust T = Σ f_i and body torque
//   η_prop = Σ r_i × (f_i e_z) + σ_i η_i e_z      (σ_i = −1 for kCcw, +1 for kCw),
// the input (T̂, η̂_prop) of the disturbance estimators; and inverse, a desired (T, η_B)
// at voltage V → commands, exact when feasible, prioritized when the rotors saturate.
//
// Allocation. T, η_x, η_y are linear in the rotor thrusts f (rows 1ᵀ, yᵀ, −xᵀ); η_z = Σ σ_i
// η_i(f_i) is not (η as a function of f through the two maps). Each iteration linearizes
// η_i(f) ≈ η_i(f_i⁰) + κ_i (f − f_i⁰) at the current thrusts f⁰, giving the 4 × N Jacobian A
// of the wrench F(f). For N = 4 the Newton step is f = f⁰ + A⁻¹ (w − F(f⁰)). For N > 4 the
// system is made square with Z f = 0, Z an orthonormal basis of the null space of the hover
// allocation matrix: the result is the pseudo-inverse (minimum-norm) allocation, whatever the
// iteration history (the redundancy is not used to desaturate). Each step is one N × N
// partial-pivoting LU of the row-equilibrated system. Unsaturated this is Newton's method on
// the exact equations: it converges quadratically and reproduces (T, η) to rounding.
// With S⁻¹[:, 0:4] = [c | b_x | b_y | b_z], a candidate is
//   f(T', β, α) = c T' + β (b_x η_x + b_y η_y) + α b_z η_z + o,   o = f⁰ − S⁻¹ [F(f⁰); Z f⁰],
// and each rotor must stay within [f_i(command_min, V), f_i(command_max, V)]. Priority order:
//   1. roll/pitch torque kept (β = 1), thrust kept (T' = T), yaw scaled down: the largest
//      α ∈ [0, 1] that fits (yaw is never reversed);
//   2. if even α = 0 does not fit: α = 0 first, T' = the feasible collective thrust closest
//      to T (roll/pitch still exact), then the largest α that fits at that T';
//   3. if no collective thrust fits the full roll/pitch torque: β = the largest roll/pitch
//      scale (the direction of [η_x, η_y] is kept) for which some T' fits, T' the closest to T
//      at that β, then the largest α.
// This is the order PX4's mixer uses (roll/pitch, then thrust, then yaw). The achieved wrench
// is the forward map of the final commands. With a nonlinear torque map the sacrificed yaw
// is optimal to first order (the linearization is re-centred every iteration).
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
template <typename Scalar, int N>
struct MixResult {
  Vec<Scalar, N> thrust_N = Vec<Scalar, N>::Zero();   ///< f_i.
  Vec<Scalar, N> torque_Nm = Vec<Scalar, N>::Zero();  ///< η_i (drag torque magnitudes).
  Vec4<Scalar> wrench = Vec4<Scalar>::Zero();
  Status status = Status::kOk;  ///< kOk, kSaturated (commands clipped) or kNanInput (all zero).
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
    A_hover_ = params_.allocation_matrix();
    if constexpr (N > 4) {
      // Orthonormal basis of the null space of the hover allocation matrix: the last N − 4
      // columns of Q in the QR factorization Aᵀ = Q R (A has full row rank).
      null_basis_ = null_space_rows(A_hover_);
    }
    // validate() proved full rank on the row-scaled matrix, so this cannot fail.
    Mat<Scalar, N, N> S;
    square_system(A_hover_, S);
    const VecN zero = VecN::Zero();
    VecN o;
    solve_system(S, zero, Wrench::Zero(), B_hover_, o);
  }

  bool configured() const noexcept { return configured_; }
  Validation validation() const { return validate(params_, options_); }
  const Params& params() const noexcept { return params_; }
  const MixerOptions<Scalar>& options() const noexcept { return options_; }
  /// Allocation matrix linearized at hover and nominal voltage, and its pseudo-inverse.
  const Mat<Scalar, 4, N>& allocation_matrix() const noexcept { return A_hover_; }
  const Mat<Scalar, N, 4>& allocation_pseudo_inverse() const noexcept { return B_hover_; }

  /// Forward: commands (normalized) at battery voltage V → rotor thrusts, torques and the
  /// wrench. Commands outside [command_min, command_max] are clipped (kSaturated).
  Status mix(const VecN& command, Scalar voltage, Mix& out) const noexcept {
    if (!configured_ || !all_finite(command) || !is_finite(voltage)) {
      out = Mix{};
      out.status = configured_ ? Status::kNanInput : Status::kInvalidConfig;
      return out.status;
    }
    Status status = Status::kOk;
    for (int i = 0; i < N; ++i) {
      Scalar u = command(i);
      if (u < params_.command_min || u > params_.command_max) {
        u = clamp(u, params_.command_min, params_.command_max);
        status = Status::kSaturated;
      }
      const RotorMap<Scalar>& m = params_.rotor_map[static_cast<std::size_t>(i)];
      out.thrust_N(i) = m.thrust(u, voltage);
      out.torque_Nm(i) = m.torque(u, voltage);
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

  /// ∂wrench/∂command (4 × N) at `command`, V; columns of clipped commands are zero.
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
    return status;
  }

  /// Inverse: desired [T, η_x, η_y, η_z] at voltage V → commands (see the header comment
  /// for the priority order). On kNanInput the commands are command_min and the rest zero.
  Status allocate(const Wrench& desired, Scalar voltage, Allocation& out) const noexcept {
    out = Allocation{};
    if (!configured_ || !all_finite(desired) || !is_finite(voltage)) {
      out.command.setConstant(configured_ ? params_.command_min : Scalar(0));
      out.status = configured_ ? Status::kNanInput : Status::kInvalidConfig;
      return out.status;
    }
    VecN lo, hi;
    for (int i = 0; i < N; ++i) {
      const RotorMap<Scalar>& m = params_.rotor_map[static_cast<std::size_t>(i)];
      lo(i) = m.thrust(params_.command_min, voltage);
      hi(i) = m.thrust(params_.command_max, voltage);
    }
    const Scalar f_scale = std::max(hi.cwiseAbs().maxCoeff(), lo.cwiseAbs().maxCoeff());
    const Scalar tol_f = options_.tolerance * f_scale;
    const Scalar T = desired(0);

    VecN f = VecN::Constant(T / Scalar(N)).cwiseMax(lo).cwiseMin(hi);
    Mat<Scalar, 4, N> A;
    A.row(0).setOnes();
    A.row(1) = y_.transpose();
    A.row(2) = -x_.transpose();
    Mat<Scalar, N, 4> B;
    Step step;
    bool converged = false;
    for (int it = 0; it < options_.max_iterations; ++it) {
      out.iterations = it + 1;
      // Linearize the yaw row at the current thrusts; F = the exact wrench there.
      Wrench F;
      F(3) = Scalar(0);
      for (int i = 0; i < N; ++i) {
        const RotorMap<Scalar>& m = params_.rotor_map[static_cast<std::size_t>(i)];
        const Scalar u = m.command_for_thrust(f(i), voltage).command;
        const Scalar df = m.dthrust_du(u, voltage);
        const Scalar kappa = df > Scalar(0) ? m.dtorque_du(u, voltage) / df : Scalar(0);
        A(3, i) = sigma_(i) * kappa;
        F(3) += sigma_(i) * m.torque(u, voltage);
      }
      F.template head<3>().noalias() = A.template topRows<3>() * f;
      // Newton step on [F(f) = w; Z f = 0] (Z: null-space basis of the hover allocation, for
      // N > 4): f + S⁻¹ ([w; 0] − [F(f); Z f]), affine in w = [T', β η_x, β η_y, α η_z] with
      // offset o = f − S⁻¹ [F(f); Z f]. For N = 4, S = A and this is A⁻¹ w minus the yaw
      // linearization offset.
      Mat<Scalar, N, N> S;
      square_system(A, S);
      VecN o;
      if (!solve_system(S, f, F, B, o)) {  // singular linearization: use the hover one
        B = B_hover_;
        o = f;
        o.noalias() -= B * F;
      }
      const VecN c = B.col(0);
      const VecN r = B.col(1) * desired(1) + B.col(2) * desired(2);
      const VecN yaw = B.col(3) * desired(3);
      step = prioritize(c, r, yaw, o, lo, hi, T, tol_f);
      const VecN f_new = (c * step.thrust + step.beta * r + step.alpha * yaw + o).cwiseMax(lo).cwiseMin(hi);
      const Scalar delta = (f_new - f).cwiseAbs().maxCoeff();
      f = f_new;
      if (delta <= tol_f) {
        converged = true;
        break;
      }
    }
    for (int i = 0; i < N; ++i)
      out.command(i) = params_.rotor_map[static_cast<std::size_t>(i)]
                           .command_for_thrust(f(i), voltage)
                           .command;
    out.command = out.command.cwiseMax(params_.command_min).cwiseMin(params_.command_max);
    Mix mixed;
    mix(out.command, voltage, mixed);
    out.thrust_N = mixed.thrust_N;
    out.wrench = mixed.wrench;
    out.roll_pitch_scale = step.beta;
    out.yaw_scale = step.alpha;
    out.thrust_adjusted = std::abs(step.thrust - T) > tol_f;
    const bool degraded = step.beta < Scalar(1) || step.alpha < Scalar(1) || out.thrust_adjusted;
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
  struct Interval {
    Scalar lo = -std::numeric_limits<Scalar>::infinity();
    Scalar hi = std::numeric_limits<Scalar>::infinity();
    bool empty() const noexcept { return !(lo <= hi); }
  };
  struct Step {
    Scalar thrust = Scalar(0);
    Scalar beta = Scalar(1);
    Scalar alpha = Scalar(1);
  };

  void wrench_of(const VecN& f, const VecN& eta, Wrench& w) const noexcept {
    w(0) = f.sum();
    w(1) = y_.dot(f);
    w(2) = -x_.dot(f);
    w(3) = sigma_.dot(eta);
  }

  // The square system S = [A; Z] (Z only for N > 4).
  void square_system(const Mat<Scalar, 4, N>& A, Mat<Scalar, N, N>& S) const noexcept {
    S.template topRows<4>() = A;
    if constexpr (N > 4) S.template bottomRows<N - 4>() = null_basis_;
  }

  // B = S⁻¹[:, 0:4] and o = f − S⁻¹ [F; Z f] through a partial-pivoting LU of the
  // row-equilibrated S (the rows have different units). False when S is singular.
  bool solve_system(const Mat<Scalar, N, N>& S, const VecN& f, const Wrench& F,
                    Mat<Scalar, N, 4>& B, VecN& o) const noexcept {
    VecN d;
    Mat<Scalar, N, N> DS = S;
    for (int r = 0; r < N; ++r) {
      const Scalar n = DS.row(r).norm();
      if (!(n > Scalar(0)) || !is_finite(n)) return false;
      d(r) = Scalar(1) / n;
      DS.row(r) *= d(r);
    }
    int perm[N];
    // Rows are unit-norm, so a pivot this small means a (numerically) singular system.
    const Scalar tiny = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
    if (!(lu_in_place(DS, perm) > tiny)) return false;
    B.setZero();
    for (int r = 0; r < 4; ++r) B(r, r) = d(r);
    lu_solve_in_place(DS, perm, B);
    Mat<Scalar, N, 1> rhs;
    rhs.template head<4>() = F.cwiseProduct(d.template head<4>());
    if constexpr (N > 4)
      rhs.template tail<N - 4>() = (null_basis_ * f).cwiseProduct(d.template tail<N - 4>());
    lu_solve_in_place(DS, perm, rhs);
    o = f - rhs;
    return B.allFinite() && o.allFinite();
  }

  // {t : lo − tol <= p + t q <= hi + tol}.
  static Interval interval(const VecN& p, const VecN& q, const VecN& lo, const VecN& hi,
                           Scalar tol) noexcept {
    Interval I;
    for (int i = 0; i < N; ++i) {
      if (q(i) == Scalar(0)) {
        if (p(i) < lo(i) - tol || p(i) > hi(i) + tol) {
          I.lo = Scalar(1);
          I.hi = Scalar(0);
          return I;
        }
        continue;
      }
      Scalar t1 = (lo(i) - tol - p(i)) / q(i);
      Scalar t2 = (hi(i) + tol - p(i)) / q(i);
      if (q(i) < Scalar(0)) std::swap(t1, t2);
      I.lo = std::max(I.lo, t1);
      I.hi = std::min(I.hi, t2);
    }
    return I;
  }

  // Largest α ∈ [0, 1] with lo <= base + α yaw <= hi (0 when none fits).
  static Scalar best_alpha(const VecN& base, const VecN& yaw, const VecN& lo, const VecN& hi,
                           Scalar tol) noexcept {
    const Interval I = interval(base, yaw, lo, hi, tol);
    if (I.empty() || I.hi < Scalar(0) || I.lo > Scalar(1)) return Scalar(0);
    return std::min(Scalar(1), I.hi);
  }

  // The priority order of the header comment on the linearized model.
  static Step prioritize(const VecN& c, const VecN& r, const VecN& yaw, const VecN& o,
                         const VecN& lo, const VecN& hi, Scalar T, Scalar tol) noexcept {
    Step s;
    s.thrust = T;
    // 1. Roll/pitch and thrust exact, largest yaw fraction.
    {
      const VecN base = c * T + r + o;
      const Interval I = interval(base, yaw, lo, hi, tol);
      if (!I.empty() && I.hi >= Scalar(0) && I.lo <= Scalar(1)) {
        s.alpha = std::min(Scalar(1), I.hi);
        return s;
      }
    }
    // 2. Zero yaw fits for some collective thrust: the closest one, then yaw back.
    {
      const Interval I = interval(r + o, c, lo, hi, tol);
      if (!I.empty()) {
        s.thrust = clamp(T, I.lo, I.hi);
        s.alpha = best_alpha(c * s.thrust + r + o, yaw, lo, hi, tol);
        return s;
      }
    }
    // 3. Largest roll/pitch scale β for which a collective thrust fits. For rotor i with
    //    c_i ≠ 0 the thrust must lie in [L_i(β), U_i(β)], affine in β; all pairs L_i <= U_j
    //    give linear bounds on β (rotors with c_i = 0 bound β directly).
    Scalar beta_lo = Scalar(0), beta_hi = Scalar(1);
    std::array<Scalar, N> l0{}, l1{}, u0{}, u1{};
    std::array<bool, N> has{};
    auto bound = [&](Scalar k0, Scalar k1) {  // k0 + k1 β >= 0
      if (k1 < Scalar(0)) beta_hi = std::min(beta_hi, k0 / -k1);
      else if (k1 > Scalar(0)) beta_lo = std::max(beta_lo, -k0 / k1);
      else if (k0 < Scalar(0)) beta_lo = Scalar(2);  // infeasible
    };
    for (int i = 0; i < N; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (c(i) == Scalar(0)) {
        has[k] = false;
        bound(o(i) - (lo(i) - tol), r(i));   // o + β r >= lo
        bound((hi(i) + tol) - o(i), -r(i));  // o + β r <= hi
        continue;
      }
      has[k] = true;
      const Scalar a_lo = (lo(i) - tol - o(i)) / c(i), a_hi = (hi(i) + tol - o(i)) / c(i);
      const Scalar slope = -r(i) / c(i);
      l0[k] = c(i) > Scalar(0) ? a_lo : a_hi;
      u0[k] = c(i) > Scalar(0) ? a_hi : a_lo;
      l1[k] = slope;
      u1[k] = slope;
    }
    for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i)
      for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j)
        if (has[i] && has[j]) bound(u0[j] - l0[i], u1[j] - l1[i]);
    if (beta_lo <= beta_hi) {
      s.beta = beta_hi;
      const VecN base = s.beta * r + o;
      Interval I = interval(base, c, lo, hi, tol);
      if (I.empty()) {  // a single point lost to rounding: take the middle
        const Scalar mid = Scalar(0.5) * (I.lo + I.hi);
        I.lo = I.hi = mid;
      }
      s.thrust = clamp(T, I.lo, I.hi);
      s.alpha = best_alpha(c * s.thrust + base, yaw, lo, hi, tol);
      return s;
    }
    // Nothing fits even without roll/pitch (bounds inconsistent with the offset): keep
    // the thrust split and let the caller clip each rotor.
    s.beta = Scalar(0);
    s.alpha = Scalar(0);
    return s;
  }

  Params params_;
  MixerOptions<Scalar> options_;
  bool configured_ = false;
  VecN x_ = VecN::Zero();
  VecN y_ = VecN::Zero();
  VecN sigma_ = VecN::Zero();
  Mat<Scalar, 4, N> A_hover_ = Mat<Scalar, 4, N>::Zero();
  Mat<Scalar, N, 4> B_hover_ = Mat<Scalar, N, 4>::Zero();
  Mat<Scalar, (N > 4 ? N - 4 : 1), N> null_basis_ = Mat<Scalar, (N > 4 ? N - 4 : 1), N>::Zero();
};

}  // namespace gust
