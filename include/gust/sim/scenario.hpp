// Needs C++ exceptions (offline code: simulator); #errors without them.
// The scenario runner: advances the truth at its rate and calls the state-estimator output model,
// any disturbance estimator, the reference (guidance or a step), any position controller and the
// attitude controller at their own rates, through small interfaces. Fully deterministic for a
// seed; every signal is kept in memory (for tests) and can be written as CSV with a header row.
// Sensor faults (issue 15): Scenario::sensor_fault sees every new state-estimator output and may
// corrupt it (a mocap glitch) or drop it (a dropout: the previous output stays the latest one).
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/exceptions.hpp"
#include "gust/control/controller.hpp"
#include "gust/control/guidance.hpp"
#include "gust/core/status.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/model/wrench_estimate.hpp"
#include "gust/sim/attitude_controller.hpp"
#include "gust/sim/random.hpp"
#include "gust/sim/sensors.hpp"
#include "gust/sim/simulator.hpp"

namespace gust::sim {

/// A disturbance estimator as the runner sees it (gust's filters through their front end, or an
/// autopilot's own). It gets what a companion computer gets: the state estimator's output, the
/// ESC commands and the measured battery voltage.
template <int N = 4>
class EstimatorAdapter {
 public:
  virtual ~EstimatorAdapter() = default;
  virtual const char* name() const noexcept = 0;
  /// The runner hands every estimator the simulator of the run before reset(); only estimators
  /// that read the truth (the oracle) keep it.
  virtual void attach(const Simulator<N>* /*sim*/) {}
  virtual void reset() = 0;
  virtual Status update(double t, const StateMeasurement& z, const Eigen::Matrix<double, N, 1>& esc_commands,
                        double voltage) = 0;
  virtual WrenchEstimate<double> estimate() const = 0;
};

/// The true disturbance, for studies of a controller alone (a perfect estimator).
template <int N = 4>
class OracleEstimator final : public EstimatorAdapter<N> {
 public:
  explicit OracleEstimator(const Simulator<N>* sim = nullptr) : sim_(sim) {}
  void attach(const Simulator<N>* sim) override { sim_ = sim; }
  const char* name() const noexcept override { return "oracle"; }
  void reset() override {}
  Status update(double, const StateMeasurement&, const Eigen::Matrix<double, N, 1>&, double) override {
    return sim_ != nullptr ? Status::kOk : Status::kNotInitialized;
  }
  WrenchEstimate<double> estimate() const override {
    WrenchEstimate<double> w;
    if (sim_ == nullptr) return w;
    w.force_W = sim_->truth().f_ext_W;
    w.torque_B = sim_->truth().eta_ext_B;
    w.valid = true;
    return w;
  }

 private:
  const Simulator<N>* sim_;
};

/// Where the references come from; updated with the measured state at the controller rate.
class ReferenceProvider {
 public:
  virtual ~ReferenceProvider() = default;
  virtual void reset() = 0;
  virtual Status update(double t, const RigidBodyState<double>& measured) = 0;
  virtual const ReferenceSource<double>& source() const = 0;
};

/// A position step from p0 to p1 at t_step (scenario (d), used to tune the controllers). With
/// `preview` the references over a horizon (reference_at(τ > 0)) show the step before it
/// happens, so an MPC starts moving early; without it, every τ sees the present set point, as
/// a set point that jumps does — the step response a PID and an MPC can be compared on.
class StepReference final : public ReferenceProvider, public ReferenceSource<double> {
 public:
  StepReference(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double t_step, double yaw = 0.0,
                bool preview = true)
      : p0_(p0), p1_(p1), t_step_(t_step), yaw_(yaw), preview_(preview) {}
  void reset() override { t_ = 0.0; }
  Status update(double t, const RigidBodyState<double>&) override {
    t_ = t;
    return Status::kOk;
  }
  const ReferenceSource<double>& source() const override { return *this; }
  PositionReference<double> reference_at(double tau) const noexcept override {
    PositionReference<double> r;
    r.p_W = t_ + (preview_ ? tau : 0.0) < t_step_ ? p0_ : p1_;
    const Eigen::Vector3d d = p1_ - p0_;
    r.tangent_W = d.norm() > 0 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitX();
    r.yaw = yaw_;
    return r;
  }

