// Builds controllers and disturbance estimators by name for the example programs, so gust_sim,
// gust_demo and gust_weight_drop offer the same choices: controllers "pid" (paper §IV-C), "mpc"
// and "mpc_slack" (§IV-D); estimators "none", "oracle" (the simulator's truth), "ekf" and "ukf"
// (§III). The definitions are compiled once into the gust_examples_common library (setup_*.cpp),
// so each tool's own file stays cheap to compile: it instantiates none of the filters, the MPC
// the simulator or the scenarios.
#pragma once

#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "gust/control/controller.hpp"
#include "gust/estimation/disturbance_config.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/sim/scenario.hpp"

namespace gust_examples {

/// State-estimator output models by name: "mocap", "gps", "perfect" (gust/sim/sensors.hpp);
/// throws std::invalid_argument naming the choices.
gust::sim::StateSensorParams sensor_by_name(const std::string& name);

/// "pid", "mpc" (the Hummingbird preset, MpcConfig::hummingbird(), RTI) or "mpc_slack" (the same
/// with its soft cross-track constraint); throws std::invalid_argument for another name.
std::unique_ptr<gust::PositionController<double>> make_controller(const std::string& name, bool feedforward);

/// The disturbance filters' tuning for a state-estimator grade: measurement noise from the
/// sensor model, σ_f / σ_η the library defaults (docs/estimation.md, "Tuning").
gust::DisturbanceFilterConfig<double> estimator_tuning(const gust::sim::StateSensorParams& sensor);

/// "none" (nullptr), "oracle", "ekf" / "ukf" (gust's filters through the autopilot front end at
/// the scenario's estimator rate). `record_inputs`, when set, receives the filter's inputs as
/// CSV (gust_bench_estimation replays them). Throws std::invalid_argument for another name.
std::unique_ptr<gust::sim::EstimatorAdapter<4>> make_estimator(const std::string& name,
                                                               const gust::DisturbanceFilterConfig<double>& tuning,
                                                               const gust::VehicleParams<double, 4>& vehicle,
                                                               std::ostream* record_inputs = nullptr);

inline std::unique_ptr<gust::sim::EstimatorAdapter<4>> make_estimator(
    const std::string& name, const gust::sim::StateSensorParams& sensor = gust::sim::StateSensorParams::mocap(),
    const gust::VehicleParams<double, 4>& vehicle = gust::hummingbird_700g<double>()) {
  return make_estimator(name, estimator_tuning(sensor), vehicle);
}

/// The paper's scenarios of gust/sim/scenarios.hpp, compiled once: by name (see
/// gust::sim::scenario_names()), the landing through a fan jet and the weight drop.
gust::sim::Scenario<4> scenario_by_name(const std::string& name, const gust::sim::StateSensorParams& sensor);
std::vector<std::string> scenario_names();
gust::sim::Scenario<4> gust_landing_scenario(double wind_speed);
gust::sim::Scenario<4> weight_drop_scenario(const gust::sim::StateSensorParams& sensor, double t_cut, double duration);

/// gust::sim::run_scenario<4>, compiled once.
gust::sim::RunResult<4> run(const gust::sim::Scenario<4>& scenario, gust::PositionController<double>& controller,
                            gust::sim::EstimatorAdapter<4>* estimator, const gust::sim::RunOptions& opt);

/// The configurations gust_demo flies: the six rows of the paper's Table I (`row` 0–5, in the
/// paper's order: PID, MPC, MPC + slack, then each with compensation by gust's EKF; row 0 is the
/// baseline) and, with `extra`, the same controllers fed by the oracle (the true disturbance,
/// the upper bound of compensation) and the PID fed by the UKF (`row` ≥ 6: not in the paper).
struct DemoVariant {
  std::string label, file, controller, estimator;
  bool feedforward;
  std::size_t row;
};
inline std::vector<DemoVariant> table1_variants(bool extra = false) {
  std::vector<DemoVariant> v = {
      {"PID", "pid", "pid", "none", false, 0},
      {"MPC", "mpc", "mpc", "none", false, 1},
      {"MPC + slack", "mpc_slack", "mpc_slack", "none", false, 2},
      {"PID + comp", "pid_ekf", "pid", "ekf", true, 3},
      {"MPC + comp", "mpc_ekf", "mpc", "ekf", true, 4},
      {"MPC + slack + comp", "mpc_slack_ekf", "mpc_slack", "ekf", true, 5},
  };
  if (extra) {
    v.push_back({"PID + comp (UKF)", "pid_ukf", "pid", "ukf", true, 6});
    v.push_back({"PID + comp (oracle)", "pid_oracle", "pid", "oracle", true, 7});
    v.push_back({"MPC + comp (oracle)", "mpc_oracle", "mpc", "oracle", true, 8});
    v.push_back({"MPC + slack + comp (oracle)", "mpc_slack_oracle", "mpc_slack", "oracle", true, 9});
  }
  return v;
}

}  // namespace gust_examples
