// Implementation detail of gust::DisturbanceEkf and gust::DisturbanceUkf (not a public API):
// the part of the two paper filters that does not depend on the attitude representation —
// prediction, per-group measurement updates with the gate-recovery counter, the covariance
// blocks of the disturbance, and the WrenchEstimate handed to controllers.
#pragma once

#include <array>

#include "gust/core/index.hpp"

#include "gust/core/status.hpp"
#include "gust/core/types.hpp"
#include "gust/core/validate.hpp"
#include "gust/estimation/disturbance_model.hpp"
#include "gust/estimation/filter_model.hpp"
#include "gust/model/wrench_estimate.hpp"

namespace gust {
namespace detail {

/// FilterT is Ekf<…> or Ukf<…> of a disturbance model; RateStored, ForceStored, TorqueStored
/// are the stored offsets of ω, f_ext and η_ext (the tangent offsets are dist_idx's; p and v
/// are stored at their tangent offsets in both filters).
template <class FilterT, int RateStored, int ForceStored, int TorqueStored>
class DisturbanceFilterBase {
 public:
  using Filter = FilterT;
  using Model = typename Filter::ModelType;
  using Scalar = typename Filter::Scalar;
  using State = typename Filter::State;
  using Covariance = typename Filter::Covariance;
  using Input = DisturbanceInput<Scalar>;
  using Config = DisturbanceFilterConfig<Scalar>;
  using Measurement = VehicleMeasurement<Scalar>;

  const Config& config() const noexcept { return cfg_; }
  bool initialized() const noexcept { return filter_.initialized(); }
  /// False when the tuning was invalid: every call then returns kInvalidConfig.
  bool configured() const noexcept { return filter_.configured(); }
  /// Why the tuning is invalid (ok() when it is valid).
  Validation validation() const {
    Validation v = cfg_.validate();
    if (v.ok()) v = filter_.validation();
    return v;
  }
  void reset() noexcept {
    filter_.reset();
    gated_.fill(0);
    info_.fill(UpdateInfo<Scalar>{});
  }

  /// Starts from an explicit state and covariance (symmetrised; must be PD).
  Status initialize(const State& x0, const Covariance& P0) noexcept {
    gated_.fill(0);
    return filter_.initialize(x0, P0);
  }

  /// Prediction over dt with u = [T̂, η̂_prop] (held constant over the step).
  Status predict(const Input& u, Scalar dt) noexcept { return filter_.predict(u, dt); }
  Status predict(Scalar thrust, const Vec3<Scalar>& eta_prop_B, Scalar dt) noexcept {
    return filter_.predict(make_disturbance_input(thrust, eta_prop_B), dt);
  }

  const State& state() const noexcept { return filter_.state(); }
  const Covariance& covariance() const noexcept { return filter_.covariance(); }
  Vec3<Scalar> force() const { return filter_.state().template segment<3>(ForceStored); }
  Vec3<Scalar> torque() const { return filter_.state().template segment<3>(TorqueStored); }

  /// f̂_ext (world) and η̂_ext (body) with their covariance blocks; valid once initialised.
  WrenchEstimate<Scalar> wrench_estimate() const {
    WrenchEstimate<Scalar> w;
    w.force_W = force();
    w.torque_B = torque();
    w.force_cov = blk(filter_.covariance(), dist_idx::force, dist_idx::force);
    w.torque_cov = blk(filter_.covariance(), dist_idx::torque, dist_idx::torque);
    w.valid = filter_.initialized();
    return w;
  }

  /// What the last update did to group g (dist_meas::kPosition … kRate).
  const UpdateInfo<Scalar>& group_info(int g) const noexcept { return info_[static_cast<std::size_t>(g)]; }

  const Filter& filter() const noexcept { return filter_; }
  Filter& filter() noexcept { return filter_; }

 protected:
  // An invalid tuning is caught here and the generic filter is left unconfigured, so that
  // every call reports kInvalidConfig.
  DisturbanceFilterBase(const Config& cfg, const Model& model, typename Filter::Config fcfg)
      : cfg_(cfg), filter_(model, cfg.validate().ok() ? fcfg : invalid(fcfg)) {}

