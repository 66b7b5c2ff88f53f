// Needs C++ exceptions (offline code: simulator); #errors without them.
// Low-level attitude controller of the simulated autopilot, in the spirit of PX4's multicopter
// attitude and rate controllers (mc_att_control / mc_rate_control, after Brescianini, Hehn &
// D'Andrea 2013): the quaternion attitude error, with the tilt corrected before the yaw (reduced
// attitude plus a yaw weight), gives a body-rate setpoint; a rate PID (derivative on the filtered
// measured rate, anti-windup) gives an angular-acceleration demand, turned into a torque with the
// inertia and the gyroscopic term; the mixer allocates (T, η) to ESC commands through the inverse
// rotor maps at the measured battery voltage. It consumes the attitude–thrust setpoint every gust
// position controller produces, or a (thrust, roll, pitch, yaw) form.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/control/controller.hpp"
#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/geometry/so3.hpp"
#include "gust/model/mixer.hpp"
#include "gust/model/vehicle.hpp"

namespace gust::sim {

struct AttitudeControllerParams {
  double rate_hz = 500.0;
  /// Attitude P gains [1/s]: rate setpoint = K ⊙ attitude error; PX4's defaults (MC_ROLL_P,
  /// MC_PITCH_P = 6.5, MC_YAW_P = 2.8), giving a ≈ 0.15–0.2 s first-order attitude response.
  Eigen::Vector3d attitude_p = Eigen::Vector3d(6.5, 6.5, 2.8);
  double yaw_weight = 0.4;  ///< PX4 MC_YAW_WEIGHT: share of the yaw error corrected with the tilt
  Eigen::Vector3d max_rate = Eigen::Vector3d(3.8, 3.8, 3.5);  ///< [rad/s] (PX4: 220°/s, 200°/s)
  /// Rate PID on angular acceleration [1/s], [1/s²], [-]: ω̇_des = P e + I ∫e − D ω̇_filtered.
  Eigen::Vector3d rate_p = Eigen::Vector3d(20.0, 20.0, 10.0);
  Eigen::Vector3d rate_i = Eigen::Vector3d(20.0, 20.0, 5.0);
  Eigen::Vector3d rate_d = Eigen::Vector3d(0.12, 0.12, 0.0);
  /// |I term| ≤ [rad/s²]. Times the inertia this is the steady torque the loop can hold: 15 rad/s²
  /// × 0.007 kg m² ≈ 0.1 N m about roll and pitch, above the fan jet's aerodynamic pitching
  /// torque (airframe and rotor drag acting above the CoM; docs/simulator.md) with margin. PX4's
  /// MC_ROLLRATE_I_LIM (0.3 of full normalised torque) gives a similar share of the actuators.
  Eigen::Vector3d rate_i_limit = Eigen::Vector3d(15.0, 15.0, 2.0);
  double d_cutoff_hz = 40.0;  ///< low-pass on the rate derivative

  Validation validate() const {
    Validation v("attitude_controller");
    v.in_range("rate_hz", rate_hz, 50.0, 2000.0);
    v.all_non_negative("attitude_p", attitude_p).in_range("yaw_weight", yaw_weight, 0.0, 1.0);
    v.all_positive("max_rate", max_rate).all_non_negative("rate_p", rate_p);
    v.all_non_negative("rate_i", rate_i).all_non_negative("rate_d", rate_d);
    v.all_non_negative("rate_i_limit", rate_i_limit).positive("d_cutoff_hz", d_cutoff_hz);
    return v;
  }
};

template <int N = 4>
class AttitudeController {
 public:
  using Vehicle = VehicleParams<double, N>;
  using Commands = Eigen::Matrix<double, N, 1>;

  AttitudeController(const Vehicle& vehicle, const AttitudeControllerParams& p)
      : p_(validated(p)), mixer_(vehicle), inertia_(vehicle.inertia) {
    reset();
  }

  const AttitudeControllerParams& params() const noexcept { return p_; }
  double dt() const noexcept { return 1.0 / p_.rate_hz; }

  void reset() {
    integral_.setZero();
    omega_prev_.setZero();
    omega_dot_f_.setZero();
    first_ = true;
    last_.setZero();
  }

