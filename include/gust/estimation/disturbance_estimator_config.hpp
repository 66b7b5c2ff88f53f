// Configuration and input types of the disturbance-estimator front end
// (disturbance_estimator.hpp): timing, input hold, voltage band, validity and consistency
// bounds; the (thrust, torque) input; the filter tuning with a vehicle's mass and inertia.
#pragma once

#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/disturbance_config.hpp"
#include "gust/model/vehicle.hpp"

namespace gust {

template <typename Scalar = double>
struct DisturbanceEstimatorConfig {
  /// Prediction intervals longer than this are split into sub-steps (≤ the filter's max_dt):
  /// forward Euler on the attitude dynamics loses accuracy beyond a few tens of ms.
  Scalar max_step = Scalar(0.02);
  /// At most this many sub-steps per call; a longer interval is a measurement gap.
  int max_substeps = 50;
  /// A measurement gap longer than this re-initialises the filter from the measurement: the
  /// disturbance may have changed arbitrarily during an outage.
  Scalar max_gap = Scalar(0.5);
  /// A sample more than this after the last accepted one [s] is taken as a clock fault, not an
  /// outage: it is rejected (kInvalidDt) and the filter keeps its time base, so that one wrong
  /// timestamp costs one sample.
  Scalar max_time_jump = Scalar(10);
  /// After this many consecutive rejected samples that agree among themselves (increasing, at
  /// most max_gap apart), the clock is taken to have jumped (back, or beyond max_time_jump)
  /// for good: the filter re-initialises in the new time base (kFallback).
  int clock_recovery_count = 10;
  /// An invalid input (NaN commands, a voltage outside the accepted band) is replaced by the
  /// last valid one for at most this long [s]; after that the prediction is skipped.
  Scalar input_hold = Scalar(0.1);
  /// Accepted battery voltages: the rotor maps' calibrated range widened by this fraction on
  /// each side. Inside the margin the maps are held at their nearest calibrated voltage and the
  /// health says so (degraded); outside it the reading is a fault: the input is rejected (held).
  Scalar voltage_margin = Scalar(0.05);
  /// The estimate is reported valid only when every σ of f̂ is below this fraction of the
  /// weight and every σ of η̂_i below J_ii times valid_torque_accel.
  Scalar valid_force_weight = Scalar(0.05);
  Scalar valid_torque_accel = Scalar(2.0);  ///< [rad/s²]
  /// Rate process noise used while the propeller torque is unknown [rad/s²/√s].
  Scalar unknown_torque_rate_noise = Scalar(30);
  /// A measurement group whose NIS per degree of freedom averages above this is flagged as
  /// inconsistent with the model.
  Scalar inconsistency_nis = Scalar(4);
  /// Position/velocity consistency: the measured displacement minus the integrated measured
  /// velocity, with exponential forgetting over consistency_window [s], is compared per axis
  /// with its σ under the filter's measurement noise; beyond consistency_sigmas σ the position
  /// is flagged (kHealthPositionInconsistent). A drifting position or a velocity bias is a
  /// disagreement of a few cm/s that the filter would otherwise turn into a force bias.
  Scalar consistency_window = Scalar(5);
  Scalar consistency_sigmas = Scalar(6);
  /// Consecutive steps with a failed prediction or a failed update after which kFault.
  int fault_after = 50;

  Validation validate() const {
    Validation v("disturbance_estimator");
    v.in_range("max_step", static_cast<double>(max_step), 1e-4, 1.0);
    v.require(max_substeps >= 1 && max_substeps <= 10000, "max_substeps", "must be in [1, 10000]");
    v.in_range("max_gap", static_cast<double>(max_gap), 1e-3, 1e3);
    v.in_range("max_time_jump", static_cast<double>(max_time_jump), 1e-3, 1e6);
    v.less("max_gap", static_cast<double>(max_gap), "max_time_jump", static_cast<double>(max_time_jump));
    v.require(clock_recovery_count >= 1 && clock_recovery_count <= 100000, "clock_recovery_count",
              "must be in [1, 100000]");
    v.in_range("input_hold", static_cast<double>(input_hold), 0.0, 10.0);
    v.in_range("voltage_margin", static_cast<double>(voltage_margin), 0.0, 0.5);
    v.in_range("valid_force_weight", static_cast<double>(valid_force_weight), 1e-6, 10.0);
    v.in_range("valid_torque_accel", static_cast<double>(valid_torque_accel), 1e-6, 1e4);
    v.in_range("unknown_torque_rate_noise", static_cast<double>(unknown_torque_rate_noise), 1e-3, 1e4);
    v.in_range("inconsistency_nis", static_cast<double>(inconsistency_nis), 1.0, 1e6);
    v.in_range("consistency_window", static_cast<double>(consistency_window), 0.05, 1e3);
    v.in_range("consistency_sigmas", static_cast<double>(consistency_sigmas), 1.0, 1e3);
    v.require(fault_after >= 1 && fault_after <= 1000000, "fault_after", "must be in [1, 1e6]");
    return v;
  }
};

/// The vehicle's wrench as the autopilot knows it: collective thrust along +z_B [N] and the
/// propeller torque [N·m], which may be unknown.
template <typename Scalar = double>
struct WrenchInput {
  Scalar thrust = Scalar(0);
  Vec3<Scalar> torque_B = Vec3<Scalar>::Zero();
  bool torque_known = true;
};

/// The filter tuning `base` with the vehicle's mass and inertia (the rest unchanged).
template <typename Scalar, int N>
DisturbanceFilterConfig<Scalar> filter_config_for(const VehicleParams<Scalar, N>& vehicle,
                                                  DisturbanceFilterConfig<Scalar> base = {}) {
  base.body.mass = vehicle.mass;
  base.body.inertia = vehicle.inertia;
  return base;
}

}  // namespace gust
