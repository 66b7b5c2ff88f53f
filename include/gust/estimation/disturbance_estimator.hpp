// The front end an autopilot calls (paper §III, Fig. "Recursive filtering architecture"): ESC
// commands (or PWM) and the battery voltage go through the rotor maps and the mixer to
// u = [T̂ η̂_prop]; the measured state (p, v, attitude, ω) with its timestamp steps the
// disturbance filter (DisturbanceEkf or DisturbanceUkf) at whatever rate the data arrive; out
// come f̂_ext, η̂_ext with their covariance as a WrenchEstimate, and a health status.
//
// Requirements on Mixer (duck-typed, no base class):
//   using Commands = ...;        // the autopilot's per-rotor commands (ESC units or PWM)
//   R mix(const Commands& commands, Scalar battery_voltage) const;
// where R is either DisturbanceInput<Scalar> ([T, η_x, η_y, η_z]) or a struct with members
// `thrust` (N, along +z_B) and `torque_B` or `eta_B` (N·m, body frame).
//
// Timing: step(t, commands, voltage, z) predicts from the previous call's time to t with the
// previous call's input held (the commands sent at a call act until the next one), then fuses z.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/disturbance_model.hpp"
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
  /// Prediction intervals longer than this are split into sub-steps (≤ the filter's max_dt).
  Scalar max_step = Scalar(0.02);
  /// A measurement gap longer than this re-initialises the filter from the measurement.
  Scalar max_gap = Scalar(0.5);
  /// An invalid input (NaN or out-of-domain commands/voltage) is replaced by the last valid one
  /// for at most this long [s]; after that the prediction is skipped (kDegraded/kFault).
  Scalar input_hold = Scalar(0.1);
  /// The estimate is reported valid only when every σ of f̂ / η̂ is below these.
  Scalar valid_force_sigma = Scalar(0.5);   ///< [N]
  Scalar valid_torque_sigma = Scalar(0.05); ///< [N·m]
  /// Consecutive steps with a failed prediction or a failed update after which kFault.
  int fault_after = 50;

  Validation validate() const {
    Validation v("disturbance_estimator");
    v.positive("max_step", static_cast<double>(max_step));
    v.positive("max_gap", static_cast<double>(max_gap));
    v.non_negative("input_hold", static_cast<double>(input_hold));
    v.positive("valid_force_sigma", static_cast<double>(valid_force_sigma));
    v.positive("valid_torque_sigma", static_cast<double>(valid_torque_sigma));
    v.require(fault_after >= 1, "fault_after", "must be >= 1");
    return v;
  }
};

namespace detail {
template <class R, class = void>
struct has_torque_B : std::false_type {};
template <class R>
struct has_torque_B<R, std::void_t<decltype(std::declval<const R&>().torque_B)>> : std::true_type {};
template <class R, class = void>
struct has_eta_B : std::false_type {};
template <class R>
struct has_eta_B<R, std::void_t<decltype(std::declval<const R&>().eta_B)>> : std::true_type {};

/// The mixer's output as the filter input u = [T, η].
template <typename Scalar, class R>
DisturbanceInput<Scalar> to_disturbance_input(const R& r) {
  if constexpr (std::is_convertible_v<R, DisturbanceInput<Scalar>>) {
    return r;
  } else if constexpr (has_torque_B<R>::value) {
    return make_disturbance_input<Scalar>(static_cast<Scalar>(r.thrust), r.torque_B.template cast<Scalar>());
  } else {
    static_assert(has_eta_B<R>::value,
                  "Mixer::mix must return [T, eta] or a struct with thrust and torque_B (or eta_B)");
    return make_disturbance_input<Scalar>(static_cast<Scalar>(r.thrust), r.eta_B.template cast<Scalar>());
  }
}
}  // namespace detail

/// Filter: DisturbanceEkf<Scalar> or DisturbanceUkf<Scalar> (anything with their interface).
template <class Filter, class Mixer>
class DisturbanceEstimator {
 public:
  using Scalar = typename Filter::Scalar;
  using Commands = typename Mixer::Commands;
  using Measurement = VehicleMeasurement<Scalar>;
  using Input = DisturbanceInput<Scalar>;
  using Config = DisturbanceEstimatorConfig<Scalar>;