  // A filter configuration that fails its own validation (max_dt = 0).
  static typename Filter::Config invalid(typename Filter::Config fcfg) noexcept {
    fcfg.max_dt = Scalar(0);
    return fcfg;
  }

  template <class MeasModel>
  static MeasModel make_group(const Vec3<Scalar>& sigma, Scalar gate) {
    MeasModel m;
    m.variance = sigma.cwiseProduct(sigma);
    m.gate = gate;
    return m;
  }

  /// One group's update, with recovery: after cfg.gate_reset_count consecutive gated updates
  /// the group's states are re-initialised from the measurement, and the states it drives are
  /// reset to their prior (velocity and position: f_ext; attitude and rates: η_ext; position
  /// or attitude without velocity or rates measured: those too) — a wrong disturbance
  /// estimate is what keeps such a group inconsistent. Reported as kFallback. `mask` is the
  /// whole measurement's mask.
  template <class Z, class Zv>
  Status update_group(int g, const Z& model, const Zv& zg, MeasurementMask bits, MeasurementMask mask) noexcept {
    auto& info = info_[static_cast<std::size_t>(g)];
    if (bits == 0u) {
      info = UpdateInfo<Scalar>{};
      return Status::kOk;
    }
    Status s = filter_.update(model, zg, bits);
    info = filter_.last_update();
    int& count = gated_[static_cast<std::size_t>(g)];
    if (s == Status::kGated) {
      if (cfg_.gate_reset_count > 0 && ++count >= cfg_.gate_reset_count) {
        count = 0;
        Status r = filter_.reset_to_measurement(model, zg, bits);
        if (is_ok(r)) r = reset_driven_states(g, mask);
        s = is_ok(r) ? Status::kFallback : r;
        info.status = s;
      }
    } else if (is_ok(s)) {
      count = 0;
    }
    return s;
  }

  /// Once per step, after all groups: the Cholesky check of cfg.pd_check == kAfterUpdate/kAlways
  /// (also when every group was rejected: the prediction may have lost definiteness then).
  Status finish_update(Status s) noexcept {
    if (filter_.initialized() && checks_after_update(cfg_.pd_check)) s = worst(s, filter_.check_covariance());
    return s;
  }

 private:
  Status reset_driven_states(int g, MeasurementMask mask) noexcept {
    const Scalar vu = cfg_.init_sigma_unmeasured * cfg_.init_sigma_unmeasured;
    Status s = Status::kOk;
    if (g == dist_meas::kPosition || g == dist_meas::kVelocity)
      s = worst(s, reset_to_zero(dist_idx::force.start, ForceStored,
                                 cfg_.init_sigma_force * cfg_.init_sigma_force));
    if (g == dist_meas::kAttitude || g == dist_meas::kRate)
      s = worst(s, reset_to_zero(dist_idx::torque.start, TorqueStored,
                                 cfg_.init_sigma_torque * cfg_.init_sigma_torque));
    if (g == dist_meas::kPosition && dist_meas::group_bits(mask, dist_meas::kVelocity) == 0u)
      s = worst(s, reset_to_zero(dist_idx::vel.start, dist_idx::vel.start, vu));
    if (g == dist_meas::kAttitude && dist_meas::group_bits(mask, dist_meas::kRate) == 0u)
      s = worst(s, reset_to_zero(dist_idx::rate.start, RateStored, vu));
    return s;
  }
  Status reset_to_zero(int tangent_start, int stored_start, Scalar variance) noexcept {
    const std::array<int, 3> idx{{tangent_start, tangent_start + 1, tangent_start + 2}};
    const Vec3<Scalar> delta = -filter_.state().template segment<3>(stored_start);
    return filter_.reset_coordinates(idx, delta, Vec3<Scalar>::Constant(variance));
  }

 protected:

  Config cfg_;
  Filter filter_;
  std::array<int, dist_meas::kGroups> gated_{};
  std::array<UpdateInfo<Scalar>, dist_meas::kGroups> info_{};
};

}  // namespace detail
}  // namespace gust
