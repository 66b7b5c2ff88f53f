// Tuning presets of the disturbance filters per state-estimator grade: indoor motion capture,
// RTK-GPS/INS and GPS/INS. The process noise is in vehicle-independent units
// (disturbance_config.hpp), so a preset fits any multirotor once the mass and inertia are set
// (DisturbanceEstimator does that from the vehicle). docs/estimation.md ("Your vehicle") has
// the table of values and when to change them.
//
// The measurement noise of a satellite-navigation solution is not white: its error wanders with
// a correlation time τ of seconds to minutes. A filter fed at rate 1/Δt that took the per-sample
// σ at face value would average the wander away and read it as a force. Over a window T ≫ τ a
// Gauss–Markov error of variance σ² averages to σ² · 2τ/T, white noise of variance r to
// r Δt / T: the presets use the white-equivalent σ_eff = σ · √(2τ/Δt) at 100 Hz for the
// correlated part, which de-weights the GNSS position against the IMU-propagated velocity.
//
// The attitude is the opposite case. Its slow wander (≈ 1° over seconds for an IMU-only
// attitude) is common to every user of that attitude: nothing the filter fuses can observe it
// (a tilt error and a horizontal force are the same acceleration), so a larger σ does not
// average it away. It only makes the filter dead-reckon the attitude from the rates between
// weak corrections, and that lags the vehicle's tilt and leaks the force estimate's own lag into
// the attitude. The GNSS presets therefore use the white part of the attitude error (0.2°), as
// the mocap preset does (docs/estimation.md §6 has the comparison that set this).
#pragma once

#include <cmath>
#include <cstdint>

#include "gust/core/types.hpp"
#include "gust/estimation/disturbance_config.hpp"

namespace gust {

/// What delivers p, v, attitude and ω to the disturbance filter.
enum class SensorGrade : std::uint8_t {
  kMocap,      ///< motion capture (Vicon, OptiTrack) fused with the IMU by the autopilot
  kRtkGpsIns,  ///< RTK GNSS (cm-level) + IMU
  kGpsIns,     ///< single-point GNSS (m-level, slowly wandering) + IMU; attitude from the IMU
};

constexpr const char* to_string(SensorGrade g) noexcept {
  switch (g) {
    case SensorGrade::kMocap: return "mocap";
    case SensorGrade::kRtkGpsIns: return "rtk_gps_ins";
    case SensorGrade::kGpsIns: return "gps_ins";
  }
  return "unknown";
}

/// Per-axis σ of a measurement group: the white part and a correlated part (Gauss–Markov
/// with correlation time tau), combined into the white-equivalent σ the filter uses.
template <typename Scalar>
Scalar white_equivalent_sigma(Scalar white, Scalar correlated, Scalar tau, Scalar dt = Scalar(0.01)) {
  const Scalar c = correlated * std::sqrt(Scalar(2) * tau / dt);
  return std::sqrt(white * white + c * c);
}

/// The preset of `grade` on top of `base` (mass, inertia and any other field of base are kept;
/// the measurement noise and the disturbance densities are set).
template <typename Scalar = double>
DisturbanceFilterConfig<Scalar> disturbance_tuning(SensorGrade grade, DisturbanceFilterConfig<Scalar> base = {}) {
  const auto set = [&](Scalar pos, Scalar vel, Scalar att, Scalar rate) {
    base.meas_sigma_pos.setConstant(pos);
    base.meas_sigma_vel.setConstant(vel);
    base.meas_sigma_att.setConstant(att);
    base.meas_sigma_rate.setConstant(rate);
  };
  const Scalar deg = Scalar(3.14159265358979323846 / 180.0);
  switch (grade) {
    case SensorGrade::kMocap:
      // Vicon-class position (≈ 1 mm), velocity from its differentiation fused with the IMU.
      set(Scalar(0.002), Scalar(0.015), Scalar(0.2) * deg, Scalar(0.005));
      base.force_accel_density = Scalar(0.4);
      base.torque_accel_density = Scalar(4);
      break;
    case SensorGrade::kRtkGpsIns:
      set(white_equivalent_sigma(Scalar(0.01), Scalar(0.01), Scalar(10)), Scalar(0.03), Scalar(0.2) * deg,
          Scalar(0.01));
      base.force_accel_density = Scalar(0.4);
      base.torque_accel_density = Scalar(4);
      break;
    case SensorGrade::kGpsIns:
      set(white_equivalent_sigma(Scalar(0.1), Scalar(0.3), Scalar(30)), Scalar(0.08), Scalar(0.2) * deg,
          Scalar(0.012));
      base.force_accel_density = Scalar(0.4);
      base.torque_accel_density = Scalar(4);
      break;
  }
  return base;
}

}  // namespace gust
