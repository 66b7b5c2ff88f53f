// Test vehicles for the issue 11 simulator checks: quads and hexas of 0.5, 1.5 and 3 kg that are
// not scaled copies of one another (different arm lengths, inertia ratios, frame layouts and
// battery cell counts), described as runtime data, and the closed-loop hover scenario each flies.
//
// A vehicle's numbers are chosen to look like real airframes of its class, not to help a filter:
//  - inertia from the rotor masses on their arms plus a body, so J_zz / J_xx ranges 1.3–2.0 and
//    some have J_xx ≠ J_yy (a long battery along x);
//  - rotor map: hummingbird_rotor_map's shape, f_nom(u) = f_max (0.05 u + 0.95 u²), with f_max
//    giving a thrust-to-weight ratio of 1.7 (heavy lifter) to 3 (small, agile) — so the hover
//    command, and with it the local slope of the map, differs — thrust ∝ V² about the pack's nominal voltage
//    (voltage_scaled_rotor_map), and a drag-torque coefficient that grows with the propeller
//    (≈ arm length); motor time constant 20–60 ms, growing with the propeller (the filters do
//    not model it, so this is a real model mismatch that differs per vehicle);
//  - battery: 3S, 4S or 6S, capacity and resistance scaled so that the sag under hover load is
//    a similar fraction of the voltage as on the 0.7 kg preset.
// Everything the filters get from a vehicle is its VehicleParams (mass, inertia, rotor maps):
// the tuning is the library's preset, untouched.
#pragma once

#include <cstdio>
#include <string>

#include <Eigen/Core>

#include "gust/model/autopilot_frames.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/sim/scenario.hpp"

namespace gust_test {

enum class Frame { kQuadPlus, kQuadX, kPx4QuadX, kPx4HexaX, kArduHexaX };

/// A test vehicle as data. `rotors` is 4 or 6; quad() / hexa() build the matching VehicleParams.
struct SimVehicle {
  const char* name;
  Frame frame;
  double mass;        ///< [kg]
  double arm;         ///< rotor distance from the centre [m]
  Eigen::Vector3d J;  ///< principal inertia [kg m²]
  int cells;          ///< LiPo cells in series
  double thrust_to_weight;  ///< all rotors at full command, nominal voltage
  double motor_tau;         ///< thrust lag of ESC + motor + propeller [s] (larger propellers: slower)

  int rotors() const { return frame == Frame::kPx4HexaX || frame == Frame::kArduHexaX ? 6 : 4; }
  double weight() const { return mass * gust::kGravity; }

