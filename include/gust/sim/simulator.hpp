// Needs C++ exceptions (offline code: simulator); #errors without them.
// The truth side of gust's simulator: a quaternion rigid body integrated with RK4 at ≥ 1 kHz,
// N rotors each a first-order lag on thrust with saturation, whose thrust and drag torque come
// from the vehicle's rotor maps at the present battery voltage (paper §II-B), a battery that
// sags under the rotors' electrical load, any number of disturbance modules evaluated at every
// RK4 stage, and ground contact (the vehicle rests on the ground; landings end there).
// Fault injection (issue 15, tests/sim/test_fault_scenarios.cpp): one rotor can lose a fraction
// of its thrust from a given time on (Params::rotor_fault, a propeller chipped or a motor
// weakening mid-flight); the ESC commands and the rotor maps the autopilot knows are unchanged.
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/core/exceptions.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/sim/battery.hpp"
#include "gust/sim/disturbance.hpp"

namespace gust::sim {

/// Propulsion parameters the vehicle model does not carry.
struct MotorParams {
  double time_constant_s = 0.03;   ///< thrust lag of ESC + motor + propeller [s]
  double rotor_radius = 0.1016;    ///< propeller radius (8-inch propellers) [m]
  double figure_of_merit = 0.55;   ///< hover efficiency of the propeller (momentum theory)
  double drive_efficiency = 0.75;  ///< motor + ESC electrical → shaft efficiency
  double avionics_power_W = 6.0;   ///< autopilot, companion computer, receivers [W]
  double air_density = 1.225;      ///< [kg/m³]
  Validation validate() const {
    Validation v("motors");
    v.non_negative("time_constant_s", time_constant_s).positive("rotor_radius", rotor_radius);
    v.in_range("figure_of_merit", figure_of_merit, 0.05, 1.0).in_range("drive_efficiency", drive_efficiency, 0.05, 1.0);
    v.non_negative("avionics_power_W", avionics_power_W).positive("air_density", air_density);
    return v;
  }
};

/// One rotor producing only `efficiency` times the thrust (and drag torque) its map gives, from
/// time t_on on; rotor < 0: no fault.
struct RotorFault {
  int rotor = -1;
  double t_on = 0.0;        ///< [s]
  double efficiency = 1.0;  ///< thrust factor in [0, 1] (0.7: 30 % thrust lost)
  Validation validate() const {
    Validation v("rotor_fault");
    v.finite("t_on", t_on).in_range("efficiency", efficiency, 0.0, 1.0);
    return v;
  }
};

template <int N = 4>
class Simulator {
 public:
  static_assert(N <= kMaxRotors, "increase gust::sim::kMaxRotors");
  using Vehicle = VehicleParams<double, N>;
  using Commands = Eigen::Matrix<double, N, 1>;

  struct Params {
    Vehicle vehicle = hummingbird_700g<double>();
    MotorParams motors;
    BatteryParams battery;
    double truth_rate_hz = 1000.0;
    bool ground_contact = true;
    double ground_height = 0.0;     ///< floor [m]
    double gear_height = 0.08;      ///< CoM height above the feet when landed [m]
    RotorFault rotor_fault{};       ///< a rotor losing thrust mid-flight (off by default)
    Validation validate() const {
      Validation v("simulator");
      v.merge(vehicle.validate()).merge(motors.validate()).merge(battery.validate()).merge(rotor_fault.validate());
      v.require(rotor_fault.rotor < N, "rotor_fault.rotor", "must be < the number of rotors");
      v.in_range("truth_rate_hz", truth_rate_hz, 1000.0, 1e5).finite("ground_height", ground_height);
      v.non_negative("gear_height", gear_height);
      return v;
    }
  };

  /// Everything the simulator knows at the present time (for logging and tests).
  struct Truth {
    double t = 0.0;
    RigidBodyState<double> state;
    Commands command = Commands::Zero();     ///< ESC commands being applied
    Commands rotor_thrust = Commands::Zero();
    Commands rotor_torque = Commands::Zero();
    double thrust = 0.0;                     ///< collective [N]
    Eigen::Vector3d eta_prop_B = Eigen::Vector3d::Zero();
    Eigen::Vector3d f_ext_W = Eigen::Vector3d::Zero();   ///< sum of all disturbances
    Eigen::Vector3d eta_ext_B = Eigen::Vector3d::Zero();
    double voltage = 0.0, current = 0.0, soc = 0.0;
    bool on_ground = false;
  };

  explicit Simulator(const Params& p) : p_(validated(p)), body_(body_params(p)), battery_(p.battery) {
    dt_ = 1.0 / p_.truth_rate_hz;
    reset(RigidBodyState<double>{}, 1);
  }

  const Params& params() const noexcept { return p_; }
  double dt() const noexcept { return dt_; }
  const RigidBody<double>& body() const noexcept { return body_; }
  const Truth& truth() const noexcept { return truth_; }

