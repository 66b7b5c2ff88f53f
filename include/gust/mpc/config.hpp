// Configuration of the MPC's optimal control problem (paper §IV-D, eq. (4)): horizon, model,
// weights, input bounds and the optional soft cross-track constraint, with the reference
// preset every comparison in gust uses (`MpcConfig::hummingbird()`: the weights ETH's
// mav_control_rw ships for the AscTec Hummingbird frame of the paper's vehicle, the attitude
// model identified on gust's simulated attitude loop, and the actuator limits of
// control/acceleration_to_attitude.hpp's ActuatorLimits — the PID's, so both fly under the same
// limits). The input box is the model's (mass-normalised thrust [m/s²], roll and pitch
// references [rad]); set it from the limits in N with with_limits(), never by hand.
#pragma once

#include <cmath>
#include <type_traits>

#include "gust/core/types.hpp"
#include "gust/control/acceleration_to_attitude.hpp"
#include "gust/core/validate.hpp"
#include "gust/mpc/model.hpp"

namespace gust::mpc {

/// Largest cost weight the validation accepts: squared errors of a few metres times this stay
/// far from overflow (also in float) and within the QP's tolerances' reach.
inline constexpr double kMaxWeight = 1e12;

/// Soft constraint |e_x|, |e_y| ≤ e_max + ε, e = (I − t tᵀ)(p − p_ref) (paper §IV-D,
/// "Soft-Constrained MPC"), each side's slack ε ≥ 0 penalised w_lin ε + w_quad ε².
template <typename Scalar = double>
struct SoftConstraintConfig {
  bool enabled = false;
  Scalar e_max = Scalar(0.05);    ///< [m] (the paper's 5 cm)
  Scalar w_lin = Scalar(100);     ///< linear slack weight [1/m]; an exact penalty above the multiplier
  Scalar w_quad = Scalar(10000);  ///< quadratic slack weight [1/m²]

  Validation validate() const noexcept {
    Validation v("soft_constraint");
    v.in_range("e_max", static_cast<double>(e_max), 1e-6, 1e3)
        .in_range("w_lin", static_cast<double>(w_lin), 0.0, kMaxWeight)
        .in_range("w_quad", static_cast<double>(w_quad), 0.0, kMaxWeight);
    v.require(!(w_lin == Scalar(0) && w_quad == Scalar(0)), "w_lin",
              "and w_quad must not both be 0 (the slack would be free)");
    return v;
  }
};

/// The OCP: J = Σ_{k<N} ‖x_k − x_ref,k‖²_Q + ‖u_k − u_ref,k‖²_R + ‖x_N − x_ref,N‖²_P
///             (+ Σ_{k=1..N} slack penalties), subject to the RK4 shooting gaps, x_0 = x̂_0 and
///             the input box; P from the DARE of the hover linearisation.
template <typename Scalar = double>
struct MpcConfig {
  int N = 20;               ///< shooting intervals
  Scalar Ts = Scalar(0.1);  ///< interval length [s]
  /// Vehicle mass [kg] (the setpoint's thrust is m T); from ActuatorLimits, see with_limits().
  Scalar mass = ActuatorLimits<Scalar>{}.mass;
  ModelParams<Scalar> model{};

  // Weights: horizontally tuned to the 1 m step criterion of docs/control.md, "Tunings" (the
  // PID's: overdamped, shortest rise time); vertically and on the attitude mav_control_rw's.
  Vec3<Scalar> q_pos = Vec3<Scalar>(Scalar(600), Scalar(600), Scalar(120));
  Vec3<Scalar> q_vel = Vec3<Scalar>(Scalar(40), Scalar(40), Scalar(100));
  Vec<Scalar, 2> q_att = Vec<Scalar, 2>(Scalar(10), Scalar(10));  ///< on (φ, θ); ψ is not weighted
  /// On u = (T, φ_ref, θ_ref).
  Vec3<Scalar> r_u = Vec3<Scalar>(Scalar(1), Scalar(10), Scalar(10));

