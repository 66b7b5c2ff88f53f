// PID position controller with disturbance feed-forward, paper §IV-C, eq. (3):
//   a_des,i = k_p,i e_p,i + k_d,i e_v,i + k_i,i ∫ e_p,i dt − f̂_ext,i / m      (i ∈ {x, y, z})
// with e_p = p_ref − p, e_v = v_ref − v, plus the reference acceleration feed-forward a_ref of
// the guidance (switchable), then a_des → thrust + attitude (AccelerationToAttitude, which adds
// the gravity compensation −g and applies the tilt and thrust limits).
//
// Anti-windup, both of the usual kinds:
//   • clamping: |k_i,i ∫e_i| ≤ integral_limit,i (the integral's acceleration contribution);
//   • conditional integration: while the setpoint is saturated, axis i does not integrate when
//     its error would push the integral further in the direction the limit cut away
//     (sign(e_p,i) = sign(a_des,i − a_achieved,i)).
// Large errors (Config::integration_band) integrate the error clamped to the band, and not at
// all while the vehicle closes in faster than the PD asks for at the band's edge: a steady
// offset beyond the band (a wind above k_p·band·m, an integral charged before a release) is
// still integrated away, while a set-point step, which closes in fast, does not charge it.
// The output of a step uses the integral accumulated up to the previous step; the step's own
// error is integrated afterwards (if allowed), so the decision uses this step's saturation.
//
// Disturbance feed-forward: −f̂_ext/m from ControllerInput::disturbance, only when the estimate
// is `valid` and the feature is switched on. Bad input (NaN/Inf in the state, the reference or a
// disturbance that would be used; no reference) gives kNanInput/kInvalidArgument and a level
// hover at thrust m·g and the last good yaw; the integrator is left untouched.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

#include "gust/control/acceleration_to_attitude.hpp"
#include "gust/control/controller.hpp"
#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/geometry/euler.hpp"

namespace gust {

template <typename Scalar = double>
class PidPositionController final : public PositionController<Scalar> {
 public:
  using SetpointConfig = typename AccelerationToAttitude<Scalar>::Config;

  /// Default tuning for the paper's 700 g quadrotor: the 1 m step criterion of docs/control.md,
  /// "Tunings" (overdamped — overshoot ≤ 1.5 % — with the shortest 10–90 % rise time, on the
  /// simulator's position_step_x/z behind its PX4-style attitude loop), where the figures are.
  struct Config {
    Vec3<Scalar> kp = Vec3<Scalar>(Scalar(8.0), Scalar(8.0), Scalar(24.0));    ///< [1/s²]
    Vec3<Scalar> kd = Vec3<Scalar>(Scalar(5.0), Scalar(5.0), Scalar(8.0));     ///< [1/s]
    /// Vertically, k_i places the third pole with the PD's: s³ + k_d s² + k_p s + k_i =
    /// (s + 4)(s² + 4s + 8), a real pole at −4 s⁻¹ and a pair at ζ = 1/√2, so the integrator
    /// takes up a vertical force (ground effect, a payload) within about a second, as the
    /// paper's table flight shows (docs/control.md, "Tunings").
    Vec3<Scalar> ki = Vec3<Scalar>(Scalar(2.0), Scalar(2.0), Scalar(32.0));    ///< [1/s³]
    /// Max |k_i ∫e| per axis [m/s²] (≈ 0.2 g sideways, 0.4 g vertically).
    Vec3<Scalar> integral_limit = Vec3<Scalar>(Scalar(2.0), Scalar(2.0), Scalar(4.0));
    /// Position-error saturation for large set-point changes: the P term uses e_p,i clamped to
    /// ±max_approach_speed_i · k_d,i / k_p,i, so that k_p e_p + k_d e_v = k_d (v_ref + (k_p/k_d) e_p
    /// − v) asks for an approach speed of at most max_approach_speed_i (PX4's cascaded position →
    /// velocity form behaves the same). Small errors see eq. (3) unchanged; large steps stay in
    /// the linear range instead of riding the tilt limit, which is what makes them overdamped.
    /// An axis with k_d,i = 0 has no velocity term whose approach speed the clamp could set (the
    /// clamp would be 0 and remove the P action): there the cap is off.
    Vec3<Scalar> max_approach_speed = Vec3<Scalar>(Scalar(1.5), Scalar(1.5), Scalar(2.5));  ///< [m/s]
    /// Conditional integration by error magnitude ("integral separation"): within |e_p,i| ≤
    /// band_i [m] an axis integrates e_p,i; beyond it, e_p,i clamped to ±band_i, and only while
    /// the vehicle does not close in faster than (k_p,i/k_d,i)·band_i (the speed the PD asks for
    /// at the band's edge). Large set-point changes then do not charge the integrator, so a
    /// stronger k_i no longer costs step-response overshoot, and a steady offset beyond the
    /// band is still removed.
    Vec3<Scalar> integration_band = Vec3<Scalar>(Scalar(0.1), Scalar(0.1), Scalar(0.1));  ///< [m]
    bool disturbance_feedforward = true;   ///< subtract f̂_ext/m when the estimate is valid
    bool acceleration_feedforward = true;  ///< add the reference acceleration a_ref
    Scalar max_dt = Scalar(0.1);           ///< larger (or negative, NaN) dt: no integration, kInvalidDt
    SetpointConfig setpoint{};             ///< mass, tilt and thrust limits

