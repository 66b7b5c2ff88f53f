// Desired acceleration (world) + yaw reference → collective thrust and attitude quaternion, the
// step after the position controller in the paper's cascade (§IV-A, §IV-C: "The output
// acceleration vector a_des is then transformed into a reference attitude quaternion and
// collective thrust"). The thrust axis is z_B ∥ (a_des − g), from ṽ = (R T e_z + f_ext)/m + g
// (paper eq. (2)); the rest of the attitude is fixed by the yaw, as in the thrust-direction +
// heading split of Brescianini, Hehn & D'Andrea 2013 ("Nonlinear quadrocopter attitude
// control", ETH technical report), where the thrust direction has priority over yaw.
//
// Limits, applied in this order so that altitude is kept first (a vehicle that cannot do
// everything should rather stop moving sideways than fall):
//   1. the vertical specific force f_z = (a_des − g)_z is clamped to [0, T_max/m];
//   2. the horizontal part is shrunk (direction kept) until the tilt of z_B from vertical is at
//      most max_tilt and ‖f‖ ≤ T_max/m;
//   3. T = m‖f‖ is clamped to [T_min, T_max] (only T_min can still bite: near free fall).
// Yaw is the ZYX yaw of gust's Euler convention (R = Rz(ψ) Ry(θ) Rx(φ)): the body x-axis
// projected on the horizontal plane points along ψ.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/hummingbird.hpp"

namespace gust {

/// The actuator limits every position controller of gust flies with: the PID through
/// AccelerationToAttitude, the MPC through MpcConfig::with_limits (which turns them into its
/// input box), so that a comparison of the two is one under the same limits (paper §V-F). The
/// defaults are those of the paper's 700 g vehicle.
template <typename Scalar = double>
struct ActuatorLimits {
  Scalar mass = Scalar(kHummingbirdMass);              ///< vehicle mass [kg]
  /// Max angle of z_B from vertical [rad]. The MPC bounds roll and pitch each by it (a box whose
  /// axes are the cone's: along x or y, as in the gust landings, both allow the same tilt).
  Scalar max_tilt = Scalar(35.0 * EIGEN_PI / 180.0);
  Scalar min_thrust = Scalar(0.7);                     ///< [N], keeps the rotors spinning
  Scalar max_thrust = Scalar(14.0);                    ///< [N], ≈ 2 × hover for the 700 g vehicle

  Validation validate() const {
    Validation v("setpoint");
    v.in_range("mass", static_cast<double>(mass), 1e-3, 1e4);  // [kg]
    // 85°: tan() stays moderate and the heading construction well conditioned.
    v.in_range("max_tilt", static_cast<double>(max_tilt), 1e-3, 85.0 * EIGEN_PI / 180.0);
    v.non_negative("min_thrust", static_cast<double>(min_thrust));
    v.in_range("max_thrust", static_cast<double>(max_thrust), 0.0, 1e6);  // [N]
    const double hover = static_cast<double>(mass) * kGravity;
    v.require(static_cast<double>(min_thrust) < hover, "min_thrust", "must be < mass * g (hover)");
    v.require(static_cast<double>(max_thrust) > hover, "max_thrust", "must be > mass * g (hover)");
    return v;
  }
};

/// The attitude whose body z-axis is the unit vector `z_B_W` and whose ZYX yaw is `yaw`.
/// x_B = normalize(y_C × z_B) with y_C = [−sin ψ, cos ψ, 0]; then x_B ⊥ y_C, so its horizontal
/// projection points along ψ, and ‖y_C × z_B‖ ≥ z_B,z: well conditioned whenever the thrust
/// axis points up. Only when z_B is (nearly) horizontal and along y_C does that cross product
/// vanish; the heading then uses x_C = [cos ψ, sin ψ, 0] projected off z_B, which is exact
/// there (x_C ⊥ y_C ∥ z_B). `z_B_W` must be a unit vector.
template <typename Scalar>
Quat<Scalar> attitude_from_thrust_direction(const Vec3<Scalar>& z_B_W, Scalar yaw) noexcept {
  const Scalar c = std::cos(yaw), s = std::sin(yaw);
  const Vec3<Scalar> y_C(-s, c, Scalar(0));
  Vec3<Scalar> x_B = y_C.cross(z_B_W);
  const Scalar n = x_B.norm();
  // Below ~√ε the cross product has lost half its digits; the x_C branch is then exact to O(n).
  if (n > Scalar(16) * std::sqrt(std::numeric_limits<Scalar>::epsilon())) {
    divide_in_place(x_B, n);
  } else {
    const Vec3<Scalar> x_C(c, s, Scalar(0));
    x_B = x_C - x_C.dot(z_B_W) * z_B_W;
    normalize_in_place(x_B);
  }
  Mat3<Scalar> R;
  R.col(0) = x_B;
  R.col(1) = z_B_W.cross(x_B);
  R.col(2) = z_B_W;
  Quat<Scalar> q(R);
  normalize_in_place(q);
  return q;
}

/// Yaw-only (level) attitude: the safe-hover orientation.
template <typename Scalar>
Quat<Scalar> level_attitude(Scalar yaw) noexcept {
  const Scalar h = yaw / Scalar(2);
  return Quat<Scalar>(std::cos(h), Scalar(0), Scalar(0), std::sin(h));
}

/// World acceleration a setpoint produces under ideal attitude tracking: R(q) e_z T/m + g
/// (paper eq. (2) with f_ext = 0). The inverse of AccelerationToAttitude when unsaturated.
template <typename Scalar>
Vec3<Scalar> acceleration_from_setpoint(const AttitudeThrustSetpoint<Scalar>& sp, Scalar mass) noexcept {
  return sp.q_W_B * Vec3<Scalar>(Scalar(0), Scalar(0), sp.thrust / mass) + gravity_W<Scalar>();
}

template <typename Scalar = double>
class AccelerationToAttitude {
 public:
  using Config = ActuatorLimits<Scalar>;