 private:
  Eigen::Vector3d p0_, p1_;
  double t_step_, yaw_, t_ = 0.0;
  bool preview_ = true;
};

/// Path-following guidance (paper §IV-B) through waypoints at a commanded speed, starting at
/// t_start (before that: hover at the first waypoint).
class PathReference final : public ReferenceProvider {
 public:
  using Guidance = PathGuidance<double>;
  PathReference(std::vector<Eigen::Vector3d> waypoints, double speed, double t_start = 0.0,
                const typename Guidance::Config& cfg = {}, double yaw = 0.0)
      : waypoints_(std::move(waypoints)), speed_(speed), t_start_(t_start), yaw_(yaw), guidance_(cfg),
        hold_(waypoints_.front(), waypoints_.front(), 0.0, yaw) {
    reset();
  }
  void reset() override {
    guidance_.set_path(waypoints_.data(), static_cast<int>(waypoints_.size()));
    guidance_.set_speed(speed_);
    guidance_.set_yaw(yaw_);
    guidance_.reset();
    started_ = t_start_ <= 0.0;
  }
  Status update(double t, const RigidBodyState<double>& measured) override {
    if (!started_ && t >= t_start_) started_ = true;
    if (!started_) return hold_.update(t, measured);
    return guidance_.update(measured.p_W);
  }
  const ReferenceSource<double>& source() const override {
    return started_ ? static_cast<const ReferenceSource<double>&>(guidance_) : hold_.source();
  }
  const Guidance& guidance() const noexcept { return guidance_; }

 private:
  std::vector<Eigen::Vector3d> waypoints_;
  double speed_, t_start_, yaw_;
  Guidance guidance_;
  StepReference hold_;
  bool started_ = false;
};

/// Noise of the attitude and rate measurements the low-level attitude controller uses.
struct ImuParams {
  double att_white = 0.05 * M_PI / 180.0;  ///< [rad]
  double gyro_white = 0.003;               ///< [rad/s]
  double voltage_white = 0.01;             ///< battery voltage measurement noise [V]
  static ImuParams perfect() { return {0.0, 0.0, 0.0}; }
};

template <int N = 4>
struct Scenario {
  std::string name;
  std::string description;
  double duration_s = 10.0;
  typename Simulator<N>::Params sim;
  StateSensorParams sensor = StateSensorParams::mocap();
  ImuParams imu;
  AttitudeControllerParams attitude;
  double position_rate_hz = 100.0;
  double estimator_rate_hz = 100.0;
  RigidBodyState<double> initial;
  std::function<void(Simulator<N>&)> add_disturbances;          ///< may be empty
  std::function<std::unique_ptr<ReferenceProvider>()> reference;  ///< required
  /// Fault injection on the state-estimator output (may be empty): called with each new sample;
  /// it may modify the sample, and returning false drops it (nobody sees it; the last delivered
  /// sample stays current, as when an autopilot's output stops arriving).
  std::function<bool(StateMeasurement&)> sensor_fault;
};

/// One logged sample (at the position-controller rate).
template <int N = 4>
struct TraceRow {
  double t = 0.0;
  RigidBodyState<double> truth, measured;
  Eigen::Vector3d rpy_truth = Eigen::Vector3d::Zero(), rpy_measured = Eigen::Vector3d::Zero();
  PositionReference<double> reference;
  Eigen::Vector3d cross_track = Eigen::Vector3d::Zero();  ///< error ⟂ to the reference tangent
  AttitudeThrustSetpoint<double> setpoint;
  Eigen::Vector3d rpy_setpoint = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, N, 1> commands = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, 1> rotor_thrust = Eigen::Matrix<double, N, 1>::Zero();
  double voltage = 0.0, voltage_measured = 0.0;
  Eigen::Vector3d f_ext_true = Eigen::Vector3d::Zero(), eta_ext_true = Eigen::Vector3d::Zero();
  WrenchEstimate<double> estimate;
  Status estimator_status = Status::kOk, controller_status = Status::kOk, attitude_status = Status::kOk;
  bool on_ground = false;
};

template <int N = 4>
struct RunResult {
  std::vector<TraceRow<N>> trace;
  double touchdown_speed = 0.0;
  int controller_errors = 0;  ///< calls that returned a non-ok status
  int estimator_errors = 0;
};

namespace detail {
inline void put(std::ostream& os, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, ",%.9g", v);
  os << buf;
}
template <typename V>
void put_vec(std::ostream& os, const V& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) put(os, v(i));
}
}  // namespace detail

