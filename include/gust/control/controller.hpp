// The common position-controller interface shared by the PID (paper §IV-C) and the MPC
// (§IV-D): a state estimate, a reference source (the path-following guidance, §IV-B, or any
// trajectory), and an optional disturbance estimate go in; an attitude–thrust setpoint for any
// attitude controller comes out, with a status. One virtual call per control step (100 Hz) is
// negligible next to the controller itself, and lets scenarios and autopilot glue choose a
// controller at run time.
#pragma once

#include <cstdint>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/model/wrench_estimate.hpp"

namespace gust {

/// A position/velocity reference at one instant, as produced by the guidance.
template <typename Scalar = double>
struct PositionReference {
  Vec3<Scalar> p_W = Vec3<Scalar>::Zero();      ///< reference position [m]
  Vec3<Scalar> v_W = Vec3<Scalar>::Zero();      ///< reference velocity [m/s]
  Vec3<Scalar> a_W = Vec3<Scalar>::Zero();      ///< feed-forward acceleration [m/s²]
  Vec3<Scalar> tangent_W = Vec3<Scalar>::UnitX();  ///< unit path tangent (cross-track direction)
  Scalar yaw = Scalar(0);                       ///< yaw reference [rad]
  Scalar yaw_rate = Scalar(0);                  ///< yaw-rate feed-forward [rad/s]
};

/// Anything that can say where the vehicle should be `tau` seconds from now (tau ≥ 0).
/// The PID samples tau = 0; the MPC samples its horizon tau = 0, Ts, …, N·Ts.
template <typename Scalar = double>
class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  virtual PositionReference<Scalar> reference_at(Scalar tau) const noexcept = 0;
};

/// The setpoint every position controller produces for the attitude controller.
template <typename Scalar = double>
struct AttitudeThrustSetpoint {
  Scalar thrust = Scalar(0);                         ///< collective thrust along +z_B [N]
  Quat<Scalar> q_W_B = Quat<Scalar>::Identity();     ///< attitude reference (body → world)
  Scalar yaw_rate = Scalar(0);                       ///< yaw-rate feed-forward [rad/s]
};

/// Per-call statistics (meaningful fields depend on the controller; the MPC fills them all).
struct ControllerStats {
  std::uint32_t iterations = 0;   ///< solver iterations (0 for the PID)
  double kkt_residual = 0.0;      ///< final KKT residual (0 for the PID)
  double solve_time_s = 0.0;      ///< wall time of the call, measured by the caller's clock if any
};

template <typename Scalar = double>
struct ControllerInput {
  Scalar t = Scalar(0);                     ///< time [s] (monotonic)
  Scalar dt = Scalar(0);                    ///< time since the previous call [s]
  RigidBodyState<Scalar> state;             ///< state estimate (p, v, q, ω)
  const ReferenceSource<Scalar>* reference = nullptr;
  WrenchEstimate<Scalar> disturbance;       ///< used only if valid and the controller's feed-forward is on
};

template <typename Scalar = double>
class PositionController {
 public:
  virtual ~PositionController() = default;
  /// Computes the setpoint; never throws, never writes NaN. On bad input the setpoint is a safe
  /// level hover and the status says why.
  virtual Status compute(const ControllerInput<Scalar>& in, AttitudeThrustSetpoint<Scalar>* out) noexcept = 0;
  /// Clears integrators / warm starts (e.g. after a mode switch).
  virtual void reset() noexcept = 0;
  virtual const char* name() const noexcept = 0;
  virtual ControllerStats stats() const noexcept { return {}; }
};

}  // namespace gust
