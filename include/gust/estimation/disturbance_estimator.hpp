// The front end an autopilot calls (paper §III, the "recursive filtering" architecture of
// Fig. 3): the ESC commands (normalised, or PWM pulse widths) and the measured battery voltage
// go through gust's rotor maps and mixer (gust/model/mixer.hpp, paper §II-B) to the filter
// input u = [T̂ η̂_prop]; the onboard state estimator's output (p, v, attitude, ω) with its
// timestamp steps the disturbance filter (DisturbanceEkf or DisturbanceUkf) at whatever rate
// the data arrive; out come f̂_ext, η̂_ext with their covariance as a WrenchEstimate, and a
// health status.
//
// Timing: step(t, commands, voltage, z) predicts from the previous call's time to t with the
// previous call's input held (the commands sent at a call act until the next one), sub-stepping
// long intervals, then fuses z, then takes (commands, voltage) as the input of the next
// interval. Hot path: no heap allocation, no exceptions; every call returns a gust::Status.
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/disturbance_model.hpp"
#include "gust/model/mixer.hpp"
#include "gust/model/vehicle.hpp"
#include "gust/model/wrench_estimate.hpp"

namespace gust {

enum class EstimatorHealth : std::uint8_t {
  kUninitialized,  ///< no estimate yet (or after reset())
  kConverging,     ///< running; the disturbance covariance is still above the validity bounds
  kHealthy,        ///< estimate valid, last step nominal
  kDegraded,       ///< estimate valid, but the last step had a problem (held input, rejected data)
  kFault,          ///< too many consecutive failed steps: the estimate must not be used
};

constexpr const char* to_string(EstimatorHealth h) noexcept {
  switch (h) {
    case EstimatorHealth::kUninitialized: return "uninitialized";
    case EstimatorHealth::kConverging: return "converging";
    case EstimatorHealth::kHealthy: return "healthy";
    case EstimatorHealth::kDegraded: return "degraded";
    case EstimatorHealth::kFault: return "fault";
  }
  return "unknown";
}

template <typename Scalar = double>
struct DisturbanceEstimatorConfig {
  /// Prediction intervals longer than this are split into sub-steps (≤ the filter's max_dt):
  /// forward Euler on the attitude dynamics loses accuracy beyond a few tens of ms.
  Scalar max_step = Scalar(0.02);
  /// A measurement gap longer than this re-initialises the filter from the measurement: the
  /// disturbance may have changed arbitrarily during an outage.
  Scalar max_gap = Scalar(0.5);
  /// An invalid input (NaN commands or a voltage outside the accepted band) is replaced by the
  /// last valid one for at most this long [s]; after that the prediction is skipped.
  Scalar input_hold = Scalar(0.1);
  /// Accepted battery voltages, as fractions of the vehicle's nominal voltage: a reading outside
  /// is a sensor fault (a 3S pack spans ≈ 0.8–1.15 of its 11.1 V nominal).
  Scalar min_voltage_ratio = Scalar(0.5);
  Scalar max_voltage_ratio = Scalar(1.5);
  /// The estimate is reported valid only when every σ of f̂ / η̂ is below these.
  Scalar valid_force_sigma = Scalar(0.5);    ///< [N]
  Scalar valid_torque_sigma = Scalar(0.05);  ///< [N·m]
  /// Consecutive steps with a failed prediction or a failed update after which kFault.
  int fault_after = 50;

  Validation validate() const {
    Validation v("disturbance_estimator");
    v.positive("max_step", static_cast<double>(max_step));
    v.positive("max_gap", static_cast<double>(max_gap));
    v.non_negative("input_hold", static_cast<double>(input_hold));
    v.positive("min_voltage_ratio", static_cast<double>(min_voltage_ratio));
    v.less("min_voltage_ratio", static_cast<double>(min_voltage_ratio), "max_voltage_ratio",
           static_cast<double>(max_voltage_ratio));
    v.positive("valid_force_sigma", static_cast<double>(valid_force_sigma));
    v.positive("valid_torque_sigma", static_cast<double>(valid_torque_sigma));
    v.require(fault_after >= 1, "fault_after", "must be >= 1");
    return v;
  }
};

/// The filter tuning `base` with the vehicle's mass and inertia (the rest unchanged).
template <typename Scalar, int N>
DisturbanceFilterConfig<Scalar> filter_config_for(const VehicleParams<Scalar, N>& vehicle,
                                                  DisturbanceFilterConfig<Scalar> base = {}) {
  base.body.mass = vehicle.mass;
  base.body.inertia = vehicle.inertia;
  return base;
}

/// Filter: DisturbanceEkf<Scalar> or DisturbanceUkf<Scalar>; N: number of rotors.
template <class Filter, int N = 4>
class DisturbanceEstimator {
 public:
  using Scalar = typename Filter::Scalar;
  using MixerType = Mixer<Scalar, N>;
  using Vehicle = VehicleParams<Scalar, N>;
  using Commands = Vec<Scalar, N>;
  using Measurement = VehicleMeasurement<Scalar>;
  using Input = DisturbanceInput<Scalar>;
  using Config = DisturbanceEstimatorConfig<Scalar>;
  using FilterConfig = DisturbanceFilterConfig<Scalar>;

