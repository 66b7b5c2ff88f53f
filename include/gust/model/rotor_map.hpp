// Per-rotor thrust and drag-torque maps from the normalized ESC command and the battery
// voltage (paper §II-B): the quadratic command map of Faessler et al. 2017 ("Differential
// flatness of quadrotor dynamics subject to rotor drag", RA-L) whose coefficients depend
// linearly on the battery voltage, plus its saturating inverse and the PWM helpers.
//
//   thrust        f(u, V) = Σ_{j=0..2} (a_j + b_j V) u^j   [N]
//   drag torque   η(u, V) = Σ_{j=0..2} (c_j + d_j V) u^j   [N·m]  (magnitude)
//
// u ∈ [0, 1] is the normalized ESC command (PWM 1000–2000 µs ↦ 0–1 by default). The map is
// defined on the domain [0, 1] × [voltage_min, voltage_max]: every evaluation clamps u and V
// into it, so nothing is ever extrapolated (an ESC clips its command; outside the calibrated
// voltage range the map is held at the nearest validated voltage, where validate() guarantees
// monotonicity). Derivatives are those of the clamped map (zero outside the domain).
#pragma once

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string_view>
#include <type_traits>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"

namespace gust {

/// The PWM pulse widths that map to command 0 and command 1.
template <typename Scalar = double>
struct PwmRange {
  Scalar min_us = Scalar(1000);  ///< Pulse width of command 0 [µs].
  Scalar max_us = Scalar(2000);  ///< Pulse width of command 1 [µs].

  Validation validate() const {
    Validation v("pwm");
    v.positive("min_us", static_cast<double>(min_us))
        .finite("max_us", static_cast<double>(max_us))
        .less("min_us", static_cast<double>(min_us), "max_us", static_cast<double>(max_us));
    return v;
  }
};

/// Normalized command of a PWM pulse width: (pwm − min) / (max − min). Not clamped, so that
/// `pwm_from_command(command_from_pwm(p)) == p`; the rotor map and the mixer clamp.
template <typename Scalar>
Scalar command_from_pwm(Scalar pwm_us, const PwmRange<Scalar>& range = PwmRange<Scalar>{}) noexcept {
  static_assert(std::is_floating_point<Scalar>::value, "use a floating-point pulse width");
  return (pwm_us - range.min_us) / (range.max_us - range.min_us);
}

/// PWM pulse width of a normalized command (inverse of command_from_pwm, not clamped).
template <typename Scalar>
Scalar pwm_from_command(Scalar command, const PwmRange<Scalar>& range = PwmRange<Scalar>{}) noexcept {
  static_assert(std::is_floating_point<Scalar>::value, "use a floating-point command");
  return range.min_us + command * (range.max_us - range.min_us);
}

/// Result of the inverse map: a command in [0, 1] (never NaN) and what happened.
template <typename Scalar>
struct RotorCommand {
  Scalar command = Scalar(0);
  Status status = Status::kOk;  ///< kOk, kSaturated (clipped to [0, 1]) or kNanInput.
};

template <typename Scalar = double>
struct RotorMap {
  static_assert(std::is_floating_point<Scalar>::value, "RotorMap needs a floating-point Scalar");

  Vec3<Scalar> a = Vec3<Scalar>::Zero();  ///< Thrust, voltage-independent part [N].
  Vec3<Scalar> b = Vec3<Scalar>::Zero();  ///< Thrust, per volt [N/V].
  Vec3<Scalar> c = Vec3<Scalar>::Zero();  ///< Drag torque, voltage-independent part [N·m].
  Vec3<Scalar> d = Vec3<Scalar>::Zero();  ///< Drag torque, per volt [N·m/V].
  Scalar voltage_min = Scalar(0);         ///< Lowest voltage the map is valid for [V].
  Scalar voltage_max = Scalar(0);         ///< Highest voltage the map is valid for [V].