  void add_disturbance(std::unique_ptr<Disturbance> d) {
    d->reset(seed_ + disturbances_.size() + 1);
    disturbances_.push_back(std::move(d));
  }
  void clear_disturbances() { disturbances_.clear(); }
  const std::vector<std::unique_ptr<Disturbance>>& disturbances() const noexcept { return disturbances_; }

  enum class RotorStart { kEquilibrium, kStopped };

  /// Restarts at state s0 with the rotors already spinning at the thrust that holds `s0` (hover
  /// when airborne; idle when on the ground) — or stopped — and reseeds every random process.
  void reset(const RigidBodyState<double>& s0, std::uint64_t seed, RotorStart start = RotorStart::kEquilibrium) {
    seed_ = seed;
    battery_.reset();
    truth_ = Truth{};
    truth_.state = s0;
    truth_.state.q_W_B.normalize();
    for (std::size_t i = 0; i < disturbances_.size(); ++i) disturbances_[i]->reset(seed_ + i + 1);
    truth_.on_ground = p_.ground_contact && s0.p_W.z() <= p_.ground_height + p_.gear_height + 1e-9;
    // Start the rotors at equilibrium at the present voltage (hover or idle on the ground).
    const double f_each = truth_.on_ground || start == RotorStart::kStopped ? 0.0 : p_.vehicle.weight() / N;
    double v = battery_.voltage();
    for (int iter = 0; iter < 3; ++iter) {  // voltage depends on the load and vice versa
      for (int i = 0; i < N; ++i) {
        const auto& map = p_.vehicle.rotor_map[static_cast<std::size_t>(i)];
        truth_.command(i) = map.command_for_thrust(f_each, v).command;
        truth_.rotor_thrust(i) = map.thrust(truth_.command(i), v);
      }
      battery_.reset();
      battery_.step(electrical_power(truth_.rotor_thrust), 1e-9);
      v = battery_.voltage();
    }
    update_rotor_torques(v);
    refresh_outputs();
  }

  /// ESC commands in [0, 1] held until the next call (clipped to the vehicle's limits).
  void set_commands(const Commands& u) {
    for (int i = 0; i < N; ++i) {
      const double ui = std::isfinite(u(i)) ? u(i) : 0.0;  // a dead ESC signal stops the motor
      truth_.command(i) = clamp(ui, p_.vehicle.command_min, p_.vehicle.command_max);
    }
  }

  /// Advances the truth by one step dt().
  void step() {
    // 1. Rotors: exact first-order lag towards the thrust the map gives at the present voltage.
    const double v = battery_.voltage();
    const double a = p_.motors.time_constant_s > 0.0 ? std::exp(-dt_ / p_.motors.time_constant_s) : 0.0;
    for (int i = 0; i < N; ++i) {
      const double target =
          rotor_efficiency(i) * p_.vehicle.rotor_map[static_cast<std::size_t>(i)].thrust(truth_.command(i), v);
      truth_.rotor_thrust(i) = target + (truth_.rotor_thrust(i) - target) * a;
    }
    update_rotor_torques(v);

    // 2. Battery under the new electrical load.
    battery_.step(electrical_power(truth_.rotor_thrust), dt_);

    // 3. Rigid body with the propeller wrench held and disturbances evaluated per RK4 stage.
    DisturbanceContext ctx = make_context(truth_.t);
    const auto f = [&](const RigidBodyVector<double>& x) {
      ctx.state = RigidBody<double>::unpack(x);
      Wrench<double> w = propeller_wrench();
      accumulate_disturbances(ctx, w.f_ext_W, w.eta_ext_B);
      return body_.quaternion_derivative(ctx.state, w);
    };
    RigidBodyState<double> next = truth_.state;
    if (!truth_.on_ground || lifts_off()) {
      truth_.on_ground = false;
      const auto x0 = RigidBody<double>::pack(truth_.state);
      // Stage times advance with the step (t, t + dt/2, t + dt/2, t + dt) for time-varying
      // disturbances: the context time is set before each stage by a small wrapper.
      const auto k1 = stage(f, ctx, truth_.t, x0);
      const auto k2 = stage(f, ctx, truth_.t + dt_ / 2, RigidBody<double>::project(x0 + dt_ / 2 * k1));
      const auto k3 = stage(f, ctx, truth_.t + dt_ / 2, RigidBody<double>::project(x0 + dt_ / 2 * k2));
      const auto k4 = stage(f, ctx, truth_.t + dt_, RigidBody<double>::project(x0 + dt_ * k3));
      next = RigidBody<double>::unpack(
          RigidBody<double>::project(x0 + dt_ / 6 * (k1 + 2 * k2 + 2 * k3 + k4)));
    }
    for (auto& d : disturbances_) d->advance(truth_.t, dt_);
    truth_.t += dt_;
    truth_.state = next;

    // 4. Ground contact: touching down ends the motion (no bounce), the vehicle sits level.
    if (p_.ground_contact) {
      const double z_rest = p_.ground_height + p_.gear_height;
      if (truth_.state.p_W.z() <= z_rest) {
        if (!truth_.on_ground) touchdown_speed_ = truth_.state.v_W.norm();
        truth_.on_ground = true;
        settle_on_ground(z_rest);
      }
    }
    refresh_outputs();
  }