  /// One controller step: attitude q_W_B and body rates ω (as the autopilot measures them),
  /// the setpoint, the measured battery voltage → ESC commands in [0, 1].
  Status update(const Eigen::Quaterniond& q_W_B, const Eigen::Vector3d& omega_B,
                const AttitudeThrustSetpoint<double>& sp, double voltage, Commands* commands) {
    if (!all_finite(q_W_B.coeffs()) || !all_finite(omega_B) || !all_finite(sp.q_W_B.coeffs()) ||
        !std::isfinite(sp.thrust) || !std::isfinite(voltage)) {
      *commands = last_;  // hold the last good output; do not corrupt the integrators
      return Status::kNanInput;
    }
    const double dt = 1.0 / p_.rate_hz;
    rate_sp_ = rate_setpoint(q_W_B.normalized(), sp.q_W_B.normalized(), sp.yaw_rate);

    // Rate loop (body frame).
    const Eigen::Vector3d e = rate_sp_ - omega_B;
    if (first_) {
      omega_prev_ = omega_B;
      first_ = false;
    }
    const double a = std::exp(-2.0 * M_PI * p_.d_cutoff_hz * dt);
    omega_dot_f_ = a * omega_dot_f_ + (1.0 - a) * (omega_B - omega_prev_) / dt;
    omega_prev_ = omega_B;
    const Eigen::Vector3d omega_dot_des =
        p_.rate_p.cwiseProduct(e) + integral_ - p_.rate_d.cwiseProduct(omega_dot_f_);
    const Eigen::Vector3d torque = inertia_ * omega_dot_des + omega_B.cross(inertia_ * omega_B);

    AllocationResult<double, N> alloc;
    const double thrust = std::max(sp.thrust, 0.0);
    const Status s = mixer_.allocate(thrust, torque, voltage, alloc);
    // Conditional integration (anti-windup): freeze the integrator while the mixer saturates.
    if (s == Status::kOk) {
      integral_ += p_.rate_i.cwiseProduct(e) * dt;
      integral_ = integral_.cwiseMax(-p_.rate_i_limit).cwiseMin(p_.rate_i_limit);
    }
    if (s == Status::kNanInput) {
      *commands = last_;
      return s;
    }
    *commands = alloc.command;
    last_ = alloc.command;
    return s;
  }

  /// The (thrust, roll, pitch, yaw) form of the setpoint.
  Status update(const Eigen::Quaterniond& q_W_B, const Eigen::Vector3d& omega_B, double thrust,
                const Eigen::Vector3d& rpy_ref, double voltage, Commands* commands) {
    AttitudeThrustSetpoint<double> sp;
    sp.thrust = thrust;
    sp.q_W_B = quaternion_from_euler(rpy_ref);
    return update(q_W_B, omega_B, sp, voltage, commands);
  }

  const Eigen::Vector3d& rate_setpoint() const noexcept { return rate_sp_; }
  const Mixer<double, N>& mixer() const noexcept { return mixer_; }

 private:
  /// PX4's attitude law: correct the thrust direction first (reduced attitude), then only
  /// `yaw_weight` of the remaining yaw error, then P gains and rate limits.
  Eigen::Vector3d rate_setpoint(const Eigen::Quaterniond& q, const Eigen::Quaterniond& qd_in,
                                double yaw_rate_ff) const {
    const Eigen::Vector3d e_z = q * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d e_z_d = qd_in * Eigen::Vector3d::UnitZ();
    Eigen::Quaterniond qd_red = Eigen::Quaterniond::FromTwoVectors(e_z, e_z_d) * q;
    Eigen::Quaterniond qd = qd_in;
    if (std::abs(qd_red.x()) > 1.0 - 1e-5 || std::abs(qd_red.y()) > 1.0 - 1e-5) {
      qd_red = qd;  // degenerate (upside down): take the full attitude
    } else {
      Eigen::Quaterniond q_mix = canonical(Eigen::Quaterniond(qd_red.conjugate() * qd));
      const double w = std::cos(p_.yaw_weight * std::acos(std::min(1.0, std::max(-1.0, q_mix.w()))));
      const double z = std::sin(p_.yaw_weight * std::asin(std::min(1.0, std::max(-1.0, q_mix.z()))));
      q_mix = Eigen::Quaterniond(w, 0.0, 0.0, z);
      qd = qd_red * q_mix;
    }
    const Eigen::Quaterniond qe = canonical(Eigen::Quaterniond(q.conjugate() * qd));
    Eigen::Vector3d rate = 2.0 * qe.vec();
    rate = rate.cwiseProduct(Eigen::Vector3d(p_.attitude_p.x(), p_.attitude_p.y(),
                                             p_.yaw_weight > 0 ? p_.attitude_p.z() / p_.yaw_weight : 0.0));
    // Yaw-rate feed-forward about the world z axis, expressed in the body frame.
    rate += q.conjugate() * Eigen::Vector3d(0, 0, yaw_rate_ff);
    return rate.cwiseMax(-p_.max_rate).cwiseMin(p_.max_rate);
  }

  AttitudeControllerParams p_;
  Mixer<double, N> mixer_;
  Eigen::Matrix3d inertia_;
  Eigen::Vector3d integral_, omega_prev_, omega_dot_f_, rate_sp_ = Eigen::Vector3d::Zero();
  Commands last_;
  bool first_ = true;
};

}  // namespace gust::sim
