// Multirotor vehicle parameters (mass, inertia, rotor geometry, spin directions, per-rotor
// thrust/torque maps, command limits) with validation, and presets: regular multirotors,
// quad-X, quad-+, and `hummingbird_700g()`, close to the paper's 700 g AscTec-Hummingbird
// based quadrotor (Hentzen et al., §V; values and sources in docs/models.md).
//
// Frames (docs/design.md): body FLU, rotor positions r_B relative to the centre of mass,
// inertia about the centre of mass in body axes. A rotor's thrust acts along +z_B; its drag
// reaction torque on the airframe is η_i along −z_B for RotorSpin::kCcw (spinning
// counter-clockwise seen from above, angular velocity along +z_B) and along +z_B for kCw.
// Each rotor has its own RotorMap, so a vehicle with individually calibrated motors is
// described as easily as one with a shared map (`set_rotor_maps`); the maps are validated on
// the vehicle's [command_min, command_max] only.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/model/hummingbird.hpp"
#include "gust/model/mass_properties.hpp"
#include "gust/model/rotor_map.hpp"
#include "gust/numerics/small_linalg.hpp"

namespace gust {

enum class RotorSpin : std::uint8_t {
  kCcw,  ///< Counter-clockwise seen from above: reaction torque along −z_B.
  kCw,   ///< Clockwise seen from above: reaction torque along +z_B.
};

/// Sign of a rotor's drag reaction torque on the airframe along z_B.
constexpr int reaction_torque_sign(RotorSpin spin) noexcept {
  return spin == RotorSpin::kCcw ? -1 : 1;
}

template <typename Scalar = double, int NumRotors = 4>
struct VehicleParams {
  static_assert(NumRotors >= 4, "a multirotor needs at least 4 rotors for full wrench control");
  static constexpr int kNumRotors = NumRotors;
  /// Rotors closer than this are "coincident" [m].
  static constexpr double kMinRotorSeparation = 1e-3;

  // Default-constructed parameters are deliberately invalid (mass 0): start from a preset.
  Scalar mass = Scalar(0);                                              ///< [kg]
  Mat3<Scalar> inertia = Mat3<Scalar>::Zero();                          ///< About the CoM, body axes [kg·m²].
  Mat<Scalar, 3, NumRotors> rotor_position_B = Mat<Scalar, 3, NumRotors>::Zero();  ///< Columns r_B,i [m].
  std::array<RotorSpin, NumRotors> rotor_spin{};
  std::array<RotorMap<Scalar>, NumRotors> rotor_map{};
  Scalar command_min = Scalar(0);  ///< Lowest normalized command the mixer sends (idle).
  Scalar command_max = Scalar(1);  ///< Highest normalized command the mixer sends.
  Scalar voltage_nominal = Scalar(0);  ///< Battery voltage for hover linearizations [V].
  PwmRange<Scalar> pwm{};              ///< PWM endpoints of the ESCs.

  void set_rotor_maps(const RotorMap<Scalar>& map) { rotor_map.fill(map); }

  Scalar weight() const noexcept { return mass * Scalar(kGravity); }

  /// True when every rotor has a drag-torque model (validate() requires all or none).
  bool yaw_torque_known() const noexcept {
    for (const RotorMap<Scalar>& m : rotor_map)
      if (!m.torque_known) return false;
    return true;
  }

  /// Allocation matrix A (4 × N) mapping rotor thrusts f to [T, η_x, η_y, η_z]:
  /// rows 1ᵀ, y_iᵀ, −x_iᵀ (r_i × f_i e_z) and σ_i κ_i, with σ_i = reaction_torque_sign and
  /// κ_i = dη_i/df_i linearized at hover (f = m g / N) at the nominal voltage. Without a torque
  /// model the last row is the spin balance σ_i (Σ σ_i f_i, in N), which the mixer holds at 0.
  Mat<Scalar, 4, NumRotors> allocation_matrix() const {
    Mat<Scalar, 4, NumRotors> A;
    const Scalar f_hover = weight() / Scalar(NumRotors);
    const bool known = yaw_torque_known();
    for (int i = 0; i < NumRotors; ++i) {
      Scalar kappa = Scalar(1);
      if (known)
        rotor_map[static_cast<std::size_t>(i)].torque_for_thrust(f_hover, voltage_nominal, command_min,
                                                                  command_max, &kappa);
      A(0, i) = Scalar(1);
      A(1, i) = rotor_position_B(1, i);
      A(2, i) = -rotor_position_B(0, i);
      A(3, i) = Scalar(reaction_torque_sign(rotor_spin[static_cast<std::size_t>(i)])) * kappa;
    }
    return A;
  }