  gust::RotorMap<double> rotor_map() const {
    const double f_max = thrust_to_weight * weight() / rotors();
    const Eigen::Vector3d f_nominal(0.0, 0.05 * f_max, 0.95 * f_max);
    const double kappa = 0.016 * arm / 0.17;  // drag torque per thrust [m], ∝ propeller size
    const double v_nom = 3.7 * cells;
    return gust::voltage_scaled_rotor_map<double>(f_nominal, kappa, v_nom, 3.3 * cells, 4.25 * cells);
  }
  gust::sim::BatteryParams battery() const {
    gust::sim::BatteryParams b;
    b.cells = cells;
    // Same energy per kg as the 0.7 kg / 2.2 Ah 3S preset; resistance scaled so that the
    // relative sag at hover current matches (I ∝ m / cells, R ∝ cells² / m).
    const double s = mass / 0.7, c = cells / 3.0;
    b.capacity_Ah *= s / c;
    b.r0_ohm *= c * c / s;
    b.r1_ohm *= c * c / s;
    b.c1_farad *= s / (c * c);
    return b;
  }
  template <int N>
  gust::VehicleParams<double, N> params() const;
};

template <>
inline gust::VehicleParams<double, 4> SimVehicle::params<4>() const {
  const Eigen::Matrix3d inertia = J.asDiagonal();
  const double v = 3.7 * cells;
  switch (frame) {
    case Frame::kQuadPlus: return gust::quad_plus<double>(mass, arm, inertia, rotor_map(), v);
    case Frame::kQuadX: return gust::quad_x<double>(mass, arm, inertia, rotor_map(), v);
    default: return gust::px4_quad_x<double>(mass, arm, inertia, rotor_map(), v);
  }
}
template <>
inline gust::VehicleParams<double, 6> SimVehicle::params<6>() const {
  const Eigen::Matrix3d inertia = J.asDiagonal();
  const double v = 3.7 * cells;
  if (frame == Frame::kArduHexaX) return gust::ardupilot_hexa_x<double>(mass, arm, inertia, rotor_map(), v);
  return gust::px4_hexa_x<double>(mass, arm, inertia, rotor_map(), v);
}

/// The vehicles of issue 11 "Must show" 1: three quads and three hexas at 0.5, 1.5 and 3 kg.
inline const SimVehicle* test_vehicles(int* count) {
  static const SimVehicle v[] = {
      // 3" – 5" class quad-X: short arms, J_zz/J_xx 1.9.
      {"quadX-0.5", Frame::kQuadX, 0.5, 0.10, Eigen::Vector3d(0.0011, 0.0013, 0.0021), 3, 3.0, 0.020},
      // 450-size PX4 quad-X with a heavy body (battery, gimbal): J_zz/J_xx 1.4.
      {"px4quadX-1.5", Frame::kPx4QuadX, 1.5, 0.225, Eigen::Vector3d(0.020, 0.022, 0.028), 4, 2.2, 0.035},
      // 650-size quad-+ with a long body along x: J_xx ≠ J_yy, J_zz/J_xx 2.0.
      {"quad+-3.0", Frame::kQuadPlus, 3.0, 0.32, Eigen::Vector3d(0.035, 0.050, 0.070), 6, 1.8, 0.055},
      // small hexa-X (PX4 order): J_zz/J_xx 1.8.
      {"px4hexaX-0.5", Frame::kPx4HexaX, 0.5, 0.13, Eigen::Vector3d(0.0022, 0.0022, 0.0040), 3, 2.5, 0.025},
      // 550-size hexa-X (PX4 order): J_zz/J_xx 1.75.
      {"px4hexaX-1.5", Frame::kPx4HexaX, 1.5, 0.275, Eigen::Vector3d(0.020, 0.021, 0.035), 4, 2.0, 0.040},
      // large light-frame hexa-X (ArduPilot order), rotor mass dominates: J_zz/J_xx 1.9.
      {"apmhexaX-3.0", Frame::kArduHexaX, 3.0, 0.40, Eigen::Vector3d(0.075, 0.080, 0.145), 6, 1.7, 0.060},
  };
  *count = static_cast<int>(sizeof v / sizeof v[0]);
  return v;
}

/// Hover at 1.5 m for `duration` s with vehicle `veh` (its own battery), `sensor` at `rate_hz`
/// and the disturbance filter at the same rate. Mirrors gust::sim::hover_scenario for N rotors.
///
/// Built by aggregate initialisation with the simulator's parameters given: the default member
/// initialiser of gust::sim::Simulator<N>::Params::vehicle is hummingbird_700g() (4 rotors), so
/// Simulator<6>::Params, and with it Scenario<6>, is not default-constructible (a library defect
/// reported with issue 11's tests; `Scenario<6> s;` does not compile).
template <int N>
gust::sim::Scenario<N> vehicle_hover_scenario(const SimVehicle& veh, const gust::sim::StateSensorParams& sensor,
                                              double rate_hz, double duration) {
  using Params = typename gust::sim::Simulator<N>::Params;
  const Eigen::Vector3d p(0, 0, 1.5);
  gust::sim::MotorParams motors;
  motors.time_constant_s = veh.motor_tau;
  motors.rotor_radius = 0.42 * veh.arm;  // propellers that clear each other and the body
  gust::sim::StateSensorParams z = sensor;
  z.rate_hz = rate_hz;
  gust::RigidBodyState<double> initial;
  initial.p_W = p;
  gust::sim::Scenario<N> s{std::string("hover_") + veh.name,
                           "hover at 1.5 m",
                           duration,
                           Params{veh.params<N>(), motors, veh.battery(), 1000.0, true, 0.0, 0.08, gust::sim::RotorFault{}},
                           z,
                           gust::sim::ImuParams{},
                           gust::sim::AttitudeControllerParams{},
                           100.0,    // position controller [Hz]
                           rate_hz,  // disturbance filter [Hz]
                           initial,
                           {},
                           [p] { return std::make_unique<gust::sim::StepReference>(p, p, 0.0); },
                           {}};
  return s;
}

}  // namespace gust_test
