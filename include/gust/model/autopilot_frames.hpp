// Vehicle presets numbered as the autopilots number their motors: rotor i of `px4_quad_x`,
// `ardupilot_quad_x`, `px4_hexa_x` and `ardupilot_hexa_x` is that autopilot's motor i + 1, at
// its position and with its spin direction, so that rotor i's command is the output that
// drives motor i + 1 (docs/models.md maps actuator_outputs / SERVOn to rotor indices). gust's
// own `quad_x` numbers rotors counter-clockwise from front-left and matches neither.
//
// Sources (layouts transcribed, no code copied):
//  - PX4: the multicopter geometries of the airframe reference, as the control-allocation
//    parameters of ROMFS/px4fmu_common/init.d/airframes/4001_quad_x and 6001_hexa_x
//    (CA_ROTORn_PX/PY in FRD, CA_ROTORn_KM > 0 for a counter-clockwise rotor), and the
//    mixer geometries src/lib/mixer/MultirotorMixer/geometries/quad_x.toml and hex_x.toml.
//  - ArduPilot: the QUAD and HEXA "X" tables of libraries/AP_Motors/AP_MotorsMatrix.cpp (arm
//    angle clockwise from the nose, yaw factor CW/CCW) and the motor-order diagrams of
//    https://ardupilot.org/copter/docs/connect-escs-and-motors.html.
// For quad-X and hexa-X both autopilots use the same numbering and spins; each frame's table
// below is the one fact both presets read.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Core>

#include "gust/core/types.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/model/vehicle.hpp"

namespace gust {

/// One motor of an autopilot's frame: arm angle measured clockwise from the nose seen from
/// above (the autopilots' convention) and spin direction seen from above.
struct AutopilotMotor {
  double angle_cw_deg;
  RotorSpin spin;
};

namespace detail {

// Quad-X, motors 1–4: front-right CCW, rear-left CCW, front-left CW, rear-right CW.
constexpr AutopilotMotor kQuadXMotors[4] = {
    {45.0, RotorSpin::kCcw}, {-135.0, RotorSpin::kCcw}, {-45.0, RotorSpin::kCw}, {135.0, RotorSpin::kCw}};

// Hexa-X, motors 1–6: right CW, left CCW, front-left CW, rear-right CCW, front-right CCW,
// rear-left CW.
constexpr AutopilotMotor kHexaXMotors[6] = {{90.0, RotorSpin::kCw},   {-90.0, RotorSpin::kCcw},
                                            {-30.0, RotorSpin::kCw},  {150.0, RotorSpin::kCcw},
                                            {30.0, RotorSpin::kCcw},  {-150.0, RotorSpin::kCw}};

}  // namespace detail

/// A vehicle whose rotor i is `motors[i]`, `arm_length` from the centre in the body x-y plane
/// (FLU: an angle clockwise from the nose is the azimuth −angle), all with the same rotor map.
template <typename Scalar, int N>
VehicleParams<Scalar, N> autopilot_frame(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                         const RotorMap<Scalar>& map, Scalar voltage_nominal,
                                         const AutopilotMotor (&motors)[N]) {
  const Scalar deg = Scalar(EIGEN_PI) / Scalar(180);
  return circular_multirotor<Scalar, N>(
      mass, arm_length, inertia, map, voltage_nominal,
      [&](int i) { return -Scalar(motors[i].angle_cw_deg) * deg; }, [&](int i) { return motors[i].spin; });
}

/// PX4 "Quadrotor x": rotor i = PX4 motor i + 1 (CA_ROTORi).
template <typename Scalar = double>
VehicleParams<Scalar, 4> px4_quad_x(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                    const RotorMap<Scalar>& map, Scalar voltage_nominal) {
  return autopilot_frame<Scalar, 4>(mass, arm_length, inertia, map, voltage_nominal, detail::kQuadXMotors);
}

/// ArduPilot QUAD / X: rotor i = ArduPilot Motor i + 1 (SERVOn_FUNCTION 33 + i).
template <typename Scalar = double>
VehicleParams<Scalar, 4> ardupilot_quad_x(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                          const RotorMap<Scalar>& map, Scalar voltage_nominal) {
  return autopilot_frame<Scalar, 4>(mass, arm_length, inertia, map, voltage_nominal, detail::kQuadXMotors);
}

/// PX4 "Hexarotor x": rotor i = PX4 motor i + 1 (CA_ROTORi).
template <typename Scalar = double>
VehicleParams<Scalar, 6> px4_hexa_x(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                    const RotorMap<Scalar>& map, Scalar voltage_nominal) {
  return autopilot_frame<Scalar, 6>(mass, arm_length, inertia, map, voltage_nominal, detail::kHexaXMotors);
}

/// ArduPilot HEXA / X: rotor i = ArduPilot Motor i + 1 (SERVOn_FUNCTION 33 + i).
template <typename Scalar = double>
VehicleParams<Scalar, 6> ardupilot_hexa_x(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                          const RotorMap<Scalar>& map, Scalar voltage_nominal) {
  return autopilot_frame<Scalar, 6>(mass, arm_length, inertia, map, voltage_nominal, detail::kHexaXMotors);
}

}  // namespace gust