    Validation validate() const {
      Validation v("pid");
      // Gains of 1e6 are already far beyond any attitude loop's bandwidth; the band and the
      // approach cap may be ∞ (eq. (3) exactly), so they have no upper bound.
      v.all_in_range("kp", kp, 0.0, 1e6);
      v.all_in_range("kd", kd, 0.0, 1e6);
      v.all_in_range("ki", ki, 0.0, 1e6);
      v.all_in_range("integral_limit", integral_limit, 0.0, 1e4);
      v.require((integration_band.array() > Scalar(0)).all(), "integration_band", "must be > 0");
      v.require((max_approach_speed.array() > Scalar(0)).all(), "max_approach_speed", "must be > 0");
      v.in_range("max_dt", static_cast<double>(max_dt), 1e-6, 10.0);
      v.merge(setpoint.validate());
      return v;
    }
  };

  /// The terms of the last successful step (for logs and tests), all in world frame [m/s²]
  /// except the errors.
  struct Terms {
    Vec3<Scalar> e_p = Vec3<Scalar>::Zero();         ///< p_ref − p [m]
    Vec3<Scalar> e_v = Vec3<Scalar>::Zero();         ///< v_ref − v [m/s]
    Vec3<Scalar> p = Vec3<Scalar>::Zero();           ///< k_p ∘ e_p
    Vec3<Scalar> i = Vec3<Scalar>::Zero();           ///< k_i ∘ ∫e_p (as used in this step)
    Vec3<Scalar> d = Vec3<Scalar>::Zero();           ///< k_d ∘ e_v
    Vec3<Scalar> ff_reference = Vec3<Scalar>::Zero();    ///< a_ref
    Vec3<Scalar> ff_disturbance = Vec3<Scalar>::Zero();  ///< −f̂_ext / m
    Vec3<Scalar> a_des = Vec3<Scalar>::Zero();       ///< sum of the above
    Vec3<Scalar> a_achieved = Vec3<Scalar>::Zero();  ///< what the limited setpoint produces
    bool integrated[3] = {false, false, false};      ///< which axes integrated this step
  };

  PidPositionController() : PidPositionController(Config{}) {}
  /// Never throws: with an invalid config, configured() is false and compute() returns
  /// kInvalidConfig with a level, zero-thrust setpoint; validation() names the bad field.
  explicit PidPositionController(const Config& config)
      : cfg_(config), configured_(config.validate().ok()), a2att_(cfg_.setpoint) {}

  bool configured() const noexcept { return configured_; }
  Validation validation() const { return cfg_.validate(); }

  const Config& config() const noexcept { return cfg_; }
  const Terms& terms() const noexcept { return terms_; }
  /// ∫e_p dt [m·s].
  const Vec3<Scalar>& integral() const noexcept { return integral_; }
  Scalar mass() const noexcept { return cfg_.setpoint.mass; }

  /// Switches the disturbance feed-forward (e.g. for A/B flights); no other state changes.
  void set_disturbance_feedforward(bool on) noexcept { cfg_.disturbance_feedforward = on; }