template <int N>
void write_csv_header(std::ostream& os) {
  os << "t";
  const auto xyz = [&](const char* p) { os << ',' << p << "_x," << p << "_y," << p << "_z"; };
  const auto rpy = [&](const char* p) { os << ',' << p << "_roll," << p << "_pitch," << p << "_yaw"; };
  xyz("p_true"), xyz("v_true"), rpy("att_true"), xyz("omega_true");
  xyz("p_meas"), xyz("v_meas"), rpy("att_meas"), xyz("omega_meas");
  xyz("p_ref"), xyz("v_ref"), xyz("cross_track");
  os << ",thrust_sp";
  rpy("att_sp");
  for (int i = 0; i < N; ++i) os << ",esc_" << i;
  for (int i = 0; i < N; ++i) os << ",rotor_thrust_" << i;
  os << ",voltage,voltage_meas";
  xyz("f_ext_true"), xyz("eta_ext_true"), xyz("f_ext_est"), xyz("eta_ext_est");
  os << ",f_est_sigma_x,f_est_sigma_y,f_est_sigma_z,est_valid,est_status,ctrl_status,att_status,on_ground\n";
}

template <int N>
void write_csv_row(std::ostream& os, const TraceRow<N>& r) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", r.t);
  os << buf;
  using detail::put;
  using detail::put_vec;
  put_vec(os, r.truth.p_W), put_vec(os, r.truth.v_W), put_vec(os, r.rpy_truth), put_vec(os, r.truth.omega_B);
  put_vec(os, r.measured.p_W), put_vec(os, r.measured.v_W), put_vec(os, r.rpy_measured), put_vec(os, r.measured.omega_B);
  put_vec(os, r.reference.p_W), put_vec(os, r.reference.v_W), put_vec(os, r.cross_track);
  put(os, r.setpoint.thrust), put_vec(os, r.rpy_setpoint);
  put_vec(os, r.commands), put_vec(os, r.rotor_thrust);
  put(os, r.voltage), put(os, r.voltage_measured);
  put_vec(os, r.f_ext_true), put_vec(os, r.eta_ext_true), put_vec(os, r.estimate.force_W), put_vec(os, r.estimate.torque_B);
  for (int i = 0; i < 3; ++i) put(os, std::sqrt(std::max(0.0, r.estimate.force_cov(i, i))));
  os << ',' << (r.estimate.valid ? 1 : 0) << ',' << to_string(r.estimator_status) << ',' << to_string(r.controller_status)
     << ',' << to_string(r.attitude_status) << ',' << (r.on_ground ? 1 : 0) << '\n';
}

struct RunOptions {
  std::uint64_t seed = 1;
  std::ostream* csv = nullptr;  ///< CSV sink (header + one row per controller step), optional
  bool keep_trace = true;
};

