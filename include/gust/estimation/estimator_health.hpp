// The health of the disturbance-estimator front end (disturbance_estimator.hpp): a state an
// autopilot can act on (use the estimate or not) and the reasons behind it, as bits.
#pragma once

#include <cstdint>

namespace gust {

enum class EstimatorHealth : std::uint8_t {
  kUninitialized,  ///< no estimate yet (or after reset())
  kConverging,     ///< running; the disturbance covariance is still above the validity bounds
  kHealthy,        ///< estimate valid, last step nominal
  kDegraded,       ///< estimate valid, but something is off: see health_reasons()
  kFault,          ///< too many consecutive failed steps: the estimate must not be used
};

constexpr const char* to_string(EstimatorHealth h) noexcept {
  switch (h) {
    case EstimatorHealth::kUninitialized: return "uninitialized";
    case EstimatorHealth::kConverging: return "converging";
    case EstimatorHealth::kHealthy: return "healthy";
    case EstimatorHealth::kDegraded: return "degraded";
    case EstimatorHealth::kFault: return "fault";
  }
  return "unknown";
}

/// Bits of DisturbanceEstimator::health_reasons(), for the last step.
enum EstimatorHealthReason : std::uint32_t {
  kHealthInputRejected = 1u << 0,         ///< the input was not finite or not mixable: held
  kHealthVoltageOutOfRange = 1u << 1,     ///< battery voltage outside the rotor maps' calibrated range
  kHealthInputHeld = 1u << 2,             ///< the prediction used an older input
  kHealthNoInput = 1u << 3,               ///< no usable input: measurement update only
  kHealthGap = 1u << 4,                   ///< measurement gap: re-initialised
  kHealthClockFault = 1u << 5,            ///< repeated or backwards timestamp
  kHealthPositionInconsistent = 1u << 6,  ///< position and integrated velocity disagree beyond their noise
  kHealthMeasurementInconsistent = 1u << 7,  ///< another group's innovations exceed their noise
  kHealthTorqueUnknown = 1u << 8,         ///< propeller torque unknown: η̂_ext includes it
  kHealthRepeatedFailures = 1u << 9,      ///< fault_after failed steps in a row
};

}  // namespace gust