  /// The filter built from `tuning` with the vehicle's mass and inertia, the mixer from the
  /// vehicle's geometry and rotor maps. Never throws: with an invalid vehicle, tuning or
  /// config the estimator is not configured(), step() returns kInvalidConfig, and
  /// validation() names the bad field.
  explicit DisturbanceEstimator(const Vehicle& vehicle, const FilterConfig& tuning = FilterConfig(),
                                const Config& config = Config())
      : DisturbanceEstimator(Filter(filter_config_for(vehicle, tuning)), MixerType(vehicle), config) {}

  DisturbanceEstimator(Filter filter, MixerType mixer, const Config& config = Config())
      : filter_(std::move(filter)), mixer_(std::move(mixer)), cfg_(config) {
    configured_ = validation().ok();
    v_min_ = cfg_.min_voltage_ratio * mixer_.params().voltage_nominal;
    v_max_ = cfg_.max_voltage_ratio * mixer_.params().voltage_nominal;
  }

  /// One autopilot cycle at time t [s] with normalised ESC commands: predicts from the previous
  /// call with the input held since then, fuses the measured state z, and takes (commands,
  /// voltage) as the input for the next interval. Returns the most severe status of the cycle;
  /// rejected data leave the estimate untouched.
  Status step(Scalar t, const Commands& esc_commands, Scalar battery_voltage, const Measurement& z) noexcept {
    last_ = step_impl(t, &esc_commands, battery_voltage, z);
    return last_;
  }

  /// The same with PWM pulse widths [µs] (the vehicle's PWM endpoints).
  Status step_pwm(Scalar t, const Commands& pwm_us, Scalar battery_voltage, const Measurement& z) noexcept {
    Commands u;
    for (int i = 0; i < N; ++i) u(i) = command_from_pwm(pwm_us(i), mixer_.params().pwm);
    return step(t, u, battery_voltage, z);
  }

  /// f̂_ext (world), η̂_ext (body) with covariance; `valid` only in kHealthy / kDegraded.
  WrenchEstimate<Scalar> estimate() const noexcept {
    WrenchEstimate<Scalar> w = filter_.wrench_estimate();
    w.valid = health_ == EstimatorHealth::kHealthy || health_ == EstimatorHealth::kDegraded;
    return w;
  }

  bool configured() const noexcept { return configured_; }
  /// Why the estimator is not configured (ok() when it is): the vehicle, the filter tuning,
  /// then this config.
  Validation validation() const {
    Validation v = mixer_.validation();
    if (v.ok()) v = filter_.validation();
    if (v.ok()) v = cfg_.validate();
    if (v.ok() && cfg_.max_step > filter_.config().max_dt)
      v.fail("disturbance_estimator.max_step") << "must be <= the filter's max_dt (" << filter_.config().max_dt
                                               << " s)";
    return v;
  }

  EstimatorHealth health() const noexcept { return health_; }
  Status last_status() const noexcept { return last_; }
  /// Time of the last accepted measurement [s].
  Scalar time() const noexcept { return t_prev_; }
  /// The input the next prediction will use (the mixed commands of the last valid call).
  const Input& held_input() const noexcept { return u_; }
  /// Status of the last mixing of the commands (kSaturated: commands clipped to the ESC range).
  Status last_mix_status() const noexcept { return mix_status_; }

  void reset() noexcept {
    filter_.reset();
    have_input_ = false;
    failures_ = 0;
    health_ = EstimatorHealth::kUninitialized;
    last_ = Status::kNotInitialized;
    mix_status_ = Status::kOk;
  }

  const Filter& filter() const noexcept { return filter_; }
  Filter& filter() noexcept { return filter_; }
  const MixerType& mixer() const noexcept { return mixer_; }
  const Config& config() const noexcept { return cfg_; }