  Status compute(const ControllerInput<Scalar>& in, AttitudeThrustSetpoint<Scalar>* out) noexcept override {
    if (out == nullptr) return Status::kInvalidArgument;
    if (!configured_) {
      *out = AttitudeThrustSetpoint<Scalar>{};
      return Status::kInvalidConfig;
    }
    if (in.reference == nullptr) return safe_hover(Status::kInvalidArgument, out);
    const PositionReference<Scalar> ref = in.reference->reference_at(Scalar(0));
    const RigidBodyState<Scalar>& x = in.state;
    const bool use_dist = cfg_.disturbance_feedforward && in.disturbance.valid;
    if (!all_finite(x.p_W) || !all_finite(x.v_W) || !all_finite(x.q_W_B.coeffs()) ||
        !all_finite(x.omega_B) || !all_finite(ref.p_W) || !all_finite(ref.v_W) ||
        !all_finite(ref.a_W) || !is_finite(ref.yaw) || !is_finite(ref.yaw_rate) ||
        (use_dist && !all_finite(in.disturbance.force_W))) {
      if (all_finite(x.q_W_B.coeffs()) && !have_yaw_ && x.q_W_B.norm() > Scalar(0.5)) {
        last_yaw_ = euler_from_quaternion(x.q_W_B)(2);  // never had a reference: hold the heading
        have_yaw_ = true;
      }
      return safe_hover(Status::kNanInput, out);
    }
    last_yaw_ = ref.yaw;
    have_yaw_ = true;

    Status status = Status::kOk;
    const bool dt_ok = is_finite(in.dt) && in.dt >= Scalar(0) && in.dt <= cfg_.max_dt;
    if (!dt_ok) status = Status::kInvalidDt;

    Terms& t = terms_;
    t.e_p = ref.p_W - x.p_W;
    t.e_v = ref.v_W - x.v_W;
    // Finite inputs whose difference overflows are as unusable as NaN ones.
    if (!all_finite(t.e_p) || !all_finite(t.e_v)) return safe_hover(Status::kNanInput, out);
    for (int i = 0; i < 3; ++i) {
      const Scalar lim = cfg_.kp(i) > Scalar(0) && cfg_.kd(i) > Scalar(0)
                             ? cfg_.max_approach_speed(i) * cfg_.kd(i) / cfg_.kp(i)
                             : std::numeric_limits<Scalar>::infinity();
      t.p(i) = cfg_.kp(i) * clamp(t.e_p(i), -lim, lim);
    }
    t.d = cfg_.kd.cwiseProduct(t.e_v);
    t.i = cfg_.ki.cwiseProduct(integral_);
    t.ff_reference = cfg_.acceleration_feedforward ? ref.a_W : Vec3<Scalar>::Zero();
    t.ff_disturbance = use_dist ? Vec3<Scalar>(-in.disturbance.force_W / mass()) : Vec3<Scalar>::Zero();
    t.a_des = t.p + t.d + t.i + t.ff_reference + t.ff_disturbance;

    const Status s_att = a2att_.compute(t.a_des, ref.yaw, out, &t.a_achieved);
    // Finite inputs whose demand overflowed: the conversion already gave the level hover at
    // this (good) yaw; do not integrate such a step either.
    if (s_att == Status::kNanInput) return s_att;
    out->yaw_rate = ref.yaw_rate;
    const bool saturated = s_att == Status::kSaturated;
    status = worst(status, s_att);

    // Integrate this step's error for the next one (conditional integration + clamp).
    for (int i = 0; i < 3; ++i) {
      t.integrated[i] = false;
      if (!dt_ok || in.dt == Scalar(0) || cfg_.ki(i) == Scalar(0)) continue;
      const Scalar band = cfg_.integration_band(i);
      if (std::abs(t.e_p(i)) > band) {
        // Beyond the band: not while closing in faster than the PD's speed at the band's edge
        // (d e_p/dt = e_v; with k_d = 0 there is no such speed and the clamped error is used).
        const Scalar closing = t.e_p(i) > Scalar(0) ? -t.e_v(i) : t.e_v(i);
        if (cfg_.kd(i) > Scalar(0) && closing > cfg_.kp(i) / cfg_.kd(i) * band) continue;
      }
      const Scalar e = clamp(t.e_p(i), -band, band);
      const Scalar cut = t.a_des(i) - t.a_achieved(i);  // demand the limits removed
      const Scalar tol = Scalar(1e-4) * (Scalar(1) + std::abs(t.a_des(i)));
      if (saturated && std::abs(cut) > tol && (e > Scalar(0)) == (cut > Scalar(0))) continue;
      const Scalar lim = cfg_.integral_limit(i) / cfg_.ki(i);
      integral_(i) = clamp(integral_(i) + e * in.dt, -lim, lim);
      t.integrated[i] = true;
    }
    return status;
  }

  void reset() noexcept override {
    integral_.setZero();
    terms_ = Terms{};
  }

  const char* name() const noexcept override { return "pid"; }

 private:
  Status safe_hover(Status why, AttitudeThrustSetpoint<Scalar>* out) const noexcept {
    *out = a2att_.hover_setpoint(have_yaw_ ? last_yaw_ : Scalar(0));
    return why;
  }

  Config cfg_;
  bool configured_ = false;
  AccelerationToAttitude<Scalar> a2att_;
  Vec3<Scalar> integral_ = Vec3<Scalar>::Zero();
  Terms terms_{};
  Scalar last_yaw_ = Scalar(0);
  bool have_yaw_ = false;
};

}  // namespace gust
