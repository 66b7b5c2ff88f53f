// Builds controllers and disturbance estimators by name for the example programs, so gust_sim
// and gust_demo offer the same choices: controllers "pid" (paper §IV-C) and, with the MPC stage,
// "mpc" and "mpc_slack" (§IV-D); estimators "none", "oracle" (the simulator's truth) and, with
// the estimation stage, "ekf" and "ukf" (§III).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "gust/control/pid.hpp"
#include "gust/mpc/mpc_controller.hpp"
#include "gust/sim/filter_estimator.hpp"
#include "gust/sim/scenario.hpp"

namespace gust_examples {

/// State-estimator output models by name: "mocap", "gps", "perfect" (gust/sim/sensors.hpp).
inline gust::sim::StateSensorParams sensor_by_name(const std::string& name) {
  if (name == "mocap") return gust::sim::StateSensorParams::mocap();
  if (name == "gps") return gust::sim::StateSensorParams::gps();
  if (name == "perfect") return gust::sim::StateSensorParams::perfect();
  throw std::invalid_argument("unknown sensor '" + name + "' (one of: mocap, gps, perfect)");
}

inline std::unique_ptr<gust::PositionController<double>> make_controller(const std::string& name, bool feedforward) {
  if (name == "pid") {
    gust::PidPositionController<double>::Config c;
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::PidPositionController<double>>(c);
  }
  if (name == "mpc" || name == "mpc_slack") {
    // The Hummingbird preset as named (MpcConfig::hummingbird()), RTI; "mpc_slack"
    // adds its soft cross-track constraint.
    if (name == "mpc_slack") {
      auto c = gust::mpc::SoftMpcController<double>::default_config();
      c.disturbance_feedforward = feedforward;
      return std::make_unique<gust::mpc::SoftMpcController<double>>(c);
    }
    gust::mpc::MpcControllerConfig<double> c;
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::mpc::MpcController<double>>(c);
  }
  throw std::invalid_argument("unknown controller '" + name + "' (one of: pid, mpc, mpc_slack)");
}

/// The disturbance filters' tuning for a state-estimator grade: measurement noise from the
/// sensor model, σ_f / σ_η the library defaults (docs/estimation.md, "Tuning").
inline gust::DisturbanceFilterConfig<double> estimator_tuning(
    const gust::sim::StateSensorParams& sensor = gust::sim::StateSensorParams::mocap()) {
  return gust::sim::tuning_for(sensor);
}

/// "ekf" / "ukf": gust's filters through the autopilot front end, same noise settings, run at
/// the scenario's estimator rate (100 Hz by default).
inline std::unique_ptr<gust::sim::EstimatorAdapter<4>> make_estimator(
    const std::string& name, const gust::sim::StateSensorParams& sensor = gust::sim::StateSensorParams::mocap(),
    const gust::VehicleParams<double, 4>& vehicle = gust::hummingbird_700g<double>()) {
  if (name == "none") return nullptr;
  if (name == "oracle") return std::make_unique<gust::sim::OracleEstimator<4>>();
  if (name == "ekf") return std::make_unique<gust::sim::EkfEstimator>("ekf", vehicle, estimator_tuning(sensor));
  if (name == "ukf") return std::make_unique<gust::sim::UkfEstimator>("ukf", vehicle, estimator_tuning(sensor));
  throw std::invalid_argument("unknown estimator '" + name + "' (one of: none, oracle, ekf, ukf)");
}

/// The controller/estimator combinations gust_demo compares (the rows of the paper's Table I
/// that this build can fly); the first row is the baseline.
struct DemoVariant {
  std::string label, controller, estimator;
  bool feedforward;
};
inline std::vector<DemoVariant> demo_variants() {
  return {
      {"PID (baseline)", "pid", "none", false},
      {"PID + comp (oracle)", "pid", "oracle", true},
      {"PID + comp (EKF)", "pid", "ekf", true},
      {"PID + comp (UKF)", "pid", "ukf", true},
      {"MPC", "mpc", "none", false},
      {"MPC + comp (oracle)", "mpc", "oracle", true},
      {"MPC + comp (EKF)", "mpc", "ekf", true},
      {"MPC + slack", "mpc_slack", "none", false},
      {"MPC + slack + comp (EKF)", "mpc_slack", "ekf", true},
  };
}

}  // namespace gust_examples
