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
#include "gust/sim/scenario.hpp"

namespace gust_examples {

inline std::unique_ptr<gust::PositionController<double>> make_controller(const std::string& name, bool feedforward) {
  if (name == "pid") {
    gust::PidPositionController<double>::Config c;
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::PidPositionController<double>>(c);
  }
  if (name == "mpc" || name == "mpc_slack") {
    // The Hummingbird preset as named (MpcConfig::hummingbird()), RTI; "mpc_slack"
    // adds its soft cross-track constraint.
    gust::mpc::MpcControllerConfig<double> c;
    c.ocp.soft.enabled = name == "mpc_slack";
    c.disturbance_feedforward = feedforward;
    return std::make_unique<gust::mpc::MpcController<double>>(c);
  }
  throw std::invalid_argument("unknown controller '" + name + "' (one of: pid, mpc, mpc_slack)");
}

inline std::unique_ptr<gust::sim::EstimatorAdapter<4>> make_estimator(const std::string& name) {
  if (name == "none") return nullptr;
  if (name == "oracle") return std::make_unique<gust::sim::OracleEstimator<4>>();
  throw std::invalid_argument("unknown estimator '" + name + "' (one of: none, oracle)");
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
      {"MPC", "mpc", "none", false},
      {"MPC + comp (oracle)", "mpc", "oracle", true},
      {"MPC + slack", "mpc_slack", "none", false},
      {"MPC + slack + comp (oracle)", "mpc_slack", "oracle", true},
  };
}

}  // namespace gust_examples