  AccelerationToAttitude() : AccelerationToAttitude(Config{}) {}
  /// Never throws: with an invalid config, configured() is false and compute() returns
  /// kInvalidConfig with a level, zero-thrust setpoint (a vehicle must not be armed then).
  explicit AccelerationToAttitude(const Config& config)
      : cfg_(config), configured_(config.validate().ok()), tan_max_tilt_(std::tan(cfg_.max_tilt)) {}

  bool configured() const noexcept { return configured_; }
  Validation validation() const { return cfg_.validate(); }
  const Config& config() const noexcept { return cfg_; }
  Scalar hover_thrust() const noexcept { return cfg_.mass * Scalar(kGravity); }

  /// Safe level hover at `yaw` (0 if yaw is not finite): thrust m·g, z_B vertical.
  AttitudeThrustSetpoint<Scalar> hover_setpoint(Scalar yaw) const noexcept {
    AttitudeThrustSetpoint<Scalar> sp;
    sp.thrust = hover_thrust();
    sp.q_W_B = level_attitude(is_finite(yaw) ? yaw : Scalar(0));
    sp.yaw_rate = Scalar(0);
    return sp;
  }

  /// Converts a_des (world, total acceleration including gravity's effect, i.e. what the vehicle
  /// should do) and a yaw reference into thrust + attitude. Returns kOk, kSaturated (a limit
  /// changed the result; `a_achieved_W` says what the setpoint will do instead), or kNanInput
  /// (non-finite input; the output is the level hover of hover_setpoint()).
  Status compute(const Vec3<Scalar>& a_des_W, Scalar yaw, AttitudeThrustSetpoint<Scalar>* out,
                 Vec3<Scalar>* a_achieved_W = nullptr) const noexcept {
    if (out == nullptr) return Status::kInvalidArgument;
    if (!configured_) {
      *out = AttitudeThrustSetpoint<Scalar>{};
      if (a_achieved_W != nullptr) a_achieved_W->setZero();
      return Status::kInvalidConfig;
    }
    if (!all_finite(a_des_W) || !is_finite(yaw)) {
      *out = hover_setpoint(yaw);
      if (a_achieved_W != nullptr) a_achieved_W->setZero();
      return Status::kNanInput;
    }
    const Scalar inv_m = Scalar(1) / cfg_.mass;
    const Scalar f_max = cfg_.max_thrust * inv_m;
    const Vec3<Scalar> f = a_des_W - gravity_W<Scalar>();  // specific force the rotors must make

    bool saturated = false;
    // 1. Vertical priority: thrust can only push up, and at most T_max.
    Scalar f_z = f.z();
    if (f_z < Scalar(0)) {
      f_z = Scalar(0);
      saturated = true;
    } else if (f_z > f_max) {
      f_z = f_max;
      saturated = true;
    }
    // 2. Horizontal authority left: tilt cone and the remaining thrust magnitude.
    const Scalar h_tilt = f_z * tan_max_tilt_;
    const Scalar h_thrust = std::sqrt(std::max(Scalar(0), f_max * f_max - f_z * f_z));
    const Scalar h_max = std::min(h_tilt, h_thrust);
    Scalar f_x = f.x(), f_y = f.y();
    const Scalar h = std::hypot(f_x, f_y);
    if (h > h_max) {
      const Scalar k = h > Scalar(0) ? h_max / h : Scalar(0);
      f_x *= k;
      f_y *= k;
      saturated = true;
    }
    const Vec3<Scalar> f_lim(f_x, f_y, f_z);
    const Scalar n = f_lim.norm();
    // Free fall (a_des ≈ g): no thrust direction is implied, so fly level; the T_min clamp below
    // then decides the (small) thrust.
    const Vec3<Scalar> z_B = n > kTinySpecificForce ? Vec3<Scalar>(f_lim / n) : Vec3<Scalar>::UnitZ();
    // 3. Thrust magnitude. Only T_min can bite here, since ‖f_lim‖ ≤ f_max by construction.
    Scalar thrust = cfg_.mass * n;
    if (thrust < cfg_.min_thrust) {
      thrust = cfg_.min_thrust;
      saturated = true;
    } else if (thrust > cfg_.max_thrust) {  // rounding only
      thrust = cfg_.max_thrust;
    }
    out->thrust = thrust;
    out->q_W_B = attitude_from_thrust_direction(z_B, yaw);
    out->yaw_rate = Scalar(0);
    if (a_achieved_W != nullptr) *a_achieved_W = z_B * (thrust * inv_m) + gravity_W<Scalar>();
    return saturated ? Status::kSaturated : Status::kOk;
  }

 private:
  // [m/s²] Below this the thrust direction is numerically meaningless (and irrelevant: T_min).
  static constexpr Scalar kTinySpecificForce = Scalar(1e-6);

  Config cfg_;
  bool configured_ = false;
  Scalar tan_max_tilt_;
};

}  // namespace gust