  /// Checks: finite coefficients; 0 < voltage_min <= voltage_max; thrust strictly increasing
  /// in u on [0, 1] for every V in the range; thrust at u = 1 positive and drag torque at u = 1
  /// non-negative over the range. df/du = (a1 + b1 V) + 2 (a2 + b2 V) u is bilinear in (u, V),
  /// so its minimum over the rectangle is at a corner: checking the four corners is exact.
  /// `prefix` names the map in the messages (e.g. "rotor_map[2]" inside a vehicle).
  Validation validate(std::string_view prefix = "rotor_map", int index = -1) const {
    Validation v = index >= 0 ? Validation(prefix, index) : Validation(prefix);
    v.all_finite("a", a).all_finite("b", b).all_finite("c", c).all_finite("d", d);
    v.positive("voltage_min", static_cast<double>(voltage_min))
        .finite("voltage_max", static_cast<double>(voltage_max));
    if (!v) return v;
    if (!(voltage_min <= voltage_max)) {
      v.fail("voltage_max") << "must be >= voltage_min (got " << voltage_max << " < " << voltage_min << ")";
      return v;
    }
    for (const Scalar V : {voltage_min, voltage_max}) {
      for (const Scalar u : {Scalar(0), Scalar(1)}) {
        const Scalar slope = slope_at(thrust_coefficients(V), u);
        if (!(slope > Scalar(0))) {
          v.fail("thrust") << "must be strictly increasing in the command on [0, 1] (dthrust/du = " << slope
                           << " at u = " << u << ", V = " << V << ")";
          return v;
        }
      }
      if (!(max_thrust(V) > Scalar(0))) {
        v.fail("thrust") << "must be > 0 at full command (got " << max_thrust(V) << " N at V = " << V << ")";
        return v;
      }
      if (!(torque(Scalar(1), V) >= Scalar(0))) {
        v.fail("torque") << "must be >= 0 at full command (got " << torque(Scalar(1), V) << " N·m at V = " << V
                         << ")";
        return v;
      }
    }
    return v;
  }

  Scalar clamp_voltage(Scalar voltage) const noexcept {
    return clamp(voltage, voltage_min, voltage_max);
  }
  static Scalar clamp_command(Scalar command) noexcept {
    return clamp(command, Scalar(0), Scalar(1));
  }
  bool in_voltage_range(Scalar voltage) const noexcept {
    return voltage >= voltage_min && voltage <= voltage_max;
  }

  /// Polynomial coefficients in u of the thrust at (clamped) voltage V: p_j = a_j + b_j V.
  Vec3<Scalar> thrust_coefficients(Scalar voltage) const noexcept {
    return a + b * clamp_voltage(voltage);
  }
  /// Polynomial coefficients in u of the drag torque at (clamped) voltage V.
  Vec3<Scalar> torque_coefficients(Scalar voltage) const noexcept {
    return c + d * clamp_voltage(voltage);
  }

  Scalar thrust(Scalar command, Scalar voltage) const noexcept {
    return horner(thrust_coefficients(voltage), clamp_command(command));
  }
  Scalar torque(Scalar command, Scalar voltage) const noexcept {
    return horner(torque_coefficients(voltage), clamp_command(command));
  }
  Scalar min_thrust(Scalar voltage) const noexcept { return thrust(Scalar(0), voltage); }
  Scalar max_thrust(Scalar voltage) const noexcept { return thrust(Scalar(1), voltage); }

  Scalar dthrust_du(Scalar command, Scalar voltage) const noexcept {
    if (!(command >= Scalar(0) && command <= Scalar(1))) return Scalar(0);
    return slope_at(thrust_coefficients(voltage), command);
  }
  Scalar dtorque_du(Scalar command, Scalar voltage) const noexcept {
    if (!(command >= Scalar(0) && command <= Scalar(1))) return Scalar(0);
    return slope_at(torque_coefficients(voltage), command);
  }
  Scalar dthrust_dV(Scalar command, Scalar voltage) const noexcept {
    if (!in_voltage_range(voltage)) return Scalar(0);
    return horner(b, clamp_command(command));
  }
  Scalar dtorque_dV(Scalar command, Scalar voltage) const noexcept {
    if (!in_voltage_range(voltage)) return Scalar(0);
    return horner(d, clamp_command(command));
  }

  /// Inverse map: the command giving thrust `thrust_N` at voltage V. Clipped to [0, 1] with
  /// kSaturated when the thrust is outside [f(0, V), f(1, V)]; kNanInput (command 0) for a
  /// NaN/Inf input. Requires a valid map (validate()); the output is never NaN.
  ///
  /// Root of p2 u² + p1 u + (p0 − f) = 0 on the increasing branch. Written as
  /// u = 2 (f − p0) / (p1 + sqrt(p1² − 4 p2 (p0 − f))), which has no cancellation (p1 > 0
  /// because the map increases at u = 0) and stays exact as p2 → 0 (near-linear maps),
  /// where the textbook (−p1 + sqrt(...)) / (2 p2) loses every digit. One Newton step polishes.
  RotorCommand<Scalar> command_for_thrust(Scalar thrust_N, Scalar voltage) const noexcept {
    using std::sqrt;
    if (!is_finite(thrust_N) || !is_finite(voltage)) return {Scalar(0), Status::kNanInput};
    const Vec3<Scalar> p = thrust_coefficients(voltage);
    const Scalar f_lo = horner(p, Scalar(0));  // the forward map's own rounding, so that
    const Scalar f_hi = horner(p, Scalar(1));  // thrust(1, V) inverts to 1 with kOk
    if (!(thrust_N > f_lo)) return {Scalar(0), thrust_N < f_lo ? Status::kSaturated : Status::kOk};
    if (!(thrust_N < f_hi)) return {Scalar(1), thrust_N > f_hi ? Status::kSaturated : Status::kOk};
    const Scalar rhs = thrust_N - p(0);  // > 0
    Scalar disc = p(1) * p(1) + Scalar(4) * p(2) * rhs;
    if (disc < Scalar(0)) disc = Scalar(0);
    const Scalar denom = p(1) + sqrt(disc);
    Scalar u = denom > Scalar(0) ? Scalar(2) * rhs / denom : bisect(p, thrust_N);
    if (!is_finite(u)) u = bisect(p, thrust_N);
    const Scalar slope = slope_at(p, u);
    if (slope > Scalar(0)) u -= (horner(p, u) - thrust_N) / slope;
    return {clamp_command(u), Status::kOk};
  }