/// Runs `scenario` with `controller` and (optionally) `estimator`. The estimator's output feeds
/// the controller's disturbance input; without one the controller gets an invalid estimate.
template <int N>
RunResult<N> run_scenario(const Scenario<N>& scenario, PositionController<double>& controller,
                          EstimatorAdapter<N>* estimator, const RunOptions& opt = {},
                          Simulator<N>* sim_out = nullptr) {
  if (!scenario.reference) throw std::invalid_argument("scenario.reference must be set");
  Simulator<N> local_sim(scenario.sim);
  Simulator<N>& sim = sim_out != nullptr ? *sim_out : local_sim;
  if (scenario.add_disturbances) scenario.add_disturbances(sim);
  sim.reset(scenario.initial, opt.seed);
  StateSensor sensor(scenario.sensor);
  sensor.reset(opt.seed);
  AttitudeController<N> attitude(scenario.sim.vehicle, scenario.attitude);
  auto reference = scenario.reference();
  reference->reset();
  controller.reset();
  if (estimator != nullptr) {
    estimator->attach(&sim);
    estimator->reset();
  }
  Random imu_rng = Random::stream(opt.seed, 0x1A0ull);

  const double rate = scenario.sim.truth_rate_hz;
  const auto divider = [&](double hz, const char* what) {
    const long d = std::lround(rate / hz);
    if (d < 1 || std::abs(rate / d - hz) > 1e-9 * hz)
      throw std::invalid_argument(std::string("scenario.") + what + " must divide the truth rate");
    return d;
  };
  const long div_sensor = divider(scenario.sensor.rate_hz, "sensor.rate_hz");
  const long div_est = divider(scenario.estimator_rate_hz, "estimator_rate_hz");
  const long div_pos = divider(scenario.position_rate_hz, "position_rate_hz");
  const long div_att = divider(scenario.attitude.rate_hz, "attitude.rate_hz");
  const long steps = std::lround(scenario.duration_s * rate);

  RunResult<N> result;
  if (opt.keep_trace) result.trace.reserve(static_cast<std::size_t>(steps / div_pos + 1));
  if (opt.csv != nullptr) write_csv_header<N>(*opt.csv);

  StateMeasurement z;
  z.state = scenario.initial;
  AttitudeThrustSetpoint<double> sp;
  sp.thrust = scenario.sim.vehicle.weight();
  sp.q_W_B = scenario.initial.q_W_B;
  Status est_status = Status::kOk, ctrl_status = Status::kOk, att_status = Status::kOk;
  WrenchEstimate<double> estimate;
  Eigen::Matrix<double, N, 1> commands = sim.truth().command;
  const auto noisy = [&](double sigma) {
    return Eigen::Vector3d(sigma * imu_rng.normal(), sigma * imu_rng.normal(), sigma * imu_rng.normal());
  };
  double v_meas = sim.truth().voltage;

  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) / rate;
    const auto& truth = sim.truth();
    sensor.record(t, truth.state);
    if (k % div_sensor == 0) {
      StateMeasurement fresh = sensor.measure(t);
      if (!scenario.sensor_fault || scenario.sensor_fault(fresh)) z = fresh;
    }
    v_meas = truth.voltage + (scenario.imu.voltage_white > 0 ? scenario.imu.voltage_white * imu_rng.normal() : 0.0);

    if (estimator != nullptr && k % div_est == 0) {
      est_status = estimator->update(t, z, commands, v_meas);
      if (!is_ok(est_status)) ++result.estimator_errors;
      estimate = estimator->estimate();
    }
    if (k % div_pos == 0) {
      reference->update(t, z.state);
      ControllerInput<double> in;
      in.t = t;
      in.dt = static_cast<double>(div_pos) / rate;
      in.state = z.state;
      in.reference = &reference->source();
      in.disturbance = estimate;
      ctrl_status = controller.compute(in, &sp);
      if (!is_ok(ctrl_status)) ++result.controller_errors;

      TraceRow<N> row;
      row.t = t;
      row.truth = truth.state;
      row.measured = z.state;
      row.rpy_truth = euler_from_quaternion(truth.state.q_W_B);
      row.rpy_measured = euler_from_quaternion(z.state.q_W_B);
      row.reference = reference->source().reference_at(0.0);
      row.cross_track = cross_track_error(truth.state.p_W, row.reference);
      row.setpoint = sp;
      row.rpy_setpoint = euler_from_quaternion(sp.q_W_B);
      row.commands = truth.command;
      row.rotor_thrust = truth.rotor_thrust;
      row.voltage = truth.voltage;
      row.voltage_measured = v_meas;
      row.f_ext_true = truth.f_ext_W;
      row.eta_ext_true = truth.eta_ext_B;
      row.estimate = estimate;
      row.estimator_status = est_status;
      row.controller_status = ctrl_status;
      row.attitude_status = att_status;
      row.on_ground = truth.on_ground;
      if (opt.csv != nullptr) write_csv_row(*opt.csv, row);
      if (opt.keep_trace) result.trace.push_back(row);
    }
    if (k % div_att == 0) {
      const Eigen::Quaterniond q_meas =
          (truth.state.q_W_B * quaternion_exp(noisy(scenario.imu.att_white))).normalized();
      const Eigen::Vector3d w_meas = truth.state.omega_B + noisy(scenario.imu.gyro_white);
      att_status = attitude.update(q_meas, w_meas, sp, v_meas, &commands);
      sim.set_commands(commands);
    }
    if (k < steps) sim.step();
  }
  result.touchdown_speed = sim.touchdown_speed();
  return result;
}

}  // namespace gust::sim