  Validation validate() const {
    Validation v("vehicle");
    validate_mass_properties(v, mass, inertia);
    v.all_finite("rotor_position_B", rotor_position_B).all_in_range("rotor_position_B", rotor_position_B, -100.0, 100.0);
    if (!v) return v;
    for (int i = 0; i < NumRotors && v.ok(); ++i) {
      for (int j = i + 1; j < NumRotors && v.ok(); ++j) {
        const double dist =
            static_cast<double>((rotor_position_B.col(i) - rotor_position_B.col(j)).norm());
        if (!(dist >= kMinRotorSeparation))
          v.fail("rotor_position_B", i) << "must not coincide with rotor " << j << " (distance " << dist
                                        << " m < " << kMinRotorSeparation << " m)";
      }
    }
    v.in_range("command_min", static_cast<double>(command_min), 0.0, 1.0)
        .in_range("command_max", static_cast<double>(command_max), 0.0, 1.0)
        .less("command_min", static_cast<double>(command_min), "command_max",
              static_cast<double>(command_max));
    // Each map need only be valid on the commands the mixer sends.
    for (int i = 0; i < NumRotors && v.ok(); ++i)
      v.merge(rotor_map[static_cast<std::size_t>(i)].validate_on(command_min, command_max, "rotor_map", i));
    for (int i = 1; i < NumRotors && v.ok(); ++i)
      if (rotor_map[static_cast<std::size_t>(i)].torque_known != rotor_map[0].torque_known)
        v.fail("rotor_map", i) << "torque_known must match rotor_map[0]: the yaw torque is known for all "
                                  "rotors or for none";
    v.merge(pwm.validate());
    v.positive("voltage_nominal", static_cast<double>(voltage_nominal));
    if (!v) return v;
    Scalar max_total_thrust = Scalar(0);
    for (int i = 0; i < NumRotors && v.ok(); ++i) {
      const RotorMap<Scalar>& m = rotor_map[static_cast<std::size_t>(i)];
      if (!m.in_voltage_range(voltage_nominal))
        v.fail("voltage_nominal") << "must lie in the valid voltage range of rotor_map[" << i << "] (["
                                  << m.voltage_min << ", " << m.voltage_max << "] V)";
      max_total_thrust += m.thrust(command_max, voltage_nominal);
    }
    if (!v) return v;
    if (!(max_total_thrust > weight()))
      v.fail("rotor_map") << "cannot hover: the rotors give at most " << max_total_thrust
                          << " N at the nominal voltage and command_max, the weight is " << weight() << " N";
    if (!v) return v;
    // Full rank, judged on the row-equilibrated matrix (the rows have different units): its
    // 4 × 4 Gram matrix has a unit diagonal, and the pivots of its LDLT factorization fall to
    // ~0 when a row is (nearly) a combination of the others.
    Mat<Scalar, 4, NumRotors> A = allocation_matrix();
    for (int r = 0; r < 4; ++r) {
      const Scalar n = A.row(r).norm();
      if (n > Scalar(0)) A.row(r) /= n;
    }
    const Mat<Scalar, 4, 4> gram = A * A.transpose();
    const Vec4<Scalar> sv = ldlt_pivots(gram);
    if (!(sv.minCoeff() > Scalar(1e-10) * sv.maxCoeff()))
      v.fail("allocation_matrix") << "must have full rank 4 (LDLT pivots of the row-scaled Gram matrix " << sv(0)
                                  << " " << sv(1) << " " << sv(2) << " " << sv(3)
                                  << "): rotors collinear, all spinning the same way, or no drag torque?";
    return v;
  }

