// A tiny closed-loop truth for estimator tests: RigidBody RK4 dynamics of a 0.7 kg quadrotor,
// a PD position controller and a geometric (SO(3)) attitude PD producing (T, η_prop) directly,
// external force/torque set by the test, and seeded Gaussian "state estimator" noise on the
// measurements. Stands in for gust::sim until the estimator scenario tests move there.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gust/estimation/disturbance_model.hpp"
#include "gust/geometry/euler.hpp"
#include "gust/model/rigid_body.hpp"
#include "gust/model/vehicle.hpp"

namespace gust_test {

struct HoverSim {
  struct Noise {
    double pos = 0.002, vel = 0.02, att = 0.005, rate = 0.01;  // σ per axis (mocap grade)
  };

  gust::RigidBody<double> body;
  gust::RigidBodyState<double> x;
  Eigen::Vector3d f_ext_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d eta_ext_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_ref = Eigen::Vector3d(0, 0, 1);
  double yaw_ref = 0;
  double kp = 4.0, kd = 3.0, k_att = 60.0, k_rate = 12.0;
  int substeps = 10;
  Noise noise;
  std::mt19937 gen;
  std::normal_distribution<double> nd{0.0, 1.0};
  double thrust = 0;
  Eigen::Vector3d eta_prop = Eigen::Vector3d::Zero();

  static gust::RigidBody<double>::Params params() {
    gust::RigidBody<double>::Params p;
    p.mass = 0.7;
    p.inertia = Eigen::Vector3d(0.007, 0.0075, 0.012).asDiagonal();
    return p;
  }

  explicit HoverSim(unsigned seed = 1) : body(params()), gen(seed) {
    x.p_W = p_ref;
    control();
  }

  /// Computes (T, η_prop) for the current truth state (the controller ignores f_ext).
  void control() {
    const double m = body.mass();
    Eigen::Vector3d a_des = kp * (p_ref - x.p_W) - kd * x.v_W;
    // Tilt and climb limits keep the loop sane for any reference jump.
    const double a_xy = a_des.head<2>().norm();
    if (a_xy > 6.0) a_des.head<2>() *= 6.0 / a_xy;
    a_des(2) = std::min(std::max(a_des(2), -6.0), 8.0);
    a_des(2) += 9.81;
    thrust = m * a_des.norm();
    const Eigen::Vector3d z_des = a_des.normalized();
    const Eigen::Vector3d x_c(std::cos(yaw_ref), std::sin(yaw_ref), 0);
    const Eigen::Vector3d y_des = z_des.cross(x_c).normalized();
    Eigen::Matrix3d R_des;
    R_des << y_des.cross(z_des), y_des, z_des;
    const Eigen::Matrix3d R = x.q_W_B.toRotationMatrix();
    const Eigen::Matrix3d E = 0.5 * (R_des.transpose() * R - R.transpose() * R_des);
    const Eigen::Vector3d e_R(E(2, 1), E(0, 2), E(1, 0));
    eta_prop = body.inertia() * (-k_att * e_R - k_rate * x.omega_B) +
               x.omega_B.cross(body.inertia() * x.omega_B);
  }

  /// Advances the truth by dt with the current (T, η_prop) held, then recomputes them.
  void step(double dt) {
    gust::Wrench<double> w;
    w.thrust = thrust;
    w.eta_prop_B = eta_prop;
    w.f_ext_W = f_ext_W;
    w.eta_ext_B = eta_ext_B;
    for (int i = 0; i < substeps; ++i) x = body.step_rk4(x, w, dt / substeps);
    control();
  }

  Eigen::Vector3d gauss(double s) { return Eigen::Vector3d(s * nd(gen), s * nd(gen), s * nd(gen)); }

  /// The state estimator's output with noise, attitude as Euler angles (the EKF's z; the UKF
  /// converts it to a quaternion).
  gust::VehicleMeasurement<double> measure() {
    return gust::VehicleMeasurement<double>::from_euler(
        x.p_W + gauss(noise.pos), x.v_W + gauss(noise.vel),
        gust::euler_from_quaternion(x.q_W_B) + gauss(noise.att), x.omega_B + gauss(noise.rate));
  }
  gust::DisturbanceInput<double> input() const { return gust::make_disturbance_input(thrust, eta_prop); }
};

/// The 0.7 kg preset the front-end tests fly.
inline const gust::VehicleParams<double, 4>& preset_vehicle() {
  static const gust::VehicleParams<double, 4> v = gust::hummingbird_700g<double>();
  return v;
}

/// HoverSim with the preset's mass and inertia, so the filter's model matches the truth.
inline HoverSim preset_hover_sim(unsigned seed) {
  HoverSim sim(seed);
  gust::RigidBody<double>::Params p;
  p.mass = preset_vehicle().mass;
  p.inertia = preset_vehicle().inertia;
  sim.body = gust::RigidBody<double>(p);
  sim.control();
  return sim;
}

}  // namespace gust_test
