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
// voltage range the map is held at the nearest validated voltage). Derivatives are those of
// the clamped map (zero outside the domain). A map need only be monotone on the commands it
// is used on: `validate_on(u_lo, u_hi)` checks that range (a vehicle passes its
// [command_min, command_max]), `validate()` the whole [0, 1]. The drag torque may be unknown
// (`torque_known = false`): the torque accessors then return NaN.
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
  /// False: the propeller drag torque is unknown (no torque model; c and d are ignored and
  /// may hold anything finite or not). Then torque(), dtorque_du(), dtorque_dV(),
  /// torque_coefficients() and torque_for_thrust() return NaN, validation skips the torque,
  /// and a vehicle's mixer reports its yaw torque as unknown (gust/model/mixer.hpp).
  bool torque_known = true;

  /// This map with the drag torque marked unknown (c = d = 0, torque_known = false).
  RotorMap without_torque() const {
    RotorMap m = *this;
    m.c.setZero();
    m.d.setZero();
    m.torque_known = false;
    return m;
  }

  /// validate_on(0, 1): the map as used on the whole command range.
  Validation validate(std::string_view prefix = "rotor_map", int index = -1) const {
    return validate_on(Scalar(0), Scalar(1), prefix, index);
  }

  /// Checks, for a map used on commands [u_lo, u_hi] ⊆ [0, 1]: finite coefficients (c, d only
  /// with a torque model); 0 < voltage_min <= voltage_max; thrust strictly increasing in u on
  /// [u_lo, u_hi] × [V_min, V_max], and > 0 at u_hi; drag torque (when known) >= 0 on the same
  /// rectangle. df/du = (a1 + b1 V) + 2 (a2 + b2 V) u is bilinear in (u, V), so its minimum over
  /// the rectangle is at a corner: the four corners are exact. η is linear in V and quadratic
  /// in u: its minimum is at V_min or V_max, at u_lo, u_hi or the vertex of the parabola.
  /// `prefix` names the map in the messages (e.g. "rotor_map[2]" inside a vehicle).
  Validation validate_on(Scalar u_lo, Scalar u_hi, std::string_view prefix = "rotor_map", int index = -1) const {
    Validation v = index >= 0 ? Validation(prefix, index) : Validation(prefix);
    v.all_finite("a", a).all_finite("b", b);
    v.positive("voltage_min", static_cast<double>(voltage_min))
        .finite("voltage_max", static_cast<double>(voltage_max));
    if (!v) return v;
    if (!(voltage_min <= voltage_max)) {
      v.fail("voltage_max") << "must be >= voltage_min (got " << voltage_max << " < " << voltage_min << ")";
      return v;
    }
    if (!(u_lo >= Scalar(0) && u_lo < u_hi && u_hi <= Scalar(1))) {
      v.fail("command_range") << "must satisfy 0 <= min < max <= 1 (got [" << u_lo << ", " << u_hi << "])";
      return v;
    }
    for (const Scalar V : {voltage_min, voltage_max}) {
      for (const Scalar u : {u_lo, u_hi}) {
        const Scalar slope = slope_at(thrust_coefficients(V), u);
        if (!(slope > Scalar(0))) {
          v.fail("thrust") << "must be strictly increasing in the command on [" << u_lo << ", " << u_hi
                           << "] (dthrust/du = " << slope << " at u = " << u << ", V = " << V << ")";
          return v;
        }
      }
      if (!(thrust(u_hi, V) > Scalar(0))) {
        v.fail("thrust") << "must be > 0 at full command (got " << thrust(u_hi, V) << " N at u = " << u_hi
                         << ", V = " << V << ")";
        return v;
      }
    }
    v.merge(validate_torque_on(u_lo, u_hi, "", -1));
    return v;
  }

  /// The drag-torque part of validate_on (nothing to check without a torque model): finite
  /// c, d and η >= 0 on [u_lo, u_hi] × [V_min, V_max]. Assumes a valid voltage and command range.
  Validation validate_torque_on(Scalar u_lo, Scalar u_hi, std::string_view prefix = "rotor_map",
                                int index = -1) const {
    Validation v = index >= 0 ? Validation(prefix, index) : Validation(prefix);
    if (!torque_known) return v;
    v.all_finite("c", c).all_finite("d", d);
    if (!v) return v;
    for (const Scalar V : {voltage_min, voltage_max}) {
      // A value below zero by no more than the rounding of its evaluation is zero: an exact fit
      // of a torque that vanishes at idle must not fail on its last bit.
      const Vec3<Scalar> q = torque_coefficients(V);
      const Scalar rounding = Scalar(64) * std::numeric_limits<Scalar>::epsilon() * q.cwiseAbs().sum();
      if (!(torque(u_hi, V) >= -rounding)) {
        v.fail("torque") << "must be >= 0 at full command (got " << torque(u_hi, V) << " N·m at u = " << u_hi
                         << ", V = " << V << ")";
        return v;
      }
      Scalar u_min = u_lo;
      if (q(2) > Scalar(0)) u_min = clamp(-q(1) / (Scalar(2) * q(2)), u_lo, u_hi);  // vertex
      for (const Scalar u : {u_lo, u_min}) {
        if (!(torque(u, V) >= -rounding)) {
          v.fail("torque") << "must be >= 0 on the command range [" << u_lo << ", " << u_hi << "] (got "
                           << torque(u, V) << " N·m at u = " << u << ", V = " << V << ")";
          return v;
        }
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
  /// Polynomial coefficients in u of the drag torque at (clamped) voltage V (NaN when unknown).
  Vec3<Scalar> torque_coefficients(Scalar voltage) const noexcept {
    if (!torque_known) return Vec3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
    return c + d * clamp_voltage(voltage);
  }

  Scalar thrust(Scalar command, Scalar voltage) const noexcept {
    return horner(thrust_coefficients(voltage), clamp_command(command));
  }
  /// Drag torque magnitude [N·m]; NaN when the torque is unknown.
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
    if (!torque_known) return std::numeric_limits<Scalar>::quiet_NaN();
    if (!(command >= Scalar(0) && command <= Scalar(1))) return Scalar(0);
    return slope_at(torque_coefficients(voltage), command);
  }
  Scalar dthrust_dV(Scalar command, Scalar voltage) const noexcept {
    if (!in_voltage_range(voltage)) return Scalar(0);
    return horner(b, clamp_command(command));
  }
  Scalar dtorque_dV(Scalar command, Scalar voltage) const noexcept {
    if (!torque_known) return std::numeric_limits<Scalar>::quiet_NaN();
    if (!in_voltage_range(voltage)) return Scalar(0);
    return horner(d, clamp_command(command));
  }

  /// Inverse map: the command giving thrust `thrust_N` at voltage V, for a map valid on
  /// [0, 1] (validate()). See the ranged overload.
  RotorCommand<Scalar> command_for_thrust(Scalar thrust_N, Scalar voltage) const noexcept {
    return command_for_thrust(thrust_N, voltage, Scalar(0), Scalar(1));
  }

  /// Inverse map on commands [u_lo, u_hi], where a valid map (validate_on(u_lo, u_hi)) is
  /// increasing: clipped to the range with kSaturated when the thrust is outside
  /// [f(u_lo, V), f(u_hi, V)]; kNanInput (command u_lo) for a NaN/Inf thrust or voltage;
  /// kInvalidArgument (command u_lo, or 0) for a range outside 0 <= u_lo <= u_hi <= 1. The
  /// output is never NaN.
  ///
  /// With q_j the coefficients of f about u_lo (q0 = f(u_lo), q1 = df/du(u_lo) > 0, q2 = p2),
  /// the root on the increasing branch is u_lo + δ, δ = 2 (f − q0) / (q1 + sqrt(q1² + 4 q2 (f − q0))):
  /// no cancellation (q1 > 0, f − q0 > 0), and exact as q2 → 0 (near-linear maps), where the
  /// textbook (−q1 + sqrt(...)) / (2 q2) loses every digit. One Newton step polishes.
  RotorCommand<Scalar> command_for_thrust(Scalar thrust_N, Scalar voltage, Scalar u_lo,
                                          Scalar u_hi) const noexcept {
    if (!(u_lo >= Scalar(0) && u_lo <= u_hi && u_hi <= Scalar(1)))
      return {u_lo >= Scalar(0) && u_lo <= Scalar(1) ? u_lo : Scalar(0), Status::kInvalidArgument};
    if (!is_finite(thrust_N) || !is_finite(voltage)) return {u_lo, Status::kNanInput};
    return invert(thrust_coefficients(voltage), thrust_N, u_lo, u_hi);
  }

  /// The map's polynomials at one (clamped) voltage, for loops that evaluate many commands at
  /// the same voltage (the mixer): the same arithmetic as the two-argument members, without
  /// recomputing the coefficients each time.
  struct AtVoltage {
    Vec3<Scalar> p;  ///< Thrust coefficients in u.
    Vec3<Scalar> q;  ///< Drag-torque coefficients in u (NaN without a torque model).
    bool torque_known = true;

    Scalar thrust(Scalar command) const noexcept { return horner(p, clamp_command(command)); }
    Scalar torque(Scalar command) const noexcept { return horner(q, clamp_command(command)); }
    Scalar dthrust_du(Scalar command) const noexcept {
      if (!(command >= Scalar(0) && command <= Scalar(1))) return Scalar(0);
      return slope_at(p, command);
    }
    Scalar dtorque_du(Scalar command) const noexcept {
      if (!torque_known) return std::numeric_limits<Scalar>::quiet_NaN();
      if (!(command >= Scalar(0) && command <= Scalar(1))) return Scalar(0);
      return slope_at(q, command);
    }
    /// command_for_thrust on [u_lo, u_hi], a range the caller has validated.
    RotorCommand<Scalar> command_for_thrust(Scalar thrust_N, Scalar u_lo, Scalar u_hi) const noexcept {
      if (!is_finite(thrust_N)) return {u_lo, Status::kNanInput};
      return invert(p, thrust_N, u_lo, u_hi);
    }
  };
  AtVoltage at_voltage(Scalar voltage) const noexcept {
    return AtVoltage{thrust_coefficients(voltage), torque_coefficients(voltage), torque_known};
  }

  /// Drag torque produced when the rotor delivers thrust `thrust_N` at voltage V (through the
  /// inverse map on [0, 1]), and optionally dη/df there (0 where the command saturates). Used
  /// by the mixer, whose yaw torque is a nonlinear function of the rotor thrusts. NaN (and
  /// dη/df NaN) when the torque is unknown.
  Scalar torque_for_thrust(Scalar thrust_N, Scalar voltage,
                           Scalar* dtorque_dthrust = nullptr) const noexcept {
    return torque_for_thrust(thrust_N, voltage, Scalar(0), Scalar(1), dtorque_dthrust);
  }

  /// The same through the inverse map on commands [u_lo, u_hi].
  Scalar torque_for_thrust(Scalar thrust_N, Scalar voltage, Scalar u_lo, Scalar u_hi,
                           Scalar* dtorque_dthrust = nullptr) const noexcept {
    const RotorCommand<Scalar> cmd = command_for_thrust(thrust_N, voltage, u_lo, u_hi);
    if (dtorque_dthrust != nullptr) {
      const Scalar slope = slope_at(thrust_coefficients(voltage), cmd.command);
      const bool inside = cmd.status == Status::kOk && slope > Scalar(0);
      if (!torque_known)
        *dtorque_dthrust = std::numeric_limits<Scalar>::quiet_NaN();
      else
        *dtorque_dthrust = inside ? slope_at(torque_coefficients(voltage), cmd.command) / slope : Scalar(0);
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
    m.torque_known = torque_known;
    return m;
  }

 private:
  static Scalar horner(const Vec3<Scalar>& p, Scalar u) noexcept {
    return p(0) + u * (p(1) + u * p(2));
  }
  static Scalar slope_at(const Vec3<Scalar>& p, Scalar u) noexcept {
    return p(1) + Scalar(2) * p(2) * u;
  }
  // The inverse of the header comment of command_for_thrust, on thrust coefficients p.
  static RotorCommand<Scalar> invert(const Vec3<Scalar>& p, Scalar thrust_N, Scalar u_lo, Scalar u_hi) noexcept {
    using std::sqrt;
    const Scalar f_lo = horner(p, u_lo);  // the forward map's own rounding, so that
    const Scalar f_hi = horner(p, u_hi);  // thrust(u_hi, V) inverts to u_hi with kOk
    if (!(thrust_N > f_lo)) return {u_lo, thrust_N < f_lo ? Status::kSaturated : Status::kOk};
    if (!(thrust_N < f_hi)) return {u_hi, thrust_N > f_hi ? Status::kSaturated : Status::kOk};
    const Scalar q1 = slope_at(p, u_lo);
    const Scalar rhs = thrust_N - f_lo;  // > 0
    Scalar disc = q1 * q1 + Scalar(4) * p(2) * rhs;
    if (disc < Scalar(0)) disc = Scalar(0);
    const Scalar denom = q1 + sqrt(disc);
    Scalar u = denom > Scalar(0) ? u_lo + Scalar(2) * rhs / denom : bisect(p, thrust_N, u_lo, u_hi);
    if (!is_finite(u)) u = bisect(p, thrust_N, u_lo, u_hi);
    const Scalar slope = slope_at(p, u);
    if (slope > Scalar(0)) u -= (horner(p, u) - thrust_N) / slope;
    return {clamp(u, u_lo, u_hi), Status::kOk};
  }
  // Fallback for maps that were not validated (the closed form needs df/du(u_lo) > 0).
  static Scalar bisect(const Vec3<Scalar>& p, Scalar thrust_N, Scalar u_lo, Scalar u_hi) noexcept {
    Scalar lo = u_lo, hi = u_hi;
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