  template <typename Other>
  VehicleParams<Other, NumRotors> cast() const {
    VehicleParams<Other, NumRotors> p;
    p.mass = static_cast<Other>(mass);
    p.inertia = inertia.template cast<Other>();
    p.rotor_position_B = rotor_position_B.template cast<Other>();
    p.rotor_spin = rotor_spin;
    for (std::size_t i = 0; i < rotor_map.size(); ++i)
      p.rotor_map[i] = rotor_map[i].template cast<Other>();
    p.command_min = static_cast<Other>(command_min);
    p.command_max = static_cast<Other>(command_max);
    p.voltage_nominal = static_cast<Other>(voltage_nominal);
    p.pwm.min_us = static_cast<Other>(pwm.min_us);
    p.pwm.max_us = static_cast<Other>(pwm.max_us);
    return p;
  }
};

/// A multirotor with N rotors on a circle of radius `arm_length` in the body x-y plane, rotor i
/// at azimuth `azimuth(i)` [rad] (counter-clockwise from +x_B seen from above) and spinning
/// `spin(i)`, all with the same rotor map: the layout behind every preset.
template <typename Scalar, int N, class Azimuth, class Spin>
VehicleParams<Scalar, N> circular_multirotor(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                             const RotorMap<Scalar>& map, Scalar voltage_nominal,
                                             Azimuth azimuth, Spin spin) {
  VehicleParams<Scalar, N> p;
  p.mass = mass;
  p.inertia = inertia;
  for (int i = 0; i < N; ++i) {
    const Scalar az = azimuth(i);
    Scalar x = arm_length * std::cos(az), y = arm_length * std::sin(az);
    // Snap the rounding residue of cos(π/2) & co. so symmetric layouts are exactly symmetric.
    const Scalar snap = Scalar(16) * std::numeric_limits<Scalar>::epsilon() * std::abs(arm_length);
    if (std::abs(x) < snap) x = Scalar(0);
    if (std::abs(y) < snap) y = Scalar(0);
    p.rotor_position_B.col(i) << x, y, Scalar(0);
    p.rotor_spin[static_cast<std::size_t>(i)] = spin(i);
  }
  p.set_rotor_maps(map);
  p.voltage_nominal = voltage_nominal;
  return p;
}

/// A regular multirotor: rotor i at azimuth `first_azimuth + i · 2π/N`, spins alternating
/// from `first_spin`.
template <typename Scalar, int N>
VehicleParams<Scalar, N> regular_multirotor(Scalar mass, Scalar arm_length,
                                            const Mat3<Scalar>& inertia,
                                            const RotorMap<Scalar>& map, Scalar voltage_nominal,
                                            Scalar first_azimuth, RotorSpin first_spin) {
  static_assert(N % 2 == 0, "alternating spins need an even number of rotors");
  const Scalar two_pi = Scalar(2) * Scalar(EIGEN_PI);
  const RotorSpin other = first_spin == RotorSpin::kCcw ? RotorSpin::kCw : RotorSpin::kCcw;
  return circular_multirotor<Scalar, N>(
      mass, arm_length, inertia, map, voltage_nominal,
      [&](int i) { return first_azimuth + two_pi * Scalar(i) / Scalar(N); },
      [&](int i) { return i % 2 == 0 ? first_spin : other; });
}

/// Quad-+: rotors 0 front (+x_B), 1 left (+y_B), 2 back, 3 right; front and back spin
/// clockwise, left and right counter-clockwise (the RotorS `hummingbird` layout).
template <typename Scalar = double>
VehicleParams<Scalar, 4> quad_plus(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                   const RotorMap<Scalar>& map, Scalar voltage_nominal) {
  return regular_multirotor<Scalar, 4>(mass, arm_length, inertia, map, voltage_nominal, Scalar(0),
                                       RotorSpin::kCw);
}

/// Quad-X: rotors 0 front-left (azimuth 45°), 1 rear-left, 2 rear-right, 3 front-right;
/// front-left and rear-right spin clockwise, rear-left and front-right counter-clockwise
/// (PX4's quad-X spin layout; PX4 numbers the motors differently). `arm_length` is the
/// distance of each rotor from the centre.
template <typename Scalar = double>
VehicleParams<Scalar, 4> quad_x(Scalar mass, Scalar arm_length, const Mat3<Scalar>& inertia,
                                const RotorMap<Scalar>& map, Scalar voltage_nominal) {
  return regular_multirotor<Scalar, 4>(mass, arm_length, inertia, map, voltage_nominal,
                                       Scalar(EIGEN_PI) / Scalar(4), RotorSpin::kCw);
}

/// Rotor map of the Hummingbird preset (docs/models.md derives every number):
/// RotorS `hummingbird`: thrust constant 8.54858e-6 N/(rad/s)², max rotor speed 838 rad/s
/// → 6.0032 N per rotor at full command, taken at the nominal 11.1 V (3S); moment constant
/// 0.016 m (η = 0.016 f). Command shape f_nom(u) = f_max (0.05 u + 0.95 u²): thrust ∝ speed²
/// with speed ∝ u, plus a 5 % linear term so df/du > 0 at u = 0 (validate() is strict).
/// Voltage: thrust ∝ V² linearized at 11.1 V (voltage_scaled_rotor_map), valid 10.5–12.6 V.
template <typename Scalar = double>
RotorMap<Scalar> hummingbird_rotor_map() {
  const Scalar k_thrust = Scalar(8.54858e-6);  // [N/(rad/s)²]
  const Scalar omega_max = Scalar(838);         // [rad/s]
  const Scalar f_max = k_thrust * omega_max * omega_max;
  const Vec3<Scalar> f_nominal(Scalar(0), Scalar(0.05) * f_max, Scalar(0.95) * f_max);
  return voltage_scaled_rotor_map<Scalar>(f_nominal, Scalar(0.016), Scalar(11.1), Scalar(10.5),
                                          Scalar(12.6));
}

/// The paper's 700 g AscTec-Hummingbird-based quadrotor (Pixhawk mini + Odroid XU4):
/// mass 0.70 kg (paper §V), RotorS `hummingbird` geometry (quad-+, arm 0.17 m, rotors 0.01 m
/// above the CoM, front/back clockwise) and body inertia diag(0.007, 0.007, 0.012) kg·m²,
/// hummingbird_rotor_map(), a 3S battery (nominal 11.1 V), commands [0, 1] ↔ 1000–2000 µs.
template <typename Scalar = double>
VehicleParams<Scalar, 4> hummingbird_700g() {
  const Mat3<Scalar> inertia =
      Vec3<Scalar>(Scalar(0.007), Scalar(0.007), Scalar(0.012)).asDiagonal();
  VehicleParams<Scalar, 4> p = quad_plus<Scalar>(Scalar(kHummingbirdMass), Scalar(0.17), inertia,
                                                 hummingbird_rotor_map<Scalar>(), Scalar(11.1));
  p.rotor_position_B.row(2).setConstant(Scalar(0.01));
  return p;
}

}  // namespace gust