  /// Drag torque produced when the rotor delivers thrust `thrust_N` at voltage V (through the
  /// inverse map), and optionally dη/df there (0 where the command saturates). Used by the
  /// mixer, whose yaw torque is a nonlinear function of the rotor thrusts.
  Scalar torque_for_thrust(Scalar thrust_N, Scalar voltage,
                           Scalar* dtorque_dthrust = nullptr) const noexcept {
    const RotorCommand<Scalar> cmd = command_for_thrust(thrust_N, voltage);
    if (dtorque_dthrust != nullptr) {
      const Scalar slope = slope_at(thrust_coefficients(voltage), cmd.command);
      const bool inside = cmd.status == Status::kOk && slope > Scalar(0);
      *dtorque_dthrust =
          inside ? slope_at(torque_coefficients(voltage), cmd.command) / slope : Scalar(0);
    }
    return torque(cmd.command, voltage);
  }

  template <typename Other>
  RotorMap<Other> cast() const {
    RotorMap<Other> m;
    m.a = a.template cast<Other>();
    m.b = b.template cast<Other>();
    m.c = c.template cast<Other>();
    m.d = d.template cast<Other>();
    m.voltage_min = static_cast<Other>(voltage_min);
    m.voltage_max = static_cast<Other>(voltage_max);
    return m;
  }

 private:
  static Scalar horner(const Vec3<Scalar>& p, Scalar u) noexcept {
    return p(0) + u * (p(1) + u * p(2));
  }
  static Scalar slope_at(const Vec3<Scalar>& p, Scalar u) noexcept {
    return p(1) + Scalar(2) * p(2) * u;
  }
  // Fallback for maps that were not validated (the closed form needs p1 > 0).
  static Scalar bisect(const Vec3<Scalar>& p, Scalar thrust_N) noexcept {
    Scalar lo = Scalar(0), hi = Scalar(1);
    for (int i = 0; i < std::numeric_limits<Scalar>::digits; ++i) {
      const Scalar mid = Scalar(0.5) * (lo + hi);
      (horner(p, mid) < thrust_N ? lo : hi) = mid;
    }
    return Scalar(0.5) * (lo + hi);
  }
};

/// A rotor map built from the thrust polynomial at a nominal voltage, assuming thrust scales
/// with V² (open-loop ESC: rotor speed ∝ duty · V, thrust ∝ speed²), linearized about
/// V_nominal so that it fits the paper's linear-in-V coefficients:
///   f(u, V) ≈ f_nom(u) · (2 V / V_nominal − 1),   η(u, V) = κ f(u, V).
/// Over a 3S battery (10.5–12.6 V about 11.1 V) the linearization is within 1.5 % of V².
/// `thrust_at_nominal` holds the coefficients of f_nom(u) = p0 + p1 u + p2 u² [N];
/// `torque_per_thrust` is κ [m] (drag torque / thrust, e.g. RotorS' moment_constant).
template <typename Scalar = double>
RotorMap<Scalar> voltage_scaled_rotor_map(const Vec3<Scalar>& thrust_at_nominal,
                                          Scalar torque_per_thrust, Scalar voltage_nominal,
                                          Scalar voltage_min, Scalar voltage_max) {
  RotorMap<Scalar> m;
  m.a = -thrust_at_nominal;
  m.b = (Scalar(2) / voltage_nominal) * thrust_at_nominal;
  m.c = torque_per_thrust * m.a;
  m.d = torque_per_thrust * m.b;
  m.voltage_min = voltage_min;
  m.voltage_max = voltage_max;
  return m;
}

}  // namespace gust