  /// Speed at the last touchdown [m/s] (0 if none).
  double touchdown_speed() const noexcept { return touchdown_speed_; }

  /// Thrust factor of rotor i at the present time (Params::rotor_fault; 1 when healthy).
  double rotor_efficiency(int i) const noexcept {
    const RotorFault& f = p_.rotor_fault;
    return i == f.rotor && truth_.t >= f.t_on ? f.efficiency : 1.0;
  }

 private:
  static typename RigidBody<double>::Params body_params(const Params& p) {
    typename RigidBody<double>::Params b;
    b.mass = p.vehicle.mass;
    b.inertia = p.vehicle.inertia;
    return b;
  }

  template <typename F>
  RigidBodyVector<double> stage(const F& f, DisturbanceContext& ctx, double t,
                                const RigidBodyVector<double>& x) const {
    ctx.t = t;
    return f(x);
  }

  /// Momentum theory: shaft power per rotor f^{3/2} / (FM √(2 ρ A)), divided by the drive
  /// efficiency, plus the avionics (Leishman, "Principles of Helicopter Aerodynamics", §2.3).
  double electrical_power(const Commands& thrust) const {
    const double area = M_PI * p_.motors.rotor_radius * p_.motors.rotor_radius;
    const double k = 1.0 / (p_.motors.figure_of_merit * std::sqrt(2.0 * p_.motors.air_density * area) *
                            p_.motors.drive_efficiency);
    double power = p_.motors.avionics_power_W;
    for (int i = 0; i < N; ++i) power += k * std::pow(std::max(thrust(i), 0.0), 1.5);
    return power;
  }

  void update_rotor_torques(double v) {
    for (int i = 0; i < N; ++i)
      truth_.rotor_torque(i) = p_.vehicle.rotor_map[static_cast<std::size_t>(i)].torque_for_thrust(truth_.rotor_thrust(i), v);
  }

  Wrench<double> propeller_wrench() const {
    Wrench<double> w;
    w.thrust = truth_.rotor_thrust.sum();
    w.eta_prop_B.setZero();
    for (int i = 0; i < N; ++i) {
      const Eigen::Vector3d r = p_.vehicle.rotor_position_B.col(i);
      w.eta_prop_B += r.cross(Eigen::Vector3d(0, 0, truth_.rotor_thrust(i)));
      w.eta_prop_B.z() += reaction_torque_sign(p_.vehicle.rotor_spin[static_cast<std::size_t>(i)]) * truth_.rotor_torque(i);
    }
    return w;
  }

  DisturbanceContext make_context(double t) const {
    DisturbanceContext c;
    c.t = t;
    c.state = truth_.state;
    c.num_rotors = N;
    for (int i = 0; i < N; ++i) {
      c.rotor_position_B[static_cast<std::size_t>(i)] = p_.vehicle.rotor_position_B.col(i);
      c.rotor_thrust[static_cast<std::size_t>(i)] = truth_.rotor_thrust(i);
    }
    c.rotor_radius = p_.motors.rotor_radius;
    return c;
  }

  void accumulate_disturbances(const DisturbanceContext& ctx, Eigen::Vector3d& f_W, Eigen::Vector3d& eta_B) const {
    f_W.setZero();
    eta_B.setZero();
    for (const auto& d : disturbances_) d->apply(ctx, f_W, eta_B);
  }

  /// On the ground the vehicle lifts off once the vertical force exceeds its weight.
  bool lifts_off() const {
    const DisturbanceContext ctx = make_context(truth_.t);
    Eigen::Vector3d f, eta;
    accumulate_disturbances(ctx, f, eta);
    const Wrench<double> w = propeller_wrench();
    const double up = (truth_.state.q_W_B * Eigen::Vector3d(0, 0, w.thrust)).z() + f.z();
    return up > p_.vehicle.weight();
  }

  void settle_on_ground(double z_rest) {
    truth_.state.p_W.z() = z_rest;
    truth_.state.v_W.setZero();
    truth_.state.omega_B.setZero();
    // Level, keeping the heading.
    const Eigen::Vector3d x_B = truth_.state.q_W_B * Eigen::Vector3d::UnitX();
    const double yaw = std::atan2(x_B.y(), x_B.x());
    truth_.state.q_W_B = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  }

  void refresh_outputs() {
    const Wrench<double> w = propeller_wrench();
    truth_.thrust = w.thrust;
    truth_.eta_prop_B = w.eta_prop_B;
    accumulate_disturbances(make_context(truth_.t), truth_.f_ext_W, truth_.eta_ext_B);
    truth_.voltage = battery_.voltage();
    truth_.current = battery_.current();
    truth_.soc = battery_.soc();
  }

  Params p_;
  RigidBody<double> body_;
  Battery battery_;
  std::vector<std::unique_ptr<Disturbance>> disturbances_;
  Truth truth_;
  double dt_ = 1e-3;
  double touchdown_speed_ = 0.0;
  std::uint64_t seed_ = 1;
};

}  // namespace gust::sim