 private:
  Status step_impl(Scalar t, const Commands* commands, Scalar voltage, const Measurement& z) noexcept {
    using std::isfinite;
    if (!configured_) return Status::kInvalidConfig;
    if (!isfinite(t)) return Status::kInvalidDt;
    if (!filter_.initialized()) {
      const Status si = filter_.initialize(z);
      if (si != Status::kOk) return si;
      t_prev_ = t;
      failures_ = 0;
      take_input(t, *commands, voltage);
      health_ = classify(Status::kOk);
      return Status::kOk;
    }
    const Scalar dt = t - t_prev_;
    if (!(dt > Scalar(0))) return Status::kInvalidDt;  // repeated or out-of-order timestamp
    Status s = Status::kOk;
    if (dt > cfg_.max_gap) {
      const Status si = filter_.initialize(z);
      if (si != Status::kOk) return si;
      t_prev_ = t;
      take_input(t, *commands, voltage);
      health_ = classify(Status::kFallback);
      return Status::kFallback;
    }
    bool failed = false;
    if (have_input_ && t_prev_ - t_input_ <= cfg_.input_hold) {
      Scalar left = dt;
      while (left > Scalar(0)) {
        const Scalar h = left > cfg_.max_step ? cfg_.max_step : left;
        const Status sp = filter_.predict(u_, h);
        s = worst(s, sp);
        if (sp != Status::kOk && sp != Status::kSaturated && sp != Status::kNotPositiveDefinite) {
          failed = true;  // rejected: the state did not advance
          break;
        }
        left -= h;
        if (left < cfg_.max_step * Scalar(1e-6)) break;  // rounding remainder
      }
      if (t_prev_ > t_input_) s = worst(s, Status::kFallback);  // predicted with a held input
    } else {
      failed = true;
      s = worst(s, Status::kFallback);  // no usable input: measurement update only
    }
    const Status su = filter_.update(z);
    s = worst(s, su);
    if (su == Status::kNanInput || su == Status::kInvalidArgument || su == Status::kNotInitialized) failed = true;
    t_prev_ = t;
    take_input(t, *commands, voltage);
    failures_ = failed ? failures_ + 1 : 0;
    health_ = classify(s);
    return s;
  }

  void take_input(Scalar t, const Commands& commands, Scalar voltage) noexcept {
    if (!(voltage >= v_min_ && voltage <= v_max_)) {  // also rejects NaN
      mix_status_ = Status::kInvalidArgument;
      return;
    }
    typename MixerType::Mix out;
    mix_status_ = mixer_.mix(commands, voltage, out);
    if (!is_ok(mix_status_) || !out.wrench.allFinite()) return;
    u_ = out.wrench;  // [T, η_x, η_y, η_z], the filter's input layout
    t_input_ = t;
    have_input_ = true;
  }

  EstimatorHealth classify(Status s) const noexcept {
    if (!filter_.initialized()) return EstimatorHealth::kUninitialized;
    if (failures_ >= cfg_.fault_after) return EstimatorHealth::kFault;
    const auto& P = filter_.covariance();
    const Scalar vf = cfg_.valid_force_sigma * cfg_.valid_force_sigma;
    const Scalar vt = cfg_.valid_torque_sigma * cfg_.valid_torque_sigma;
    for (int i = 0; i < 3; ++i)
      if (!(P(dist_idx::force.start + i, dist_idx::force.start + i) <= vf) ||
          !(P(dist_idx::torque.start + i, dist_idx::torque.start + i) <= vt))
        return EstimatorHealth::kConverging;
    return is_ok(s) ? EstimatorHealth::kHealthy : EstimatorHealth::kDegraded;
  }

  static_assert(dist_input_idx::thrust.start == 0 && dist_input_idx::torque.start == 1,
                "the mixer's wrench [T, η] must be the filter input's layout");

  Filter filter_;
  MixerType mixer_;
  Config cfg_;
  bool configured_ = false;
  Scalar v_min_ = Scalar(0), v_max_ = Scalar(0);
  Input u_ = Input::Zero();
  Scalar t_prev_ = Scalar(0);
  Scalar t_input_ = Scalar(0);
  bool have_input_ = false;
  int failures_ = 0;
  EstimatorHealth health_ = EstimatorHealth::kUninitialized;
  Status last_ = Status::kNotInitialized;
  Status mix_status_ = Status::kOk;
};

}  // namespace gust