  DisturbanceEstimator(Filter filter, Mixer mixer, const Config& config = Config())
      : filter_(std::move(filter)), mixer_(std::move(mixer)), cfg_(validated(config)) {
    Validation v("disturbance_estimator");
    v.require(!(cfg_.max_step > filter_.config().max_dt), "max_step", "must be <= the filter's max_dt");
    v.throw_if_invalid();
  }

  /// One autopilot cycle at time t [s]: predicts from the previous call with the input held
  /// since then, fuses the measured state z, and takes (commands, voltage) as the input for the
  /// next interval. Returns the most severe status of the cycle; the estimate is untouched by
  /// rejected data.
  Status step(Scalar t, const Commands& commands, Scalar battery_voltage, const Measurement& z) noexcept {
    last_ = step_impl(t, commands, battery_voltage, z);
    return last_;
  }

  /// f̂_ext (world), η̂_ext (body) with covariance; valid only in kHealthy / kDegraded.
  WrenchEstimate<Scalar> estimate() const noexcept {
    WrenchEstimate<Scalar> w = filter_.wrench_estimate();
    w.valid = health_ == EstimatorHealth::kHealthy || health_ == EstimatorHealth::kDegraded;
    return w;
  }

  EstimatorHealth health() const noexcept { return health_; }
  Status last_status() const noexcept { return last_; }
  /// Time of the last accepted measurement [s].
  Scalar time() const noexcept { return t_prev_; }
  /// The input the next prediction will use (the mixed commands of the last valid call).
  const Input& held_input() const noexcept { return u_; }

  void reset() noexcept {
    filter_.reset();
    have_input_ = false;
    failures_ = 0;
    health_ = EstimatorHealth::kUninitialized;
    last_ = Status::kNotInitialized;
  }

  const Filter& filter() const noexcept { return filter_; }
  Filter& filter() noexcept { return filter_; }
  const Mixer& mixer() const noexcept { return mixer_; }
  const Config& config() const noexcept { return cfg_; }

 private:
  Status step_impl(Scalar t, const Commands& commands, Scalar voltage, const Measurement& z) noexcept {
    using std::isfinite;
    if (!isfinite(t)) return Status::kInvalidDt;
    if (!filter_.initialized()) {
      const Status si = filter_.initialize(z);
      if (si != Status::kOk) return si;
      t_prev_ = t;
      failures_ = 0;
      take_input(t, commands, voltage);
      health_ = classify(Status::kOk);
      return Status::kOk;
    }
    const Scalar dt = t - t_prev_;
    if (!(dt > Scalar(0))) return Status::kInvalidDt;  // repeated or out-of-order timestamp
    Status s = Status::kOk;
    if (dt > cfg_.max_gap) {
      // A data outage: the disturbance may have changed arbitrarily; start again.
      const Status si = filter_.initialize(z);
      if (si != Status::kOk) return si;
      t_prev_ = t;
      take_input(t, commands, voltage);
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
    take_input(t, commands, voltage);
    failures_ = failed ? failures_ + 1 : 0;
    health_ = classify(s);
    return s;
  }

  void take_input(Scalar t, const Commands& commands, Scalar voltage) noexcept {
    using std::isfinite;
    if (!isfinite(voltage)) return;
    const Input u = detail::to_disturbance_input<Scalar>(mixer_.mix(commands, voltage));
    if (!u.allFinite()) return;
    u_ = u;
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
    return s == Status::kOk || s == Status::kSaturated ? EstimatorHealth::kHealthy : EstimatorHealth::kDegraded;
  }

  Filter filter_;
  Mixer mixer_;
  Config cfg_;
  Input u_ = Input::Zero();
  Scalar t_prev_ = Scalar(0);
  Scalar t_input_ = Scalar(0);
  bool have_input_ = false;
  int failures_ = 0;
  EstimatorHealth health_ = EstimatorHealth::kUninitialized;
  Status last_ = Status::kNotInitialized;
};

}  // namespace gust
