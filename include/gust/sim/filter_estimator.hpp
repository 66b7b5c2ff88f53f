// Needs C++ exceptions (offline code: simulator); #errors without them.
// gust's disturbance filters (DisturbanceEkf / DisturbanceUkf, paper §III) as the scenario
// runner's EstimatorAdapter: the simulator's state-estimator output (mocap or GPS grade), its
// ESC commands and the measured battery voltage go through the autopilot front end
// (gust/estimation/disturbance_estimator.hpp) exactly as on the vehicle.
//
// Timing: the state-estimator output is valid for z.t = t − latency. The adapter keeps the
// recent (t, commands, voltage) it was given and steps the front end at z.t with the commands
// that were being applied at z.t, so input and measurement refer to the same instant (what a
// companion computer does with time-stamped actuator outputs). A measurement already fused
// (no new sensor sample since the last call) is skipped.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

#include <Eigen/Core>

#include "gust/core/exceptions.hpp"
#include "gust/core/status.hpp"
#include "gust/estimation/disturbance_ekf.hpp"
#include "gust/estimation/disturbance_estimator.hpp"
#include "gust/estimation/disturbance_ukf.hpp"
#include "gust/estimation/tuning.hpp"
#include "gust/sim/input_history.hpp"
#include "gust/sim/metrics.hpp"
#include "gust/sim/scenario.hpp"
#include "gust/sim/sensors.hpp"

namespace gust::sim {

/// The library's tuning preset for the grade of a simulated state estimator (the simulator uses
/// the presets of gust/estimation/tuning.hpp; it does not own them).
inline DisturbanceFilterConfig<double> tuning_for(const StateSensorParams& s,
                                                  DisturbanceFilterConfig<double> base = {}) {
  return disturbance_tuning(s.grade, base);
}

/// Filter: DisturbanceEkf<double[, bias]> or DisturbanceUkf<…>; N rotors.
template <class Filter, int N = 4>
class FilterEstimator final : public EstimatorAdapter<N> {
 public:
  using FrontEnd = DisturbanceEstimator<Filter, N>;
  using Commands = Eigen::Matrix<double, N, 1>;

  FilterEstimator(std::string name, const VehicleParams<double, N>& vehicle,
                  const DisturbanceFilterConfig<double>& tuning,
                  const DisturbanceEstimatorConfig<double>& front_end = {})
      : name_(std::move(name)), est_(vehicle, tuning, front_end) {}

  const char* name() const noexcept override { return name_.c_str(); }
  void reset() override {
    est_.reset();
    history_.clear();
    last_z_t_ = -1e300;
  }

  Status update(double t, const StateMeasurement& z, const Commands& esc_commands, double voltage) override {
    history_.push(t, esc_commands, voltage);
    if (!(z.t > last_z_t_)) return est_.filter().initialized() ? Status::kOk : Status::kNotInitialized;
    last_z_t_ = z.t;
    const auto& in = history_.at(z.t);
    const VehicleMeasurement<double> m =
        Filter::kAttitudeForm == AttitudeForm::kQuaternion
            ? VehicleMeasurement<double>::from_quaternion(z.state.p_W, z.state.v_W, z.state.q_W_B, z.state.omega_B)
            : VehicleMeasurement<double>::from_euler(z.state.p_W, z.state.v_W, euler_from_quaternion(z.state.q_W_B),
                                                     z.state.omega_B);
    const Status s = est_.step(z.t, in.commands, in.voltage, m);
    if (inputs_ != nullptr) record(z.t, m);
    return s;
  }

  /// Writes every fused step as a CSV row to `os` (nullptr: off): the closed-loop input
  /// sequence gust_bench_estimation replays. Columns (header written here):
  ///   t, T, eta_x, eta_y, eta_z  — the filter input u = mixer(commands, voltage) held from t
  ///   p_x..p_z, v_x..v_z, roll, pitch, yaw, omega_x..omega_z — the measurement fused at t.
  void record_inputs(std::ostream* os) {
    inputs_ = os;
    if (os != nullptr) *os << "t,T,eta_x,eta_y,eta_z,p_x,p_y,p_z,v_x,v_y,v_z,roll,pitch,yaw,omega_x,omega_y,omega_z\n";
  }

  WrenchEstimate<double> estimate() const override { return est_.estimate(); }

  const FrontEnd& front_end() const noexcept { return est_; }
  FrontEnd& front_end() noexcept { return est_; }

 private:

  void record(double t, const VehicleMeasurement<double>& m) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6f", t);
    *inputs_ << buf;
    const Eigen::Vector3d rpy = m.euler();
    const auto put = [&](double v) {
      std::snprintf(buf, sizeof buf, ",%.10g", v);
      *inputs_ << buf;
    };
    for (int i = 0; i < 4; ++i) put(est_.held_input()(i));
    for (int i = 0; i < 3; ++i) put(m.p_W(i));
    for (int i = 0; i < 3; ++i) put(m.v_W(i));
    for (int i = 0; i < 3; ++i) put(rpy(i));
    for (int i = 0; i < 3; ++i) put(m.omega_B(i));
    *inputs_ << '\n';
  }

  std::string name_;
  FrontEnd est_;
  std::ostream* inputs_ = nullptr;
  InputHistory<N> history_;
  double last_z_t_ = -1e300;
};

using EkfEstimator = FilterEstimator<DisturbanceEkf<double>>;
using UkfEstimator = FilterEstimator<DisturbanceUkf<double>>;

}  // namespace gust::sim
