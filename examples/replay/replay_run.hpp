// The estimator side of gust_replay and gust_tune: builds the front end (EKF or UKF, 4 or 6
// rotors) from a vehicle and a tuning and replays a log through it (gust/io/replay.hpp), and
// evaluates the innovation likelihood of a tuning on a log (gust_tune's objective). Compiled
// once, with the build's optimisation, in replay_run.cpp; the tools' own files only parse
// arguments and files and print.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "gust/estimation/disturbance_config.hpp"
#include "gust/estimation/disturbance_estimator_config.hpp"
#include "gust/io/replay.hpp"
#include "gust/model/vehicle.hpp"

namespace gust_examples {

/// A vehicle of 4 or 6 rotors, and what PX4's normalised setpoints scale to.
struct ReplayVehicle {
  int rotors = 4;
  gust::VehicleParams<double, 4> quad = gust::hummingbird_700g<double>();
  gust::VehicleParams<double, 6> hexa;
  double thrust_max = 0.0;  ///< [N] (--input wrench)
  Eigen::Vector3d torque_max = Eigen::Vector3d::Zero();  ///< [N·m] per FRD axis
  double mass() const { return rotors == 6 ? hexa.mass : quad.mass; }
  Eigen::Matrix3d inertia() const { return rotors == 6 ? hexa.inertia : quad.inertia; }
};

struct ReplayJob {
  std::string filter = "ekf";  ///< "ekf" or "ukf"
  ReplayVehicle vehicle;
  gust::DisturbanceFilterConfig<double> tuning;
  gust::DisturbanceEstimatorConfig<double> front_end;
  gust::io::ReplayOptions options;
  std::function<void(double)> progress;  ///< may be empty
};

struct ReplayOutput {
  std::vector<gust::io::ReplayRow> rows;
  gust::io::ReplaySummary summary;
  std::string error;  ///< the estimator could not be built (names the bad field)
};

ReplayOutput run_replay(const gust::io::ReplayLog& log, const ReplayJob& job);

/// gust_tune's objective: the log-likelihood of the log's measurement innovations under `job`'s
/// tuning (EKF), −½ Σ (νᵀ S⁻¹ ν + log det S + k log 2π) over every fused step, with S = H P⁻ Hᵀ + R
/// from the predicted covariance. Gates are off while evaluating (a gate would censor exactly
/// the innovations that tell a too-small σ). Also the NIS per degree of freedom of each group.
struct Likelihood {
  double log_likelihood = 0.0;
  std::size_t steps = 0;
  std::array<double, 4> nis_mean{};
  bool ok = false;
};
Likelihood innovation_likelihood(const gust::io::ReplayLog& log, const ReplayJob& job);

}  // namespace gust_examples
