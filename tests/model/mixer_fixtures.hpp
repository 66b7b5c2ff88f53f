// Vehicles and rotor maps shared by the model tests (rotor map, vehicle, mixer, calibration).
#pragma once

#include <algorithm>

#include <Eigen/Dense>

#include "gust/model/vehicle.hpp"

namespace {

// Thrust/torque map whose drag torque is not proportional to the thrust.
inline gust::RotorMap<double> nonlinear_map() {
  gust::RotorMap<double> m;
  m.a << 0.02, 0.4, 2.2;
  m.b << -0.001, 0.03, 0.25;
  m.c << 0.0002, 0.004, 0.05;
  m.d << 0.00001, 0.0004, 0.002;
  m.voltage_min = 10.5;
  m.voltage_max = 12.6;
  return m;
}

// A 6S map (21.0–25.2 V) shaped like a real thrust-stand fit whose ESC idles at 1400 µs
// (u = 0.4): df/du at u = 0 is a1 + b1 V = 14.574 − 0.6 V, negative above 24.29 V, and the
// drag torque (0.02 × thrust) is negative at u = 0 above 25 V. Both are outside the commands
// a vehicle with command_min = 0.4 sends; on [0.4, 1] the map is increasing and η > 0.
template <typename Scalar = double>
gust::RotorMap<Scalar> six_s_idle_map() {
  gust::RotorMap<Scalar> m;
  m.a << Scalar(0.5), Scalar(14.574), Scalar(-10.0);
  m.b << Scalar(-0.02), Scalar(-0.6), Scalar(2.0);
  m.c = Scalar(0.02) * m.a;
  m.d = Scalar(0.02) * m.b;
  m.voltage_min = Scalar(21.0);
  m.voltage_max = Scalar(25.2);
  return m;
}

// A 4 kg quad-X on that map, idling at u = 0.4 (nominal 22.2 V).
template <typename Scalar = double>
gust::VehicleParams<Scalar, 4> six_s_quad(const gust::RotorMap<Scalar>& map = six_s_idle_map<Scalar>()) {
  const gust::Mat3<Scalar> J = gust::Vec3<Scalar>(Scalar(0.08), Scalar(0.08), Scalar(0.15)).asDiagonal();
  gust::VehicleParams<Scalar, 4> p = gust::quad_x<Scalar>(Scalar(4.0), Scalar(0.35), J, map, Scalar(22.2));
  p.command_min = Scalar(0.4);
  return p;
}

const Eigen::Matrix3d kInertia = Eigen::Vector3d(0.01, 0.012, 0.02).asDiagonal();

inline gust::VehicleParams<double, 4> nonlinear_quad_x() {
  return gust::quad_x(1.0, 0.2, kInertia, nonlinear_map(), 11.1);
}
inline gust::VehicleParams<double, 4> thrust_only_quad_x() {
  return gust::quad_x(1.0, 0.2, kInertia, nonlinear_map().without_torque(), 11.1);
}
inline gust::VehicleParams<double, 6> nonlinear_hexa() {
  return gust::regular_multirotor<double, 6>(1.5, 0.25, kInertia, nonlinear_map(), 11.1, 0.0,
                                             gust::RotorSpin::kCcw);
}

// Independent forward model: Σ f_i, Σ r_i × (f_i e_z) + σ_i η_i e_z.
template <int N>
Eigen::Vector4d reference_wrench(const gust::VehicleParams<double, N>& p,
                                 const Eigen::Matrix<double, N, 1>& u, double V) {
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();
  double T = 0;
  for (int i = 0; i < N; ++i) {
    const auto& m = p.rotor_map[static_cast<std::size_t>(i)];
    const double f = m.thrust(u(i), V), eta = m.torque(u(i), V);
    const double sigma = p.rotor_spin[static_cast<std::size_t>(i)] == gust::RotorSpin::kCcw ? -1.0 : 1.0;
    T += f;
    tau += p.rotor_position_B.col(i).cross(Eigen::Vector3d(0, 0, f)) + Eigen::Vector3d(0, 0, sigma * eta);
  }
  Eigen::Vector4d w;
  w << T, tau;
  return w;
}

// Per-component scales for relative comparisons: thrust, roll/pitch, yaw.
template <int N>
Eigen::Vector4d wrench_scale(const gust::VehicleParams<double, N>& p, double V) {
  double f = 0, eta = 0, arm = 0;
  for (int i = 0; i < N; ++i) {
    f += p.rotor_map[static_cast<std::size_t>(i)].max_thrust(V);
    eta += p.rotor_map[static_cast<std::size_t>(i)].torque(1.0, V);
    arm = std::max(arm, p.rotor_position_B.col(i).template head<2>().norm());
  }
  return Eigen::Vector4d(f, arm * f, arm * f, eta);
}

}  // namespace