  // The input box, derived from ActuatorLimits (with_limits()): T_min/m, T_max/m [m/s²] and
  // |φ_ref|, |θ_ref| ≤ max_tilt [rad].
  Scalar thrust_min = ActuatorLimits<Scalar>{}.min_thrust / ActuatorLimits<Scalar>{}.mass;
  Scalar thrust_max = ActuatorLimits<Scalar>{}.max_thrust / ActuatorLimits<Scalar>{}.mass;
  Scalar roll_max = ActuatorLimits<Scalar>{}.max_tilt;
  Scalar pitch_max = ActuatorLimits<Scalar>{}.max_tilt;

  SoftConstraintConfig<Scalar> soft{};

  /// DARE of the terminal weight: iteration limit and relative tolerance.
  int dare_max_iter = 100000;
  Scalar dare_tol = std::is_same_v<Scalar, float> ? Scalar(1e-6) : Scalar(1e-12);

  /// The reference configuration (the weights, model and limits tuned in docs/control.md, "Tunings").
  static MpcConfig hummingbird() { return MpcConfig{}; }

  /// This configuration with its mass and input box set from `limits` (thrust in N → the
  /// model's mass-normalised thrust; the tilt bound on roll and pitch each).
  MpcConfig with_limits(const ActuatorLimits<Scalar>& limits) const {
    MpcConfig c = *this;
    c.mass = limits.mass;
    c.thrust_min = limits.min_thrust / limits.mass;
    c.thrust_max = limits.max_thrust / limits.mass;
    c.roll_max = limits.max_tilt;
    c.pitch_max = limits.max_tilt;
    return c;
  }
  /// The limits in the PID's units (the inverse of with_limits when roll_max == pitch_max).
  ActuatorLimits<Scalar> limits() const {
    ActuatorLimits<Scalar> l;
    l.mass = mass;
    l.min_thrust = thrust_min * mass;
    l.max_thrust = thrust_max * mass;
    l.max_tilt = roll_max < pitch_max ? roll_max : pitch_max;
    return l;
  }

  Validation validate() const noexcept {
    Validation v("mpc");
    v.require(N >= 1 && N <= 10000, "N", "must be in [1, 10000]");
    v.in_range("Ts", static_cast<double>(Ts), 1e-4, 10.0).in_range("mass", static_cast<double>(mass), 1e-3, 1e4);
    v.merge(model.validate());
    v.all_in_range("q_pos", q_pos, 0.0, kMaxWeight).all_in_range("q_vel", q_vel, 0.0, kMaxWeight);
    v.all_in_range("q_att", q_att, 0.0, kMaxWeight);
    v.all_in_range("r_u", r_u, 1e-9, kMaxWeight);  // > 0: the input Hessian must be PD
    v.positive("thrust_min", static_cast<double>(thrust_min));
    v.in_range("thrust_max", static_cast<double>(thrust_max), 0.0, 1e3);  // 100 g
    v.less("thrust_min", static_cast<double>(thrust_min), "thrust_max",
           static_cast<double>(thrust_max));
    v.require(static_cast<double>(thrust_min) < kGravity && static_cast<double>(thrust_max) > kGravity,
              "thrust_min", "and thrust_max must bracket hover (g)");
    v.in_range("roll_max", static_cast<double>(roll_max), 1e-6, 1.57);
    v.in_range("pitch_max", static_cast<double>(pitch_max), 1e-6, 1.57);
    v.merge(soft.validate());
    v.require(dare_max_iter >= 1, "dare_max_iter", "must be >= 1");
    v.positive("dare_tol", static_cast<double>(dare_tol));
    return v;
  }

  Vec<Scalar, kNu> u_lb() const {
    return Vec<Scalar, kNu>(thrust_min, -roll_max, -pitch_max);
  }
  Vec<Scalar, kNu> u_ub() const { return Vec<Scalar, kNu>(thrust_max, roll_max, pitch_max); }
  /// Diagonal of the stage state weight Q.
  Vec<Scalar, kNx> q_diag() const {
    Vec<Scalar, kNx> q;
    q << q_pos, q_vel, q_att, Scalar(0);
    return q;
  }
};

}  // namespace gust::mpc
